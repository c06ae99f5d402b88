"""``ftc-fmu run`` and ``ftc-fmu demo``: the orchestrator's part of the command line."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Dict, Optional

DEMO_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "demo.toml"


def _parse_value(text: str) -> Any:
    lowered = text.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _overrides(items) -> Dict[str, Any]:
    from .errors import ScenarioError

    overrides = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or "." not in key:
            raise ScenarioError(f"--set {item!r}: expected component.parameter=value")
        overrides[key.strip()] = _parse_value(value.strip())
    return overrides


class _Progress:
    """A tqdm bar that appears only for runs longer than a second."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.bar = None
        self.started = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            if time.perf_counter() - self.started < 1.0 and done < total:
                return
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=self.label, unit="step", file=sys.stderr, leave=False,
                            disable=None)  # None: no bar when stderr is not a terminal
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_command(scenario, out: Optional[Path], stop: Optional[float], step: Optional[float],
                sets, timeout: Optional[float], plots: bool = True, label: Optional[Path] = None,
                backend: Optional[str] = None, formats: Optional[list] = None, fmu_logging: bool = False) -> int:
    """Run one scenario (a TOML path or a System, e.g. an imported SSP) from the command line;
    returns the exit code (0: completed or terminated by an FMU, 1: stopped early). ``label``
    names it in the messages (default: the scenario path)."""
    from .errors import SimulationError
    from .run import run_scenario

    label = Path(label or scenario)
    progress = _Progress(label.stem)
    try:
        result = run_scenario(scenario, out=out, stop=stop, step=step, overrides=_overrides(sets),
                              timeout=timeout, progress=progress, plots=plots, backend=backend, formats=formats,
                              fmu_logging=fmu_logging)
    except SimulationError as error:
        progress.close()
        partial = error.result
        info = partial.info if partial is not None else {}
        folder = info.get("output_folder")
        if info.get("status") == "failed":  # the results could not be written (e.g. disk full)
            print(f"ftc-fmu run: error: {info.get('reason') or error}; free space (or choose another --out) and "
                  f"run again", file=sys.stderr)
        else:
            print(f"ftc-fmu run: the run stopped early: {error}", file=sys.stderr)
            if partial is not None:
                print(f"ftc-fmu run: {info.get('recorded_points', len(partial.time))} recorded points up to t = "
                      f"{error.time:.9g} s were written to {folder}", file=sys.stderr)
        if info.get("summary_error"):
            print(f"ftc-fmu run: {info['summary_error']}", file=sys.stderr)
        return 1
    progress.close()
    info = result.info
    how = f"{info['steps']} steps of {info['step']:g} s ({info['algorithm']}) in {info['wall_time']:.2f} s"
    if info.get("status") == "terminated":
        print(f"{label}: terminated by {info.get('failed_component')} at t = {info['terminated_at']:.9g} s "
              f"(fmi2Terminated) after {how} -> {info.get('output_folder')}")
    else:
        print(f"{label}: {how} -> {info.get('output_folder')}")
    for name, value in result.metrics.items():
        reason = result.metric_reasons.get(name)
        print(f"  {name} = {value}" + (f" ({reason})" if reason else ""))
    if info.get("summary_error"):
        print(f"ftc-fmu run: {info['summary_error']}", file=sys.stderr)
        return 1
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    return run_command(args.scenario, args.out, args.stop, args.step, args.set, args.timeout, not args.no_plots,
                       backend=args.backend, formats=_formats(args),
                       fmu_logging=getattr(args, "fmu_logging", False))


def _formats(args: argparse.Namespace) -> Optional[list]:
    """``--format csv,mat --format parquet`` as a list (None: the scenario's output.format)."""
    items = getattr(args, "format", None)
    return [f for item in items for f in item.split(",")] if items else None


def _cmd_demo(args: argparse.Namespace) -> int:
    from ftc_fmu.fmi.build import ensure_built

    print("building the FMUs that are missing or out of date ...")
    ensure_built(backend="auto")
    return run_command(DEMO_SCENARIO, args.out or Path("results/demo"), None, None, [], None, not args.no_plots)


def add_run_options(p, out_default: str = "the scenario's output.folder") -> None:
    """The options every command that runs a system takes (``run``, ``run-ssp``)."""
    p.add_argument("--out", type=Path, default=None, help=f"output folder (default: {out_default})")
    p.add_argument("--stop", type=float, default=None, help="override the stop time (s)")
    p.add_argument("--step", type=float, default=None, help="override the base communication step (s)")
    p.add_argument("--set", action="append", metavar="COMP.PARAM=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--timeout", type=float, default=None, help="wall-clock limit (s); stops cleanly between steps")
    p.add_argument("--no-plots", action="store_true", help="write no figures")
    p.add_argument("--no-plot", dest="no_plots", action="store_true", help=argparse.SUPPRESS)  # old spelling
    p.add_argument("--format", action="append", metavar="FMT",
                   help="result files besides results.csv: parquet, mat (comma-separated or repeated; default: the "
                        "scenario's output.format)")
    p.add_argument("--fmu-logging", action="store_true",
                   help="print the FMUs' own log messages on the console as they come")
    p.add_argument("--backend", choices=("python", "native", "auto"), default=None,
                   help="which build of our FMUs to run (default: the scenario's experiment.backend, else auto: "
                        "native FMUs where the block has kernels)")


def add_subcommands(sub) -> None:
    """Add ``run`` and ``demo`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("run", help="run a scenario file: CSV, PNG figures and summary.json")
    p.add_argument("scenario", type=Path, help="scenario TOML file")
    add_run_options(p)
    p.set_defaults(handler=_cmd_run)

    p = sub.add_parser("demo", help="build missing FMUs and run the default closed loop")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/demo)")
    p.add_argument("--no-plots", action="store_true", help="write no figures")
    p.set_defaults(handler=_cmd_demo)

    import importlib

    for module in _FEATURE_COMMANDS:  # each feature module adds its own subcommands
        try:
            feature = importlib.import_module(f"orchestrator.{module}")
        except ModuleNotFoundError as exc:
            if exc.name != f"orchestrator.{module}":
                raise
            continue
        feature.add_subcommands(sub)


#: Modules of the orchestrator that contribute subcommands through ``add_subcommands(sub)``.
_FEATURE_COMMANDS = ("interop_cli", "campaign_cli", "report_cli", "backends", "plot_cli")
