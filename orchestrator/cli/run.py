"""``ftc-fmu run SCENARIO.toml|FILE.ssp`` and ``ftc-fmu demo``: run one system from the command line."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Dict, Optional

from ftc_fmu.locations import resolve_scenario, scenarios_dir

from .options import add_no_plots_option, add_run_options, result_formats

DEMO_SCENARIO = scenarios_dir() / "demo.toml"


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
    from ..errors import ScenarioError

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
    from ..errors import SimulationError
    from ..sim.scenario import run_scenario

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


def run_ssp_command(path: Path, out, stop, step, sets, timeout, plots: bool = True, formats=None,
                    fmu_logging: bool = False) -> int:
    """``ftc-fmu run FILE.ssp``: import the SSP and run it like a scenario; returns the exit code."""
    from ..interop.ssp import errors_name_the_ssp, import_ssp

    with errors_name_the_ssp():
        return run_command(import_ssp(path, stop=stop, step=step), out, None, None, sets, timeout, plots,
                           label=path, formats=formats, fmu_logging=fmu_logging)


def _cmd_run(args: argparse.Namespace) -> int:
    if Path(args.scenario).suffix.lower() == ".ssp":
        return run_ssp_command(Path(args.scenario), args.out, args.stop, args.step, args.set, args.timeout,
                               not args.no_plots, result_formats(args), args.fmu_logging)
    return run_command(resolve_scenario(args.scenario), args.out, args.stop, args.step, args.set, args.timeout,
                       not args.no_plots, label=args.scenario, backend=args.backend, formats=result_formats(args),
                       fmu_logging=getattr(args, "fmu_logging", False))


def _cmd_demo(args: argparse.Namespace) -> int:
    from ftc_fmu.backends.build import ensure_built

    print("building the FMUs that are missing or out of date ...")
    ensure_built(backend="auto")
    return run_command(DEMO_SCENARIO, args.out or Path("results/demo"), None, None, [], None, not args.no_plots)


def add_subcommands(sub) -> None:
    """Add ``run`` and ``demo`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("run", help="run a scenario file: CSV, PNG figures and summary.json")
    p.add_argument("scenario", type=Path, help="scenario TOML file, an SSP 1.0 archive (.ssp), or a scenario "
                                               "shipped with ftc-fmu by name (e.g. arm/case1; see "
                                               "'ftc-fmu scenarios list')")
    add_run_options(p)
    p.set_defaults(handler=_cmd_run)

    p = sub.add_parser("demo", help="build missing FMUs and run the default closed loop")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: results/demo)")
    add_no_plots_option(p, old_spelling=False)
    p.set_defaults(handler=_cmd_demo)
