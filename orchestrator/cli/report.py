"""``ftc-fmu report``: the campaign report of a campaign's output folder, as one HTML file."""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def _cmd_report(args: argparse.Namespace) -> int:
    from ..campaign.report import REPORT, write_report

    started = time.perf_counter()
    out = args.out if args.out is not None else args.folder / REPORT
    path = write_report(args.folder, out, figures=not args.no_figures)  # a ScenarioError: ftc-fmu's main, exit 2
    print(f"{path} written in {time.perf_counter() - started:.2f} s (open it in a browser: file://{path.resolve()})")
    return 0


def add_subcommands(sub) -> None:
    """Add ``report`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("report", help="the HTML report of a campaign's output folder",
                       description="Write one self-contained HTML page (inline figures and style, no network) "
                                   "from a campaign's output folder (campaign.json and runs.csv): its design, "
                                   "every metric's mean, std and 95 % confidence interval per scenario and "
                                   "design factor, paired comparisons, detector trade-offs, recovery-time "
                                   "distributions and the table of runs with links to their figures.")
    p.add_argument("folder", type=Path, metavar="CAMPAIGN_DIR", help="the campaign's output folder")
    p.add_argument("--out", type=Path, default=None, help="the HTML file (default: CAMPAIGN_DIR/report.html)")
    p.add_argument("--no-figures", action="store_true", help="tables only (no figures: faster)")
    p.set_defaults(handler=_cmd_report)
