"""``ftc-fmu plot RUN_DIR... [--figure NAME] [--out FILE]``: draw a scenario figure again from the
output folders of finished runs, one run or several overlaid (one colour and one legend entry
per run), e.g. active against passive half-car, BSMC against AB-AFTC, the four AGV controllers.

Each run folder is read with :meth:`orchestrator.results.result.Result.load` (``results.csv``, its units
sidecar and ``summary.json``, which holds the figure definitions); a folder written before
``summary.json`` held figures falls back to the scenario file named there. The figures are the
first run's; a signal another run did not record is left out for that run.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import List, Optional, Sequence

from ..errors import ScenarioError, did_you_mean
from .options import comma_separated


def run_figures(result, folder: Path) -> List:
    """The figure definitions of a loaded run (from its summary, else its scenario file)."""
    if result.figures:
        return list(result.figures)
    source = result.info.get("source")
    if source and Path(source).is_file() and Path(source).suffix == ".toml":
        from ..sim.scenario import load_scenario

        return list(load_scenario(Path(source)).figures)
    return []


def plot_runs(folders: Sequence[Path], figures: Optional[Sequence[str]] = None, out: Optional[Path] = None,
              labels: Optional[Sequence[str]] = None, formats: Optional[Sequence[str]] = None,
              dpi: Optional[float] = None, title: Optional[str] = None) -> List[Path]:
    """Draw figures of the runs in ``folders`` (overlaid when there are several); return the files.

    Parameters
    ----------
    folders
        Output folders of finished runs (``results.csv`` + ``summary.json``).
    figures
        Names of the figures to draw (default: every figure of the first run).
    out
        A file (one figure; its suffix is the format) or a folder (default: the run's folder for
        one run, the current folder for several).
    labels
        Legend entry of each run (default: the folder names).
    formats, dpi, title
        Override the figure's formats, resolution (dots per inch) and title.
    """
    from dataclasses import replace

    from ..figures.plotting import plot_figure
    from ..figures.schema import figure_formats
    from ..results.result import Result

    folders = [Path(f) for f in folders]
    if not folders:
        raise ScenarioError("give at least one run folder")
    results = [Result.load(folder) for folder in folders]
    if labels is not None and len(labels) != len(folders):
        raise ScenarioError(f"--label was given {len(labels)} times for {len(folders)} runs: give one per run, "
                            f"in the same order")
    labels = list(labels) if labels is not None else [folder.resolve().name for folder in folders]
    available = run_figures(results[0], folders[0])
    if not available:
        raise ScenarioError(f"{folders[0]}: the run has no figure definitions (its scenario has no [[figures]])")
    by_name = {figure.name: figure for figure in available}
    names = list(figures) if figures else list(by_name)
    for name in names:
        if name not in by_name:
            raise ScenarioError(f"--figure {name!r}: {folders[0]} has no such figure{did_you_mean(name, by_name)}; "
                                f"its figures: {', '.join(by_name)}")
    out_file = out is not None and Path(out).suffix != ""
    if out_file and len(names) != 1:
        raise ScenarioError(f"--out {out} is a file, but {len(names)} figures are drawn: pick one with --figure, or "
                            f"give a folder")
    folder = Path(out) if out is not None and not out_file else (folders[0] if len(folders) == 1 else Path.cwd())
    runs = list(zip(labels, results)) if len(results) > 1 else results[0]
    written: List[Path] = []
    for name in names:
        figure = by_name[name]
        changes = {}
        if formats:
            changes["format"] = figure_formats(list(formats), None, "--format")
        if dpi is not None:
            changes["dpi"] = dpi
        if title is not None:
            changes["title"] = title
        figure = replace(figure, **changes) if changes else figure
        written += plot_figure(runs, figure, folder, str(results[0].info.get("source", "")),
                               out=Path(out) if out_file else None)
    return written


def _cmd_plot(args: argparse.Namespace) -> int:
    formats = comma_separated(args.format)
    for path in plot_runs(args.runs, args.figure, args.out, args.label, formats, args.dpi, args.title):
        print(path)
    return 0


def add_subcommands(sub) -> None:
    """Add ``plot`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("plot", help="draw a scenario figure from finished runs, several runs overlaid",
                       description="Draw figures of the scenario again from run output folders (results.csv + "
                                   "summary.json); with several folders, overlay the runs: one colour and one "
                                   "legend entry per run.")
    p.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR", help="output folder of a run")
    p.add_argument("--figure", action="append", metavar="NAME", help="figure to draw (repeatable; default: all)")
    p.add_argument("--out", type=Path, default=None,
                   help="output file (one figure; suffix .png/.pdf/.svg/.eps/.jpg) or folder (default: the run's "
                        "folder for one run, the current folder for several)")
    p.add_argument("--label", action="append", metavar="TEXT", help="legend entry of each run, in order (default: "
                                                                     "the folder names)")
    p.add_argument("--format", action="append", metavar="FMT", help="figure formats, e.g. png,pdf (default: the "
                                                                     "figure's)")
    p.add_argument("--dpi", type=float, default=None, help="resolution of raster formats (dots per inch)")
    p.add_argument("--title", default=None, help="figure title (default: the first run's)")
    p.set_defaults(handler=_cmd_plot)
