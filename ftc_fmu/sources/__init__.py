"""Signal sources: kernel blocks that know only :mod:`ftc_fmu.core` (no FMI)."""
