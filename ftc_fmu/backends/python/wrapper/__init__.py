"""Our FMI 2.0 binary for Python FMUs: ``fmi2_python.c`` (compiled at build time) and ``loader.py``."""

from pathlib import Path

#: The C source of the FMU binary.
SOURCE = Path(__file__).resolve().parent / "fmi2_python.c"
#: The loader the binary executes, relative to an FMU's ``resources`` folder.
LOADER = "ftc_fmu/backends/python/wrapper/loader.py"
