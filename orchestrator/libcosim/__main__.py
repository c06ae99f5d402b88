"""``python -m orchestrator.libcosim SCENARIO.toml|FILE.ssp OUT.csv [--stop S] [--via ssp|api] [--consistent]``."""

from ..interop.libcosim import main

main()
