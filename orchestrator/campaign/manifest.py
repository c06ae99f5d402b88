"""``campaign.json``: what a campaign folder holds, for the report and other readers of ``runs.csv``.

Written by every campaign invocation next to ``runs.csv``: the campaign's name and files, the
experiment, the design (fixed values, scenarios, grid, Latin hypercube ranges, seeds), the
metric definitions, the columns of ``runs.csv`` by role (design, factors, metrics), their units
and the ``[report]`` options. ``ftc-fmu report`` reads it with ``runs.csv`` only, so a report
needs neither the campaign file nor the FMUs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict

from ..errors import ScenarioError
from ..results.result import write_json

#: The manifest's file name in a campaign's output folder.
MANIFEST = "campaign.json"
#: Version of the manifest's layout.
FORMAT = 1


def manifest(campaign, total: int) -> Dict[str, Any]:
    """The manifest of ``campaign`` (a :class:`~orchestrator.campaign.design.Campaign`)."""
    system = campaign.system
    factors = [[f, "grid" if f in campaign.grid else "lhs"] for f in campaign.factor_columns()]
    return {
        "format": FORMAT,
        "name": campaign.name,
        "source": str(campaign.source),
        "base": str(campaign.base_path),
        "experiment": {"start": float(system.start), "stop": float(system.stop), "step": float(system.step),
                       "algorithm": system.algorithm, "timeout": campaign.timeout},
        "total": total,
        "fixed": campaign.fixed,
        "scenarios": campaign.scenarios,
        "grid": campaign.grid,
        "lhs": ({"samples": campaign.lhs_samples, "seed": campaign.lhs_seed,
                 "ranges": {k: list(v) for k, v in campaign.lhs_ranges.items()}} if campaign.lhs_ranges else None),
        "seeds": ({"values": list(campaign.seeds), "parameters": dict(campaign.seed_parameters)}
                  if campaign.has_seeds else None),
        "linked": campaign.linked,
        "metrics": campaign.metrics,
        "columns": campaign.columns(),
        "design_columns": campaign.design_columns(),
        "factors": factors,
        "metric_columns": campaign.metric_columns(),
        "units": campaign.units(),
        "figures": [figure.name for figure in campaign.figures],
        "timeseries": bool(campaign.timeseries),
        "report": campaign.report,
    }


def write_manifest(campaign, folder: Path, total: int) -> Path:
    """Write ``campaign.json`` into ``folder``; returns its path."""
    return write_json(Path(folder) / MANIFEST, manifest(campaign, total))


def read_manifest(folder: Path) -> Dict[str, Any]:
    """The manifest of the campaign folder ``folder``.

    Raises
    ------
    ScenarioError
        ``folder`` is not a campaign's output folder, or its manifest is unreadable or of a
        newer format.
    """
    folder = Path(folder)
    path = folder / MANIFEST
    if not folder.is_dir():
        raise ScenarioError(f"{folder} is not a folder: expected the output folder of a campaign")
    if not path.is_file():
        if (folder / "runs.csv").is_file():
            raise ScenarioError(f"{folder} has runs.csv but no {MANIFEST} (written by ftc-fmu campaign since the "
                                f"campaign report): run the same ftc-fmu campaign command again, which reuses the "
                                f"recorded runs and writes it")
        raise ScenarioError(f"{folder} holds no {MANIFEST} and no runs.csv: not the output folder of a campaign "
                            f"(ftc-fmu campaign CAMPAIGN.toml --out DIR writes them)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ScenarioError(f"{path} cannot be read: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ScenarioError(f"{path}: format {data.get('format') if isinstance(data, dict) else None!r} is not "
                            f"allowed: this version reads format {FORMAT}")
    return data
