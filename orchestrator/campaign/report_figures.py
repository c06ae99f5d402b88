"""Figures of the campaign report, written directly as inline SVG.

A report of 1,000 runs draws many small plots; matplotlib takes about a second per figure of a
dozen axes, so these figures are plain SVG elements written here (milliseconds each): linear
axes with round ticks, grid lines, polylines, points, box plots, steps, legends. Each function
returns one ``<svg>`` element as text (no XML prolog, no external reference, no script), whose
text is the page's font; colours follow matplotlib's default cycle, as the run figures do.
"""

from __future__ import annotations

import html
import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .report_stats import finite

#: matplotlib's "tab10" cycle, the colours of the run figures.
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
          "#17becf")
#: Box plots draw their runs as points up to this many per box.
MAX_POINTS = 300


def _esc(text: str) -> str:
    return html.escape(str(text), quote=True)


def _num(value: float) -> str:
    return f"{value:.2f}".rstrip("0").rstrip(".") if math.isfinite(value) else "0"


def nice_ticks(low: float, high: float, count: int = 5) -> List[float]:
    """About ``count`` round tick values covering ``[low, high]`` (steps 1, 2, 2.5 or 5 x 10^k)."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return [0.0]
    if high <= low:
        return [low]
    raw = (high - low) / max(count, 1)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    first = math.ceil(low / step - 1e-9) * step
    ticks = []
    value = first
    while value <= high + step * 1e-9:
        ticks.append(0.0 if abs(value) < step * 1e-9 else value)
        value += step
    return ticks


def _range(values: Sequence[float], include_zero: bool = False) -> Tuple[float, float]:
    data = [v for v in values if math.isfinite(v)]
    if include_zero:
        data.append(0.0)
    if not data:
        return 0.0, 1.0
    low, high = min(data), max(data)
    if high == low:
        pad = abs(low) * 0.1 or 1.0
        return low - pad, high + pad
    pad = (high - low) * 0.06
    return low - pad, high + pad


def _tick_text(value: float) -> str:
    return f"{value:.4g}"


class Axes:
    """One plot area: data coordinates mapped into a box of the figure (pixels)."""

    def __init__(self, left: float, top: float, width: float, height: float, xlim: Tuple[float, float],
                 ylim: Tuple[float, float]) -> None:
        self.left, self.top, self.width, self.height = left, top, width, height
        self.xlim, self.ylim = xlim, ylim
        self.parts: List[str] = []

    def sx(self, x: float) -> float:
        low, high = self.xlim
        return self.left + (x - low) / (high - low) * self.width

    def sy(self, y: float) -> float:
        low, high = self.ylim
        return self.top + self.height - (y - low) / (high - low) * self.height

    def frame(self, title: str = "", xlabel: str = "", ylabel: str = "",
              categories: Optional[Sequence[str]] = None) -> None:
        """Grid, ticks, tick labels, axis labels and the title; ``categories`` at x = 1, 2, ..."""
        parts = self.parts
        for y in nice_ticks(*self.ylim):
            if self.ylim[0] <= y <= self.ylim[1]:
                py = self.sy(y)
                parts.append(f'<line x1="{_num(self.left)}" y1="{_num(py)}" x2="{_num(self.left + self.width)}" '
                             f'y2="{_num(py)}" stroke="#e3e8ee"/>')
                parts.append(f'<text x="{_num(self.left - 4)}" y="{_num(py + 3)}" text-anchor="end">'
                             f'{_esc(_tick_text(y))}</text>')
        if categories is not None:
            for i, name in enumerate(categories, start=1):
                px = self.sx(i)
                parts.append(f'<text x="{_num(px)}" y="{_num(self.top + self.height + 12)}" '
                             f'text-anchor="middle">{_esc(name)}</text>')
        else:
            for x in nice_ticks(*self.xlim):
                if self.xlim[0] <= x <= self.xlim[1]:
                    px = self.sx(x)
                    parts.append(f'<line x1="{_num(px)}" y1="{_num(self.top)}" x2="{_num(px)}" '
                                 f'y2="{_num(self.top + self.height)}" stroke="#e3e8ee"/>')
                    parts.append(f'<text x="{_num(px)}" y="{_num(self.top + self.height + 12)}" '
                                 f'text-anchor="middle">{_esc(_tick_text(x))}</text>')
        parts.append(f'<rect x="{_num(self.left)}" y="{_num(self.top)}" width="{_num(self.width)}" '
                     f'height="{_num(self.height)}" fill="none" stroke="#5b6675"/>')
        if title:
            parts.append(f'<text x="{_num(self.left + self.width / 2)}" y="{_num(self.top - 6)}" '
                         f'text-anchor="middle" font-weight="600">{_esc(title)}</text>')
        if xlabel:
            parts.append(f'<text x="{_num(self.left + self.width / 2)}" y="{_num(self.top + self.height + 27)}" '
                         f'text-anchor="middle">{_esc(xlabel)}</text>')
        if ylabel:
            x, y = self.left - 42, self.top + self.height / 2
            parts.append(f'<text x="{_num(x)}" y="{_num(y)}" text-anchor="middle" '
                         f'transform="rotate(-90 {_num(x)} {_num(y)})">{_esc(ylabel)}</text>')

    def polyline(self, xs: Sequence[float], ys: Sequence[float], color: str, width: float = 1.5) -> None:
        points = " ".join(f"{_num(self.sx(x))},{_num(self.sy(y))}" for x, y in zip(xs, ys))
        self.parts.append(f'<polyline points="{points}" fill="none" stroke="{color}" stroke-width="{width}"/>')

    def points(self, xs: Sequence[float], ys: Sequence[float], color: str, radius: float = 2.0,
               opacity: float = 1.0) -> None:
        circles = "".join(f'<circle cx="{_num(self.sx(x))}" cy="{_num(self.sy(y))}" r="{radius}"/>'
                          for x, y in zip(xs, ys))
        self.parts.append(f'<g fill="{color}" fill-opacity="{opacity}">{circles}</g>')

    def box(self, position: float, values: Sequence[float], color: str, half_width: float = 0.25) -> None:
        """A box plot: quartiles, median, whiskers to the last value within 1.5 IQR."""
        data = np.sort(np.asarray(values, dtype=float))
        q1, median, q3 = (float(np.quantile(data, q)) for q in (0.25, 0.5, 0.75))
        iqr = q3 - q1
        low = float(data[data >= q1 - 1.5 * iqr].min())
        high = float(data[data <= q3 + 1.5 * iqr].max())
        x0, x1, xc = self.sx(position - half_width), self.sx(position + half_width), self.sx(position)
        parts = self.parts
        parts.append(f'<rect x="{_num(x0)}" y="{_num(self.sy(q3))}" width="{_num(x1 - x0)}" '
                     f'height="{_num(max(self.sy(q1) - self.sy(q3), 0.5))}" fill="{color}" fill-opacity="0.15" '
                     f'stroke="{color}"/>')
        parts.append(f'<line x1="{_num(x0)}" y1="{_num(self.sy(median))}" x2="{_num(x1)}" y2="{_num(self.sy(median))}" '
                     f'stroke="{color}" stroke-width="2"/>')
        for a, b in ((q3, high), (q1, low)):
            parts.append(f'<line x1="{_num(xc)}" y1="{_num(self.sy(a))}" x2="{_num(xc)}" y2="{_num(self.sy(b))}" '
                         f'stroke="{color}"/>')
            parts.append(f'<line x1="{_num(xc - (xc - x0) / 2)}" y1="{_num(self.sy(b))}" x2="{_num(xc + (xc - x0) / 2)}" '
                         f'y2="{_num(self.sy(b))}" stroke="{color}"/>')

    def text(self, x: float, y: float, text: str, color: str = "#1d2430", dx: float = 4, dy: float = -4) -> None:
        self.parts.append(f'<text x="{_num(self.sx(x) + dx)}" y="{_num(self.sy(y) + dy)}" fill="{color}">'
                          f'{_esc(text)}</text>')


def _svg(width: float, height: float, parts: Sequence[str], label: str) -> str:
    return (f'<svg width="{_num(width)}" height="{_num(height)}" '
            f'viewBox="0 0 {_num(width)} {_num(height)}" role="img" aria-label="{_esc(label)}" '
            f'font-family="inherit" font-size="10" fill="#1d2430">' + "".join(parts) + "</svg>")


def _legend(entries: Sequence[Tuple[str, str]], left: float, top: float) -> List[str]:
    parts = []
    for i, (name, color) in enumerate(entries):
        y = top + 14 * i
        parts.append(f'<rect x="{_num(left)}" y="{_num(y - 7)}" width="12" height="8" fill="{color}"/>'
                     f'<text x="{_num(left + 16)}" y="{_num(y)}">{_esc(name)}</text>')
    return parts


def distributions(values: Dict[str, Dict[str, List[float]]], metrics: Sequence[str], units: Dict[str, str],
                  title: str) -> Optional[str]:
    """Box plots of every metric per scenario, the runs as points (``values[metric][scenario]``)."""
    shown = [m for m in metrics if any(values[m].values())]
    if not shown:
        return None
    columns = min(3, len(shown))
    rows = (len(shown) + columns - 1) // columns
    cell_w, cell_h, plot_w, plot_h = 400.0, 220.0, 330.0, 150.0
    parts = [f'<text x="{_num(columns * cell_w / 2)}" y="16" text-anchor="middle" font-size="12" '
             f'font-weight="600">{_esc(title)}</text>']
    jitter = np.random.default_rng(0)
    for index, metric in enumerate(shown):
        scenarios = list(values[metric])
        every = [v for s in scenarios for v in values[metric][s]]
        left = (index % columns) * cell_w + 58
        top = (index // columns) * cell_h + 48
        axes = Axes(left, top, plot_w, plot_h, (0.4, len(scenarios) + 0.6), _range(every))
        unit = units.get(metric, "")
        axes.frame(f"{metric} [{unit}]" if unit else metric, categories=scenarios)
        for position, scenario in enumerate(scenarios, start=1):
            data = values[metric][scenario]
            if not data:
                continue
            color = COLORS[(position - 1) % len(COLORS)]
            axes.box(position, data, color)
            if len(data) <= MAX_POINTS:
                axes.points(position + jitter.uniform(-0.15, 0.15, len(data)), data, color, 1.6, 0.45)
        parts += axes.parts
    return _svg(columns * cell_w, rows * cell_h + 30, parts, title)


Curve = Tuple[str, List[Tuple[float, float, str]]]


def tradeoff(curves: Sequence[Curve], x_label: str, y_label: str, title: str) -> Optional[str]:
    """Detection delay against false alarm rate: one curve per scenario, points labelled by level."""
    if not any(points for _, points in curves):
        return None
    xs = [p[0] for _, points in curves for p in points]
    ys = [p[1] for _, points in curves for p in points]
    axes = Axes(70, 34, 520, 300, _range(xs, include_zero=True), _range(ys, include_zero=True))
    axes.frame(title, x_label, y_label)
    legend = []
    for index, (scenario, points) in enumerate(curves):
        if not points:
            continue
        color = COLORS[index % len(COLORS)]
        x, y, labels = zip(*points)
        axes.polyline(x, y, color)
        axes.points(x, y, color, 3.0)
        for xi, yi, label in points:
            if label:
                axes.text(xi, yi, label, color)
        legend.append((scenario, color))
    return _svg(760, 380, axes.parts + _legend(legend, 606, 44), title)


def ecdf(groups: Dict[str, Tuple[List[float], int]], x_label: str, title: str) -> Optional[str]:
    """Empirical distribution of a time per scenario: the fraction of all ``total`` runs (also
    those without a value) whose value is at most x; a curve below 1 has runs that never reach it."""
    finite_values = {s: sorted(float(v) for v in values if finite(v)) for s, (values, _) in groups.items()}
    every = [v for values in finite_values.values() for v in values]
    if not every:
        return None
    axes = Axes(70, 34, 520, 260, (0.0, _range(every, include_zero=True)[1]), (0.0, 1.02))
    axes.frame(title, x_label, "fraction of runs")
    legend = []
    for index, (scenario, (_, total)) in enumerate(groups.items()):
        data = finite_values[scenario]
        if not data or not total:
            continue
        color = COLORS[index % len(COLORS)]
        xs, ys = [0.0], [0.0]
        for k, value in enumerate(data, start=1):
            xs += [value, value]
            ys += [ys[-1], k / total]
        xs.append(axes.xlim[1])
        ys.append(ys[-1])
        axes.polyline(xs, ys, color)
        legend.append((f"{scenario} ({len(data)} of {total} runs)", color))
    return _svg(820, 340, axes.parts + _legend(legend, 606, 44), title)
