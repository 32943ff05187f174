"""Animation of the agents' link ellipsoids moving through the rounds (GIF or MP4).

Frames are the trace samples nearest to ``max_frames`` instants evenly spaced in simulated time
(the first and the last sample always among them), so the animation plays at a constant rate
of simulated time. GIF is written with Pillow (a dependency of matplotlib) from frames
blitted on a canvas drawn once; MP4 with matplotlib's ``FFMpegWriter`` when ``ffmpeg`` is on
PATH.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from matplotlib import animation
from PIL import Image

from ltlabs.report.plots import (
    agent_colors,
    base_link_indices,
    draw_ellipses,
    draw_workspace,
    ellipse_xy,
    new_figure,
    round_segments,
)
from ltlabs.sim.trace import Trace

MAX_FRAMES = 120


def animation_suffix() -> str:
    """``.mp4`` where ffmpeg is on PATH, else ``.gif``."""
    return ".mp4" if shutil.which("ffmpeg") else ".gif"


def frame_indices(t: np.ndarray, max_frames: int = MAX_FRAMES, rounds=None) -> np.ndarray:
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


def write_animation(
    mission,
    trace: Trace,
    path: str | Path,
    *,
    max_frames: int = MAX_FRAMES,
    fps: int = 15,
    dpi: int = 80,
) -> Path:
    """Write the animation to ``path`` (``.gif`` or ``.mp4``, by its suffix) and return it.

    Each frame shows the workspace and regions, every link ellipsoid (xy shadow in 3D), the base
    paths since the start of the current round, and the round and simulated time in the title
    (so no two frames are equal: Pillow would merge identical consecutive GIF frames).
    """
    path = Path(path)
    frames = frame_indices(trace.t, max_frames, trace.round)
    colors = agent_colors(len(trace.agents))
    bases = base_link_indices(trace)
    records = dict(enumerate(trace.rounds))  # trace.round indexes trace.rounds
    round_start = np.zeros(trace.t.size, dtype=int)  # first sample of each sample's round
    for _, idx in round_segments(trace):
        round_start[idx] = idx[0]

    # A fixed layout: a layout engine would re-run its solver on every frame.
    fig = new_figure(5.0, 5.2, layout=None)
    ax = fig.add_axes((0.12, 0.09, 0.85, 0.84))
    draw_workspace(ax, mission)
    patches = draw_ellipses(ax, trace, int(frames[0]), colors, alpha=0.8, lw=0.5, zorder=4)
    trails = [
        ax.plot([], [], color=colors[i], lw=1.0, zorder=2, label=name)[0]
        for i, name in enumerate(trace.agents)
    ]
    ax.legend(fontsize=7, loc="upper right")
    title = ax.set_title("", fontsize=9)
    note = " (xy shadow)" if mission.workspace.dim == 3 else ""

    def update(k: int):
        for link, e in enumerate(patches):
            c, w, h, ang = ellipse_xy(
                trace.link_center[k, link],
                trace.link_rotation[k, link],
                trace.link_semi_axes[link],
            )
            e.set_center(c)
            e.set_width(w)
            e.set_height(h)
            e.set_angle(ang)
        for i, line in enumerate(trails):
            p = trace.link_center[round_start[k] : k + 1, bases[i]]
            line.set_data(p[:, 0], p[:, 1])
        rec = records.get(int(trace.round[k]))
        label = f"round {rec.index} ({rec.phase})" if rec is not None else f"round {trace.round[k]}"
        title.set_text(f"{mission.name}{note}: {label}, t = {trace.t[k]:7.2f} s")

    if path.suffix == ".mp4":
        writer = animation.FFMpegWriter(fps=fps, bitrate=800)
        with writer.saving(fig, str(path), dpi):
            for k in frames:
                update(int(k))
                writer.grab_frame()
        return path

    # GIF: draw the static part (workspace, regions, axes, legend) once and blit only the moving
    # artists on it; measured 3x faster than PillowWriter's full redraw of every frame.
    fig.set_dpi(dpi)
    moving = [*patches, *trails, title]
    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for k in frames:
        update(int(k))
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()))
    # One palette for all frames (from the first, which shows every agent's colour).
    palette = images[0].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    frames_p = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    frames_p[0].save(
        path,
        save_all=True,
        append_images=frames_p[1:],
        duration=round(1000 / fps),
        loop=0,
        optimize=False,
    )
    return path
