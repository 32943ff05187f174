"""Figures of an execution, in the layout of the paper's Section V figures (PNG, Agg backend).

Every function takes the trace (and the mission where regions are drawn), writes one PNG and
returns its path. Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas,
never through ``pyplot``, so no global state or display is involved.

Speed (the report of the paper spec is written in well under the 1.5 s of issue 7): every figure
has a fixed layout computed here in inches (:func:`grid`), so it is drawn once — a layout engine
(``constrained``, ``tight_layout``) draws every figure twice to measure its text. Long titles are
wrapped to the width they get (:func:`wrap`), and the margins grow with the wrapped lines and the
legend rows, so nothing is clipped (the tests check every text's extent against the canvas).
Series are one line per agent and component with NaN breaks at round boundaries, round starts
one collection, link ellipses one :class:`~matplotlib.collections.EllipseCollection` per panel.

Time series break at round boundaries: the target changes there, so γ_i, φ_i, β_i (the set of
avoided regions) and V jump, and a line joining the rounds would be drawn where no state was.
Round starts are marked with dashed vertical lines.

3-D workspaces are drawn as two projections per round: the top view (xy) and, under it, the side
view (xz) with the same x scale, so heights (arm poses, regions at other heights) are visible.
Both show shadows (:func:`ellipse_shadow`), not slices.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator

from ltlabs.sim.trace import Trace

DPI = 100
#: Font sizes (points): figure titles, panel titles, legends and small labels.
TITLE_PT, PANEL_PT, SMALL_PT = 10, 9, 7
#: Average advance of a DejaVu Sans character in em, rounded up (for wrapping titles).
CHAR_EM = 0.62
#: Agents up to which legends sit inside the axes; more go in rows under the figure.
LEGEND_INSIDE = 6
#: Columns of a legend under the figure.
LEGEND_COLUMNS = 8


def agent_colors(n: int) -> list:
    """One colour per agent: tab10 up to 10 agents, else tab20, tab20b and tab20c (60 distinct
    colours), cycled beyond."""
    from matplotlib import colormaps

    if n <= 10:
        return [colormaps["tab10"](i) for i in range(n)]
    pool = [colormaps[m](k) for m in ("tab20", "tab20b", "tab20c") for k in range(20)]
    return [pool[i % len(pool)] for i in range(n)]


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
    col_widths,
    row_heights,
    *,
    left=0.8,
    right=0.25,
    top=0.45,
    bottom=0.5,
    wgap=0.75,
    hgaps=None,
):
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


def legend_columns(labels, width_in: float) -> int:
    """Columns of a :func:`legend_below` of ``labels`` that fit ``width_in`` inches (at most
    :data:`LEGEND_COLUMNS`)."""
    em = SMALL_PT / 72.0
    entry = (max(len(str(x)) for x in labels) * CHAR_EM + 1.5 + 1.2 + 0.8) * em
    return int(max(1, min(len(labels), LEGEND_COLUMNS, (width_in - 0.2) // entry)))


def legend_below(fig: Figure, handles, labels, bottom_in: float = 0.05) -> None:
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


def legend_rows_height(labels, width_in: float) -> float:
    """Inches a :func:`legend_below` of ``labels`` takes on a figure ``width_in`` wide."""
    rows = math.ceil(len(labels) / legend_columns(labels, width_in))
    return rows * SMALL_PT * 1.55 / 72.0 + 0.1


def ellipse_shadow(center, rotation, semi_axes, plane=(0, 1)):
    """The shadow of ellipsoids {c + R diag(s) u : ‖u‖ ≤ 1} on a coordinate plane, vectorised.

    The shadow (every point of the plane some point of the ellipsoid projects to, not the slice)
    is {c_P + A^{1/2} v : ‖v‖ ≤ 1} with A the ``plane`` block of R diag(s²) Rᵀ, i.e. of the dual
    quadric (design notes, "Geometry"). In 2D with plane (0, 1) it is the ellipse itself.

    ``center (..., d)``, ``rotation (..., d, d)``, ``semi_axes (..., d)``; returns the centres
    (..., 2), full widths and heights along the principal axes (...,) and the angle of the first
    axis in degrees (...,), as :class:`matplotlib.patches.Ellipse` and ``EllipseCollection`` take
    them.
    """
    center = np.asarray(center, dtype=float)
    R = np.asarray(rotation, dtype=float)
    s = np.asarray(semi_axes, dtype=float)
    i, j = plane
    P = R[..., [i, j], :] * s[..., None, :]  # rows i, j of R diag(s)
    A = P @ np.swapaxes(P, -1, -2)  # (..., 2, 2)
    a, b, c = A[..., 0, 0], A[..., 0, 1], A[..., 1, 1]
    # Eigen-decomposition of a symmetric 2×2 in closed form.
    mean, diff = 0.5 * (a + c), 0.5 * (a - c)
    rad = np.hypot(diff, b)
    big, small = mean + rad, np.clip(mean - rad, 0.0, None)
    angle = np.degrees(0.5 * np.arctan2(2.0 * b, a - c))
    return center[..., [i, j]], 2.0 * np.sqrt(big), 2.0 * np.sqrt(small), angle


def ellipse_xy(center, rotation, semi_axes) -> tuple[np.ndarray, float, float, float]:
    """The xy shadow of one ellipsoid (or the ellipse itself in 2D); see :func:`ellipse_shadow`.

    >>> c, w, h, ang = ellipse_xy([1.0, 2.0], np.eye(2), [3.0, 1.0])
    >>> c.tolist(), round(w, 9), round(h, 9), round(ang % 180.0, 9)
    ([1.0, 2.0], 6.0, 2.0, 0.0)
    """
    c, w, h, ang = ellipse_shadow(center, rotation, semi_axes)
    return c.copy(), float(w), float(h), float(ang)


def round_segments(trace: Trace) -> list[tuple[int, np.ndarray]]:
    """Contiguous runs of samples of one round: [(position in ``trace.rounds``, sample
    indices), ...]. ``trace.round`` indexes ``trace.rounds``; ``RoundRecord.index`` is the
    round's number in the plan (idle rounds are skipped by the simulator, so they differ)."""
    r = np.asarray(trace.round)
    if r.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(r) != 0) + 1
    return [(int(r[idx[0]]), idx) for idx in np.split(np.arange(r.size), cuts)]


