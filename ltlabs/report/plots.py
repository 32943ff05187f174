"""Figures of an execution, in the layout of the paper's Section V figures (PNG, Agg backend).

Every function takes the trace (and the mission where regions are drawn), writes one PNG and
returns its path. Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas,
never through ``pyplot``, so no global state or display is involved.

Time series are drawn one segment per round: at a round boundary the target changes, so γ_i,
φ_i, β_i (the set of avoided regions) and V jump, and a line joining the rounds would be drawn
where no state was. Round starts are marked with dashed vertical lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse

from ltlabs.sim.trace import Trace

DPI = 110


def agent_colors(n: int) -> list:
    """One colour per agent (tab10, cycled)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def new_figure(width: float, height: float, layout: str | None = "constrained") -> Figure:
    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def ellipse_xy(center, rotation, semi_axes) -> tuple[np.ndarray, float, float, float]:
    """The xy shadow of an ellipsoid {c + R diag(s) u : ‖u‖ ≤ 1} as a matplotlib ellipse.

    The shadow (every point of the plane some point of the ellipsoid projects to, not the slice
    z = const) is {c_xy + A^{1/2} v : ‖v‖ ≤ 1} with A the xy block of R diag(s²) Rᵀ, i.e. the
    xy block of the dual quadric (design notes, "Geometry"). In 2D it is the ellipse itself.

    Returns the centre (2,), full width and height along the principal axes, and the angle of
    the first axis in degrees, as :class:`matplotlib.patches.Ellipse` takes them.

    >>> c, w, h, ang = ellipse_xy([1.0, 2.0], np.eye(2), [3.0, 1.0])
    >>> c.tolist(), round(w, 9), round(h, 9), round(ang % 180.0, 9)
    ([1.0, 2.0], 6.0, 2.0, 0.0)
    """
    center = np.asarray(center, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    s = np.asarray(semi_axes, dtype=float)
    A = (rotation * s**2) @ rotation.T
    A = A[:2, :2]
    evals, evecs = np.linalg.eigh(A)  # ascending
    evals = np.clip(evals, 0.0, None)
    major = evecs[:, 1]
    angle = float(np.degrees(np.arctan2(major[1], major[0])))
    return center[:2].copy(), 2.0 * float(np.sqrt(evals[1])), 2.0 * float(np.sqrt(evals[0])), angle


def round_segments(trace: Trace) -> list[tuple[int, np.ndarray]]:
    """Contiguous runs of samples of one round: [(position in ``trace.rounds``, sample
    indices), ...]. ``trace.round`` indexes ``trace.rounds``; ``RoundRecord.index`` is the
    round's number in the plan (idle rounds are skipped by the simulator, so they differ)."""
    r = np.asarray(trace.round)
    if r.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(r) != 0) + 1
    return [(int(r[idx[0]]), idx) for idx in np.split(np.arange(r.size), cuts)]


def mark_rounds(ax, trace: Trace) -> None:
    """Dashed vertical lines at round starts, labelled with the round index."""
    for rec in trace.rounds:
        ax.axvline(rec.t_start, color="0.5", lw=0.8, ls="--", zorder=0)
        ax.text(
            rec.t_start,
            1.0,
            f" r{rec.index}",
            transform=ax.get_xaxis_transform(),
            va="top",
            ha="left",
            fontsize=7,
            color="0.4",
        )


def _auto_log(ax, values: np.ndarray) -> None:
    """Log y-axis when the data are all positive and span more than three decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and np.all(v > 0) and v.max() / v.min() > 1e3:
        ax.set_yscale("log")


def _series(ax, trace: Trace, y: np.ndarray, color, label: str, **kw) -> None:
    for k, (_, idx) in enumerate(round_segments(trace)):
        ax.plot(trace.t[idx], y[idx], color=color, label=label if k == 0 else None, **kw)


def base_link_indices(trace: Trace) -> list[int]:
    """Index of each agent's base link (link 0 of each agent, the base ellipsoid)."""
    link_agent = np.asarray(trace.link_agent)
    return [int(np.flatnonzero(link_agent == i)[0]) for i in range(len(trace.agents))]


def draw_workspace(ax, mission) -> None:
    """Workspace boundary (the circle of radius r0) and the regions of interest, labelled."""
    r0 = mission.workspace.radius
    ax.add_patch(Circle((0.0, 0.0), r0, fill=False, ec="black", lw=1.2))
    for region in mission.regions:
        c = region.center
        ax.add_patch(Circle((c[0], c[1]), region.radius, fc="0.92", ec="0.55", lw=0.8, zorder=0))
        labels = ",".join(sorted(region.labels))
        text = (
            region.name if not labels or labels == region.name else f"{region.name}\n{{{labels}}}"
        )
        # Near the top of the disc, where agents (which end near the centre) rarely cover it.
        ax.text(
            c[0],
            c[1] + 0.72 * region.radius,
            text,
            ha="center",
            va="center",
            fontsize=8,
            color="0.35",
            zorder=1,
        )
    ax.set_xlim(-1.05 * r0, 1.05 * r0)
    ax.set_ylim(-1.05 * r0, 1.05 * r0)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def draw_ellipses(ax, trace: Trace, k: int, colors, **kw) -> list[Ellipse]:
    """All link ellipses (xy shadows) at sample ``k``, coloured by agent."""
    patches = []
    for link in range(len(trace.link_name)):
        c, w, h, ang = ellipse_xy(
            trace.link_center[k, link], trace.link_rotation[k, link], trace.link_semi_axes[link]
        )
        e = Ellipse(c, w, height=h, angle=ang, color=colors[int(trace.link_agent[link])], **kw)
        ax.add_patch(e)
        patches.append(e)
    return patches


