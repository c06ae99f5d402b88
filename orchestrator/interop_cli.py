"""``ftc-fmu export-ssp``, ``export-container``, ``run-ssp`` and ``ftc-fmu run FILE.ssp``.

``orchestrator.cli`` calls :func:`add_subcommands` after it has added ``run``; this module adds
its subcommands and lets ``run`` take an ``.ssp`` file as well as a TOML scenario (the ``run``
handler is wrapped: a TOML file goes to the original handler unchanged).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable

from .cli import add_run_options


def _scenario_with_backend(args: argparse.Namespace):
    """The scenario file, or its System with ``--backend`` applied (which build of our FMUs to pack)."""
    if getattr(args, "backend", None) is None:
        return args.scenario
    from .scenario import load_scenario

    system = load_scenario(Path(args.scenario))
    system.backend = args.backend
    return system


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from .ssp import export_ssp

    path = export_ssp(_scenario_with_backend(args), args.out, parameter_files=args.ssv)
    print(f"{args.scenario} -> {path} (SSP 1.0, validated against the SSP 1.0 schema)")
    return 0


def _cmd_export_container(args: argparse.Namespace) -> int:
    from .container import ContainerValidationError, export_container

    try:
        path = export_container(_scenario_with_backend(args), args.out, algorithm=args.algorithm,
                                validate=args.validate)
    except ContainerValidationError as error:
        print(f"ftc-fmu export-container: error: {error}", file=sys.stderr)
        return 1
    checked = ", validated by FMPy and its default experiment" if args.validate else ""
    print(f"{args.scenario} -> {path} (one FMI 2.0 co-simulation FMU, FMPy container{checked})")
    return 0


def run_ssp_command(path: Path, out, stop, step, sets, timeout, plots: bool = True, formats=None,
                    fmu_logging: bool = False) -> int:
    """``ftc-fmu run FILE.ssp``: import the SSP and run it like a scenario; returns the exit code."""
    from .cli import run_command
    from .ssp import import_ssp

    return run_command(import_ssp(path, stop=stop, step=step), out, None, None, sets, timeout, plots, label=path,
                       formats=formats, fmu_logging=fmu_logging)


def _cmd_run_ssp(args: argparse.Namespace) -> int:
    from .cli import _formats

    return run_ssp_command(args.ssp, args.out, args.stop, args.step, args.set, args.timeout, not args.no_plots,
                           _formats(args), args.fmu_logging)


def _wrap_run(original: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        if Path(args.scenario).suffix.lower() == ".ssp":
            from .cli import _formats

            return run_ssp_command(Path(args.scenario), args.out, args.stop, args.step, args.set, args.timeout,
                                   not args.no_plots, _formats(args), args.fmu_logging)
        return original(args)
    return run


def _add_backend_option(p) -> None:
    p.add_argument("--backend", choices=("python", "native", "auto"), default=None,
                   help="which build of our FMUs to pack (default: the scenario's experiment.backend, else auto: "
                        "native FMUs where the block has kernels)")


def add_subcommands(sub) -> None:
    """Add ``export-ssp``, ``export-container`` and ``run-ssp``; let ``run`` accept ``.ssp`` files."""
    p = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (.ssp) with its FMUs")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("out", type=Path, help="the .ssp file to write")
    p.add_argument("--ssv", action="store_true", help="parameter values in resources/*.ssv files (default: inline)")
    _add_backend_option(p)
    p.set_defaults(handler=_cmd_export_ssp)

    p = sub.add_parser("export-container", help="pack a whole scenario into ONE co-simulation FMU (FMPy container)")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    p.add_argument("out", type=Path, help="the .fmu file to write")
    p.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default=None,
                   help="coupling inside the container (default: the scenario's algorithm)")
    p.add_argument("--no-validate", dest="validate", action="store_false",
                   help="skip FMPy's validator and the default-experiment simulation")
    _add_backend_option(p)
    p.set_defaults(handler=_cmd_export_container)

    p = sub.add_parser("run-ssp", help="run an SSP 1.0 archive (ours or another tool's): CSV, figures, summary")
    p.add_argument("ssp", type=Path, help="the .ssp file")
    add_run_options(p, out_default="results/<ssp name>")
    p.set_defaults(handler=_cmd_run_ssp)

    run = sub.choices.get("run")
    if run is not None:
        original = run.get_default("handler")
        if original is not None:
            run.set_defaults(handler=_wrap_run(original))
            for action in run._actions:  # say so in `ftc-fmu run --help`
                if action.dest == "scenario":
                    action.help = "scenario TOML file, or an SSP 1.0 archive (.ssp)"
