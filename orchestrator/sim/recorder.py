"""Recording communication points: streamed to a CSV file with bounded memory.

A :class:`Recorder` collects rows (``time`` + the recorded signals) in a small pending block
and writes them to the CSV file when the block is full or when ``flush_interval`` seconds of
wall time have passed since the last write, whichever comes first. Every write is whole rows
in one ``write`` system call on an unbuffered file, so a killed run leaves a CSV whose rows up
to the last write are complete (at most ``flush_interval`` s of computing is lost). A write that
fails (disk full) cuts the file back to its last complete row and raises
:class:`RecordingError`.

In memory, a recorder that streams keeps at most ``memory_rows`` rows for the returned
:class:`~orchestrator.results.result.Result` (figures): past that it keeps every 2nd, 4th, ... row
(``keep_every``), so memory does not grow with the horizon; the CSV holds every row and
metrics are then computed from it (:mod:`orchestrator.results.metrics`). A recorder without a CSV
keeps every row (the caller checks that they fit, :func:`memory_estimate`).
"""

from __future__ import annotations

import errno
import os
import time as _time
from pathlib import Path
from typing import BinaryIO, Dict, List, Optional, Sequence

import numpy as np

from ftc_fmu.core.errors import FtcFmuError

from ..results.result import csv_header

#: Bytes per value in the CSV size estimate: ``%.17g`` of a Real ("-1.2345678901234567e-05",
#: 17 significant digits, sign, point, exponent) with its separator; Integers/Booleans are short.
REAL_BYTES = 24
INTEGER_BYTES = 4
#: Default in-memory budget of a streaming recorder (bytes of kept rows).
MEMORY_BUDGET = 128 * 2**20
#: Default longest wall time (s) between two writes of a streaming recorder.
FLUSH_INTERVAL = 0.2


def csv_size_estimate(names: Sequence[str], rows: int, integer_columns: int = 0) -> int:
    """Estimated size (bytes) of a CSV of ``rows`` rows of time + ``names``.

    Parameters
    ----------
    names : sequence of str
        Recorded signal names (the last ``integer_columns`` of them Integer or Boolean).
    rows : int
        Rows (recorded communication points).
    integer_columns : int
        How many of the columns hold Integer/Boolean values (short numbers).
    """
    reals = 1 + len(names) - integer_columns  # time is a Real column
    per_row = reals * REAL_BYTES + integer_columns * INTEGER_BYTES
    return len(csv_header(names)) + 1 + rows * per_row


def memory_estimate(columns: int, rows: int) -> int:
    """Bytes a recorder without a CSV needs to keep ``rows`` rows of time + ``columns`` values."""
    return rows * (columns + 1) * 8