#: Events drawn on the time plots, with their colours; the others (``"lyapunov unchecked"``,
#: ``"stay unguaranteed"``) are about a whole run or round and are listed in the table only.
EVENT_COLORS = {
    "stall": "crimson",
    "retry": "darkorange",
    "replan": "purple",
    "recovered": "seagreen",
    "interrupt": "black",
}
#: Events closer than this fraction of the plotted time span share one label.
EVENT_LABEL_GAP = 0.02
#: Events after which the goals change within a round (the series jump there).
GOAL_CHANGES = ("retry", "replan")


def timed_events(trace: Trace) -> list:
    """The trace's events drawn on the time plots (kinds of :data:`EVENT_COLORS`), by time."""
    events = [e for e in getattr(trace, "events", []) if e.kind in EVENT_COLORS]
    return sorted(events, key=lambda e: e.time)


def _round_cuts(trace: Trace) -> np.ndarray:
    """Sample indices where a series must break: round starts, and the restart after a retry
    or replan (new goals within the round; the simulator records the event's time twice,
    before and after the change, else the first sample after it)."""
    t = np.asarray(trace.t, dtype=float)
    cuts = set((np.flatnonzero(np.diff(np.asarray(trace.round)) != 0) + 1).tolist())
    for e in getattr(trace, "events", []):
        if e.kind not in GOAL_CHANGES or t.size < 2:
            continue
        k = int(np.searchsorted(t, e.time + 1e-9 * max(1.0, abs(e.time)), side="right"))
        if 1 < k <= t.size and t[k - 1] == t[k - 2]:
            k -= 1  # the second of two samples at the event's time holds the new goals
        if 0 < k < t.size:
            cuts.add(k)
    return np.array(sorted(cuts), dtype=int)


def _broken(values, cuts) -> np.ndarray:
    """``values`` (T, ...) with a NaN row before each round start: one line, gaps between
    rounds."""
    return np.insert(np.asarray(values, dtype=float), cuts, np.nan, axis=0)


def mark_rounds(ax, trace: Trace, labels: bool = True) -> None:
    """Dashed vertical lines at round starts (one collection), labelled with the round index
    (at most 12 labels; with more rounds every k-th; none with ``labels=False``)."""
    if not trace.rounds:
        return
    starts = [rec.t_start for rec in trace.rounds]
    ax.vlines(
        starts, 0, 1, transform=ax.get_xaxis_transform(), colors="0.5", lw=0.8, ls="--", zorder=0
    )
    step = max(1, math.ceil(len(starts) / 12))
    for rec in trace.rounds[::step] if labels else ():
        ax.text(
            rec.t_start,
            0.99,
            f" r{rec.index}",
            transform=ax.get_xaxis_transform(),
            va="top",
            ha="left",
            fontsize=SMALL_PT,
            color="0.4",
        )


def event_groups(trace: Trace) -> list[tuple[float, list]]:
    """:func:`timed_events` in groups that share one label: each group starts at its first
    event's time and holds the events less than :data:`EVENT_LABEL_GAP` of the time span after
    it (a stall and its retry happen at the same instant)."""
    events = timed_events(trace)
    if not events:
        return []
    t = np.asarray(trace.t, dtype=float)
    span = float(t[-1] - t[0]) if t.size > 1 else 1.0
    groups: list[tuple[float, list]] = []
    for e in events:
        if groups and e.time - groups[-1][0] < EVENT_LABEL_GAP * max(span, 1e-9):
            groups[-1][1].append(e)
        else:
            groups.append((float(e.time), [e]))
    return groups


def event_label(events) -> str:
    """``stall + retry`` for a group of events (each kind once, in order)."""
    return " + ".join(dict.fromkeys(e.kind for e in events))


def mark_events(ax, trace: Trace, labels: bool = True) -> None:
    """Stalls, retries, replans, recoveries and interrupts (:class:`~ltlabs.sim.trace.Event`)
    as dotted vertical lines in their colours (one collection), each group labelled along its
    line at the bottom of the axes (``labels=False``: lines only)."""
    events = timed_events(trace)
    if not events:
        return
    ax.vlines(
        [e.time for e in events],
        0,
        1,
        transform=ax.get_xaxis_transform(),
        colors=[EVENT_COLORS[e.kind] for e in events],
        lw=1.1,
        ls=":",
        zorder=1,
        gid="events",
    )
    for time, group in event_groups(trace) if labels else ():
        ax.text(
            time,
            0.02,
            f" {event_label(group)}",
            transform=ax.get_xaxis_transform(),
            rotation=90,
            va="bottom",
            ha="right",
            fontsize=SMALL_PT,
            color=EVENT_COLORS[group[0].kind],
            bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 0.6},
            gid="event label",
        )


