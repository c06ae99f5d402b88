"""Comparison run of the four AGV steering controllers (spec agv_path_following.md §7.2, Figs. 3-4 style).

Runs the sixteen cases (2 maneuvers x 2 initial conditions x PPC-FTC, PPC, CBC-FTC, CBC) with the
monolithic block diagram (bit-identical to the co-simulation of the FMUs, see
``tests/test_agv_fmus.py``) and writes

* ``comparison.md`` and ``comparison.csv`` - the table of all sixteen runs (default: beside this
  script, where the checked-in copies live; ``tests/test_agv_acceptance.py`` checks they are current);
* per maneuver, the paper-style figures (``--figures``, default ``results/agv/comparison``):
  ``<maneuver>_track.png`` (path and vehicle tracks in the plane), ``<maneuver>_preview_error.png``
  (e_p of the four controllers with the funnel), ``<maneuver>_speed_error.png`` (e_v with its
  funnel), ``<maneuver>_commands.png`` (steering-column and torque commands) and
  ``<maneuver>_estimates.png`` (adaptive estimates); one column per initial condition.

Usage (from the repository root, about one minute)::

    python scenarios/agv/compare.py [--table-dir DIR] [--figures DIR] [--no-figures]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ftc_fmu.controllers.agv_comparison import (CONTROLLERS, MANEUVERS, comparison_markdown, run_comparison,
                                                write_comparison_csv)

HERE = Path(__file__).resolve().parent
REFERENCE_JSON = HERE.parents[2] / "shared" / "specs" / "agv_path_following_reference_results.json"
COLORS = {"PPC-FTC": "tab:red", "PPC": "tab:blue", "CBC-FTC": "tab:green", "CBC": "tab:orange"}


def write_table(rows, folder: Path) -> None:
    reference = json.loads(REFERENCE_JSON.read_text()) if REFERENCE_JSON.is_file() else None
    header = ("# AGV path following: comparison of the four steering controllers\n\n"
              "Sixteen monolithic runs of spec `agv_path_following.md` §7.2 (1 ms, plant RK4 x 2, faults "
              "c_t = 0.8 sin t and eta_T = 0.2 from t = 0; S-curve 60 s, DLC 20 s), written by "
              "`scenarios/agv/compare.py`. RMS over the whole run unless marked t ≥ 10 s; \"e_p in funnel\" "
              "for all t, else the first exit; a run whose |e_d| exceeds 20 m counts as spun out and its "
              "figures stop there. \"ref\" is the reference implementation's value "
              "(`agv_path_following_reference_results.json`).\n\n")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "comparison.md").write_text(header + comparison_markdown(rows, reference), encoding="utf-8")
    write_comparison_csv(rows, folder / "comparison.csv")


def write_figures(rows, folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    by_case = {(r["maneuver"], r["ic"], r["controller"]): r["signals"] for r in rows}
    for maneuver, spec in MANEUVERS.items():
        ics = ("+", "-")

        def figure(name, panels, plot):
            fig, axes = plt.subplots(len(panels), 2, figsize=(12, 2.6 * len(panels) + 0.8), squeeze=False)
            for column, ic in enumerate(ics):
                for row, panel in enumerate(panels):
                    axis = axes[row, column]
                    plot(axis, panel, ic)
                    axis.grid(True, alpha=0.3)
                    if row == 0:
                        axis.set_title(f"IC {ic}", fontsize=10)
                axes[-1, column].set_xlabel("time [s]" if name != "track" else "X [m]")
            axes[0, 0].legend(fontsize=7, loc="best")
            fig.suptitle(f"{spec.title}: {name.replace('_', ' ')}")
            fig.tight_layout()
            fig.savefig(folder / f"{maneuver}_{name}.png", dpi=110)
            plt.close(fig)

        def track(axis, panel, ic):
            first = by_case[(maneuver, ic, "PPC-FTC")]
            axis.plot(first["path.x_ref"], first["path.y_ref"], "k--", linewidth=1.0, label="path")
            for controller in CONTROLLERS:
                s = by_case[(maneuver, ic, controller)]
                axis.plot(s["vehicle.x"], s["vehicle.y"], color=COLORS[controller], linewidth=0.9, label=controller)
            axis.set_ylabel("Y [m]")
            if maneuver == "dlc":
                axis.set_ylim(-6.0, 8.0)

        def timeline(signal, ylabel, bounds=None, limits=None):
            def plot(axis, panel, ic):
                for controller in CONTROLLERS:
                    s = by_case[(maneuver, ic, controller)]
                    axis.plot(s["time"], s[signal], color=COLORS[controller], linewidth=0.8, label=controller)
                if bounds:
                    s = by_case[(maneuver, ic, "PPC-FTC")]
                    for b in bounds:
                        axis.plot(s["time"], s[b], "k:", linewidth=1.0, label="funnel" if b == bounds[0] else None)
                axis.set_ylabel(ylabel)
                if limits:
                    axis.set_ylim(*limits)
            return plot

        figure("track", [None], track)
        figure("preview_error", ["full", "zoom"], lambda axis, panel, ic: timeline(
            "steering.e_p", "e_p [m]", ("steering.bound_lo_p", "steering.bound_up_p"),
            None if panel == "full" else (-0.3, 0.3))(axis, panel, ic))
        figure("speed_error", ["full", "zoom"], lambda axis, panel, ic: timeline(
            "speed.e_v", "e_v [m/s]", ("speed.bound_lo_v", "speed.bound_up_v"),
            None if panel == "full" else (-0.6, 1.1))(axis, panel, ic))
        commands = [("steering.steer_column_cmd", "u [rad]"), ("vehicle.delta_f", "delta_f [rad]"),
                    ("speed.wheel_torque_cmd", "T_a [N m]")]
        figure("commands", commands, lambda axis, panel, ic: timeline(*panel)(axis, panel, ic))
        estimates = [("steering.b_hat", "b_hat [s^2]"), ("steering.d_m_hat", "d_m_hat [m/s^2]"),
                     ("steering.lambda3_hat", "lambda3_hat"), ("steering.a_hat_1", "a_hat_1"),
                     ("steering.a_hat_3", "a_hat_3"), ("speed.bv_hat", "bv_hat [kg m]"),
                     ("speed.lambda_v3_hat", "lambda_v3_hat")]
        figure("estimates", estimates, lambda axis, panel, ic: timeline(*panel)(axis, panel, ic))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--table-dir", type=Path, default=HERE, help="folder of comparison.md/.csv")
    parser.add_argument("--figures", type=Path, default=Path("results/agv/comparison"), help="folder of the PNGs")
    parser.add_argument("--no-figures", action="store_true", help="write the table only")
    args = parser.parse_args()
    start = time.time()
    rows = run_comparison(keep_signals=not args.no_figures)
    write_table(rows, args.table_dir)
    print(f"16 runs in {time.time() - start:.1f} s; table in {args.table_dir}")
    if not args.no_figures:
        write_figures(rows, args.figures)
        print(f"figures in {args.figures}")


if __name__ == "__main__":
    main()
