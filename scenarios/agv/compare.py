"""Comparison of the four AGV steering controllers (spec agv_path_following.md §7.2, Figs. 3-4 style).

Runs the sixteen scenario files of this folder (2 maneuvers x 2 initial conditions x PPC-FTC, PPC,
CBC-FTC, CBC) through the orchestrator, i.e. the FMUs (each into ``results/agv/<case>/``:
``results.csv``, ``summary.json``), and writes

* ``comparison.md`` and ``comparison.csv`` - the table of all sixteen runs, computed from the
  recorded signals (default: beside this script, where the checked-in copies live;
  ``tests/test_agv_acceptance.py`` checks they are current against the monolithic diagram, which
  the co-simulation reproduces bit for bit, see ``tests/test_agv_fmus.py``);
* per maneuver and initial condition, the scenario's figures with the four controllers overlaid
  (``--figures``, default ``results/agv/comparison``), drawn from the runs' folders exactly as
  ``ftc-fmu plot`` draws them: ``<maneuver>_<ic>_track.png`` (path and vehicle tracks in the
  plane), ``_preview_error`` (e_p in its funnel), ``_speed`` (speed and e_v in its funnel),
  ``_commands`` (steering and torque commands before and after the faults), ``_estimates``.
  The same figure from the command line, e.g.::

      ftc-fmu plot results/agv/dlc_pos_ppc_ftc results/agv/dlc_pos_ppc results/agv/dlc_pos_cbc_ftc \\
          results/agv/dlc_pos_cbc --figure preview_error --label PPC-FTC --label PPC --label CBC-FTC \\
          --label CBC --out dlc_pos_preview_error.pdf

Usage (from the repository root, a few minutes)::

    python scenarios/agv/compare.py [--runs DIR] [--reuse] [--table-dir DIR] [--figures DIR] [--no-figures]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ftc_fmu.controllers.agv_comparison import (CONTROLLERS, MANEUVERS, STEP, all_cases, case_metrics, case_name,
                                                comparison_markdown, write_comparison_csv)
from orchestrator import Result, SimulationError, run_scenario
from orchestrator.cli.plot import plot_runs

HERE = Path(__file__).resolve().parent
REFERENCE_JSON = HERE.parents[2] / "shared" / "specs" / "agv_path_following_reference_results.json"
FIGURES = ("track", "preview_error", "speed", "commands", "estimates")
IC_NAMES = {"+": "pos", "-": "neg"}


def run_cases(runs: Path, reuse: bool = False):
    """Run (or, with ``reuse``, read back) the sixteen scenarios; one table row per case."""
    rows = []
    for maneuver, ic, controller in all_cases():
        name = case_name(maneuver, ic, controller)
        folder = runs / name
        summary = folder / "summary.json"
        if reuse and summary.is_file() and json.loads(summary.read_text()).get("status") == "completed":
            result = Result.load(folder)
        else:
            try:
                result = run_scenario(HERE / f"{name}.toml", out=folder, plots=False)
            except SimulationError as error:  # a run that stops early is reported with what it recorded
                print(f"{name}: stopped early: {error}")
                result = error.result
        row = {"maneuver": maneuver, "ic": ic, "controller": controller, "dt": STEP,
               "T": MANEUVERS[maneuver].duration, "folder": folder}
        row.update(case_metrics(result, MANEUVERS[maneuver].duration))
        rows.append(row)
    return rows


def write_table(rows, folder: Path) -> None:
    reference = json.loads(REFERENCE_JSON.read_text()) if REFERENCE_JSON.is_file() else None
    header = ("# AGV path following: comparison of the four steering controllers\n\n"
              "Sixteen runs of spec `agv_path_following.md` §7.2 through the FMUs (the scenario files of "
              "`scenarios/agv`, identical to the monolithic diagram; 1 ms, plant RK4 x 2, faults "
              "c_t = 0.8 sin t and eta_T = 0.2 from t = 0; S-curve 60 s, DLC 20 s), written by "
              "`scenarios/agv/compare.py`. RMS over the whole run unless marked t ≥ 10 s; \"e_p in funnel\" "
              "for all t, else the first exit; a run whose |e_d| exceeds 20 m counts as spun out and its "
              "figures stop there. \"ref\" is the reference implementation's value "
              "(`agv_path_following_reference_results.json`).\n\n")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "comparison.md").write_text(header + comparison_markdown(rows, reference), encoding="utf-8")
    write_comparison_csv(rows, folder / "comparison.csv")


def write_figures(rows, folder: Path) -> None:
    """The scenario figures per maneuver and initial condition, the four controllers overlaid."""
    folder.mkdir(parents=True, exist_ok=True)
    by_case = {(r["maneuver"], r["ic"], r["controller"]): r["folder"] for r in rows}
    for maneuver, spec in MANEUVERS.items():
        for ic in ("+", "-"):
            runs = [by_case[(maneuver, ic, controller)] for controller in CONTROLLERS]
            for figure in FIGURES:
                plot_runs(runs, [figure], folder / f"{maneuver}_{IC_NAMES[ic]}_{figure}.png", list(CONTROLLERS),
                          title=f"{spec.title}, initial condition {ic}: {figure.replace('_', ' ')}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=Path, default=Path("results/agv"), help="folder of the sixteen run folders")
    parser.add_argument("--reuse", action="store_true", help="read back the runs already completed there")
    parser.add_argument("--table-dir", type=Path, default=HERE, help="folder of comparison.md/.csv")
    parser.add_argument("--figures", type=Path, default=Path("results/agv/comparison"), help="folder of the PNGs")
    parser.add_argument("--no-figures", action="store_true", help="write the table only")
    args = parser.parse_args()
    start = time.time()
    rows = run_cases(args.runs, args.reuse)
    write_table(rows, args.table_dir)
    print(f"16 runs in {time.time() - start:.1f} s (in {args.runs}); table in {args.table_dir}")
    if not args.no_figures:
        write_figures(rows, args.figures)
        print(f"figures in {args.figures}")


if __name__ == "__main__":
    main()
