"""Animation of the agents' link ellipsoids moving through the rounds (GIF or MP4).

Frames are the trace samples nearest to ``max_frames`` instants evenly spaced in simulated time
(the first and the last sample always among them), so the animation plays at a constant rate
of simulated time. GIF is written with Pillow (a dependency of matplotlib) from frames
blitted on a canvas drawn once; MP4 with matplotlib's ``FFMpegWriter`` when ``ffmpeg`` is on
PATH.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from matplotlib import animation, font_manager
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.text import Text
from numpy.typing import ArrayLike
from PIL import Image, ImageDraw, ImageFont

from ltlabs.report.layout import (
    LEGEND_INSIDE,
    grid,
    legend_below,
    legend_rows_height,
    new_figure,
    split_axes,
    text_height,
    wrap,
)
from ltlabs.report.scene import (
    ARM_GAP,
    ARM_VIEWS_MAX,
    Plane,
    Shadows,
    arm_axes_style,
    arm_panel_size,
    arm_view,
    arm_view_limits,
    draw_workspace,
    ellipse_collection,
    ellipse_shadow,
    side_view_limits,
)
from ltlabs.report.style import Color, agent_colors, base_link_indices, round_segments
from ltlabs.report.text import title_text
from ltlabs.sim.trace import RoundRecord, Trace
from ltlabs.spec.model import Mission

MAX_FRAMES = 120


def frame_indices(
    t: ArrayLike, max_frames: int = MAX_FRAMES, rounds: ArrayLike | None = None
) -> np.ndarray:
    """Sample indices of the frames: all samples if there are at most ``max_frames``, else the
    samples nearest to ``max_frames`` evenly spaced instants. Samples that would show the same
    title (same round and the same time to 0.01 s, e.g. an event sample next to a grid sample)
    are dropped: Pillow merges identical consecutive GIF frames.

    >>> frame_indices(np.linspace(0.0, 10.0, 101), 11).tolist()
    [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
    """
    t = np.asarray(t, dtype=float)
    if t.size <= max_frames:
        chosen = np.arange(t.size)
    else:
        targets = np.linspace(t[0], t[-1], max_frames)
        right = np.clip(np.searchsorted(t, targets), 1, t.size - 1)
        left = right - 1
        chosen = np.unique(np.where(targets - t[left] <= t[right] - targets, left, right))
    r = np.zeros(t.size, dtype=int) if rounds is None else np.asarray(rounds)
    keep, seen = [], set()
    for k in chosen:
        key = (int(r[k]), round(float(t[k]), 2))
        if key not in seen:
            seen.add(key)
            keep.append(int(k))
    return np.array(keep, dtype=int)


#: Agents whose colours get fixed GIF palette entries (two each); the rest of the 256 entries
#: come from a median cut of the first frame.
PALETTE_AGENTS = 60


def gif_palette(first: Image.Image, colors: Sequence[Color]) -> Image.Image:
    """One palette for all frames: each agent's colour as drawn (opaque edge, and the 0.8-alpha
    fill over white) as fixed entries, then a 128-colour median cut of the first frame.

    A median cut alone (the palette before) gave a small agent's purple no entry of its own, so
    Pillow mapped it to the nearest grey: a5 turned grey. Quantising to this palette maps an
    agent's pixels to its own entries in every frame."""
    fixed = []
    for c in list(colors)[:PALETTE_AGENTS]:
        rgb = [float(x) for x in c[:3]]
        fixed.append([round(255 * x) for x in rgb])
        fixed.append([round(255 * (0.8 * x + 0.2)) for x in rgb])
    rest = first.quantize(colors=128, method=Image.Quantize.MEDIANCUT).getpalette() or []
    flat = [v for rgb in fixed for v in rgb] + rest[: 3 * 128]
    flat = flat[: 3 * 256]
    pal = Image.new("P", (1, 1))
    pal.putpalette(flat + [0] * (3 * 256 - len(flat)))
    return pal


