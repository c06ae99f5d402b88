"""``orchestrator.outputs`` is :mod:`orchestrator.sim.output_folder` (output folders checked before a
run and locked during it), kept at this name for ``ftc_fmu/cli.py`` (``ftc-fmu build --out``), which
imports ``check_folder`` from here; remove it once that import names ``orchestrator.sim.output_folder``."""

from ..sim.output_folder import OutputBusyError, OutputError, OutputLock, check_file_target, check_folder

__all__ = ["check_folder", "check_file_target", "OutputLock", "OutputError", "OutputBusyError"]
