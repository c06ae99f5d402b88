"""Benchmark (not a test): campaign runs per second with FMU instance reuse vs a fresh run each time.

Runs the same N runs of one FMU (``mass_spring_damper`` driven by a constant force, its stiffness
``k`` varied per run, 1 s at a 1 ms communication step by default) in four ways, on this machine
in one invocation, and prints runs/s for each (best of ``--repeat`` interleaved rounds, so load
from other processes affects every variant alike):

1. ``campaign worker, instance reused``: the campaign's worker function on every run in this
   process: one Master, its FMU unzipped and instantiated once, ``fmi2Reset`` between runs (what
   every pool or Dask worker process does);
2. ``fresh System.run() per run``: a new Master per run (instantiated each time; the unzipped
   FMU is cached per process);
3. ``fresh fmpy.simulate_fmu per run``: FMPy unzips, instantiates, simulates and frees per run;
4. ``whole campaign``: ``run_campaign(workers=0)`` end to end, i.e. 1. plus the one-off costs of
   a campaign (parsing and validating the files, the run log, the table, summary and plot).

Usage::

    python benchmarks/campaign_reuse.py [--runs 30] [--stop 1.0] [--step 0.001] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

FMU = "mass_spring_damper"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="runs per variant (default 30)")
    parser.add_argument("--stop", type=float, default=1.0, help="simulated time per run (s)")
    parser.add_argument("--step", type=float, default=1e-3, help="communication step (s)")
    parser.add_argument("--repeat", type=int, default=3, help="interleaved rounds; the best is shown (default 3)")
    args = parser.parse_args()

    import fmpy
    import numpy as np

    from ftc_fmu.backends.build import ensure_built
    from orchestrator import System
    from orchestrator.campaign import load_campaign, run_campaign, worker_context
    from orchestrator.campaign.worker import clear_cache, run_one

    fmu_path = ensure_built([FMU])[0]
    values = [1.0 + 9.0 * i / max(1, args.runs - 1) for i in range(args.runs)]  # k in N/m, 1 .. 10
    n_steps = int(round(args.stop / args.step))
    print(f"{args.runs} runs of {FMU} ({n_steps} steps of {args.step:g} s each, {fmu_path.stat().st_size / 1e3:.0f} kB "
          f"FMU), best of {args.repeat} rounds")
    folder = Path(tempfile.mkdtemp(prefix="campaign_reuse_"))
    (folder / "base.toml").write_text(f"""
[experiment]
stop = {args.stop!r}
step = {args.step!r}
[components.plant]
fmu = "{FMU}"
start = {{ f = 1.0 }}
[metrics]
peak = {{ kind = "max_abs", signal = "plant.x" }}
""")
    (folder / "campaign.toml").write_text(f'base = "base.toml"\nname = "reuse"\n[design.grid]\nplant.k = {values!r}\n')

    def reused():
        campaign = load_campaign(folder / "campaign.toml")
        context = worker_context(campaign)
        started = time.perf_counter()
        records = [run_one(context, run) for run in campaign.runs()]  # exactly what a campaign worker does
        seconds = time.perf_counter() - started
        clear_cache()
        assert all(r["status"] == "completed" for r in records), records
        assert len({r["instance"] for r in records}) == 1  # one instance served every run
        return seconds, [r["metrics"]["peak"] for r in records]

    def fresh_system():
        started = time.perf_counter()
        peaks = []
        for k in values:
            system = System(stop=args.stop, step=args.step)
            system.add("plant", FMU, parameters={"k": k}, start={"f": 1.0})
            system.record = ["plant.x"]
            peaks.append(float(np.max(np.abs(system.run()["plant.x"]))))
        return time.perf_counter() - started, peaks

    def fresh_fmpy():
        started = time.perf_counter()
        peaks = []
        for k in values:
            result = fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=args.stop, output_interval=args.step,
                                       start_values={"k": k, "f": 1.0}, output=["x"])
            peaks.append(float(np.max(np.abs(result["x"]))))
        return time.perf_counter() - started, peaks

    def whole(round_index=[0]):
        round_index[0] += 1
        started = time.perf_counter()
        report = run_campaign(folder / "campaign.toml", out=folder / f"out{round_index[0]}", workers=0, progress=False)
        seconds = time.perf_counter() - started
        assert report.completed == args.runs, report.summary
        return seconds, [row["peak"] for row in report.rows]

    variants = [("campaign worker, instance reused", reused), ("fresh System.run() per run", fresh_system),
                ("fresh fmpy.simulate_fmu per run", fresh_fmpy), ("whole campaign (+ parse, log, table, plot)", whole)]
    best = {label: float("inf") for label, _ in variants}
    peaks = {}
    for _ in range(max(1, args.repeat)):
        for label, function in variants:
            seconds, peaks[label] = function()
            best[label] = min(best[label], seconds)
    for label, _ in variants:
        print(f"  {label:<44} {args.runs / best[label]:8.2f} runs/s  ({best[label] / args.runs * 1e3:7.1f} ms/run)")
    reuse, system_time, fmpy_time = (best[label] for label, _ in variants[:3])
    print(f"  instance reuse is {fmpy_time / reuse:.2f}x faster than a fresh simulate_fmu per run and "
          f"{system_time / reuse:.2f}x faster than a fresh System per run")
    same = peaks[variants[0][0]] == peaks[variants[1][0]] == peaks[variants[3][0]]
    close = np.allclose(peaks[variants[0][0]], peaks[variants[2][0]], rtol=1e-9, atol=0.0)
    print(f"  results: reuse == fresh System == whole campaign bit for bit: {same}; "
          f"reuse ~ simulate_fmu (rtol 1e-9): {close}")
    return 0 if same and close else 1


if __name__ == "__main__":
    sys.exit(main())
