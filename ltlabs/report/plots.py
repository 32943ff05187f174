"""Figures of an execution, in the layout of the paper's Section V figures (PNG, Agg backend).

Every function takes the trace (and the mission where regions are drawn), writes one PNG and
returns its path. Figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas,
never through ``pyplot``, so no global state or display is involved.

Speed (the report of the paper spec is written in well under the 1.5 s of issue 7): every figure
has a fixed layout in inches (:mod:`ltlabs.report.layout`), so it is drawn once. Series are one
line per agent and component with NaN breaks at round boundaries, round starts one collection,
link ellipses one :class:`~matplotlib.collections.EllipseCollection` per panel.

Time series break at round boundaries: the target changes there, so γ_i, φ_i, β_i (the set of
avoided regions) and V jump, and a line joining the rounds would be drawn where no state was.
Round starts are marked with dashed vertical lines.

The workspace figure (and its 3-D views) is drawn by :mod:`ltlabs.report.scene`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike

from ltlabs.report.layout import (
    LEGEND_INSIDE,
    SMALL_PT,
    TITLE_PT,
    figure_title,
    grid,
    legend_below,
    legend_right,
    legend_rows_height,
    legend_width,
    new_figure,
    save,
    text_height,
    wrap,
)
from ltlabs.report.scene import workspace_figure
from ltlabs.report.style import agent_colors
from ltlabs.sim.trace import Event, Trace
from ltlabs.spec.model import Mission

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


def timed_events(trace: Trace) -> list[Event]:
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


def _broken(values: ArrayLike, cuts: np.ndarray) -> np.ndarray:
    """``values`` (T, ...) with a NaN row before each round start: one line, gaps between
    rounds."""
    return np.insert(np.asarray(values, dtype=float), cuts, np.nan, axis=0)


def mark_rounds(ax: Axes, trace: Trace, labels: bool = True) -> None:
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


def event_groups(trace: Trace) -> list[tuple[float, list[Event]]]:
    """:func:`timed_events` in groups that share one label: each group starts at its first
    event's time and holds the events less than :data:`EVENT_LABEL_GAP` of the time span after
    it (a stall and its retry happen at the same instant)."""
    events = timed_events(trace)
    if not events:
        return []
    t = np.asarray(trace.t, dtype=float)
    span = float(t[-1] - t[0]) if t.size > 1 else 1.0
    groups: list[tuple[float, list[Event]]] = []
    for e in events:
        if groups and e.time - groups[-1][0] < EVENT_LABEL_GAP * max(span, 1e-9):
            groups[-1][1].append(e)
        else:
            groups.append((float(e.time), [e]))
    return groups


def event_label(events: Sequence[Event]) -> str:
    """``stall + retry`` for a group of events (each kind once, in order)."""
    return " + ".join(dict.fromkeys(e.kind for e in events))


def mark_events(ax: Axes, trace: Trace, labels: bool = True) -> None:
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


def _auto_log(ax: Axes, values: np.ndarray) -> None:
    """Log y-axis when the data are all positive and span more than three decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and np.all(v > 0) and v.max() / v.min() > 1e3:
        ax.set_yscale("log")


def _time_axes(
    title: str, labels: Sequence[str] = (), height: float = 2.8, width: float = 6.2
) -> tuple[Figure, Axes]:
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


def _agent_series(
    fig: Figure, ax: Axes, trace: Trace, Y: np.ndarray, labels: Sequence[str]
) -> None:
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


def torque_limits(mission: Mission | None, name: str, n: int) -> np.ndarray | None:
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

        robot = build_robot(mission.agent(name).robot, mission.workspace.dim)
        if robot.torque_limit is None:
            return None
        bounds = np.asarray(robot.torque_limit, dtype=float)
    else:
        bounds = np.asarray(lim, dtype=float)
    out = np.broadcast_to(bounds, (n,))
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


def coordinate_names(mission: Mission | None, agent: str, n: int) -> list[str]:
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


def _mark_clipped(
    ax: Axes,
    t: np.ndarray,
    Y: np.ndarray,
    lim: tuple[float, float],
    styles: Sequence[tuple[str, str]],
) -> str | None:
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


def _tau_layout(
    trace: Trace, ncols: int, comp: dict[str, list[str]], limited: bool
) -> tuple[Figure, list[list[Axes]], dict[str, int]]:
    """The τ figure's grid of panels, its title, and each agent's legend columns (the legend
    right of each panel is sized for the longest, clip note included)."""
    names = trace.agents
    N = len(names)
    nrows = math.ceil(N / ncols)
    width = 6.2 if ncols == 1 else 3.6
    height = 1.9 if N <= 4 else 1.45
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
            if limited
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
    return fig, axes, legend_cols


def tau_figure(trace: Trace, mission: Mission | None = None) -> Figure:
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
    limits = {name: torque_limits(mission, name, trace.tau[name].shape[1]) for name in names}
    comp = {name: coordinate_names(mission, name, trace.tau[name].shape[1]) for name in names}
    fig, axes, legend_cols = _tau_layout(
        trace, ncols, comp, any(v is not None for v in limits.values())
    )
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
        clip = robust_limits(tau)
        _draw_torque_limit(ax, tau, limits[name], styles, (t_lo, t_hi))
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


def _draw_torque_limit(
    ax: Axes,
    tau: np.ndarray,
    lim: np.ndarray | None,
    styles: Sequence[tuple[str, str]],
    span: tuple[float, float],
) -> None:
    """The robot's torque limit as dashed ±lines over ``span`` (one per component when they
    differ), or named in the panel when it is more than 3× above the peak; unlimited components
    get no line."""
    if lim is None or not np.isfinite(lim).any():
        return
    t_lo, t_hi = span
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


def _mark_integration_peak(ax: Axes, trace: Trace, name: str, tau: np.ndarray) -> None:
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


def plot_workspace(mission: Mission, trace: Trace, path: str | Path) -> Path:
    """Write :func:`workspace_figure` to ``path`` (PNG)."""
    return save(workspace_figure(mission, trace), path)


def plot_beta(trace: Trace, path: str | Path) -> Path:
    """Write :func:`beta_figure` to ``path`` (PNG)."""
    return save(beta_figure(trace), path)


def plot_tau(trace: Trace, path: str | Path, mission: Mission | None = None) -> Path:
    """Write :func:`tau_figure` to ``path`` (PNG)."""
    return save(tau_figure(trace, mission), path)


def plot_c_tilde(trace: Trace, path: str | Path) -> Path:
    """Write :func:`c_tilde_figure` to ``path`` (PNG)."""
    return save(c_tilde_figure(trace), path)


def plot_V(trace: Trace, path: str | Path) -> Path:
    """Write :func:`V_figure` to ``path`` (PNG)."""
    return save(V_figure(trace), path)
