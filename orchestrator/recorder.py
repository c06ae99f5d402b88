"""Recording communication points into preallocated arrays, optionally streamed to a CSV file.

When a CSV path is given, rows are appended to it every ``chunk`` rows during the run, so a run
that is killed leaves a readable CSV of everything up to the last chunk; :meth:`Recorder.close`
writes the rest.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional, Sequence, TextIO

import numpy as np


def csv_header(names: Sequence[str]) -> str:
    """The header line of our CSV files: ``"time"`` first, every name quoted (FMI cross-check style)."""
    return ",".join(f'"{n}"' for n in ["time", *names])


class Recorder:
    """Rows of ``time`` + ``names`` values.

    Each ``append`` copies the master's whole value buffers (one memcpy each, the cheapest thing a
    step can do); the recorded columns are picked out when the result is built or a chunk is
    streamed.

    Parameters
    ----------
    names : sequence of str
        Signal names of the recorded columns after time.
    capacity : int
        Rows to preallocate (the run's recorded communication points).
    sources : sequence of ndarray
        The buffers copied at each ``append``, in order.
    columns : sequence of int
        For each name, its index in the concatenation of ``sources``.
    stream_csv : Path, optional
        CSV file to stream rows into during the run.
    chunk : int
        Rows per streamed chunk.
    """

    def __init__(self, names: Sequence[str], capacity: int, sources: Sequence[np.ndarray],
                 columns: Sequence[int], stream_csv: Optional[Path] = None, chunk: int = 2000) -> None:
        self.names = list(names)
        self._sources = list(sources)
        bounds, position = [], 1
        for source in self._sources:
            bounds.append((position, position + source.shape[0]))
            position += source.shape[0]
        self._bounds = bounds
        self._raw = np.empty((capacity, position))
        self._columns = np.array([0] + [1 + c for c in columns], dtype=np.intp)
        self.count = 0
        self._chunk = chunk
        self._written = 0
        self._file: Optional[TextIO] = None
        if stream_csv is not None:
            Path(stream_csv).parent.mkdir(parents=True, exist_ok=True)
            self._file = open(stream_csv, "w", newline="")
            self._file.write(csv_header(self.names) + "\n")
            self._file.flush()

    def append(self, t: float) -> None:
        """Store one communication point: the time and the current content of every source."""
        row = self._raw[self.count]
        row[0] = t
        for source, (start, stop) in zip(self._sources, self._bounds):
            row[start:stop] = source
        self.count += 1
        if self._file is not None and self.count - self._written >= self._chunk:
            self._flush()

    def _flush(self) -> None:
        if self._file is None or self.count == self._written:
            return
        np.savetxt(self._file, self._raw[self._written:self.count][:, self._columns], delimiter=",", fmt="%.17g")
        self._file.flush()
        self._written = self.count

    def close(self) -> None:
        """Write what is left to the CSV stream and close it."""
        if self._file is not None:
            self._flush()
            self._file.close()
            self._file = None

    @property
    def time(self) -> np.ndarray:
        """Recorded times (s)."""
        return self._raw[:self.count, 0].copy()

    def columns(self) -> Dict[str, np.ndarray]:
        """Recorded signals by name."""
        data = self._raw[:self.count][:, self._columns[1:]]
        return {name: data[:, i].copy() for i, name in enumerate(self.names)}
