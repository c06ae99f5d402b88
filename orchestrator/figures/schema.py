"""What a figure is, as data: :class:`FigureSpec` and the keys a figure and a panel take.

No matplotlib here: a scenario, a run's ``summary.json`` and an SSP carry figure definitions that
are read and written without drawing them. What each key means, how a figure is checked against
matplotlib (colours, format strings) and drawn: :mod:`orchestrator.figures.plotting`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from ..errors import ScenarioError

#: The file formats a figure is written in.
FORMATS = ("png", "pdf", "svg", "eps", "jpg")
#: Resolution (dots per inch) of raster output when a figure gives none.
DEFAULT_DPI = 110
#: The keys of a signal's ``style`` table (keyword arguments of matplotlib's ``Axes.plot``).
STYLE_KEYS = ("color", "linestyle", "linewidth", "marker", "markersize", "alpha")
#: The keys of a ``[[figures.panels]]`` table.
PANEL_KEYS = {"signals", "labels", "style", "bounds", "ylabel", "title", "x", "xlabel", "equal_aspect", "xlim",
              "ylim", "vlines", "legend"}
#: The keys of a ``[[figures]]`` table.
FIGURE_KEYS = {"name", "title", "panels", "fault_markers", "format", "dpi", "size", "colors"}


@dataclass
class FigureSpec:
    """A figure of the figure set: ``name.<format>`` with one axis per panel.

    The panel keys (``signals``, ``labels``, ``style``, ``bounds``, ...) are described in
    :mod:`orchestrator.figures.plotting`.

    Attributes
    ----------
    name : str
        File name without suffix.
    title : str
        Figure title.
    panels : list of dict
        One table per axis.
    fault_markers : bool
        Mark the onsets of the recorded fault labels (``*.active_<i>``) on the time panels.
    format : list of str
        File formats written: ``png``, ``pdf``, ``svg``, ``eps``, ``jpg``.
    dpi : float, optional
        Resolution of raster output (dots per inch; default 110).
    size : [float, float], optional
        Width and height (inches).
    colors : dict, optional
        ``{component: colour}``: fixed colours (the others come from the colour cycle).
    """

    name: str
    title: str = ""
    panels: List[Dict[str, Any]] = field(default_factory=list)
    fault_markers: bool = True
    format: List[str] = field(default_factory=lambda: ["png"])
    dpi: Optional[float] = None
    size: Optional[List[float]] = None
    colors: Optional[Dict[str, str]] = None

    def to_dict(self) -> Dict[str, Any]:
        """The definition as a scenario-format table (JSON-serialisable; ``summary.json``)."""
        table: Dict[str, Any] = {"name": self.name, "title": self.title, "panels": [dict(p) for p in self.panels],
                                 "fault_markers": self.fault_markers, "format": list(self.format)}
        if self.dpi is not None:
            table["dpi"] = self.dpi
        if self.size is not None:
            table["size"] = list(self.size)
        if self.colors:
            table["colors"] = dict(self.colors)
        return table

    @classmethod
    def from_dict(cls, table: Dict[str, Any]) -> "FigureSpec":
        """The inverse of :meth:`to_dict`."""
        return cls(table["name"], table.get("title", ""), list(table.get("panels", [])),
                   table.get("fault_markers", True), list(table.get("format", ["png"])), table.get("dpi"),
                   table.get("size"), table.get("colors"))


def figure_formats(value: Any, source: Optional[str], entry: Optional[str]) -> List[str]:
    """A figure's ``format`` (``"png"`` or a list of :data:`FORMATS`) as a list of lower-case formats, each once."""
    formats = [value] if isinstance(value, str) else value
    if not isinstance(formats, list) or not formats or not all(isinstance(f, str) for f in formats):
        raise ScenarioError(f"format = {value!r} is not allowed: expected one of {', '.join(FORMATS)} or a list "
                            f"of them", source, entry)
    for fmt in formats:
        if fmt.lower() not in FORMATS:
            raise ScenarioError(f"format {fmt!r} is not allowed: expected {', '.join(FORMATS)}", source, entry)
    return [f.lower() for f in dict.fromkeys(formats)]