def _auto_log(ax, values: np.ndarray) -> None:
    """Log y-axis when the data are all positive and span more than three decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and np.all(v > 0) and v.max() / v.min() > 1e3:
        ax.set_yscale("log")


def base_link_indices(trace: Trace) -> list[int]:
    """Index of each agent's base link (link 0 of each agent, the base ellipsoid)."""
    link_agent = np.asarray(trace.link_agent)
    return [int(np.flatnonzero(link_agent == i)[0]) for i in range(len(trace.agents))]


def region_label(region) -> str:
    labels = ",".join(sorted(region.labels))
    return region.name if not labels or labels == region.name else f"{region.name}\n{{{labels}}}"


def draw_workspace(ax, mission, plane=(0, 1), labels=True) -> None:
    """Workspace boundary (the shadow of the ball of radius r0: a circle) and the regions of
    interest on ``plane`` (their shadows are circles too), labelled in the top view."""
    r0 = mission.workspace.radius
    i, j = plane
    ax.add_patch(Circle((0.0, 0.0), r0, fill=False, ec="black", lw=1.2))
    discs = [Circle((r.center[i], r.center[j]), r.radius) for r in mission.regions]
    ax.add_collection(PatchCollection(discs, fc="0.92", ec="0.55", lw=0.8, zorder=0))
    if labels:
        for region in mission.regions:
            c = region.center
            # Near the top of the disc, where agents (which end near the centre) rarely are.
            ax.text(
                c[i],
                c[j] + 0.72 * region.radius,
                region_label(region),
                ha="center",
                va="center",
                fontsize=8,
                color="0.35",
                zorder=1,
            )
    ax.set_xlim(-1.05 * r0, 1.05 * r0)
    ax.set_ylim(-1.05 * r0, 1.05 * r0)
    ax.set_aspect("equal", adjustable="box")
    names = "xyz"
    ax.set_xlabel(f"{names[i]} [m]")
    ax.set_ylabel(f"{names[j]} [m]")


def ellipse_collection(ax, trace: Trace, k: int, colors, plane=(0, 1), **kw) -> EllipseCollection:
    """All link ellipses (shadows on ``plane``) at sample ``k`` as one collection, coloured by
    agent."""
    c, w, h, ang = ellipse_shadow(
        trace.link_center[k], trace.link_rotation[k], trace.link_semi_axes, plane
    )
    col = [colors[int(a)] for a in trace.link_agent]
    coll = EllipseCollection(w, h, ang, units="xy", offsets=c, offset_transform=ax.transData, **kw)
    if kw.get("facecolors") is None and "fc" not in kw:
        coll.set_facecolor(col)
    coll.set_edgecolor(col)
    ax.add_collection(coll)
    return coll


def side_view_limits(mission, trace: Trace, x_half: float) -> tuple[float, float, float]:
    """z limits of the side view (xz) and the height/width ratio of its axes: every region's
    ball and every link ellipsoid's height range fit, with equal scales on x and z."""
    zs = [(r.center[2] - r.radius, r.center[2] + r.radius) for r in mission.regions]
    if trace.t.size:
        # z half-extent of each ellipsoid: sqrt of the zz entry of R diag(s²) Rᵀ.
        R, s = trace.link_rotation, trace.link_semi_axes
        ext = np.sqrt(np.einsum("tlk,lk->tl", R[:, :, 2, :] ** 2, s**2))
        z = trace.link_center[:, :, 2]
        zs.append((float(np.min(z - ext)), float(np.max(z + ext))))
    lo = min(a for a, _ in zs)
    hi = max(b for _, b in zs)
    pad = 0.08 * (hi - lo) + 0.1
    lo, hi = lo - pad, hi + pad
    ratio = float(np.clip((hi - lo) / (2.0 * x_half), 0.25, 1.0))
    mid = 0.5 * (lo + hi)
    half = ratio * x_half
    return mid - half, mid + half, ratio


#: 3-D runs: teams up to this size get arm views (one panel per agent and round, and in the
#: GIF); a larger team only the top and side views (its panels would be too small to read).
ARM_VIEWS_MAX = 6
#: Arm-view panels per row, and the gap between two of them (inches: their y tick labels).
ARM_VIEWS_PER_ROW = 3
ARM_GAP = 0.45


