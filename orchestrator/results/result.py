"""The result of a co-simulation: time, recorded signals with units, run information."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ..errors import ScenarioError, did_you_mean
from ..figures.schema import FigureSpec
from .units import read_units


def csv_header(names: Sequence[str]) -> str:
    """The header line of our CSV files: ``"time"`` first, every name quoted (FMI cross-check style)."""
    return ",".join(f'"{n}"' for n in ["time", *names])


class Result:
    """Recorded signals of one run.

    ``result["plant.x"]`` is a numpy array aligned with ``result.time``; ``result.info`` holds
    the algorithm, step, number of steps, wall time, status ("completed", "fmu_error",
    "non_finite", "timeout", "algebraic_loop") and the stop message.
    """

    def __init__(self, time: np.ndarray, signals: Dict[str, np.ndarray], units: Optional[Dict[str, str]] = None,
                 info: Optional[Dict[str, Any]] = None) -> None:
        self.time = np.asarray(time)
        self._signals = dict(signals)
        self.units = dict(units or {})
        self.info = dict(info or {})
        self.metrics: Dict[str, Any] = {}
        #: why a metric has no value (None in ``metrics``), by metric name
        self.metric_reasons: Dict[str, str] = {}
        #: the CSV file the run streamed into, if any (metrics read it when rows were thinned out in memory)
        self.csv_path: Optional[Path] = None
        #: the figure definitions of the system that produced it (:class:`~orchestrator.figures.schema.FigureSpec`)
        self.figures: List[Any] = []

    @property
    def signals(self) -> List[str]:
        """Names of the recorded signals."""
        return list(self._signals)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self._signals[name]
        except KeyError:
            raise KeyError(f"{name!r} was not recorded{did_you_mean(name, self._signals)}") from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self._signals

    def __len__(self) -> int:
        return len(self.time)

    @property
    def completed(self) -> bool:
        return self.info.get("status", "completed") == "completed"

    def to_csv(self, path: Path, signals: Optional[List[str]] = None) -> Path:
        """Write ``time`` and the signals (default: all) as CSV: time first, quoted names."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = signals or self.signals
        data = np.column_stack([self.time] + [self[n] for n in names]) if len(self.time) else np.empty((0, 1 + len(names)))
        with open(path, "w", newline="") as stream:
            stream.write(csv_header(names) + "\n")
            np.savetxt(stream, data, delimiter=",", fmt="%.17g")
        return path

    @classmethod
    def from_csv(cls, path: Path) -> "Result":
        """Read a CSV written by :meth:`to_csv` (or streamed by a run), with the units of its
        sidecar ``results.units.json`` when there is one.

        A last line without its newline (a writer killed in the middle of a row) is left out:
        every returned row is complete.
        """
        path = Path(path)
        with open(path) as stream:
            header = [h.strip().strip('"') for h in stream.readline().strip().split(",")]
            text = stream.read()
        rows = text.split("\n")
        rows.pop()  # after the last newline: empty, or a row cut short by a killed writer
        rows = [line for line in rows if line.strip()]
        data = np.loadtxt(rows, delimiter=",", ndmin=2) if rows else np.empty((0, len(header)))
        units = read_units(path)
        return cls(data[:, 0], {name: data[:, i] for i, name in enumerate(header) if i > 0},
                   units={name: units[name] for name in header[1:] if name in units})

    @classmethod
    def load(cls, folder: Path) -> "Result":
        """A run's output folder read back: ``results.csv`` (with its units), and from
        ``summary.json`` the run information, metrics and figure definitions."""
        folder = Path(folder)
        csv = folder / "results.csv"
        if not csv.is_file():
            raise ScenarioError(f"{folder} holds no results.csv: not the output folder of a run")
        result = cls.from_csv(csv)
        summary_path = folder / "summary.json"
        if summary_path.is_file():
            summary = json.loads(summary_path.read_text(encoding="utf-8"))
            result.metrics = dict(summary.pop("metrics", {}) or {})
            result.figures = [FigureSpec.from_dict(f) for f in summary.pop("figures", []) or []]
            for key in ("recorded_points", "signals"):
                summary.pop(key, None)
            result.info = summary
        return result

    def to_dataframe(self):
        """The signals as a ``pandas.DataFrame`` indexed by time (s); ``df.attrs["units"]`` holds
        the unit of each column, ``df.attrs["info"]`` the run information.

        Raises
        ------
        ImportError
            pandas is not installed (``pip install pandas`` or ``pip install "ftc-fmu[pandas]"``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError('Result.to_dataframe() needs pandas: pip install pandas (or pip install '
                              '"ftc-fmu[pandas]")') from None
        frame = pd.DataFrame({name: self._signals[name] for name in self.signals},
                             index=pd.Index(self.time, name="time"))
        frame.attrs["units"] = {name: self.units.get(name, "") for name in self.signals}
        frame.attrs["info"] = dict(self.info)
        return frame

    def summary(self) -> Dict[str, Any]:
        """Run information and metrics, JSON-serialisable (strict JSON: no NaN or Infinity)."""
        summary = {**self.info, "metrics": self.metrics, "metric_reasons": self.metric_reasons,
                   "recorded_points": self.info.get("recorded_points", len(self.time)),
                   "signals": self.signals}
        if self.figures:  # what `ftc-fmu plot` draws again from the run's folder
            summary["figures"] = [figure.to_dict() for figure in self.figures]
        return _strict(summary)

    def write_summary(self, path: Path) -> Path:
        """Write :meth:`summary` as strict JSON.

        An existing file is overwritten in place (its disk blocks are reused), so a summary
        reserved at the start of a run (:func:`reserve_summary`) can still be written when the
        disk has filled up since.
        """
        return write_json(Path(path), self.summary())

    def plot(self, path: Path, signals: Optional[List[str]] = None, title: str = "") -> Path:
        """PNG with one panel per component (signal group), units in the axis labels."""
        from ..figures.plotting import plot_groups

        return plot_groups(self, Path(path), signals or self.signals, title)

    def plot_figures(self, folder: Path, names: Optional[List[str]] = None) -> List[Path]:
        """Draw the figure set of the system that produced this result (:attr:`figures`, see
        :mod:`orchestrator.figures.plotting`) into ``folder``; without figures, ``results.png`` (one panel
        per component). Returns the files written."""
        from ..figures.plotting import plot_figure

        folder = Path(folder)
        if not self.figures:
            return [self.plot(folder / "results.png", title=Path(str(self.info.get("source", ""))).stem)]
        paths: List[Path] = []
        for figure in self.figures:
            if names is None or figure.name in names:
                paths += plot_figure(self, figure, folder, str(self.info.get("source", "")))
        return paths


def _strict(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN or Infinity)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        return _strict(value.tolist())
    return value


#: Size (bytes) reserved for summary.json at the start of a run.
SUMMARY_RESERVE = 64 * 1024


def write_json(path: Path, data: Dict[str, Any], reserve: int = 0) -> Path:
    """Write ``data`` as strict JSON into ``path``, in place if the file exists.

    Parameters
    ----------
    path : Path
        The JSON file.
    data : dict
        JSON-serialisable data (non-finite floats are written as null).
    reserve : int
        Pad the file with trailing blanks to this many bytes (valid JSON), reserving its disk
        blocks for a later in-place rewrite.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_strict(data), indent=2, default=_jsonable, allow_nan=False).encode() + b"\n"
    if len(text) < reserve:
        text += b" " * (reserve - len(text))
    mode = "r+b" if path.is_file() else "wb"
    with open(path, mode) as stream:
        stream.write(text)
        stream.truncate(len(text))
    return path


def _jsonable(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return str(value)
