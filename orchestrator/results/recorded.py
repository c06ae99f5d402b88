"""A run's recorded signals as a metric reads them: the result in memory, or the run's CSV file
block by block; :class:`MetricUndefined` when a metric has no value for the run.

The signal metrics (:mod:`orchestrator.results.metrics`) and the fault metrics
(:mod:`orchestrator.results.fault_metrics`) both read through :func:`signal_chunks`.
"""

from __future__ import annotations

from typing import Dict, Iterator, List, Tuple

import numpy as np


class MetricUndefined(Exception):
    """A metric has no value for this run; ``reason`` says why (written with a null value)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


#: Rows read at once when a metric is computed from a CSV file.
CSV_CHUNK_ROWS = 65536


def _csv_chunks(path, names: List[str]):
    """``(time, {name: values})`` blocks of the CSV ``path`` (only the columns ``names``), in order;
    a last line without newline (a killed writer) is left out."""
    with open(path) as stream:
        header = [h.strip().strip('"') for h in stream.readline().strip().split(",")]
        missing = [n for n in names if n not in header]
        if missing:
            raise MetricUndefined(f"{', '.join(missing)} not in {path}")
        columns = [0] + [header.index(n) for n in names]
        lines: List[str] = []
        for line in stream:
            if not line.endswith("\n"):
                break
            lines.append(line)
            if len(lines) >= CSV_CHUNK_ROWS:
                yield _parse_chunk(lines, columns, names)
                lines = []
        if lines:
            yield _parse_chunk(lines, columns, names)


def _parse_chunk(lines: List[str], columns: List[int], names: List[str]):
    data = np.loadtxt(lines, delimiter=",", usecols=columns, ndmin=2)
    return data[:, 0], {name: data[:, i + 1] for i, name in enumerate(names)}


def signal_chunks(result, names: List[str]) -> Iterator[Tuple[np.ndarray, Dict[str, np.ndarray]]]:
    """The data a metric reads: the result in memory (one block) when it holds every recorded
    row, else the run's CSV file read block by block (exact: the CSV holds every row)."""
    every = int(result.info.get("in_memory_every", 1) or 1)
    path = getattr(result, "csv_path", None)
    if every > 1:
        if path is None:
            raise MetricUndefined("the result in memory holds every "
                                  f"{every}th row only and no CSV file of the run is known")
        yield from _csv_chunks(path, names)
        return
    for name in names:
        if name not in result.signals:
            raise MetricUndefined(f"{name} is not a recorded signal")
    yield result.time, {name: result[name] for name in names}