def arm_view(trace: Trace, agent: int, samples=None):
    """Agent ``agent``'s links seen from the side, in the vertical plane of its reach: the
    horizontal axis points from the base's centre to the link centre farthest from it (0 at the
    base), the vertical axis is the height z. This is the view of an arm pose that a top view
    and a world-fixed side view (xz) cannot give: on the whole workspace an arm is a few pixels,
    and an arm pointing along y has no extent in xz. Shadows, as the other views.

    Returns, for ``samples`` (default all) and the agent's links, the shadows' centres
    (K, L, 2), full widths, heights and angles (K, L) and half-extents along the two axes
    (K, L, 2).
    """
    links = np.flatnonzero(np.asarray(trace.link_agent) == agent)
    k = np.arange(trace.t.size) if samples is None else np.asarray(samples)
    C = trace.link_center[k][:, links]  # (K, L, 3)
    R = trace.link_rotation[k][:, links]  # (K, L, 3, 3)
    s = trace.link_semi_axes[links]
    rel = C - C[:, :1]
    horiz = rel[..., :2]
    far = np.argmax(np.linalg.norm(horiz, axis=-1), axis=1)
    u = horiz[np.arange(k.size), far]
    # a folded arm (nothing away from the base): the base's own x axis, else world x
    u = np.where(np.linalg.norm(u, axis=1, keepdims=True) > 1e-9, u, R[:, 0, :2, 0])
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    u = np.where(norm > 1e-9, u / np.maximum(norm, 1e-300), [1.0, 0.0])
    Q = np.zeros((k.size, 3, 3))
    Q[:, 0, 0], Q[:, 0, 1] = u[:, 0], u[:, 1]
    Q[:, 1, 0], Q[:, 1, 1] = -u[:, 1], u[:, 0]
    Q[:, 2, 2] = 1.0
    local = np.einsum("kij,klj->kli", Q, rel)
    local[..., 2] = C[..., 2]  # absolute height: the floor stays at z = 0
    Rl = np.einsum("kij,kljm->klim", Q, R)
    c, w, h, ang = ellipse_shadow(local, Rl, s[None], plane=(0, 2))
    P = Rl[..., [0, 2], :] * s[None, :, None, :]
    return c, w, h, ang, np.sqrt(np.sum(P**2, axis=-1))


def arm_view_limits(views) -> tuple[tuple[float, float], tuple[float, float]]:
    """Reach and z limits that hold every link of every agent in ``views`` (:func:`arm_view`
    of each agent over the whole run), padded: one scale for all agents, rounds and frames, so
    arm poses compare at a glance."""
    lo = np.min([(c - ext).min(axis=(0, 1)) for c, _, _, _, ext in views], axis=0)
    hi = np.max([(c + ext).max(axis=(0, 1)) for c, _, _, _, ext in views], axis=0)
    pad = 0.08 * (hi - lo) + 0.05
    return (float(lo[0] - pad[0]), float(hi[0] + pad[0])), (
        float(lo[1] - pad[1]),
        float(hi[1] + pad[1]),
    )