@dataclass
class AnimationLayout:
    """The animation's fixed layout: the figure, the top (and side) view axes with their planes,
    the arm-view panels, and the title's static line."""

    fig: Figure
    axes: list[Axes]
    planes: list[tuple[int, int]]
    arm_axes: list[Axes]
    per_row: int
    z_limits: tuple[float, float] | None
    head: str
    inside: bool


def animation_layout(mission: Mission, trace: Trace) -> AnimationLayout:
    """A fixed layout (a layout engine would re-run its solver on every frame): the top view,
    in 3-D the side view (xz) under it and the arm views of teams up to ``ARM_VIEWS_MAX``."""
    N = len(trace.agents)
    three_d = mission.workspace.dim == 3
    planes = [(0, 1), (0, 2)] if three_d else [(0, 1)]
    side = 4.2
    heights, gaps = [side], []
    arms = three_d and 0 < N <= ARM_VIEWS_MAX
    per_row, arm_w = arm_panel_size(N, side)
    arm_rows = -(-N // per_row) if arms else 0
    z_limits = None
    if three_d:
        z_lo, z_hi, ratio = side_view_limits(mission, trace, 1.05 * mission.workspace.radius)
        z_limits = (z_lo, z_hi)
        heights.append(side * ratio)
        gaps.append(0.5)
        heights += [arm_w] * arm_rows
        gaps += [0.55 + text_height("x", 9)] * arm_rows
    views = (
        " — top view (xy), side view (xz)"
        + (", each agent in the plane of its reach" if arms else "")
        + "; shadows"
    )
    head = wrap(title_text(mission.name) + (views if three_d else ""), side + 0.8, 9)
    top = 0.1 + text_height(head + "\nround", 9)
    inside = N <= LEGEND_INSIDE
    bottom = 0.5 + (0.0 if inside else legend_rows_height(trace.agents, 0.7 + side + 0.2))
    fig = new_figure(1.0, 1.0)
    rows = grid(fig, [side], heights, top=top, bottom=bottom, hgaps=gaps, left=0.7, right=0.2)
    axes = [row[0] for row in rows]
    arm_axes: list[Axes] = []
    for a in range(arm_rows):
        row = list(range(a * per_row, min(N, (a + 1) * per_row)))
        arm_axes += split_axes(fig, axes[len(planes) + a], len(row), ARM_GAP, arm_w)
    return AnimationLayout(
        fig, axes[: len(planes)], planes, arm_axes, per_row, z_limits, head, inside
    )


@dataclass
class AnimationScene:
    """The drawn figure and what moves in it: ellipse collections with their shadows at every
    frame, each view's trail collection, and the round/time line."""

    layout: AnimationLayout
    ellipses: list[EllipseCollection]
    shadows: list[Shadows]
    trails: list[tuple[tuple[int, int], LineCollection]]
    title: Text
    trace: Trace
    frames: np.ndarray
    bases: list[int] = field(init=False)
    records: dict[int, RoundRecord] = field(init=False)
    round_start: np.ndarray = field(init=False)

    def update(self, k: int) -> None:
        """Move every artist to sample ``k`` (one of :attr:`frames`)."""
        trace = self.trace
        f = int(np.searchsorted(self.frames, k))
        for coll, (c, w, h, ang) in zip(self.ellipses, self.shadows, strict=True):
            coll.set_offsets(c[f])
            coll.set_widths(w[f])
            coll.set_heights(h[f])
            coll.set_angles(ang[f])
        start = self.round_start[k]
        trail = trace.link_center[start : k + 1][:, self.bases]  # (samples, N, d)
        for (i, j), lines in self.trails:
            lines.set_segments(list(np.swapaxes(trail[:, :, [i, j]], 0, 1)))
        rec = self.records.get(int(trace.round[k]))
        label = f"round {rec.index} ({rec.phase})" if rec is not None else f"round {trace.round[k]}"
        self.title.set_text(f"{label}, t = {trace.t[k]:7.2f} s")

    def __post_init__(self) -> None:
        self.bases = base_link_indices(self.trace)
        self.records = dict(enumerate(self.trace.rounds))  # trace.round indexes trace.rounds
        self.round_start = np.zeros(self.trace.t.size, dtype=int)  # first sample of its round
        for _, idx in round_segments(self.trace):
            self.round_start[idx] = idx[0]

    def moving(self) -> list[Artist]:
        """The artists redrawn on every frame but the title."""
        return [*self.ellipses, *(lines for _, lines in self.trails)]


def _views(
    mission: Mission,
    trace: Trace,
    layout: AnimationLayout,
    frames: np.ndarray,
    colors: Sequence[Color],
) -> tuple[list[EllipseCollection], list[Shadows], list[tuple[Plane, LineCollection]]]:
    """The top (and side) views: workspace, regions, every link's ellipse collection with its
    shadows at all frames (one vectorised call), and all agents' trails as one collection."""
    ells, shadows, trails = [], [], []
    N = len(trace.agents)
    for ax, plane in zip(layout.axes, layout.planes, strict=True):
        draw_workspace(ax, mission, plane, labels=plane == (0, 1))
        if plane == (0, 2) and layout.z_limits is not None:
            ax.set_ylim(*layout.z_limits)
        ells.append(
            ellipse_collection(
                ax, trace, int(frames[0]), colors, plane, alpha=0.8, lw=0.5, zorder=4
            )
        )
        shadows.append(
            ellipse_shadow(
                trace.link_center[frames],
                trace.link_rotation[frames],
                trace.link_semi_axes[None],
                plane,
            )
        )
        lines = LineCollection([np.zeros((0, 2))] * N, colors=colors, lw=1.0, zorder=2)
        ax.add_collection(lines)
        trails.append((plane, lines))
    return ells, shadows, trails


def _arm_views(
    trace: Trace, layout: AnimationLayout, frames: np.ndarray, colors: Sequence[Color]
) -> tuple[list[EllipseCollection], list[Shadows]]:
    """One collection per agent's arm view, the shadows of all frames computed at once."""
    ells: list[EllipseCollection] = []
    shadows: list[Shadows] = []
    axes = layout.arm_axes
    if not axes:
        return ells, shadows
    limits = arm_view_limits([arm_view(trace, i) for i in range(len(axes))])
    for i, ax in enumerate(axes):
        arm_axes_style(ax, trace.agents[i], limits, first=i % layout.per_row == 0)
        c, w, h, ang, _ = arm_view(trace, i, frames)
        coll = EllipseCollection(
            w[0],
            h[0],
            ang[0],
            units="xy",
            offsets=c[0],
            offset_transform=ax.transData,
            facecolors=[colors[i]],
            edgecolors=[colors[i]],
            alpha=0.8,
            lw=0.5,
            zorder=4,
        )
        ax.add_collection(coll)
        ells.append(coll)
        shadows.append((c, w, h, ang))
    return ells, shadows


def animation_scene(mission: Mission, trace: Trace, frames: np.ndarray) -> AnimationScene:
    """The figure of the animation at its first frame, with the legend and the title lines."""
    layout = animation_layout(mission, trace)
    N = len(trace.agents)
    colors = agent_colors(N)
    ells, shadows, trails = _views(mission, trace, layout, frames, colors)
    arm_ells, arm_shadows = _arm_views(trace, layout, frames, colors)
    handles = [Line2D([], [], color=colors[i], lw=1.0) for i in range(N)]
    fig = layout.fig
    if layout.inside:
        layout.axes[0].legend(handles, list(trace.agents), fontsize=7, loc="upper right")
    else:
        legend_below(fig, handles, list(trace.agents))
    H = fig.get_size_inches()[1]
    # The static line is drawn once with the background; only the short round/time line is
    # redrawn per frame (glyph rendering was most of the GIF's time).
    fig.text(0.5, 1.0 - 0.06 / H, layout.head, ha="center", va="top", fontsize=9)
    top = 1.0 - (0.06 + text_height(layout.head, 9)) / H
    title = fig.text(0.5, top, "", ha="center", va="top", fontsize=9)
    return AnimationScene(
        layout, [*ells, *arm_ells], [*shadows, *arm_shadows], trails, title, trace, frames
    )


def write_animation(
    mission: Mission,
    trace: Trace,
    path: str | Path,
    *,
    max_frames: int = MAX_FRAMES,
    fps: int = 15,
    dpi: int = 80,
) -> Path:
    """Write the animation to ``path`` (``.gif`` or ``.mp4``, by its suffix) and return it.

    Each frame shows the workspace and regions, every link ellipsoid, the base paths since the
    start of the current round, and the round and simulated time in the title (so no two frames
    are equal: Pillow would merge identical consecutive GIF frames). In 3D the top view (xy) is
    drawn above the side view (xz), both as shadows. The ellipses of all frames are computed in
    one vectorised call; each frame redraws one ellipse collection per view.
    """
    path = Path(path)
    frames = frame_indices(trace.t, max_frames, trace.round)
    scene = animation_scene(mission, trace, frames)
    if path.suffix == ".mp4":
        writer = animation.FFMpegWriter(fps=fps, bitrate=800)
        with writer.saving(scene.layout.fig, str(path), dpi):
            for k in frames:
                scene.update(int(k))
                writer.grab_frame()
        return path
    write_gif(scene, path, fps, dpi)
    return path


def pixels(canvas: FigureCanvasAgg) -> Any:
    """The canvas's RGBA buffer (a memoryview; untyped in matplotlib's stubs)."""
    return canvas.buffer_rgba()  # type: ignore[no-untyped-call]


def write_gif(scene: AnimationScene, path: Path, fps: int, dpi: int) -> None:
    """The GIF: the static part (workspace, regions, axes, legend) drawn once, only the moving
    artists blitted on it per frame (3x faster than PillowWriter's full redraw of every frame).
    The round/time line is written by Pillow on each frame, in matplotlib's font file and
    size: matplotlib's text layout and glyph rendering of that one line were half of the
    GIF's time."""
    fig, title = scene.layout.fig, scene.title
    fig.set_dpi(dpi)
    moving = scene.moving()
    title.set_visible(False)
    for artist in moving:
        artist.set_animated(True)
    canvas = cast(FigureCanvasAgg, fig.canvas)  # new_figure attaches an Agg canvas
    canvas.draw()  # type: ignore[no-untyped-call]  # (matplotlib's stubs leave it untyped)
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[no-untyped-call]
    font = ImageFont.truetype(
        font_manager.findfont(title.get_fontproperties()), round(9 * dpi / 72.0)
    )
    width_px, height_px = canvas.get_width_height()
    title_xy = (0.5 * width_px, (1.0 - title.get_position()[1]) * height_px)
    images = []
    for k in scene.frames:
        scene.update(int(k))
        canvas.restore_region(background)  # type: ignore[no-untyped-call]
        for artist in moving:
            fig.draw_artist(artist)
        im = Image.frombuffer(
            "RGBA", (width_px, height_px), pixels(canvas), "raw", "RGBA", 0, 1
        ).convert("RGB")
        ImageDraw.Draw(im).text(title_xy, title.get_text(), fill="black", font=font, anchor="ma")
        images.append(im)
    palette = gif_palette(images[0], agent_colors(len(scene.trace.agents)))
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    frames_p[0].save(
        path,
        save_all=True,
        append_images=frames_p[1:],
        duration=round(1000 / fps),
        loop=0,
        optimize=False,
    )