def human_bytes(count: float) -> str:
    """``count`` bytes as a short text, e.g. ``"87.3 TiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(count) < 1024 or unit == "PiB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024.0
    return f"{count:.1f} PiB"  # pragma: no cover


class RecordingError(FtcFmuError, OSError):
    """Writing the CSV failed (e.g. no space left on device); the file holds every complete row
    written before, ``rows`` of them, the last at ``last_time`` (s, None if none)."""

    def __init__(self, message: str, path: Path, rows: int, last_time: Optional[float], os_error: OSError) -> None:
        super().__init__(message)
        self.path = path
        self.rows = rows
        self.last_time = last_time
        self.os_error = os_error
        self.errno = os_error.errno


def _open_stream(path: Path) -> BinaryIO:
    """The unbuffered binary file the CSV is written through (a seam for fault-injection tests)."""
    return open(path, "wb", buffering=0)


class Recorder:
    """Rows of ``time`` + ``names`` values, streamed to CSV in whole rows.

    Each :meth:`append` copies the master's whole value buffers into a pending block (the
    cheapest thing a step can do; the master's loop does it itself, see :meth:`commit`); the
    recorded columns are picked out when the block is written.

    Parameters
    ----------
    names : sequence of str
        Signal names of the recorded columns after time.
    sources : sequence of ndarray
        The buffers copied at each ``append``, in order.
    columns : sequence of int
        For each name, its index in the concatenation of ``sources``.
    stream_csv : Path, optional
        CSV file to stream rows into during the run (created, truncated).
    block_rows : int
        Rows of the pending block: the most rows written at once.
    flush_interval : float, optional
        Longest wall time (s) between writes of pending rows while the run goes on (default
        :data:`FLUSH_INTERVAL`; ``inf``: write whole blocks only).
    memory_rows : int, optional
        With ``stream_csv``: most rows kept in memory (default: :data:`MEMORY_BUDGET` bytes).
    """

    def __init__(self, names: Sequence[str], sources: Sequence[np.ndarray], columns: Sequence[int],
                 stream_csv: Optional[Path] = None, block_rows: int = 4096, flush_interval: Optional[float] = None,
                 memory_rows: Optional[int] = None) -> None:
        self.names = list(names)
        self._sources = list(sources)
        self._block_rows = max(1, int(block_rows))
        # the pending block: the times, and one array of rows per source (one row copied per source)
        self._times = np.empty(self._block_rows)
        self._blocks = [np.empty((self._block_rows, source.shape[0])) for source in self._sources]
        self._columns = np.array([0] + [1 + c for c in columns], dtype=np.intp)
        self._n = 0  # pending rows
        self.count = 0  # rows appended before the pending block
        self._kept: List[np.ndarray] = []
        self._kept_rows = 0
        self.keep_every = 1
        width = len(self._columns)
        self._memory_rows = (max(2, int(memory_rows)) if memory_rows is not None
                             else max(1024, MEMORY_BUDGET // (8 * width)))
        self._flush_interval = float(FLUSH_INTERVAL if flush_interval is None else flush_interval)
        self._format = ",".join(["%.17g"] * width) + "\n"
        self.path = Path(stream_csv) if stream_csv is not None else None
        self._file: Optional[BinaryIO] = None
        self._offset = 0  # bytes of complete rows in the file
        self.rows_written = 0
        self.last_written_time: Optional[float] = None
        self.failure: Optional[RecordingError] = None
        self._next_check = self._block_rows
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = _open_stream(self.path)
            self._write((csv_header(self.names) + "\n").encode())
            self._last_flush = _time.perf_counter()
            self._deadline = self._last_flush + 0.75 * self._flush_interval
            self._next_check = 1

    # ------------------------------------------------------------------ hot path
    def append(self, t: float) -> None:
        """Store one communication point: the time and the current content of every source."""
        n = self._n
        self._times[n] = t
        for block, source in zip(self._blocks, self._sources):
            block[n] = source
        n += 1
        self._n = n
        if n >= self._next_check:
            self._check()

    # The master's own hot loop writes rows into the pending block itself (no call per row):
    # ``times[n] = t; blocks[i][n] = sources[i]`` for rows ``pending ..`` at most ``room()`` of
    # them, then ``commit(n)``.
    def pending_arrays(self):
        """The pending block: the array of times and, per source, ``(rows array, source)``."""
        return self._times, list(zip(self._blocks, self._sources))

    @property
    def pending(self) -> int:
        """Rows in the pending block (the next row is written at this index)."""
        return self._n

    def room(self) -> int:
        """How many rows may be written into the pending block before :meth:`commit` (>= 1)."""
        return self._next_check - self._n

    def commit(self, n: int, check: bool = True) -> None:
        """The pending block holds ``n`` rows now (written by the caller, at most :meth:`room`
        more than before); ``check``: then write them if the block is full or the write is due,
        as :meth:`append` does (without: :meth:`close` writes them)."""
        self._n = n
        if check and n >= self._next_check:
            self._check()

    def _check(self) -> None:
        """Write the pending rows if the block is full or the write is due; else decide after how
        many more rows to look at the clock again.

        The clock is read about every ``flush_interval / 8`` of wall time (the count of rows in
        between is estimated from the rows so far, at most doubling each time), and a write is
        due ``3/4 flush_interval`` after the last one, so rows reach the file at most about
        ``flush_interval`` apart whatever a step costs.
        """
        n = self._n
        if n >= self._block_rows or self._file is None:
            self._flush()
            return
        now = _time.perf_counter()
        if now >= self._deadline:
            self._flush()
            return
        per_row = (now - self._last_flush) / n
        ahead = int(min(self._flush_interval / 8 / per_row, self._block_rows)) if per_row > 0 else n
        self._next_check = min(self._block_rows, n + max(1, min(ahead, n)))

    # ------------------------------------------------------------------ writing
    def _write(self, data: bytes, times: Optional[np.ndarray] = None) -> None:
        """Write ``data`` (whole lines; ``times``: the time of each row, None for the header) at
        the end of the file; on failure cut the file back to its last complete line and raise
        :class:`RecordingError`."""
        view = memoryview(data)
        done = 0
        try:
            while done < len(view):
                written = self._file.write(view[done:])
                if not written:
                    raise OSError(errno.EIO, "the file accepted no bytes")
                done += written
        except OSError as exc:
            complete = data.rfind(b"\n", 0, done) + 1  # bytes of whole lines that reached the file
            self._offset += complete
            if times is not None:
                rows = data.count(b"\n", 0, complete)
                self.rows_written += rows
                if rows:
                    self.last_written_time = float(times[rows - 1])
            try:
                os.ftruncate(self._file.fileno(), self._offset)
            except OSError:
                pass
            reason = os.strerror(exc.errno) if exc.errno else str(exc)
            self.failure = RecordingError(
                f"writing {self.path} failed: {reason}; it holds the {self.rows_written} complete rows "
                f"written before" + (f" (up to t = {self.last_written_time:.9g} s)"
                                     if self.last_written_time is not None else ""),
                self.path, self.rows_written, self.last_written_time, exc)
            self._close_file()
            raise self.failure from None
        self._offset += done
        if times is not None:
            self.rows_written += len(times)
            if len(times):
                self.last_written_time = float(times[-1])

    def _flush(self) -> None:
        n = self._n
        if n:
            block = np.concatenate([self._times[:n, None]] + [b[:n] for b in self._blocks], axis=1)[:, self._columns]
            if self._file is not None:
                self._write((self._format * n % tuple(block.ravel().tolist())).encode(), block[:, 0])
            self._keep(block)
            self.count += n
            self._n = 0
        if self._file is not None:
            now = _time.perf_counter()
            self._last_flush = now
            self._deadline = now + 0.75 * self._flush_interval
            self._next_check = 1

    def _keep(self, block: np.ndarray) -> None:
        """Keep the rows of ``block`` whose global index is a multiple of ``keep_every``."""
        if self._file is None:
            self._kept.append(block)
            self._kept_rows += len(block)
            return
        first = (-self.count) % self.keep_every
        kept = block[first::self.keep_every]
        if len(kept):
            self._kept.append(kept.copy())
            self._kept_rows += len(kept)
        while self._kept_rows > self._memory_rows:  # every other kept row: still every keep_every-th
            whole = np.concatenate(self._kept)[::2]
            self._kept = [whole]
            self._kept_rows = len(whole)
            self.keep_every *= 2

    def _close_file(self) -> None:
        if self._file is not None:
            try:
                self._file.close()
            except OSError:
                pass
            self._file = None

    def close(self) -> None:
        """Write what is left to the CSV stream and close it (no write after a failed one)."""
        try:
            if self.failure is None:
                self._flush()
        finally:
            self._close_file()

    # ------------------------------------------------------------------ reading
    @property
    def total_rows(self) -> int:
        """Rows appended so far (all of them are in the CSV after :meth:`close`)."""
        return self.count + self._n

    def _data(self) -> np.ndarray:
        if not self._kept:
            return np.empty((0, len(self._columns)))
        if len(self._kept) > 1:
            self._kept = [np.concatenate(self._kept)]
        return self._kept[0]

    @property
    def time(self) -> np.ndarray:
        """Times of the rows kept in memory (s): every row, or every ``keep_every``-th."""
        return self._data()[:, 0].copy()

    def columns(self) -> Dict[str, np.ndarray]:
        """Signals of the rows kept in memory, by name."""
        data = self._data()
        return {name: data[:, i + 1].copy() for i, name in enumerate(self.names)}
