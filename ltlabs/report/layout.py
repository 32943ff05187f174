"""The figures' fixed layout, in inches: figure and canvas, the grid of axes, titles wrapped to
their width, legends beside or under the axes, and PNG writing.

Every figure has a fixed layout computed here (:func:`grid`), so it is drawn once — a layout
engine (``constrained``, ``tight_layout``) draws every figure twice to measure its text. Long
titles are wrapped to the width they get (:func:`wrap`), and the margins grow with the wrapped
lines and the legend rows, so nothing is clipped (the tests check every text's extent against the
canvas).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.legend import Legend

DPI = 100


#: Font sizes (points): figure titles, panel titles, legends and small labels.
TITLE_PT, PANEL_PT, SMALL_PT = 10, 9, 7


#: Average advance of a DejaVu Sans character in em, rounded up (for wrapping titles).
CHAR_EM = 0.62


#: Agents up to which legends sit inside the axes; more go in rows under the figure.
LEGEND_INSIDE = 6


#: Columns of a legend under the figure.
LEGEND_COLUMNS = 8


def new_figure(width: float, height: float) -> Figure:
    """A figure with an Agg canvas and no layout engine (see the module docstring)."""
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG (zlib level 3: measured as fast as level 1 and within 4 % of level 6's
    size on these figures)."""
    path = Path(path)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 3})
    return path


def wrap(text: str, width_in: float, points: float) -> str:
    """``text`` wrapped to lines that fit ``width_in`` inches at font size ``points``."""
    chars = max(16, int(width_in * 72.0 / (CHAR_EM * points)))
    return "\n".join(textwrap.wrap(text, chars, break_on_hyphens=False)) or text


def text_height(text: str, points: float) -> float:
    """Height in inches of ``text`` (its line count) at ``points``, line spacing included."""
    return (text.count("\n") + 1) * points * 1.3 / 72.0


def grid(
    fig: Figure,
    col_widths: Sequence[float],
    row_heights: Sequence[float],
    *,
    left: float = 0.8,
    right: float = 0.25,
    top: float = 0.45,
    bottom: float = 0.5,
    wgap: float = 0.75,
    hgaps: Sequence[float] | None = None,
) -> list[list[Axes]]:
    """Axes on a fixed grid given in inches; sets the figure size and returns rows × columns of
    axes (a list of lists). ``hgaps``: the gap above each row after the first (default 0.55)."""
    hgaps = list(hgaps) if hgaps is not None else [0.55] * (len(row_heights) - 1)
    W = left + sum(col_widths) + wgap * (len(col_widths) - 1) + right
    H = top + sum(row_heights) + sum(hgaps) + bottom
    fig.set_size_inches(W, H)
    axes, y = [], H - top
    for r, h in enumerate(row_heights):
        if r:
            y -= hgaps[r - 1]
        y -= h
        row, x = [], left
        for w in col_widths:
            row.append(fig.add_axes((x / W, y / H, w / W, h / H)))
            x += w + wgap
        axes.append(row)
    return axes


def figure_title(fig: Figure, text: str, top_in: float) -> None:
    """A figure title centred ``top_in`` inches below the top edge (``text`` already wrapped)."""
    H = fig.get_size_inches()[1]
    fig.text(0.5, 1.0 - top_in / H, text, ha="center", va="top", fontsize=TITLE_PT)


def legend_columns(labels: Sequence[object], width_in: float) -> int:
    """Columns of a :func:`legend_below` of ``labels`` that fit ``width_in`` inches (at most
    :data:`LEGEND_COLUMNS`)."""
    em = SMALL_PT / 72.0
    entry = (max(len(str(x)) for x in labels) * CHAR_EM + 1.5 + 1.2 + 0.8) * em
    return int(max(1, min(len(labels), LEGEND_COLUMNS, (width_in - 0.2) // entry)))


def legend_below(
    fig: Figure, handles: Sequence[Artist], labels: Sequence[str], bottom_in: float = 0.05
) -> None:
    """A legend in rows along the bottom of the figure (:func:`legend_columns` per row)."""
    W, H = fig.get_size_inches()
    fig.legend(
        handles,
        labels,
        loc="lower center",
        bbox_to_anchor=(0.5, bottom_in / H),
        ncols=legend_columns(labels, W),
        fontsize=SMALL_PT,
        frameon=False,
        handlelength=1.5,
        columnspacing=1.2,
    )


def legend_rows_height(labels: Sequence[object], width_in: float) -> float:
    """Inches a :func:`legend_below` of ``labels`` takes on a figure ``width_in`` wide."""
    rows = math.ceil(len(labels) / legend_columns(labels, width_in))
    return rows * SMALL_PT * 1.55 / 72.0 + 0.1


def legend_width(labels: Sequence[object], points: float = SMALL_PT, columns: int = 1) -> float:
    """Inches a legend of ``labels`` in ``columns`` columns takes beside an axes (handle,
    padding and the longest label)."""
    if not labels:
        return 0.0
    em = points / 72.0
    entry = (max(len(str(x)) for x in labels) * CHAR_EM + 1.5 + 0.8 + 1.2) * em
    return columns * entry + 0.25


def legend_right(
    ax: Axes,
    handles: Sequence[Artist],
    labels: Sequence[str],
    columns: int = 1,
    title: str | None = None,
) -> Legend:
    """A legend just right of ``ax``, outside its data area (legends never cover curves)."""
    return ax.legend(
        handles,
        labels,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
        fontsize=SMALL_PT,
        title=title,
        title_fontsize=SMALL_PT,
        ncols=columns,
        frameon=False,
        handlelength=1.5,
        columnspacing=1.2,
        alignment="left",
    )


def split_axes(fig: Figure, ax: Axes, n: int, gap_in: float, panel_in: float) -> list[Axes]:
    """Replace ``ax`` by ``n`` axes ``panel_in`` inches wide, ``gap_in`` apart, from its left
    edge (a short last row of panels keeps the others' size and columns)."""
    W = fig.get_size_inches()[0]
    x0, y0, _, h = ax.get_position().bounds
    fig.delaxes(ax)
    return [fig.add_axes((x0 + k * (panel_in + gap_in) / W, y0, panel_in / W, h)) for k in range(n)]
