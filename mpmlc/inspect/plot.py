"""Plots of the inspect curves: a compact one for the terminal, and an SVG file.

Both show distance from rest and speed over time, the rests shaded and the suggested
boundaries marked. Plain text and plain SVG: no plotting dependency.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np

from mpmlc.inspect.analysis import Curves

BARS = " ▁▂▃▄▅▆▇█"
WIDTH = 72  # terminal columns of the plot


def _columns(times: np.ndarray, width: int) -> np.ndarray:
    """The plot column of every frame."""
    span = max(float(times[-1] - times[0]), 1e-12)
    cols: np.ndarray = np.minimum(((times - times[0]) / span * width).astype(int), width - 1)
    return cols


def _scale_top(values: np.ndarray) -> float:
    """The top of a plot's scale: the maximum, unless a few outliers (a T-pose frame of
    mocap) would flatten the rest; then the 99th percentile, and the outliers are clipped."""
    if values.size == 0:
        return 0.0
    top, p99 = float(values.max()), float(np.percentile(values, 99))
    return p99 if p99 > 0 and top > 3 * p99 else top


def sparkline(values: np.ndarray, times: np.ndarray, width: int = WIDTH) -> str:
    """One row of block characters: each column shows the largest value in it.

    >>> sparkline(np.array([0.0, 1.0, 2.0, 4.0]), np.array([0.0, 1.0, 2.0, 3.0]), 4)
    ' ▂▄█'
    """
    width = min(width, values.size)
    cols = _columns(times, width)
    peak = np.zeros(width)
    np.maximum.at(peak, cols, values)
    top = _scale_top(values)
    levels = np.zeros(width, dtype=int) if top <= 0 else np.ceil(peak / top * 8).astype(int)
    return "".join(BARS[k] for k in np.clip(levels, 0, 8))


def terminal_plot(curves: Curves, width: int = WIDTH) -> list[str]:
    """Five lines: distance, speed, rests (-), suggested boundaries (^), the time axis."""
    t = curves.times
    width = min(width, t.size)
    cols = _columns(t, width)
    rest = [" "] * width
    for first, last in curves.rests:
        for c in range(int(cols[first]), int(cols[last]) + 1):
            rest[c] = "-"
    marks = [" "] * width
    for s in curves.suggestions:
        marks[int(cols[s.frame])] = "^"
    end = f"{t[-1]:.2f} s"
    distance = sparkline(curves.distance, t, width)
    return [f"distance |{distance}| max {curves.distance.max():.0f} deg",
            f"speed    |{sparkline(curves.speed, t, width)}| max {curves.speed.max():.0f} deg/s",
            f"rest     |{''.join(rest)}|",
            f"bounds   |{''.join(marks)}|",
            f"          {t[0]:.2f} s{end:>{max(width - 6, len(end))}}"]


# --- SVG ---------------------------------------------------------------------------------

_W, _PANEL, _LEFT, _RIGHT, _TOP, _GAP = 900, 160, 70, 20, 50, 50


def _ticks(top: float) -> list[float]:
    """Round tick values from 0 to at least `top`.

    >>> _ticks(95.0)
    [0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
    """
    if top <= 0:
        return [0.0, 1.0]
    raw = top / 5
    step = 10 ** np.floor(np.log10(raw))
    step = next(m * step for m in (1, 2, 5, 10) if m * step >= raw)
    return [float(k * step) for k in range(int(np.ceil(top / step)) + 1)]


def svg_plot(curves: Curves, title: str) -> str:
    """An SVG of both curves: two panels over a shared time axis."""
    t = curves.times
    span = max(float(t[-1] - t[0]), 1e-12)
    plot_w = _W - _LEFT - _RIGHT
    height = _TOP + 2 * _PANEL + _GAP + 40

    def x(v: float | np.ndarray) -> np.ndarray:
        at: np.ndarray = _LEFT + (np.asarray(v) - t[0]) / span * plot_w
        return at

    out = [(f'<svg xmlns="http://www.w3.org/2000/svg" width="{_W}" height="{height}" '
            f'viewBox="0 0 {_W} {height}" font-family="sans-serif" font-size="12">'),
           '<rect width="100%" height="100%" fill="white"/>',
           f'<text x="{_LEFT}" y="18" font-size="14">{escape(title)}</text>']
    panels = (("distance", "distance from rest (deg)", curves.distance, "#1f5fa8"),
              ("speed", "speed (deg/s)", curves.speed, "#c0392b"))
    for k, (name, label, values, colour) in enumerate(panels):
        y0 = _TOP + k * (_PANEL + _GAP)
        ticks = _ticks(_scale_top(values))
        top = ticks[-1]

        def y(v: np.ndarray, y0: int = y0, top: float = top) -> np.ndarray:
            return y0 + _PANEL - np.asarray(v) / top * _PANEL
        for first, last in curves.rests:
            out.append(f'<rect class="rest" x="{x(t[first]):.2f}" y="{y0}" '
                       f'width="{max(x(t[last]) - x(t[first]), 1.0):.2f}" height="{_PANEL}" '
                       'fill="#e8f4e8"/>')
        for tick in ticks:
            ty = float(y(np.array(tick)))
            out.append(f'<line x1="{_LEFT}" x2="{_LEFT + plot_w}" y1="{ty:.2f}" y2="{ty:.2f}" '
                       f'stroke="#ddd"/><text x="{_LEFT - 6}" y="{ty + 4:.2f}" '
                       f'text-anchor="end">{tick:g}</text>')
        out.append(f'<text x="{_LEFT}" y="{y0 - 6}">{label}</text>')
        for s in curves.suggestions:
            out.append(f'<line class="boundary" x1="{x(s.time):.2f}" x2="{x(s.time):.2f}" '
                       f'y1="{y0}" y2="{y0 + _PANEL}" stroke="#555" stroke-dasharray="4 3"/>')
        points = " ".join(f"{a:.2f},{b:.2f}" for a, b in zip(x(t), y(np.minimum(values, top))))
        out.append(f'<polyline class="{name}" data-top="{top:g}" fill="none" '
                   f'stroke="{colour}" stroke-width="1.5" points="{points}"/>')
    axis_y = _TOP + 2 * _PANEL + _GAP + 16
    for tick in _ticks(span):
        if tick <= span + 1e-9:
            out.append(f'<text x="{float(x(t[0] + tick)):.2f}" y="{axis_y}" '
                       f'text-anchor="middle">{tick:g} s</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
