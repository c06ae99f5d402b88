"""The options several commands share, defined once: how a run is overridden, which result files and
figures it writes, which build of our FMUs it runs or packs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import List, Optional

from ..sim.system import SYSTEM_BACKENDS


def add_no_plots_option(p, old_spelling: bool = True, help: str = "write no figures") -> None:
    """``--no-plots`` (and, unless ``old_spelling`` is False, its old spelling ``--no-plot``, hidden)."""
    p.add_argument("--no-plots", action="store_true", help=help)
    if old_spelling:
        p.add_argument("--no-plot", dest="no_plots", action="store_true", help=argparse.SUPPRESS)


def add_run_options(p, out_default: str = "the scenario's output.folder") -> None:
    """The options every command that runs a system takes (``run``, ``run-ssp``)."""
    p.add_argument("--out", type=Path, default=None, help=f"output folder (default: {out_default})")
    p.add_argument("--stop", type=float, default=None, help="override the stop time (s)")
    p.add_argument("--step", type=float, default=None, help="override the base communication step (s)")
    p.add_argument("--set", action="append", metavar="COMP.PARAM=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--timeout", type=float, default=None, help="wall-clock limit (s); stops cleanly between steps")
    add_no_plots_option(p)
    p.add_argument("--format", action="append", metavar="FMT",
                   help="result files besides results.csv: parquet, mat (comma-separated or repeated; default: the "
                        "scenario's output.format)")
    p.add_argument("--fmu-logging", action="store_true",
                   help="print the FMUs' own log messages on the console as they come")
    add_backend_option(p, "run")


def add_backend_option(p, verb: str) -> None:
    """``--backend python|native|auto``: which build of our FMUs to ``verb`` (``"run"``, ``"pack"``)."""
    p.add_argument("--backend", choices=SYSTEM_BACKENDS, default=None,
                   help=f"which build of our FMUs to {verb} (default: the scenario's experiment.backend, else auto: "
                        f"native FMUs where the block has kernels)")


def comma_separated(items: Optional[List[str]]) -> Optional[List[str]]:
    """``--format csv,mat --format parquet`` as ``["csv", "mat", "parquet"]`` (None when not given)."""
    return [f for item in items for f in item.split(",")] if items else None


def result_formats(args: argparse.Namespace) -> Optional[list]:
    """``--format csv,mat --format parquet`` as a list (None: the scenario's output.format)."""
    return comma_separated(getattr(args, "format", None))