def plot_workspace(mission, trace: Trace, path: str | Path) -> Path:
    """The paper's Fig. "navigation": one panel per round with the workspace, the labelled
    regions, each agent's base path and its link ellipsoids at the start (outlined) and end
    (filled) of the round. In 3D the xy shadow is drawn, and the title says so."""
    path = Path(path)
    segs = round_segments(trace)
    n = max(len(segs), 1)
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    fig = new_figure(4.2 * ncols, 4.4 * nrows)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    colors = agent_colors(len(trace.agents))
    bases = base_link_indices(trace)
    records = dict(enumerate(trace.rounds))  # trace.round indexes trace.rounds
    for ax, (ri, idx) in zip(axes[: len(segs)], segs, strict=True):
        draw_workspace(ax, mission)
        rec = records.get(ri)
        draw_ellipses(ax, trace, idx[0], colors, fill=False, lw=1.0, ls="--", zorder=3)
        draw_ellipses(ax, trace, idx[-1], colors, alpha=0.75, lw=0.5, zorder=4)
        for i, name in enumerate(trace.agents):
            p = trace.link_center[idx, bases[i]]
            move = ""
            if rec is not None:
                move = f": {rec.sources.get(name, '?')}→{rec.targets.get(name, '?')}"
            ax.plot(p[:, 0], p[:, 1], color=colors[i], lw=1.2, zorder=2, label=f"{name}{move}")
        label = f"round {rec.index} ({rec.phase})" if rec is not None else f"round {ri}"
        title = f"{label}, t = {trace.t[idx[0]]:.1f}–{trace.t[idx[-1]]:.1f} s"
        if rec is not None and rec.status != "ok":
            title += f" [{rec.status}]"
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="upper right", framealpha=0.8)
    for ax in axes[len(segs) :]:
        ax.set_axis_off()
    note = " — xy projection (shadows) of the 3D workspace" if mission.workspace.dim == 3 else ""
    fig.suptitle(
        f"{mission.name}: paths per round; ellipsoids at start (dashed) and end (filled){note}",
        fontsize=10,
    )
    fig.savefig(path, dpi=DPI)
    return path


def plot_beta(trace: Trace, path: str | Path) -> Path:
    """β_i(t) for every agent (paper eq. betas; the paper's Fig. "gamma beta")."""
    path = Path(path)
    fig = new_figure(7.0, 3.6)
    ax = fig.subplots()
    for i, (name, color) in enumerate(
        zip(trace.agents, agent_colors(len(trace.agents)), strict=True)
    ):
        _series(ax, trace, trace.beta[:, i], color, f"β_{name}", lw=1.2)
    _auto_log(ax, trace.beta)
    if ax.get_yscale() == "linear":
        ax.axhline(0.0, color="black", lw=0.6)
    mark_rounds(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("β_i")
    ax.set_title("β_i(t): collision/connectivity/singularity function (> 0 is safe)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=DPI)
    return path


def plot_tau(trace: Trace, path: str | Path) -> Path:
    """τ_i(t), one panel per agent, one line per component of q_i (eq. control law; the paper's
    Fig. "inputs")."""
    path = Path(path)
    n = len(trace.agents)
    fig = new_figure(7.0, 2.3 * n + 0.6)
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)).ravel()
    for ax, name in zip(axes, trace.agents, strict=True):
        tau = trace.tau[name]
        for c in range(tau.shape[1]):
            _series(ax, trace, tau[:, c], f"C{c % 10}", f"τ[{c}]", lw=1.0)
        mark_rounds(ax, trace)
        ax.set_ylabel(f"τ_{name}")
        ax.legend(fontsize=7, loc="upper right", ncols=min(tau.shape[1], 6))
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("control inputs τ_i(t) (components in the order of q_i)", fontsize=10)
    fig.savefig(path, dpi=DPI)
    return path


def plot_c_tilde(trace: Trace, path: str | Path) -> Path:
    """c̃_i(t) = ĉ_i(t) − c_i (the paper's Fig. "c tilde")."""
    path = Path(path)
    fig = new_figure(7.0, 3.4)
    ax = fig.subplots()
    c_tilde = trace.c_tilde
    for i, (name, color) in enumerate(
        zip(trace.agents, agent_colors(len(trace.agents)), strict=True)
    ):
        _series(ax, trace, c_tilde[:, i], color, f"c̃_{name} (c = {trace.c_true[i]:g})", lw=1.2)
    ax.axhline(0.0, color="black", lw=0.6)
    mark_rounds(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("c̃_i")
    ax.set_title("adaptation error c̃_i(t) = ĉ_i(t) − c_i (eq. adaptation law)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=DPI)
    return path


def plot_V(trace: Trace, path: str | Path) -> Path:
    """V(t), the Lyapunov-like function of the paper's proof; non-increasing within a round."""
    path = Path(path)
    fig = new_figure(7.0, 3.4)
    ax = fig.subplots()
    _series(ax, trace, trace.V, "C0", "V", lw=1.2)
    _auto_log(ax, trace.V)
    mark_rounds(ax, trace)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V")
    ax.set_title("V(t) = Σ_i φ_i + ½ q̇_iᵀ M_i q̇_i + c̃_i²/(2σ_i); rounds dashed", fontsize=10)
    fig.savefig(path, dpi=DPI)
    return path
