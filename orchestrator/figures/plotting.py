"""Figures of results with matplotlib (Agg backend, no screen needed): a scenario's figure set,
paper-ready, for one run or overlaying several runs.

A figure (``[[figures]]`` of a scenario, :class:`~orchestrator.figures.schema.FigureSpec`) has one axis
per panel. What a panel and a figure take (checked by :func:`check_figure` before a run):

``signals``
    ``"component.variable"`` names drawn against time (or against ``x``).
``labels``
    Legend texts: a list parallel to ``signals`` or a table ``{ "comp.var" = "text" }`` (also
    for bounds); matplotlib mathtext works (``"$\\hat\\theta_1$"``). Default: the signal name.
``style``
    Per signal (table by name, or a list parallel to ``signals``): a matplotlib format string
    (``"k--"``) or a table of ``color``, ``linestyle``, ``linewidth``, ``marker``,
    ``markersize``, ``alpha``.
``bounds``
    Signals or numbers drawn as bounds: dashed grey by default, one legend entry ``bounds``
    (a number is a horizontal line). Bounds need not be listed in ``signals``.
``ylabel``, ``title``, ``xlabel``, ``xlim``, ``ylim``, ``vlines``, ``x``, ``equal_aspect``, ``legend``
    Axis label (default: the units), panel title, zoom (``xlim = [0, 1]``: the y range follows
    the visible data), explicit y range, vertical markers (s), a phase/plane plot against ``x``
    (one abscissa, or one per signal), equal scales in a plane plot (default true), legend
    location (``"best"``, ``"upper right"``, ... or ``false``).

Figure keys: ``name``, ``title``, ``panels``, ``fault_markers`` (default true), ``format``
(``"png"`` or a list of ``png``, ``pdf``, ``svg``, ``eps``, ``jpg``), ``dpi`` (default 110),
``size = [width, height]`` (inches), ``colors = { component = "colour" }``. ``[output]`` of a
scenario sets defaults for every figure: ``figure_format``, ``figure_dpi``, ``figure_colors``.

Colours: each component keeps one colour across the panels of a figure (``colors``, else the
colour cycle in the order in which the figure first names the components); further signals of
the same component in one panel are told apart by line style (solid, dashed, dash-dot, dotted). With several runs (``ftc-fmu plot RUN...``),
each run has one colour and one legend entry; the signals of a panel are told apart by line style.

Fault markers: for every recorded ``component.active_<i>`` output (the fault blocks' ground-truth
label), each onset (a step from 0 to non-zero) is a dotted vertical line on the time panels,
labelled ``fault onset (component)``; a fault active from the first point has no onset.
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ..errors import ScenarioError
from .schema import DEFAULT_DPI, FORMATS, PANEL_KEYS, STYLE_KEYS, FigureSpec, figure_formats

LINESTYLES = ("-", "--", "-.", ":")
BOUND_STYLE = {"color": "0.45", "linestyle": "--", "linewidth": 0.9}
MARKER_STYLE = {"color": "0.15", "linestyle": ":", "linewidth": 1.0}
#: At most this many onset markers per fault label (a Markov fault can switch hundreds of times).
MAX_ONSETS = 50
_FAULT_LABEL = re.compile(r"^(?P<component>[A-Za-z_]\w*)\.active_\d+$")


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (files only, no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(result, signals: Sequence[str]) -> str:
    units = sorted({result.units.get(s, "") for s in signals} - {""})
    return f"[{', '.join(units)}]" if units else ""


def _component(signal: str) -> str:
    return signal.split(".", 1)[0]


# ---------------------------------------------------------------------------------------- checking
def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _parse_format_string(text: str, source: str, entry: str) -> Dict[str, Any]:
    from matplotlib.axes._base import _process_plot_format

    try:
        linestyle, marker, color = _process_plot_format(text)
    except ValueError as exc:
        raise ScenarioError(f"style {text!r} is not a matplotlib format string ({exc}); e.g. 'k--' or "
                            f"{{ color = 'black', linestyle = '--' }}", source, entry) from None
    style: Dict[str, Any] = {}
    if linestyle is not None:
        style["linestyle"] = linestyle
    if marker is not None:
        style["marker"] = marker
    if color is not None:
        style["color"] = color
    return style


def _check_style(value: Any, source: str, entry: str) -> Dict[str, Any]:
    """One signal's style as keyword arguments of ``Axes.plot``."""
    if isinstance(value, str):
        return _parse_format_string(value, source, entry)
    if not isinstance(value, dict):
        raise ScenarioError(f"style {value!r} is not allowed: expected a format string ('k--') or a table of "
                            f"{', '.join(STYLE_KEYS)}", source, entry)
    from matplotlib.colors import is_color_like
    from matplotlib.lines import Line2D

    for key, item in value.items():
        if key not in STYLE_KEYS:
            raise ScenarioError(f"unknown style key {key!r}; allowed: {', '.join(STYLE_KEYS)}", source,
                                f"{entry}.{key}")
        if key == "color" and not is_color_like(item):
            raise ScenarioError(f"color = {item!r} is not a matplotlib colour (e.g. 'black', 'tab:red', '0.5', "
                                f"'#1f77b4')", source, f"{entry}.color")
        if key == "linestyle" and item not in Line2D.lineStyles and item not in ("solid", "dashed", "dashdot",
                                                                                  "dotted"):
            raise ScenarioError(f"linestyle = {item!r} is not allowed: expected one of -, --, -., :, solid, dashed, "
                                f"dashdot, dotted, none", source, f"{entry}.linestyle")
        if key in ("linewidth", "markersize", "alpha") and not (_is_number(item) and item >= 0):
            raise ScenarioError(f"{key} = {item!r} is not allowed: expected a number >= 0", source, f"{entry}.{key}")
        if key == "marker" and not isinstance(item, str):
            raise ScenarioError(f"marker = {item!r} is not allowed: expected a matplotlib marker ('o', '.', 'x')",
                                source, f"{entry}.marker")
    return dict(value)


