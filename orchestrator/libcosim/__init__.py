"""``orchestrator.libcosim`` is :mod:`orchestrator.interop.libcosim` (a scenario run under libcosim),
kept at this name for ``python -m orchestrator.libcosim SCENARIO.toml|FILE.ssp OUT.csv``."""

from ..interop.libcosim import clone_system, libcosim_missing, main, run_libcosim, with_consistent_inputs

__all__ = ["run_libcosim", "with_consistent_inputs", "clone_system", "libcosim_missing", "main"]
