"""The workspace scene: the workspace ball and the regions, the link ellipsoids as shadows on a
coordinate plane, and each arm seen in the vertical plane of its reach; ``workspace.png`` (one
panel per round) and the animation draw it.

3-D workspaces are drawn as two projections: the top view (xy) and, under it, the side view
(xz) with the same x scale, so heights (arm poses, regions at other heights) are visible. Both
show shadows (:func:`ellipse_shadow`), not slices.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike

from ltlabs.report.layout import (
    LEGEND_INSIDE,
    PANEL_PT,
    SMALL_PT,
    TITLE_PT,
    figure_title,
    grid,
    legend_below,
    legend_columns,
    legend_rows_height,
    new_figure,
    split_axes,
    text_height,
    wrap,
)
from ltlabs.report.style import Color, agent_colors, base_link_indices, round_segments
from ltlabs.sim.trace import Trace
from ltlabs.spec.model import Mission, Region

#: A coordinate plane, as the indices of its two axes: (0, 1) is xy, (0, 2) xz.
Plane = tuple[int, int]
#: Shadows of ellipsoids on a plane: centres (..., 2), full widths, heights, angles in degrees.
Shadows = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: :func:`arm_view`: the shadows and the half-extents along the view's two axes.
ArmView = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: (low, high) of the horizontal and the vertical axis.
Limits = tuple[tuple[float, float], tuple[float, float]]


def ellipse_shadow(
    center: ArrayLike, rotation: ArrayLike, semi_axes: ArrayLike, plane: Plane = (0, 1)
) -> Shadows:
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


def ellipse_xy(
    center: ArrayLike, rotation: ArrayLike, semi_axes: ArrayLike
) -> tuple[np.ndarray, float, float, float]:
    """The xy shadow of one ellipsoid (or the ellipse itself in 2D); see :func:`ellipse_shadow`.

    >>> c, w, h, ang = ellipse_xy([1.0, 2.0], np.eye(2), [3.0, 1.0])
    >>> c.tolist(), round(w, 9), round(h, 9), round(ang % 180.0, 9)
    ([1.0, 2.0], 6.0, 2.0, 0.0)
    """
    c, w, h, ang = ellipse_shadow(center, rotation, semi_axes)
    return c.copy(), float(w), float(h), float(ang)


def region_label(region: Region) -> str:
    labels = ",".join(sorted(region.labels))
    return region.name if not labels or labels == region.name else f"{region.name}\n{{{labels}}}"


def draw_workspace(ax: Axes, mission: Mission, plane: Plane = (0, 1), labels: bool = True) -> None:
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


def ellipse_collection(
    ax: Axes, trace: Trace, k: int, colors: Sequence[Color], plane: Plane = (0, 1), **kw: Any
) -> EllipseCollection:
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


def side_view_limits(mission: Mission, trace: Trace, x_half: float) -> tuple[float, float, float]:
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


def arm_view(trace: Trace, agent: int, samples: ArrayLike | None = None) -> ArmView:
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


def arm_view_limits(views: Sequence[ArmView]) -> Limits:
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


def arm_axes_style(ax: Axes, agent_name: str, limits: Limits, first: bool) -> None:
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


def arm_panel_size(n_agents: int, width_in: float) -> tuple[int, float]:
    """Panels per row and the width (= height) of each, for arm views in ``width_in``."""
    k = max(1, min(n_agents, ARM_VIEWS_PER_ROW))
    return k, min((width_in - ARM_GAP * (k - 1)) / k, 1.8)


def draw_arm_view(
    ax: Axes, trace: Trace, agent: int, color: Color, view: ArmView, start: int, end: int
) -> None:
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


@dataclass
class WorkspaceLayout:
    """The workspace figure's fixed layout: per round a top view, in 3-D the side view under it
    and the arm-view rows (``per`` rows of axes a round, ``ncols`` rounds a row)."""

    fig: Figure
    axes: list[list[Axes]]
    ncols: int
    nrows: int
    planes: list[Plane]
    arm_rows: int
    per_row: int
    arm_w: float
    side: float
    z_limits: tuple[float, float] | None
    title: str
    inside: bool
    moves_w: list[str]
    leg_h: float

    @property
    def per(self) -> int:
        return len(self.planes) + self.arm_rows


def workspace_layout(mission: Mission, trace: Trace, n_rounds: int) -> WorkspaceLayout:
    """The panels of :func:`workspace_figure`, their title and legend space, in inches."""
    n = max(n_rounds, 1)
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    three_d = mission.workspace.dim == 3
    side = 3.6 if ncols > 1 else 4.4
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
    per_row, arm_w = arm_panel_size(N, side)
    arm_rows = -(-N // per_row) if three_d and 0 < N <= ARM_VIEWS_MAX else 0
    head_gap = 0.55 + text_height("x", PANEL_PT)  # tick and axis labels, then a panel title
    z_limits = None
    if three_d:
        z_lo, z_hi, ratio = side_view_limits(mission, trace, 1.05 * mission.workspace.radius)
        z_limits = (z_lo, z_hi)
        # Per round: top view, side view under it (x labels only between them), arm views.
        heights = [side, side * ratio, *[arm_w] * arm_rows] * nrows
        gaps = [0.5, *[head_gap] * arm_rows, head_gap + leg_h] * nrows
        gaps = gaps[: len(heights) - 1]
    else:
        heights, gaps = [side] * nrows, [head_gap + leg_h] * (nrows - 1)
    fig = new_figure(1.0, 1.0)
    axes = grid(fig, [side] * ncols, heights, top=top, bottom=bottom, hgaps=gaps)
    planes = [(0, 1), (0, 2)] if three_d else [(0, 1)]
    return WorkspaceLayout(
        fig, axes, ncols, nrows, planes, arm_rows, per_row, arm_w, side, z_limits, title,
        inside, moves_w, leg_h,
    )  # fmt: skip


def _round_views(
    lay: WorkspaceLayout,
    mission: Mission,
    trace: Trace,
    s: int,
    segment: tuple[int, np.ndarray],
    handles: list[Line2D],
) -> None:
    """Round ``s``'s top (and side) view: workspace, links at its first (dashed) and last
    (filled) sample, base paths; its title and the legend of its moves on the top view."""
    ri, idx = segment
    r, c = divmod(s, lay.ncols)
    rec = dict(enumerate(trace.rounds)).get(ri)  # trace.round indexes trace.rounds
    colors = agent_colors(len(trace.agents))
    bases = base_link_indices(trace)
    for p, plane in enumerate(lay.planes):
        ax = lay.axes[lay.per * r + p][c]
        draw_workspace(ax, mission, plane, labels=p == 0)
        if p == 1 and lay.z_limits is not None:
            ax.set_ylim(*lay.z_limits)
        ellipse_collection(
            ax, trace, idx[0], colors, plane, facecolors="none", lw=1.0, ls="--", zorder=3
        )
        ellipse_collection(ax, trace, idx[-1], colors, plane, alpha=0.75, lw=0.5, zorder=4)
        paths = trace.link_center[idx][:, bases][:, :, list(plane)]  # (samples, N, 2)
        ax.add_collection(
            LineCollection(list(np.swapaxes(paths, 0, 1)), colors=colors, lw=1.2, zorder=2)
        )
        if p != 0:
            continue
        label = f"round {rec.index} ({rec.phase})" if rec is not None else f"round {ri}"
        head = f"{label}, t = {trace.t[idx[0]]:.1f}–{trace.t[idx[-1]]:.1f} s"
        if rec is not None and rec.status != "ok":
            head += f" [{rec.status}]"
        round_inputs = getattr(trace, "round_inputs", None)  # reactive runs (issue 18)
        if round_inputs is not None and rec is not None and rec.index in round_inputs:
            head += f"; inputs: {', '.join(round_inputs[rec.index]) or 'none'}"
        ax.set_title(head, fontsize=PANEL_PT, pad=4 + 72 * lay.leg_h)
        if lay.inside:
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
                ncols=legend_columns(lay.moves_w, lay.side),
                frameon=False,
                handlelength=1.5,
                columnspacing=1.2,
                borderaxespad=0.2,
            )


def _round_arm_views(
    lay: WorkspaceLayout, trace: Trace, s: int, idx: np.ndarray, views: list[ArmView]
) -> None:
    """Round ``s``'s arm views: each agent at the round's first and last sample."""
    r, c = divmod(s, lay.ncols)
    N = len(trace.agents)
    colors = agent_colors(N)
    view_limits = arm_view_limits(views)
    for a in range(lay.arm_rows):
        row = list(range(a * lay.per_row, min(N, (a + 1) * lay.per_row)))
        host = lay.axes[lay.per * r + len(lay.planes) + a][c]
        panels = split_axes(lay.fig, host, len(row), ARM_GAP, lay.arm_w)
        for i, ax in zip(row, panels, strict=True):
            arm_axes_style(ax, trace.agents[i], view_limits, first=i == row[0])
            draw_arm_view(ax, trace, i, colors[i], views[i], int(idx[0]), int(idx[-1]))


def workspace_figure(mission: Mission, trace: Trace) -> Figure:
    """The paper's Fig. "navigation": one panel per round with the workspace, the labelled
    regions, each agent's base path and its link ellipsoids at the start (dashed) and end
    (filled) of the round. In 3D each round also gets the side view (xz) under its top view."""
    segs = round_segments(trace)
    lay = workspace_layout(mission, trace, len(segs))
    N = len(trace.agents)
    colors = agent_colors(N)
    views = [arm_view(trace, i) for i in range(N)] if lay.arm_rows else []
    handles = [Line2D([], [], color=colors[i], lw=1.2) for i in range(N)]
    for s, segment in enumerate(segs):
        _round_views(lay, mission, trace, s, segment, handles)
        if lay.arm_rows:
            _round_arm_views(lay, trace, s, segment[1], views)
    for s in range(len(segs), lay.nrows * lay.ncols):
        r, c = divmod(s, lay.ncols)
        for p in range(lay.per):
            lay.axes[lay.per * r + p][c].set_axis_off()
    figure_title(lay.fig, lay.title, 0.15)
    if not lay.inside:
        legend_below(lay.fig, handles, list(trace.agents))
    return lay.fig
