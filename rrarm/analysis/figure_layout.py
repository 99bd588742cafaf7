"""What every figure of a run shares: a grid of axes on an object-API Figure (no pyplot, no backend:
rrarm.analysis.plots says why), the run's events as dotted lines, axis labels with units, the
time axis named `t (s)`, zoom windows, and a note where a panel's line is constant (so a flat line
reads as a measured constant, not as a panel left empty).

Layout: fixed margins in inches (MARGINS), set once with subplots_adjust.  matplotlib's
constrained layout measured every text of every axes again at each save: 55 % of the time to save
a run's figures (1.7 of 3.1 s of CPU for MRAC's six).  The margins hold the tick labels and labels
drawn here (tests/numeric/test_figure_content.py checks that no text leaves the figure and no
axes' labels run into another's)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from rrarm.analysis.decimate import envelope

T_LABEL = "t (s)"
# inches: left (tick labels and y label), right, bottom (tick labels and x label), top (the
# figure's title), between columns (the next column's y tick labels and label), between rows
# (none of x tick labels when the columns share x, else tick labels and x label), a column title.
MARGINS = {"left": 1.0, "right": 0.2, "bottom": 0.6, "top": 0.5, "wspace": 1.0, "hspace": 0.3,
           "hspace_labelled": 0.65, "title": 0.3}


def place(fig: Figure, rows: int, cols: int, sharex: bool = True, titles: bool = False, **inches) -> None:
    """subplots_adjust of a rows x cols grid from the margins in inches (MARGINS, overridden by
    ``inches``): independent of the figure's size, so a panel's labels always fit the same way."""
    m = {**MARGINS, **inches}
    w, h = fig.get_size_inches()
    top = m["top"] + (m["title"] if titles else 0.0)
    hs = m["hspace"] if sharex else m["hspace_labelled"]
    hs += m["title"] if titles else 0.0
    ax_w = (w - m["left"] - m["right"] - (cols - 1) * m["wspace"]) / cols
    ax_h = (h - m["bottom"] - top - (rows - 1) * hs) / rows
    fig.subplots_adjust(left=m["left"] / w, right=1 - m["right"] / w, bottom=m["bottom"] / h, top=1 - top / h,
                        wspace=m["wspace"] / ax_w, hspace=hs / ax_h)


def grid(rows: int, cols: int, title: str, height: float = 2.2, width: float = 5.0, sharex: bool = True,
         titles: bool = False):
    """(fig, axes raveled row by row) of a rows x cols grid, titled; ``titles``: room for a title
    above each axes (column titles, panel names)."""
    extra = 0.6 + (MARGINS["title"] * rows if titles else 0.0)
    fig = Figure(figsize=(width * cols, height * rows + extra))
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=sharex, squeeze=False)).ravel()
    place(fig, rows, cols, sharex=sharex, titles=titles)
    fig.suptitle(title)
    return fig, axes


def title_of(result, what: str) -> str:
    return f"{what} — {result.name}" if result.name else what


def events(ax, result) -> None:
    """Parameter events (a payload grasped) as vertical dotted lines."""
    for ev in result.events:
        ax.axvline(ev.time, color="0.4", linestyle=":", linewidth=1.0)


def line(ax, t, y, *args, **kwargs):
    """A time series through the min-max envelope (rrarm.analysis.decimate)."""
    return ax.plot(*envelope(t, y), *args, **kwargs)


def finish(axes, result, ylabels, cols: int = 1) -> None:
    """y labels (with their units), grid, events; `t (s)` under the last row."""
    for ax, label in zip(axes, ylabels):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        events(ax, result)
    for ax in axes[-cols:]:
        ax.set_xlabel(T_LABEL)


def note_if_constant(ax, y, what: str) -> None:
    """A constant signal (a damping that never engaged) says so in the panel."""
    y = np.asarray(y, float)
    finite = y[np.isfinite(y)]
    if finite.size and float(finite.max()) == float(finite.min()):
        ax.text(0.5, 0.5, f"{what} = {finite[0]:.3g} throughout", transform=ax.transAxes, ha="center",
                va="bottom", fontsize="small", color="0.3")


def zoom(ax, curves, window: tuple[float, float]) -> None:
    """x limits to the window, y limits to what the curves [(t, y), ...] do inside it (5 % margin)."""
    lo, hi = window
    ax.set_xlim(lo, hi)
    inside = [np.asarray(y, float)[(np.asarray(t) >= lo) & (np.asarray(t) <= hi)] for t, y in curves]
    values = np.concatenate([v[np.isfinite(v)] for v in inside]) if inside else np.array([])
    if values.size:
        a, b = float(values.min()), float(values.max())
        pad = 0.05 * (b - a) if b > a else max(abs(a), 1e-6) * 0.05
        ax.set_ylim(a - pad, b + pad)
