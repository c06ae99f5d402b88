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

    Parameters
    ----------
    names : sequence of str
        Signal names of the columns after time.
    capacity : int
        Rows to preallocate (the run's recorded communication points).
    stream_csv : Path, optional
        CSV file to stream rows into during the run.
    chunk : int
        Rows per streamed chunk.
    """

    def __init__(self, names: Sequence[str], capacity: int, stream_csv: Optional[Path] = None,
                 chunk: int = 2000) -> None:
        self.names = list(names)
        self.data = np.empty((capacity, 1 + len(self.names)))
        self.count = 0
        self._chunk = chunk
        self._written = 0
        self._file: Optional[TextIO] = None
        if stream_csv is not None:
            Path(stream_csv).parent.mkdir(parents=True, exist_ok=True)
            self._file = open(stream_csv, "w", newline="")
            self._file.write(csv_header(self.names) + "\n")
            self._file.flush()

    def append(self, t: float, reals: np.ndarray, discretes: np.ndarray) -> None:
        """Store one communication point: time, then Real columns, then discrete columns."""
        row = self.data[self.count]
        row[0] = t
        n = reals.shape[0]
        row[1:1 + n] = reals
        row[1 + n:] = discretes
        self.count += 1
        if self._file is not None and self.count - self._written >= self._chunk:
            self._flush()

    def _flush(self) -> None:
        if self._file is None or self.count == self._written:
            return
        np.savetxt(self._file, self.data[self._written:self.count], delimiter=",", fmt="%.17g")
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
        return self.data[:self.count, 0].copy()

    def columns(self) -> Dict[str, np.ndarray]:
        """Recorded signals by name."""
        return {name: self.data[:self.count, i + 1].copy() for i, name in enumerate(self.names)}
