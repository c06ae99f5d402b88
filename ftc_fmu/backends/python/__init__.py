"""The Python FMU: our FMI 2.0 binary running the block's Python code in the importer's Python.

* :mod:`.slave`: ``BlockSlave``, the slave class the binary drives (FMI calls to block calls and statuses);
* :mod:`.state_codec`: FMU states serialized in a data-only format;
* :mod:`.wrapper`: the binary's C source (``fmi2_python.c``) and the loader it runs (``loader.py``);
* :mod:`.binary`: compiling that binary; :mod:`.bundle`: the code the FMU carries;
* :mod:`.build`: writing the FMU archive.
"""
