"""The units sidecar of a results CSV: ``results.units.json`` beside ``results.csv``.

``{"time": "s", "plant.x": "m", ...}``: the unit of every column from the FMUs' modelDescription
(``""`` for none), in column order; :meth:`Result.from_csv
<orchestrator.results.result.Result.from_csv>` reads it back.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, Sequence

UNITS_FILE = "results.units.json"


def write_units(units: Dict[str, str], names: Sequence[str], path: Path) -> Path:
    """The units sidecar: ``time`` and every name, in column order."""
    path = Path(path)
    table = {"time": "s"}
    table.update({name: units.get(name, "") for name in names})
    path.write_text(json.dumps(table, indent=1) + "\n", encoding="utf-8")
    return path


def read_units(csv_path: Path) -> Dict[str, str]:
    """The units beside ``csv_path`` (``results.units.json``), or ``{}``."""
    path = Path(csv_path).with_name(UNITS_FILE) if Path(csv_path).name == "results.csv" else \
        Path(csv_path).with_suffix(".units.json")
    if not path.is_file():
        return {}
    try:
        table = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return {}
    return {str(k): str(v) for k, v in table.items()} if isinstance(table, dict) else {}


def units_path(csv_path: Path) -> Path:
    """Where the units of ``csv_path`` live."""
    csv_path = Path(csv_path)
    return csv_path.with_name(UNITS_FILE) if csv_path.name == "results.csv" else csv_path.with_suffix(".units.json")