def arm_axes_style(ax, agent_name: str, limits, first: bool) -> None:
    """Equal scales on a square panel (the shorter range grows about its middle), the floor,
    the agent as title; axis labels and the z tick labels on the ``first`` panel of a row only
    (the panels share the limits)."""
    (x0, x1), (z0, z1) = limits
    half = 0.5 * max(x1 - x0, z1 - z0)
    xm, zm = 0.5 * (x0 + x1), 0.5 * (z0 + z1)
    ax.set_xlim(xm - half, xm + half)
    ax.set_ylim(zm - half, zm + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_gid("arm view")
    if z0 < 0.0 < z1:
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
    ax.set_title(agent_name, fontsize=PANEL_PT)
    ax.tick_params(labelsize=SMALL_PT, labelleft=first)
    if first:
        ax.set_xlabel("reach [m]", fontsize=SMALL_PT)
        ax.set_ylabel("z [m]", fontsize=SMALL_PT)
    ax.xaxis.set_major_locator(MaxNLocator(3))
    ax.yaxis.set_major_locator(MaxNLocator(4))


def split_axes(fig: Figure, ax, n: int, gap_in: float, panel_in: float) -> list:
    """Replace ``ax`` by ``n`` axes ``panel_in`` inches wide, ``gap_in`` apart, from its left
    edge (a short last row of panels keeps the others' size and columns)."""
    W = fig.get_size_inches()[0]
    x0, y0, _, h = ax.get_position().bounds
    fig.delaxes(ax)
    return [fig.add_axes((x0 + k * (panel_in + gap_in) / W, y0, panel_in / W, h)) for k in range(n)]


def arm_panel_size(n_agents: int, width_in: float) -> tuple[int, float]:
    """Panels per row and the width (= height) of each, for arm views in ``width_in``."""
    k = max(1, min(n_agents, ARM_VIEWS_PER_ROW))
    return k, min((width_in - ARM_GAP * (k - 1)) / k, 1.8)


def draw_arm_view(ax, trace: Trace, agent: int, color, view, start: int, end: int) -> None:
    """The agent's links at two samples of :func:`arm_view` output ``view``: ``start`` dashed,
    ``end`` filled."""
    c, w, h, ang, _ = view
    for f, kw in (
        (start, {"facecolors": "none", "ls": "--", "lw": 1.0, "zorder": 3}),
        (end, {"alpha": 0.75, "lw": 0.5, "zorder": 4}),
    ):
        coll = EllipseCollection(
            w[f], h[f], ang[f], units="xy", offsets=c[f], offset_transform=ax.transData, **kw
        )
        if "facecolors" not in kw:
            coll.set_facecolor(color)
        coll.set_edgecolor(color)
        ax.add_collection(coll)


def workspace_figure(mission, trace: Trace) -> Figure:
    """The paper's Fig. "navigation": one panel per round with the workspace, the labelled
    regions, each agent's base path and its link ellipsoids at the start (dashed) and end
    (filled) of the round. In 3D each round also gets the side view (xz) under its top view."""
    segs = round_segments(trace)
    n = max(len(segs), 1)
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    three_d = mission.workspace.dim == 3
    side = 3.6 if ncols > 1 else 4.4
    x_half = 1.05 * mission.workspace.radius
    N = len(trace.agents)
    inside = N <= LEGEND_INSIDE
    what = "base paths; links at the round's start (dashed) and end (filled)"
    if three_d:
        what += (
            "; top view xy, side view xz, each agent in the vertical plane of its reach (shadows)"
            if N <= ARM_VIEWS_MAX
            else f"; top view xy over side view xz (shadows; arm views: ≤ {ARM_VIEWS_MAX} agents)"
        )
    width_in = 0.8 + ncols * side + 0.75 * (ncols - 1) + 0.25  # grid()'s default margins
    from ltlabs.report.text import title_text  # the name as plain, short text (mathtext: $)

    title = wrap(f"{title_text(mission.name)}: {what}", width_in - 0.3, TITLE_PT)
    # the per-round legend of moves sits between the panel title and the top view, outside the
    # axes (inside, it covered the workspace); sized for the longest move label
    moves_w = [f"{a}: {'x' * 12}→{'x' * 12}" for a in trace.agents]
    leg_h = legend_rows_height(moves_w, side) if inside else 0.0
    top = 0.15 + text_height(title, TITLE_PT) + 0.1 + text_height("x", PANEL_PT) + leg_h
    bottom = 0.5 + (0.0 if inside else legend_rows_height(trace.agents, width_in))
    arms = three_d and 0 < N <= ARM_VIEWS_MAX
    per_row, arm_w = arm_panel_size(N, side)
    arm_rows = -(-N // per_row) if arms else 0
    head_gap = 0.55 + text_height("x", PANEL_PT)  # tick and axis labels, then a panel title
    if three_d:
        z_lo, z_hi, ratio = side_view_limits(mission, trace, x_half)
        # Per round: top view, side view under it (x labels only between them), arm views.
        heights = [side, side * ratio, *[arm_w] * arm_rows] * nrows
        gaps = [0.5, *[head_gap] * arm_rows, head_gap + leg_h] * nrows
        gaps = gaps[: len(heights) - 1]
    else:
        heights, gaps = [side] * nrows, [head_gap + leg_h] * (nrows - 1)
    fig = new_figure(1.0, 1.0)
    axes = grid(fig, [side] * ncols, heights, top=top, bottom=bottom, hgaps=gaps)
    colors = agent_colors(N)
    bases = base_link_indices(trace)
    records = dict(enumerate(trace.rounds))  # trace.round indexes trace.rounds
    planes = [(0, 1), (0, 2)] if three_d else [(0, 1)]
    per = len(planes) + arm_rows
    if arms:
        views = [arm_view(trace, i) for i in range(N)]
        view_limits = arm_view_limits(views)
    handles = [Line2D([], [], color=colors[i], lw=1.2) for i in range(N)]
    for s, (ri, idx) in enumerate(segs):
        r, c = divmod(s, ncols)
        rec = records.get(ri)
        for p, plane in enumerate(planes):
            ax = axes[per * r + p][c]
            draw_workspace(ax, mission, plane, labels=p == 0)
            if p == 1:
                ax.set_ylim(z_lo, z_hi)
            ellipse_collection(
                ax, trace, idx[0], colors, plane, facecolors="none", lw=1.0, ls="--", zorder=3
            )
            ellipse_collection(ax, trace, idx[-1], colors, plane, alpha=0.75, lw=0.5, zorder=4)
            paths = trace.link_center[idx][:, bases][:, :, list(plane)]  # (samples, N, 2)
            ax.add_collection(
                LineCollection(list(np.swapaxes(paths, 0, 1)), colors=colors, lw=1.2, zorder=2)
            )
            if p == 0:
                label = f"round {rec.index} ({rec.phase})" if rec is not None else f"round {ri}"
                head = f"{label}, t = {trace.t[idx[0]]:.1f}–{trace.t[idx[-1]]:.1f} s"
                if rec is not None and rec.status != "ok":
                    head += f" [{rec.status}]"
                inputs_of = getattr(trace, "inputs_of", None)  # reactive runs (issue 18)
                if inputs_of is not None and rec is not None:
                    head += f"; inputs: {', '.join(sorted(inputs_of(rec.index))) or 'none'}"
                ax.set_title(head, fontsize=PANEL_PT, pad=4 + 72 * leg_h)
                if inside:
                    moves = [
                        f"{name}: {rec.sources.get(name, '?')}→{rec.targets.get(name, '?')}"
                        if rec is not None
                        else name
                        for name in trace.agents
                    ]
                    ax.legend(
                        handles,
                        moves,
                        fontsize=SMALL_PT,
                        loc="lower center",
                        bbox_to_anchor=(0.5, 1.0),
                        ncols=legend_columns(moves_w, side),
                        frameon=False,
                        handlelength=1.5,
                        columnspacing=1.2,
                        borderaxespad=0.2,
                    )
        for a in range(arm_rows):
            row = list(range(a * per_row, min(N, (a + 1) * per_row)))
            panels = split_axes(fig, axes[per * r + len(planes) + a][c], len(row), ARM_GAP, arm_w)
            panels += [None] * (per_row - len(row))
            for i, ax in zip(row, panels, strict=False):
                arm_axes_style(ax, trace.agents[i], view_limits, first=i == row[0])
                draw_arm_view(ax, trace, i, colors[i], views[i], int(idx[0]), int(idx[-1]))
    for s in range(len(segs), nrows * ncols):
        r, c = divmod(s, ncols)
        for p in range(per):
            axes[per * r + p][c].set_axis_off()
    figure_title(fig, title, 0.15)
    if not inside:
        legend_below(fig, handles, list(trace.agents))
    return fig


def legend_width(labels, points: float = SMALL_PT, columns: int = 1) -> float:
    """Inches a legend of ``labels`` in ``columns`` columns takes beside an axes (handle,
    padding and the longest label)."""
    if not labels:
        return 0.0
    em = points / 72.0
    entry = (max(len(str(x)) for x in labels) * CHAR_EM + 1.5 + 0.8 + 1.2) * em
    return columns * entry + 0.25


def legend_right(ax, handles, labels, columns: int = 1, title: str | None = None):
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


def _time_axes(title: str, labels=(), height: float = 2.8, width: float = 6.2):
    """One time-series axes with its title wrapped to fit; the legend goes right of the axes,
    or under the figure when it has more than :data:`LEGEND_INSIDE` entries."""
    below = len(labels) > LEGEND_INSIDE
    right = 0.25 + (0.0 if below else legend_width(labels))
    text = wrap(title, width + right - 0.25, TITLE_PT)
    fig = new_figure(1.0, 1.0)
    bottom = 0.5 + (legend_rows_height(labels, 0.8 + width + right) if below else 0.0)
    ((ax,),) = grid(
        fig,
        [width],
        [height],
        top=0.12 + text_height(text, TITLE_PT),
        bottom=bottom,
        right=right,
    )
    figure_title(fig, text, 0.08)
    return fig, ax


def _agent_series(fig, ax, trace: Trace, Y: np.ndarray, labels) -> None:
    """One line per agent (columns of ``Y``), broken at round boundaries, with the legend."""
    cuts = _round_cuts(trace)
    t = _broken(trace.t, cuts)
    Yb = _broken(Y, cuts)
    colors = agent_colors(Y.shape[1])
    lines = [ax.plot(t, Yb[:, i], color=colors[i], lw=1.2)[0] for i in range(Y.shape[1])]
    if len(labels) > LEGEND_INSIDE:
        legend_below(fig, lines, labels)
    else:
        legend_right(ax, lines, labels)


def beta_figure(trace: Trace) -> Figure:
    """β_i(t) for every agent (paper eq. betas; the paper's Fig. "gamma beta")."""
    labels = [f"β_{name}" for name in trace.agents]
    fig, ax = _time_axes(
        "β_i(t): collision/connectivity/singularity function (> 0 is safe)", labels
    )
    _agent_series(fig, ax, trace, trace.beta, labels)
    _auto_log(ax, trace.beta)
    if ax.get_yscale() == "linear":
        ax.axhline(0.0, color="black", lw=0.6)
    mark_rounds(ax, trace)
    mark_events(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("β_i")
    return fig


def torque_limits(mission, name: str, n: int) -> np.ndarray | None:
    """The (n,) |τ| bounds of agent ``name`` from its ``robot.torque_limit``, or None."""
    if mission is None:
        return None
    try:
        lim = mission.agent(name).robot.torque_limit
    except KeyError:
        return None
    if lim is None:
        return None
    if isinstance(lim, str):  # "urdf": the model's effort limits (inf on the base)
        from ltlabs.robots import build_robot

        lim = build_robot(mission.agent(name).robot, mission.workspace.dim).torque_limit
    out = np.broadcast_to(np.asarray(lim, dtype=float), (n,))
    return out if out.shape == (n,) else None


#: Colours of τ components beyond tab10's ten (drawn dashed, so no two components look alike).
EXTRA_COLORS = (
    "#000000",
    "#8b0000",
    "#000080",
    "#008080",
    "#b8860b",
    "#6b8e23",
    "#c71585",
    "#4b0082",
    "#a0522d",
    "#708090",
)


def component_style(c: int) -> tuple[str, str]:
    """(colour, line style) of component ``c``: tab10 solid for the first ten, then ten other
    colours dashed, then dotted (TIAGo has 11 coordinates: τ[0] and τ[10] must differ)."""
    if c < 10:
        return f"C{c}", "-"
    return EXTRA_COLORS[(c - 10) % 10], "--" if c < 20 else ":"


def coordinate_names(mission, agent: str, n: int) -> list[str]:
    """Names of agent ``agent``'s n coordinates q_i: base x, base y, then the robot model's joint
    names (θ for the paper's agent, q = (x, y, θ)); ``q[k]`` where no model can be built."""
    names: list[str] = []
    if mission is not None:
        try:
            from ltlabs.robots.team import robot_of

            robot = robot_of(mission.agent(agent).robot, mission.workspace.dim)
            for j in range(1, robot.model.njoints):
                jn, k = str(robot.model.names[j]), int(robot.model.joints[j].nq)
                names += [jn] if k == 1 else [f"{jn}[{i}]" for i in range(k)]
            names = [{"base_x": "base x", "base_y": "base y"}.get(x, x) for x in names]
            if robot.kind == "paper" and len(names) == 3:
                names[2] = "θ"
        except Exception:  # a robot that cannot be built here (e.g. a missing URDF package)
            names = []
    if len(names) != n:
        names = ["base x", "base y", *[f"q[{i}]" for i in range(2, n)]][:n]
    return names


#: A τ panel's y-axis is clipped to the central samples when all of them span more than this
#: many times the 0.5–99.5 % quantile range (one spike at a retry set the axis to ±2000).
CLIP_RATIO = 5.0


def robust_limits(values: np.ndarray) -> tuple[float, float] | None:
    """y-limits showing the 0.5–99.5 % quantile range of ``values`` widened by half of it on each
    side (so the tails of the curve stay in; only outliers go beyond), or None
    when every value fits within :data:`CLIP_RATIO` times that range (no clipping needed)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 20:
        return None
    lo, hi = np.quantile(v, [0.005, 0.995])
    span = hi - lo
    if span <= 0 or v.max() - v.min() <= CLIP_RATIO * span:
        return None
    return float(lo - 0.5 * span), float(hi + 0.5 * span)


def _mark_clipped(ax, t, Y, lim, styles) -> str | None:
    """Triangles on the axis edge at the samples beyond ``lim``; the legend title names the
    extreme values (so nothing is hidden, only drawn at the edge)."""
    lo, hi = lim
    notes = []
    for c in range(Y.shape[1]):
        col = Y[:, c]
        for side, mask, y in (("▲", col > hi, hi), ("▼", col < lo, lo)):
            if np.any(mask):
                ax.plot(
                    t[mask],
                    np.full(int(mask.sum()), y),
                    ls="none",
                    marker="^" if side == "▲" else "v",
                    ms=4,
                    color=styles[c][0],
                    clip_on=False,
                    zorder=5,
                    gid="clipped",
                )
    above, below = Y > hi, Y < lo
    if np.any(above):
        notes.append(f"▲ {int(above.sum())} beyond, max {np.nanmax(Y):.4g}")
    if np.any(below):
        notes.append(f"▼ {int(below.sum())} beyond, min {np.nanmin(Y):.4g}")
    return "axis clipped:\n" + "\n".join(notes) if notes else None


def tau_figure(trace: Trace, mission=None) -> Figure:
    """τ_i(t), one panel per agent, one line per coordinate of q_i named after it (base x,
    base y, the robot's joint names; eq. control law, the paper's Fig. "inputs"), the legend
    right of the panel. A panel whose samples span more than :data:`CLIP_RATIO` times their
    0.5–99.5 % range is clipped to it, the samples beyond marked on the edge and named in the
    legend title. With ``mission`` given, each agent's ``robot.torque_limit`` is drawn as dashed
    ±limit lines (one per component when they differ), or named in the panel when it is more
    than 3× above the peak (a line there would flatten the plot)."""
    names = trace.agents
    N = len(names)
    ncols = 1 if N <= 4 else min(3, math.ceil(N / 8))
    nrows = math.ceil(N / ncols)
    width = 6.2 if ncols == 1 else 3.6
    height = 1.9 if N <= 4 else 1.45
    limits = {name: torque_limits(mission, name, trace.tau[name].shape[1]) for name in names}
    comp = {name: coordinate_names(mission, name, trace.tau[name].shape[1]) for name in names}
    rows_fit = max(1, int((height * 72.0 - 6) // (SMALL_PT * 1.45)))
    legend_cols = {name: max(1, math.ceil(len(comp[name]) / rows_fit)) for name in names}
    clip_lines = ["axis clipped:", "▲ 9999 beyond, max -1.234e+05"]
    leg_w = (
        max(legend_width([*comp[name], *clip_lines], columns=legend_cols[name]) for name in names)
        if N
        else 0.0
    )
    title = wrap(
        "control inputs τ_i(t), one line per coordinate of q_i"
        + (
            "; commanded τ, dashed: the robot's torque limit ±τ_max, which the plant clips to"
            if any(v is not None for v in limits.values())
            else ""
        ),
        ncols * (width + leg_w + 0.75),
        TITLE_PT,
    )
    fig = new_figure(1.0, 1.0)
    axes = grid(
        fig,
        [width] * ncols,
        [height] * nrows,
        top=0.12 + text_height(title, TITLE_PT),
        hgaps=[0.3] * (nrows - 1),
        left=0.85,
        wgap=0.75 + leg_w,
        right=0.1 + leg_w,
    )
    figure_title(fig, title, 0.08)
    cuts = _round_cuts(trace)
    t = _broken(trace.t, cuts)
    flat = [ax for row in axes for ax in row]
    t_lo = float(trace.t[0]) if trace.t.size else 0.0
    t_hi = float(trace.t[-1]) if trace.t.size else 1.0
    for k, (ax, name) in enumerate(zip(flat, names, strict=False)):
        tau = trace.tau[name]
        Tb = _broken(tau, cuts)
        styles = [component_style(c) for c in range(tau.shape[1])]
        lines = [
            ax.plot(t, Tb[:, c], color=styles[c][0], ls=styles[c][1], lw=1.0)[0]
            for c in range(tau.shape[1])
        ]
        lim = limits[name]
        clip = robust_limits(tau)
        if lim is not None and np.isfinite(lim).any():  # unlimited components get no line
            peak = float(np.max(np.abs(tau))) if tau.size else 0.0
            top = float(np.max(lim[np.isfinite(lim)]))
            if top > 3.0 * max(peak, 1e-300):
                ax.text(
                    0.01,
                    0.04,
                    f"limit ±{top:g} (off scale)",
                    transform=ax.transAxes,
                    fontsize=SMALL_PT,
                    color="0.3",
                )
            elif np.all(lim == lim[0]):
                ax.hlines([lim[0], -lim[0]], t_lo, t_hi, colors="crimson", lw=0.9, ls="--")
            else:
                for c, v in enumerate(lim):
                    if np.isfinite(v):
                        ax.hlines([v, -v], t_lo, t_hi, colors=styles[c][0], lw=0.8, ls="--")
        note = None
        if clip is not None:
            ax.set_ylim(*clip)
            note = _mark_clipped(ax, np.asarray(trace.t, dtype=float), tau, clip, styles)
        _mark_integration_peak(ax, trace, name, tau)
        # Many panels: round labels on the top row only, four y ticks (text is the cost).
        mark_rounds(ax, trace, labels=k < ncols)
        mark_events(ax, trace, labels=k < ncols)
        ax.set_ylabel(f"τ_{name}", fontsize=8)
        ax.tick_params(labelsize=8)
        if N > 4:
            ax.yaxis.set_major_locator(MaxNLocator(4))
        ax.set_xlim(t_lo, t_hi)
        # every panel its legend (robots differ between agents), unless it repeats the one of
        # the panel above (same robot) in a large team
        above = comp.get(names[k - ncols]) if k >= ncols else None
        if N <= 4 or above != comp[name] or note is not None:
            legend_right(ax, lines, comp[name], columns=legend_cols[name], title=note)
        if k < N - ncols:
            ax.tick_params(labelbottom=False)
        else:
            ax.set_xlabel("t [s]")
    for ax in flat[N:]:
        ax.set_axis_off()
    return fig


def _mark_integration_peak(ax, trace: Trace, name: str, tau: np.ndarray) -> None:
    """The run's peak ‖τ_i‖ (every accepted integration stage, ``RoundRecord.max_tau``) when it
    lies between the samples and above their largest norm: a triangle on the top edge at its
    time and its value in the panel (the 0.05 s samples miss such peaks)."""
    best, when = 0.0, None
    for rec in trace.rounds:
        v = rec.max_tau.get(name, 0.0)
        t = getattr(rec, "max_tau_time", {}).get(name)
        if v > best and t is not None:
            best, when = v, t
    sampled = float(np.max(np.linalg.norm(tau, axis=1))) if tau.size else 0.0
    if when is None or best <= sampled * (1.0 + 1e-9):
        return
    trans = ax.get_xaxis_transform()
    ax.plot([when], [1.0], marker="v", color="crimson", ms=5, transform=trans, clip_on=False)
    ax.text(
        0.99,
        0.04,
        f"▼ peak ‖τ‖ {best:.4g} at t = {when:.3f} s (integration; samples ≤ {sampled:.4g})",
        transform=ax.transAxes,
        fontsize=SMALL_PT,
        color="crimson",
        ha="right",
    )


def c_tilde_figure(trace: Trace) -> Figure:
    """c̃_i(t) = ĉ_i(t) − c_i (the paper's Fig. "c tilde")."""
    labels = [f"c̃_{n} (c = {c:g})" for n, c in zip(trace.agents, trace.c_true, strict=True)]
    fig, ax = _time_axes("adaptation error c̃_i(t) = ĉ_i(t) − c_i (eq. adaptation law)", labels)
    _agent_series(fig, ax, trace, trace.c_tilde, labels)
    ax.axhline(0.0, color="black", lw=0.6)
    mark_rounds(ax, trace)
    mark_events(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("c̃_i")
    return fig


def V_figure(trace: Trace) -> Figure:
    """V(t), the Lyapunov-like function of the paper's proof; non-increasing within a round."""
    fig, ax = _time_axes("V(t) = Σ_i φ_i + ½ q̇_iᵀ M_i q̇_i + c̃_i²/(2σ_i); rounds dashed")
    cuts = _round_cuts(trace)
    ax.plot(_broken(trace.t, cuts), _broken(trace.V, cuts), color="C0", lw=1.2)
    _auto_log(ax, trace.V)
    mark_rounds(ax, trace)
    mark_events(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V")
    return fig


def plot_workspace(mission, trace: Trace, path: str | Path) -> Path:
    """Write :func:`workspace_figure` to ``path`` (PNG)."""
    return save(workspace_figure(mission, trace), path)


def plot_beta(trace: Trace, path: str | Path) -> Path:
    """Write :func:`beta_figure` to ``path`` (PNG)."""
    return save(beta_figure(trace), path)


def plot_tau(trace: Trace, path: str | Path, mission=None) -> Path:
    """Write :func:`tau_figure` to ``path`` (PNG)."""
    return save(tau_figure(trace, mission), path)


def plot_c_tilde(trace: Trace, path: str | Path) -> Path:
    """Write :func:`c_tilde_figure` to ``path`` (PNG)."""
    return save(c_tilde_figure(trace), path)


def plot_V(trace: Trace, path: str | Path) -> Path:
    """Write :func:`V_figure` to ``path`` (PNG)."""
    return save(V_figure(trace), path)
