"""Result files beside ``results.csv``: Parquet and MATLAB ``.mat``.

A run always streams ``results.csv`` (time first, one quoted column per signal) and writes its
units sidecar ``results.units.json`` (:mod:`orchestrator.results.units`). After the run:

* with ``--format parquet`` (or ``[output] format = ["parquet"]``): ``results.parquet``, one
  column per signal with its unit in the field metadata (``b"unit"``) and the run's summary in
  the schema metadata (``b"ftc_fmu"``, JSON); needs pyarrow;
* with ``--format mat``: ``results.mat`` (MATLAB 5 format, ``scipy.io.savemat``): ``time``, one
  struct per component with a field per signal (``plant.x`` is ``plant.x`` in MATLAB), ``units``
  and ``names`` (the original names) with the same layout, ``info`` (scenario, experiment, status)
  and ``metrics``. Names are made MATLAB-valid (letters, digits and ``_``, a letter first, not a
  keyword, at most 63 characters).

The formats are converted from the CSV on disk, so they hold exactly what ``results.csv`` holds
(also for a run that stopped early).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ..errors import ScenarioError
from .result import Result

RESULT_FORMATS = ("csv", "parquet", "mat")
#: MATLAB's reserved words (``iskeyword``): not allowed as variable or field names.
MATLAB_KEYWORDS = frozenset("break case catch classdef continue else elseif end for function global if otherwise "
                            "parfor persistent return spmd switch try while".split())
MATLAB_NAME_LENGTH = 63
#: Top-level variables of results.mat besides the component structs.
MAT_RESERVED = ("time", "units", "names", "info", "metrics")


def check_formats(value: Any, source: Optional[str] = None, entry: Optional[str] = "--format") -> List[str]:
    """``"mat"``, ``"csv,mat"`` or ``["csv", "mat"]`` as a list of result formats (csv always first)."""
    items = value.split(",") if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(i, str) for i in items):
        raise ScenarioError(f"format = {value!r} is not allowed: expected one or more of {', '.join(RESULT_FORMATS)}",
                            source, entry)
    formats = []
    for item in items:
        item = item.strip().lower()
        if item not in RESULT_FORMATS:
            raise ScenarioError(f"result format {item!r} is not allowed: expected {', '.join(RESULT_FORMATS)}",
                                source, entry)
        formats.append(item)
    if "parquet" in formats:
        _pyarrow()  # before anything runs: a clear error when pyarrow is missing
    return ["csv"] + [f for f in dict.fromkeys(formats) if f != "csv"]


# ---------------------------------------------------------------------------------------- MATLAB
def matlab_name(name: str, taken: Sequence[str] = ()) -> str:
    """A MATLAB-valid variable or field name for ``name``, not in ``taken``.

    Every character other than a letter, a digit or ``_`` becomes ``_``; a name that does not start
    with a letter gets an ``x`` in front; a keyword gets a ``_`` behind; at most 63 characters; a
    clash gets ``_2``, ``_3``, ...
    """
    text = re.sub(r"[^A-Za-z0-9_]", "_", str(name)) or "x"
    if not text[0].isalpha():
        text = "x" + text
    if text in MATLAB_KEYWORDS:
        text += "_"
    text = text[:MATLAB_NAME_LENGTH]
    candidate, n = text, 1
    while candidate in taken:
        n += 1
        suffix = f"_{n}"
        candidate = text[:MATLAB_NAME_LENGTH - len(suffix)] + suffix
    return candidate


def _mat_value(value: Any) -> Any:
    """A JSON-like value as something ``savemat`` stores (None: an empty matrix; dicts: structs)."""
    if value is None:
        return np.zeros((0, 0))
    if isinstance(value, dict):
        fields: Dict[str, Any] = {}
        for key, item in value.items():
            fields[matlab_name(key, list(fields))] = _mat_value(item)
        return fields
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return np.asarray(value, dtype=float)
        cell = np.empty((len(value),), dtype=object)
        for i, item in enumerate(value):
            cell[i] = _mat_value(item)
        return cell
    if isinstance(value, float) and not math.isfinite(value):
        return value
    if isinstance(value, (bool, int, float, str, np.ndarray, np.generic)):
        return value
    return str(value)


def mat_layout(result, summary: Dict[str, Any]) -> Dict[str, Any]:
    """The variables of ``results.mat`` (see the module docstring)."""
    variables: Dict[str, Any] = {"time": np.asarray(result.time, dtype=float)}
    units: Dict[str, Any] = {"time": "s"}
    names: Dict[str, Any] = {"time": "time"}
    structs: Dict[str, str] = {}  # component -> MATLAB name
    for signal in result.signals:
        component, _, variable = signal.partition(".")
        if component not in structs:
            structs[component] = matlab_name(component, list(MAT_RESERVED) + list(structs.values()))
            variables[structs[component]] = {}
            units[structs[component]] = {}
            names[structs[component]] = {}
        struct = variables[structs[component]]
        field = matlab_name(variable or component, list(struct))
        struct[field] = np.asarray(result[signal], dtype=float)
        units[structs[component]][field] = result.units.get(signal, "")
        names[structs[component]][field] = signal
    variables["units"] = units
    variables["names"] = names
    info = {k: v for k, v in summary.items() if k not in ("signals", "metrics", "figures")}
    variables["info"] = _mat_value(info)
    variables["metrics"] = _mat_value(summary.get("metrics", {}))
    return variables


def write_mat(result, path: Path, summary: Optional[Dict[str, Any]] = None) -> Path:
    """``result`` as a MATLAB 5 ``.mat`` file (``scipy.io.savemat``; layout: :func:`mat_layout`)."""
    from scipy.io import savemat

    path = Path(path)
    savemat(str(path), mat_layout(result, summary or {}), long_field_names=True, do_compression=True,
            oned_as="column")
    return path


# ---------------------------------------------------------------------------------------- Parquet
def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ScenarioError('--format parquet needs pyarrow: pip install pyarrow (or pip install "ftc-fmu[parquet]")'
                            ) from None
    return pa, pq


def write_parquet(result, path: Path, summary: Optional[Dict[str, Any]] = None) -> Path:
    """``result`` as Parquet: ``time`` and one float64 column per signal, units in the field metadata."""
    pa, pq = _pyarrow()
    fields = [pa.field("time", pa.float64(), metadata={b"unit": b"s"})]
    columns = [pa.array(np.asarray(result.time, dtype=float))]
    for signal in result.signals:
        fields.append(pa.field(signal, pa.float64(), metadata={b"unit": result.units.get(signal, "").encode()}))
        columns.append(pa.array(np.asarray(result[signal], dtype=float)))
    metadata = {b"ftc_fmu": json.dumps({k: v for k, v in (summary or {}).items() if k != "signals"},
                                       default=str).encode()}
    table = pa.Table.from_arrays(columns, schema=pa.schema(fields, metadata=metadata))
    path = Path(path)
    pq.write_table(table, str(path))
    return path


# ---------------------------------------------------------------------------------------- conversion
def convert_results(folder: Path, formats: Sequence[str]) -> List[Path]:
    """Write ``results.<format>`` for each non-CSV format from ``folder/results.csv`` (with its units
    sidecar and ``summary.json``); return the files written."""
    folder = Path(folder)
    wanted = [f for f in check_formats(list(formats)) if f != "csv"]
    if not wanted:
        return []
    result = Result.from_csv(folder / "results.csv")
    summary_path = folder / "summary.json"
    summary = json.loads(summary_path.read_text(encoding="utf-8")) if summary_path.is_file() else {}
    written = []
    for fmt in wanted:
        path = folder / f"results.{fmt}"
        written.append(write_parquet(result, path, summary) if fmt == "parquet" else write_mat(result, path, summary))
    return written