def _by_signal(panel: Dict[str, Any], key: str, signals: Sequence[str], source: str, entry: str,
               extra: Sequence[str] = ()) -> Dict[str, Any]:
    """``labels`` / ``style`` of a panel as a table by signal (a list is parallel to ``signals``)."""
    value = panel.get(key)
    if value is None:
        return {}
    if isinstance(value, list):
        if len(value) != len(signals):
            raise ScenarioError(f"{key} has {len(value)} entries for {len(signals)} signals: give one per signal, "
                                f"or a table {{ \"comp.var\" = ... }}", source, f"{entry}.{key}")
        return {s: v for s, v in zip(signals, value)}
    if isinstance(value, dict):
        allowed = list(signals) + list(extra)
        for name in value:
            if name not in allowed:
                raise ScenarioError(f"{key} names {name!r}, which the panel does not draw; its signals and "
                                    f"bounds: {', '.join(allowed)}", source, f"{entry}.{key}")
        return dict(value)
    raise ScenarioError(f"{key} must be a list (one per signal) or a table by signal name", source, f"{entry}.{key}")


def check_figure(figure, check_signal: Callable[[str, str], Any], source: str) -> None:
    """Check one figure definition before a run; raise :class:`ScenarioError` naming the entry.

    ``check_signal(signal, entry)`` checks that a signal exists (raising a ScenarioError).
    """
    entry = f"figures.{figure.name}"
    if figure.fault_markers not in (True, False):
        raise ScenarioError(f"fault_markers = {figure.fault_markers!r} is not allowed: expected true or false",
                            source, f"{entry}.fault_markers")
    figure.format = figure_formats(figure.format, source, f"{entry}.format")
    if figure.dpi is not None and not (_is_number(figure.dpi) and 10 <= figure.dpi <= 2400):
        raise ScenarioError(f"dpi = {figure.dpi!r} is not allowed: expected a number in [10, 2400]", source,
                            f"{entry}.dpi")
    if figure.size is not None and not (isinstance(figure.size, list) and len(figure.size) == 2
                                        and all(_is_number(v) and 0 < v <= 100 for v in figure.size)):
        raise ScenarioError(f"size = {figure.size!r} is not allowed: expected [width, height] in inches", source,
                            f"{entry}.size")
    colors = getattr(figure, "colors", None) or {}
    if not isinstance(colors, dict):
        raise ScenarioError("colors must be a table { component = 'colour' }", source, f"{entry}.colors")
    if colors:
        from matplotlib.colors import is_color_like

        for component, color in colors.items():
            if not is_color_like(color):
                raise ScenarioError(f"{component} = {color!r} is not a matplotlib colour (e.g. 'black', 'tab:red', "
                                    f"'0.5', '#1f77b4')", source, f"{entry}.colors.{component}")
    if not figure.panels:
        raise ScenarioError("a figure needs at least one [[figures.panels]] table", source, f"{entry}.panels")
    for index, panel in enumerate(figure.panels):
        where = f"{entry}.panels[{index}]"
        for key in panel:
            if key not in PANEL_KEYS:
                raise ScenarioError(f"unknown panel key {key!r}; allowed: {', '.join(sorted(PANEL_KEYS))}", source,
                                    f"{where}.{key}")
        signals = panel.get("signals", [])
        if not isinstance(signals, list) or not all(isinstance(s, str) for s in signals):
            raise ScenarioError("signals must be a list of 'component.variable' names", source, f"{where}.signals")
        bounds = panel.get("bounds", [])
        if not isinstance(bounds, list) or not all(isinstance(b, str) or _is_number(b) for b in bounds):
            raise ScenarioError("bounds must be a list of signals ('component.variable') or numbers", source,
                                f"{where}.bounds")
        if not signals and not bounds:
            raise ScenarioError("a panel needs signals = [...] (or bounds)", source, f"{where}.signals")
        xs = panel.get("x", [])
        xs = [xs] if isinstance(xs, str) else list(xs)
        if xs and len(xs) not in (1, len(signals)):
            raise ScenarioError(f"x has {len(xs)} entries for {len(signals)} signals: give one x, or one per signal",
                                source, f"{where}.x")
        bound_signals = [b for b in bounds if isinstance(b, str)]
        for signal in [*signals, *xs, *bound_signals]:
            check_signal(signal, where)
        labels = _by_signal(panel, "labels", signals, source, where, bound_signals)
        for name, text in labels.items():
            if not isinstance(text, str):
                raise ScenarioError(f"label {text!r} for {name} is not a string", source, f"{where}.labels")
        for name, style in _by_signal(panel, "style", signals, source, where, bound_signals).items():
            _check_style(style, source, f"{where}.style.{name}")
        for key in ("xlim", "ylim"):
            if key in panel and not (isinstance(panel[key], list) and len(panel[key]) == 2
                                     and all(_is_number(v) for v in panel[key]) and panel[key][0] < panel[key][1]):
                raise ScenarioError(f"{key} = {panel[key]!r} is not allowed: expected [low, high] with low < high",
                                    source, f"{where}.{key}")
        if "vlines" in panel and not (isinstance(panel["vlines"], list) and all(_is_number(v) for v in panel["vlines"])):
            raise ScenarioError("vlines must be a list of times (s)", source, f"{where}.vlines")
        legend = panel.get("legend", "best")
        if legend is not False and not isinstance(legend, str):
            raise ScenarioError(f"legend = {legend!r} is not allowed: expected a location ('best', 'upper right', "
                                f"...) or false", source, f"{where}.legend")


