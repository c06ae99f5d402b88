"""``ftc-fmu campaign``: run (or resume) a fault campaign from the command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import add_no_plots_option


def _cmd_campaign(args: argparse.Namespace) -> int:
    from ..campaign import load_campaign, run_campaign

    from ftc_fmu.locations import resolve_campaign

    campaign = load_campaign(resolve_campaign(args.campaign))  # a ScenarioError is reported by ftc-fmu's main (exit 2)
    if args.workers is not None and args.workers < 0:
        print("ftc-fmu campaign: error: --workers must be 0 (run in this process) or more", file=sys.stderr)
        return 2
    total = len(campaign.runs())
    try:
        report = run_campaign(campaign, out=args.out, workers=args.workers, scheduler=args.scheduler,
                              progress=not args.no_progress, retry_failed=args.retry_failed,
                              plot=not args.no_plots)
    except KeyboardInterrupt:
        print(f"ftc-fmu campaign: interrupted; the finished runs are recorded: run the same command again to "
              f"finish the campaign", file=sys.stderr)
        return 130
    print(f"{args.campaign}: {total} runs ({report.skipped} already done, {report.ran} run on "
          f"{report.where or 'nothing: all done'})")
    if report.stale:
        print(f"  {report.stale} records of an earlier version of the campaign were ignored")
    print(report.summary, end="")
    written = [p for p in (report.table_csv, report.table_parquet, report.summary_txt, report.summary_png,
                           report.by_factor_csv, report.factors_png) if p]
    print("written: " + ", ".join(str(p) for p in written))
    return 0


def add_subcommands(sub) -> None:
    """Add ``campaign`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("campaign", help="run a campaign of many co-simulations (faults x parameters x seeds)",
                       description="Run (or resume) the runs of a campaign file on a local process pool "
                                   "or a Dask cluster; write the table runs.csv (and runs.parquet with "
                                   "pyarrow), summary.txt and summary.png into the output folder.")
    p.add_argument("campaign", type=Path, help="campaign TOML file, or a campaign shipped with ftc-fmu by name "
                                               "(e.g. pid_gains_lhs; see 'ftc-fmu scenarios list')")
    p.add_argument("--workers", type=int, default=None,
                   help="processes of the local pool (default: the number of CPUs; 0: run in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster of this scheduler (e.g. tcp://127.0.0.1:8786)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: the campaign's output.folder, else results/campaigns/NAME)")
    p.add_argument("--retry-failed", action="store_true", help="run again the runs recorded as failed")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (there is none anyway when stderr is not a terminal)")
    add_no_plots_option(p, help="write no summary figures")
    p.set_defaults(handler=_cmd_campaign)
