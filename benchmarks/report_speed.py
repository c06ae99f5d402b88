"""Benchmark (not a test): ``ftc-fmu report`` on campaign folders of 1,000 runs.

For each campaign file (default: every ``campaigns/showcase/*.toml``), makes a campaign output
folder of ``--runs`` runs synthetically: the campaign's own design with as many seeds (or LHS
samples) as it takes to reach ``--runs`` runs, its ``campaign.json`` (what ``ftc-fmu campaign`` writes), a
``runs.csv`` with the campaign's columns (metric values drawn at random, some empty, 2 % of the
runs failed) and, when the campaign draws per-run figures, one small PNG per run and figure. Then
times, in one invocation, best of ``--repeat`` interleaved rounds (wall clock):

1. ``read runs.csv``: the csv module reading the table (the floor: what any report reads);
2. ``ftc-fmu --version``: a fresh interpreter starting the command line (the floor of a command);
3. ``ftc-fmu report --no-figures``: tables only, in a fresh process;
4. ``ftc-fmu report``: the whole report, in a fresh process (what a user waits for);

and prints each time, the report's size and the ratio of 4 to 2. The goal: under 10 s for
1,000 runs on the shared 2-core development machine.

Usage::

    python benchmarks/report_speed.py [--runs 1000] [--repeat 3] [--campaign FILE ...]
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: A 1 x 1 PNG (what a per-run figure link points to; its content does not matter here).
PNG = bytes.fromhex("89504e470d0a1a0a0000000d49484452000000010000000108060000001f15c4890000000d49444154789c6360"
                    "000002000154a24f5d0000000049454e44ae426082")


def synthetic_folder(campaign_file: Path, runs: int, folder: Path) -> int:
    """Write a campaign folder of about ``runs`` runs of ``campaign_file``'s design; returns the count."""
    import numpy as np

    from orchestrator.campaign.design import load_campaign
    from orchestrator.campaign.manifest import write_manifest
    from orchestrator.campaign.results import write_csv
    from orchestrator.campaign.worker import run_folder

    campaign = load_campaign(campaign_file)
    if campaign.has_seeds:  # as many seeds as it takes
        per_seed = max(1, len(campaign.runs()) // len(campaign.seeds))
        campaign.seeds = list(range(math.ceil(runs / per_seed)))
        campaign._runs = None
    elif campaign.lhs_ranges:  # as many LHS samples as it takes
        per_sample = max(1, len(campaign.runs()) // campaign.lhs_samples)
        campaign.lhs_samples = math.ceil(runs / per_sample)
        campaign._runs = None
    specs = campaign.runs()[:runs]
    rng = np.random.default_rng(0)
    rows = []
    for spec in specs:
        row = {"run_id": spec.run_id, "scenario": spec.scenario, **spec.design, "seed": spec.seed}
        failed = rng.random() < 0.02
        for column in campaign.metric_columns():
            if failed or rng.random() < 0.03:
                row[column] = None
            elif column.endswith((".episodes", ".count", ".undetected", ".unrecovered")):
                row[column] = int(rng.integers(0, 4))
            else:
                row[column] = float(rng.lognormal(-1.0, 0.5))
        row.update(status="fmu_error" if failed else "completed", error="synthetic failure" if failed else None,
                   wall_time=float(rng.uniform(0.5, 2.0)))
        rows.append(row)
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(rows, campaign.columns(), folder / "runs.csv")
    write_manifest(campaign, folder, len(rows))
    for spec in specs if campaign.figures else []:
        run_dir = folder / run_folder(spec.run_id)
        run_dir.mkdir(parents=True, exist_ok=True)
        for figure in campaign.figures:
            (run_dir / f"{figure.name}.png").write_bytes(PNG)
    return len(rows)


def timed(command) -> float:
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - started


def read_table(path: Path) -> float:
    started = time.perf_counter()
    with open(path, newline="") as stream:
        sum(1 for _ in csv.reader(stream))
    return time.perf_counter() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs per campaign folder (default 1000)")
    parser.add_argument("--repeat", type=int, default=3, help="interleaved rounds; the best is shown (default 3)")
    parser.add_argument("--campaign", type=Path, action="append", default=None,
                        help="campaign file (repeatable; default: every campaigns/showcase/*.toml)")
    args = parser.parse_args()
    campaigns = args.campaign or sorted((ROOT / "campaigns" / "showcase").glob("*.toml"))
    ftc = [sys.executable, "-m", "ftc_fmu.cli"]
    work = Path(tempfile.mkdtemp(prefix="report_speed_"))
    worst = 0.0
    try:
        for campaign_file in campaigns:
            folder = work / campaign_file.stem
            count = synthetic_folder(campaign_file, args.runs, folder)
            best = {"read runs.csv": math.inf, "ftc-fmu --version": math.inf, "ftc-fmu report --no-figures": math.inf,
                    "ftc-fmu report": math.inf}
            for _ in range(args.repeat):
                best["read runs.csv"] = min(best["read runs.csv"], read_table(folder / "runs.csv"))
                best["ftc-fmu --version"] = min(best["ftc-fmu --version"], timed(ftc + ["--version"]))
                best["ftc-fmu report --no-figures"] = min(best["ftc-fmu report --no-figures"],
                                                          timed(ftc + ["report", str(folder), "--no-figures"]))
                best["ftc-fmu report"] = min(best["ftc-fmu report"], timed(ftc + ["report", str(folder)]))
            size = (folder / "report.html").stat().st_size
            print(f"{campaign_file.relative_to(ROOT) if campaign_file.is_relative_to(ROOT) else campaign_file}: "
                  f"{count} runs, {len(next(csv.reader(open(folder / 'runs.csv'))))} columns, report "
                  f"{size / 1e6:.2f} MB (best of {args.repeat})")
            for name, seconds in best.items():
                print(f"  {name:<30} {seconds:8.3f} s")
            print(f"  report / command start-up      {best['ftc-fmu report'] / best['ftc-fmu --version']:8.1f} x; "
                  f"under 10 s: {'yes' if best['ftc-fmu report'] < 10.0 else 'NO'}")
            worst = max(worst, best["ftc-fmu report"])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"slowest report: {worst:.2f} s for {args.runs} runs")
    return 0 if worst < 10.0 else 1


if __name__ == "__main__":
    sys.exit(main())