# ---------------------------------------------------------------------------------------- fault onsets
def fault_onsets(result) -> Dict[str, List[float]]:
    """Onset times (s) of every recorded fault label ``component.active_<i>``: where it steps from 0
    to non-zero (a fault active from the first point has no onset)."""
    onsets: Dict[str, List[float]] = {}
    for signal in result.signals:
        if not _FAULT_LABEL.match(signal):
            continue
        active = np.asarray(result[signal]) != 0
        steps = np.flatnonzero(active[1:] & ~active[:-1]) + 1
        if steps.size:
            onsets[signal] = [float(t) for t in result.time[steps[:MAX_ONSETS]]]
    return onsets


# ---------------------------------------------------------------------------------------- drawing
def color_cycle() -> List[str]:
    """The colours of matplotlib's colour cycle (``axes.prop_cycle``), in order."""
    import matplotlib

    return list(matplotlib.rcParams["axes.prop_cycle"].by_key().get("color", ["C0", "C1", "C2", "C3"]))


def component_colors(panels: Sequence[Dict[str, Any]], fixed: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    """One colour per component: ``fixed`` ones, the others from the colour cycle (skipping the
    fixed colours) in the order in which the panels first name them."""
    colors: Dict[str, str] = dict(fixed or {})
    palette = [c for c in color_cycle() if c not in colors.values()] or color_cycle()
    used = 0
    for panel in panels:
        for signal in panel.get("signals", []):
            component = _component(signal)
            if component not in colors:
                colors[component] = palette[used % len(palette)]
                used += 1
    return colors


Runs = Sequence[Tuple[str, Any]]


def _has(result, signal: str) -> bool:
    return signal in result


def draw_figure(runs: Union[Any, Runs], figure, source: str = ""):
    """The matplotlib Figure of ``figure`` (a FigureSpec) for one result or several ``(label, result)`` runs.

    With one run the legend names the signals; with several, each run has one colour and one
    legend entry, and the signals of a panel are told apart by line style.
    """
    plt = pyplot()
    if not isinstance(runs, (list, tuple)):
        runs = [("", runs)]
    panels = figure.panels
    xy = any("x" in panel for panel in panels)
    shared = not xy and not any(panel.get("xlim") for panel in panels)
    size = tuple(figure.size) if getattr(figure, "size", None) else (9, 2.2 + (3.2 if xy else 2.0) * len(panels))
    fig, axes = plt.subplots(len(panels), 1, sharex=shared, squeeze=False, figsize=size)
    colors = component_colors(panels, getattr(figure, "colors", None))
    palette = color_cycle()
    run_colors = [palette[i % len(palette)] for i in range(len(runs))]
    onsets = [fault_onsets(result) if getattr(figure, "fault_markers", True) else {} for _, result in runs]
    for index, (axis, panel) in enumerate(zip(axes[:, 0], panels)):
        _draw_panel(axis, panel, f"figures.{figure.name}.panels[{index}]", runs, source, colors, run_colors, onsets,
                    shared)
    if shared:
        axes[-1, 0].set_xlabel("time [s]")
    if figure.title:
        fig.suptitle(figure.title)
    fig.tight_layout()
    return fig


def _draw_panel(axis, panel: Dict[str, Any], where: str, runs: Runs, source: str, colors: Dict[str, str],
                run_colors: List[str], onsets: List[Dict[str, List[float]]], shared: bool) -> None:
    """One panel on ``axis``: its signals, bounds and fault onsets, axis labels and limits, legend."""
    overlay = len(runs) > 1
    first = runs[0][1]
    signals = list(panel.get("signals", []))
    bounds = list(panel.get("bounds", []))
    bound_signals = [b for b in bounds if isinstance(b, str)]
    labels = _by_signal(panel, "labels", signals, source, where, bound_signals)
    styles = {name: _check_style(style, source, f"{where}.style.{name}")
              for name, style in _by_signal(panel, "style", signals, source, where, bound_signals).items()}
    xs = panel.get("x")
    if isinstance(xs, str):
        xs = [xs] * len(signals)
    missing = [s for s in signals + bound_signals + list(xs or []) if not any(_has(r, s) for _, r in runs)]
    if missing:
        raise ScenarioError(f"{', '.join(missing)} not recorded in the run(s)", source, where)
    seen: Dict[str, int] = {}
    linestyles: List[str] = []
    for signal in signals:  # the j-th signal of one colour in this panel: the j-th line style
        color = str(styles.get(signal, {}).get("color", colors[_component(signal)]))
        j = seen.get(color, 0) if not overlay else len(linestyles)
        seen[color] = j + 1
        linestyles.append(LINESTYLES[j % len(LINESTYLES)])
    abscissas, visible_values = _draw_signals(axis, runs, signals, xs, labels, styles, colors, linestyles, run_colors)
    _draw_bounds(axis, runs, bounds, xs, labels, styles, abscissas, visible_values)
    if not xs:
        _draw_fault_onsets(axis, onsets, overlay, run_colors)
    for marker in panel.get("vlines", []):  # e.g. a designed settling time
        axis.axvline(float(marker), color="0.4", linestyle="--", linewidth=0.8, gid="vline")
    if xs:
        axis.set_xlabel(panel.get("xlabel") or f"{', '.join(dict.fromkeys(xs))} {_label(first, xs)}")
        if panel.get("equal_aspect", True):
            axis.set_aspect("equal", adjustable="datalim")
    elif not shared:
        axis.set_xlabel(panel.get("xlabel") or "time [s]")
    axis.set_ylabel(panel.get("ylabel") or _label(first, signals + bound_signals))
    if panel.get("xlim"):  # a zoom, e.g. on the first second: y range of the visible data
        low, high = panel["xlim"]
        axis.set_xlim(low, high)
        parts = [v[(a >= low) & (a <= high)] for a, v in zip(abscissas, visible_values)]
        parts = [p[np.isfinite(p)] for p in parts]
        parts = [p for p in parts if p.size]
        if parts:
            bottom, top = min(float(p.min()) for p in parts), max(float(p.max()) for p in parts)
            margin = 0.05 * (top - bottom) or 1e-12
            axis.set_ylim(bottom - margin, top + margin)
    if panel.get("ylim"):
        axis.set_ylim(*panel["ylim"])
    if panel.get("title"):
        axis.set_title(panel["title"], fontsize=9)
    axis.grid(True, alpha=0.3)
    location = panel.get("legend", "best")
    if location is not False:
        _draw_legend(axis, location, runs, run_colors, signals, linestyles, labels)


def _draw_legend(axis, location: str, runs: Runs, run_colors: List[str], signals: List[str], linestyles: List[str],
                 labels: Dict[str, Any]) -> None:
    """The panel's legend at ``location``: the lines' labels for one run; for several, one entry per run
    (its colour), one per signal (its line style) and the labelled bounds and fault onsets."""
    from matplotlib.lines import Line2D

    if len(runs) > 1:
        handles = [Line2D([], [], color=run_colors[r], linewidth=1.2, label=label)
                   for r, (label, _) in enumerate(runs)]
        if len(signals) > 1:
            handles += [Line2D([], [], color="0.3", linewidth=1.0, linestyle=linestyles[j],
                               label=labels.get(s, s)) for j, s in enumerate(signals)]
        extra = [line for line in axis.get_lines()
                 if str(line.get_gid()).startswith(("bound:", "fault_onset:"))
                 and not line.get_label().startswith("_")]
        axis.legend(handles=handles + extra, fontsize=7, loc=location)
    else:
        axis.legend(fontsize=7, loc=location)


def _draw_signals(axis, runs: Runs, signals: List[str], xs, labels: Dict[str, Any], styles: Dict[str, Dict[str, Any]],
                  colors: Dict[str, str], linestyles: List[str], run_colors: List[str]):
    """The panel's signals of every run (against time, or against ``xs``); returns the abscissas and
    values drawn (for the y range of a zoom)."""
    overlay = len(runs) > 1
    visible_values: List[np.ndarray] = []
    abscissas: List[np.ndarray] = []
    for r, (run_label, result) in enumerate(runs):
        for j, signal in enumerate(signals):
            if not _has(result, signal) or (xs and not _has(result, xs[j])):
                continue
            abscissa = result[xs[j]] if xs else result.time
            style: Dict[str, Any] = {"linewidth": 1.0, "linestyle": linestyles[j]}
            if overlay:
                style["color"] = run_colors[r]
                style.update({k: v for k, v in styles.get(signal, {}).items() if k != "color"})
                label = f"{run_label}: {labels.get(signal, signal)}"
            else:
                style["color"] = colors[_component(signal)]
                style.update(styles.get(signal, {}))
                label = labels.get(signal, signal)
            axis.plot(abscissa, result[signal], label=label, gid=f"signal:{signal}", **style)
            visible_values.append(np.asarray(result[signal]))
            abscissas.append(np.asarray(abscissa))
    return abscissas, visible_values


def _draw_bounds(axis, runs: Runs, bounds: List[Any], xs, labels: Dict[str, Any], styles: Dict[str, Dict[str, Any]],
                 abscissas: List[np.ndarray], visible_values: List[np.ndarray]) -> None:
    """The panel's bounds: dashed grey, one legend entry; an identical curve of another run is drawn once
    (appended to ``abscissas``/``visible_values``)."""
    bound_label = None
    drawn: List[Tuple[np.ndarray, np.ndarray]] = []
    for bound in bounds:
        style = dict(BOUND_STYLE)
        style.update(styles.get(bound, {}) if isinstance(bound, str) else {})
        text = labels.get(bound, bound_label or "bounds") if isinstance(bound, str) else (bound_label or "bounds")
        label = text if text != bound_label else "_nolegend_"
        if isinstance(bound, (int, float)):
            axis.axhline(float(bound), label=label, gid=f"bound:{bound}", **style)
            bound_label = text
            continue
        for _, result in runs:
            if not _has(result, bound):
                continue
            abscissa = result[xs[0]] if xs else result.time
            values = np.asarray(result[bound])
            if any(len(a) == len(abscissa) and np.array_equal(a, abscissa) and np.array_equal(v, values)
                   for a, v in drawn):
                continue
            drawn.append((np.asarray(abscissa), values))
            axis.plot(abscissa, values, label=label, gid=f"bound:{bound}", **style)
            visible_values.append(values)
            abscissas.append(np.asarray(abscissa))
            bound_label, label = text, "_nolegend_"


def _draw_fault_onsets(axis, onsets: List[Dict[str, List[float]]], overlay: bool, run_colors: List[str]) -> None:
    """A dotted vertical line at each fault onset of the runs (once per time; a run's own colour when
    the runs differ there), one legend entry per faulty component."""
    labelled = set()
    times_seen: Dict[float, int] = {}
    for r, run_onsets in enumerate(onsets):
        for signal, times in run_onsets.items():
            component = _component(signal)
            for t in times:
                if t in times_seen:
                    continue
                times_seen[t] = r
                style = dict(MARKER_STYLE)
                if overlay and not all(t in o.get(signal, []) for o in onsets):
                    style["color"] = run_colors[r]
                text = f"fault onset ({component})"
                axis.axvline(t, label=text if text not in labelled else "_nolegend_", gid=f"fault_onset:{signal}",
                             **style)
                labelled.add(text)


def save_figure(fig, stem: Path, formats: Sequence[str] = ("png",), dpi: Optional[float] = None) -> List[Path]:
    """Write ``fig`` as ``stem.<format>`` for each format; close it; return the paths."""
    plt = pyplot()
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    try:
        for fmt in formats:
            path = stem.with_name(f"{stem.name}.{fmt}")
            fig.savefig(path, dpi=dpi or DEFAULT_DPI)
            paths.append(path)
    finally:
        plt.close(fig)
    return paths


def plot_figure(runs: Union[Any, Runs], figure, folder: Path, source: str = "",
                out: Optional[Path] = None) -> List[Path]:
    """Draw ``figure`` for one result (or several runs) and write it into ``folder`` as
    ``<name>.<format>`` for each of the figure's formats (``out``: one file, its suffix the format)."""
    fig = draw_figure(runs, figure, source)
    if out is not None:
        out = Path(out)
        fmt = out.suffix.lstrip(".").lower() or "png"
        if fmt not in FORMATS:
            raise ScenarioError(f"--out {out}: the suffix .{fmt} is not a figure format; use one of "
                                f"{', '.join('.' + f for f in FORMATS)}")
        return save_figure(fig, out.with_suffix(""), [fmt], figure.dpi)
    return save_figure(fig, Path(folder) / figure.name, figure.format or ["png"], figure.dpi)


def plot_panels(result, path: Path, panels: List[Dict[str, Any]], title: str = "") -> Path:
    """One axis per panel (see the module docstring for the panel keys), written to ``path`` (PNG)."""
    path = Path(path)
    figure = FigureSpec(path.stem, title, list(panels))
    return save_figure(draw_figure(result, figure), path.with_suffix(""), [path.suffix.lstrip(".") or "png"])[0]


def plot_groups(result, path: Path, signals: Sequence[str], title: str = "") -> Path:
    """One panel per component, with all of that component's signals."""
    groups: "OrderedDict[str, List[str]]" = OrderedDict()
    for signal in signals:
        groups.setdefault(signal.split(".", 1)[0], []).append(signal)
    panels = [{"signals": members, "title": component, "ylabel": _label(result, members)}
              for component, members in groups.items()]
    return plot_panels(result, path, panels, title)
