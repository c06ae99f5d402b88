"""PNG figures of results with matplotlib (Agg backend, no screen needed)."""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Any, Dict, List, Sequence


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(result, signals: Sequence[str]) -> str:
    units = sorted({result.units.get(s, "") for s in signals} - {""})
    return f"[{', '.join(units)}]" if units else ""


def plot_panels(result, path: Path, panels: List[Dict[str, Any]], title: str = "") -> Path:
    """One axis per panel; a panel is ``{"signals": [...], "ylabel": "..."}`` against time, or with
    ``"x": "comp.var"`` the signals against that signal (e.g. a vehicle track in the plane), or
    ``"x": [...]`` one abscissa per signal (a track and its path on the same axes)."""
    plt = _pyplot()
    xy = any("x" in panel for panel in panels)
    shared = not xy and not any(panel.get("xlim") for panel in panels)
    figure, axes = plt.subplots(len(panels), 1, sharex=shared, squeeze=False,
                                figsize=(9, 2.2 + (3.2 if xy else 2.0) * len(panels)))
    for axis, panel in zip(axes[:, 0], panels):
        signals = panel.get("signals", [])
        xs = panel.get("x")
        if isinstance(xs, str):
            xs = [xs] * len(signals)
        abscissa = result[xs[0]] if xs else result.time
        for i, signal in enumerate(signals):
            axis.plot(result[xs[i]] if xs else result.time, result[signal], label=signal, linewidth=1.0)
        if xs:
            axis.set_xlabel(panel.get("xlabel") or f"{', '.join(dict.fromkeys(xs))} {_label(result, xs)}")
            if panel.get("equal_aspect", True):
                axis.set_aspect("equal", adjustable="datalim")
        elif not shared:
            axis.set_xlabel("time [s]")
        axis.set_ylabel(panel.get("ylabel") or _label(result, signals))
        for marker in panel.get("vlines", []):  # e.g. a designed settling time
            axis.axvline(float(marker), color="0.4", linestyle="--", linewidth=0.8)
        if panel.get("xlim"):  # a zoom, e.g. on the first second: y range of the visible data
            low, high = panel["xlim"]
            axis.set_xlim(low, high)
            visible = (abscissa >= low) & (abscissa <= high)
            values = [result[s][visible] for s in signals if visible.any()]
            if values:
                bottom, top = min(float(v.min()) for v in values), max(float(v.max()) for v in values)
                margin = 0.05 * (top - bottom) or 1e-12
                axis.set_ylim(bottom - margin, top + margin)
        if panel.get("title"):
            axis.set_title(panel["title"], fontsize=9)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=7, loc="best")
    if shared:
        axes[-1, 0].set_xlabel("time [s]")
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def plot_groups(result, path: Path, signals: Sequence[str], title: str = "") -> Path:
    """One panel per component, with all of that component's signals."""
    groups: "OrderedDict[str, List[str]]" = OrderedDict()
    for signal in signals:
        groups.setdefault(signal.split(".", 1)[0], []).append(signal)
    panels = [{"signals": members, "title": component, "ylabel": _label(result, members)}
              for component, members in groups.items()]
    return plot_panels(result, path, panels, title)
