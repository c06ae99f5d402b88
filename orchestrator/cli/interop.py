"""``ftc-fmu export-ssp``, ``export-container`` and ``run-ssp``: SSP 1.0 archives and container FMUs.

(``ftc-fmu run FILE.ssp`` is ``run-ssp``'s twin: :func:`orchestrator.cli.run.run_ssp_command`.)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..sim.system import ALGORITHMS
from .options import add_backend_option, add_run_options, result_formats
from .run import run_ssp_command


def _scenario_with_backend(args: argparse.Namespace):
    """The scenario file, or its System with ``--backend`` applied (which build of our FMUs to pack)."""
    if getattr(args, "backend", None) is None:
        return args.scenario
    from ..sim.scenario import load_scenario

    system = load_scenario(Path(args.scenario))
    system.backend = args.backend
    return system


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from ..interop.ssp import export_ssp

    path = export_ssp(_scenario_with_backend(args), args.out, parameter_files=args.ssv)
    print(f"{args.scenario} -> {path} (SSP 1.0, validated against the SSP 1.0 schema)")
    return 0


def _cmd_export_container(args: argparse.Namespace) -> int:
    from ..interop.container import ContainerValidationError, export_container

    try:
        path = export_container(_scenario_with_backend(args), args.out, algorithm=args.algorithm,
                                validate=args.validate)
    except ContainerValidationError as error:
        print(f"ftc-fmu export-container: error: {error}", file=sys.stderr)
        return 1
    checked = ", validated by FMPy and its default experiment" if args.validate else ""
    print(f"{args.scenario} -> {path} (one FMI 2.0 co-simulation FMU, FMPy container{checked})")
    return 0


def _cmd_run_ssp(args: argparse.Namespace) -> int:
    return run_ssp_command(args.ssp, args.out, args.stop, args.step, args.set, args.timeout, not args.no_plots,
                           result_formats(args), args.fmu_logging)


def add_subcommands(sub) -> None:
    """Add ``export-ssp``, ``export-container`` and ``run-ssp``."""
    p = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (.ssp) with its FMUs")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("out", type=Path, help="the .ssp file to write")
    p.add_argument("--ssv", action="store_true", help="parameter values in resources/*.ssv files (default: inline)")
    add_backend_option(p, "pack")
    p.set_defaults(handler=_cmd_export_ssp)

    p = sub.add_parser("export-container", help="pack a whole scenario into ONE co-simulation FMU (FMPy container)")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("out", type=Path, help="the .fmu file to write")
    p.add_argument("--algorithm", choices=ALGORITHMS, default=None,
                   help="coupling inside the container (default: the scenario's algorithm)")
    p.add_argument("--no-validate", dest="validate", action="store_false",
                   help="skip FMPy's validator and the default-experiment simulation")
    add_backend_option(p, "pack")
    p.set_defaults(handler=_cmd_export_container)

    p = sub.add_parser("run-ssp", help="run an SSP 1.0 archive (ours or another tool's): CSV, figures, summary")
    p.add_argument("ssp", type=Path, help="the .ssp file")
    add_run_options(p, out_default="results/<ssp name>")
    p.set_defaults(handler=_cmd_run_ssp)
