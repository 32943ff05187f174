"""Executing action rounds (issue 17 §3): the end effector reaches the action's target and holds it.

A plan state ``π@a`` (:mod:`ltlabs.abstraction.actions`) is agent i doing action a at region π
in that round. The round is run by the same decentralized controller with every barrier active;
only the goal configuration of the acting agent differs: its q_{k'_i} (what the navigation
potential φ_i drives to, :mod:`ltlabs.sim.goals`) is an inverse-kinematics solution
(:func:`ltlabs.robots.ik.solve_ik`, solved once at the round's start from the agent's current
configuration) with the end effector on the target, the base in the region's goal disc
(Definition 1 with ε, as every goal), every joint within its limits, not self-colliding, not
singular and its links ``controller.goal_clearance`` clear of the other agents' goals. The others
go to their own targets (or hold their region) as in any round.

Two phases, one :class:`~ltlabs.sim.trace.RoundRecord`:

1. *reach*: until every agent is in its target region (Definition 1) and every actor's end
   effector is within :data:`REACH_FRACTION` × tolerance of its target with ‖q̇_i‖ ≤
   :data:`REACH_SPEED` (a terminal event), or the round's time limit (status ``timeout``);
2. *hold*: ``duration`` seconds more under the same goals.

The monitors check every sample as in any round (clearances, connectivity, workspace,
singularity, β, V) and, for each actor, the new guarantee ``end effector held``: ‖p_ee(q(t)) −
target‖ ≤ tolerance at every sample of [t_reach, t_reach + duration]. Each action performed is an
:class:`ActionRecord` in ``trace.actions`` (in ``summary.json`` as ``actions``), from which the
executed word gets the action propositions (:mod:`ltlabs.verification.words`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from scipy.integrate import solve_ivp

from ltlabs import rules
from ltlabs.abstraction.actions import action_of, action_target, goal_disc, site_name, split_site
from ltlabs.robots.ik import end_effector_frame, end_effector_position, goal_problem, solve_ik
from ltlabs.sim.dynamics import TeamODE, accepting
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.integrator import choose_method
from ltlabs.sim.trace import RoundRecord, Violation

if TYPE_CHECKING:
    from ltlabs.control.controller import TeamController
    from ltlabs.geometry import Ellipsoid
    from ltlabs.robots.robot import Robot
    from ltlabs.robots.team import Team
    from ltlabs.sim.perturbation import Perturbation
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission, SimulationOptions

__all__ = [
    "REACH_FRACTION",
    "REACH_SPEED",
    "RELEASE_SAMPLES",
    "ActionRecord",
    "action_letters",
    "round_kind",
    "run_action_round",
    "split_moves",
    "staying_next_sites",
]

#: The reach phase ends when the end effector is this fraction of the tolerance from the target
#: (the hold then has the rest of the tolerance as its margin) ...
REACH_FRACTION = 0.5
#: ... and the actor moves slower than this (‖q̇_i‖, rad/s and m/s): arriving fast overshoots.
REACH_SPEED = 0.05
#: The IK's own tolerance, a fraction of the action's (as the check's).
IK_FRACTION = 0.1
#: An actor's base is first brought this fraction of ε inside its Definition-1 disc (_settle).
SETTLE_FRACTION = 0.9
#: Spacing of the intermediate goals of the reach, in units of 1 / length_factor of γ_i's metric;
#: a goal is left half a spacing before it, so the next one starts ≤ 0.75 / f away.
WAYPOINT_STEP = 0.5
#: Longest time on one intermediate goal of the reach (_waypoints) [s].
WAYPOINT_TIME = 10.0
#: A release round (an agent leaves an action site without moving) lasts this many samples.
RELEASE_SAMPLES = 2

#: a terminal ``solve_ivp`` event of (t, y)
EventFn = Callable[[float, np.ndarray], float]
Goals = dict[str, np.ndarray]


@dataclass
class ActionRecord:
    """One action performed: who, what, where, in which round; ``t_reach`` (the hold begins),
    ``t_end`` (t_reach + duration, or where the run stopped), the target and tolerance, the end
    effector's frame, the largest error over the hold (``max_error``) and ``held`` (the
    guarantee ``end effector held`` was met for the whole duration)."""

    agent: str
    action: str
    region: str
    round: int
    t_start: float
    t_reach: float
    t_end: float
    duration: float
    target: list[float]
    tolerance: float
    frame: str
    max_error: float = float("nan")
    held: bool = False
    ik_error: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in d.items()}


class ActionRun(Protocol):
    """What an action round reads and sets of the run: :class:`ltlabs.sim.execute.Execution`
    (which imports this module, so it is described here, not imported)."""

    mission: Mission
    sim: SimulationOptions
    team: Team
    ctrl: TeamController
    names: tuple[str, ...]
    method: str
    progress: Callable[[int, int, float], None] | None
    c_true: np.ndarray
    pert: Perturbation
    q: list[np.ndarray]
    dq: list[np.ndarray]
    c_hat: np.ndarray
    t: float
    records: list[RoundRecord]
    violation: Violation | None
    current: tuple[TeamODE, RoundRecord] | None
    round_method: str
    round_stiffness: float | None
    action_records: list[ActionRecord]
    action_progress: tuple[int, int] | None

    def new_record(
        self, index: int, phase: str, sources: dict[str, str], targets: dict[str, str]
    ) -> tuple[RoundRecord, float]: ...

    def use_round(
        self,
        goals: Mapping[str, np.ndarray],
        sources: dict[str, str],
        targets: dict[str, str],
        q_now: Mapping[str, np.ndarray],
    ) -> None: ...

    def predict_start_torques(self, index: int) -> None: ...

    def check_samples(
        self, ode: TeamODE, ts: Sequence[float], ys: Sequence[np.ndarray], rr: RoundRecord
    ) -> np.ndarray: ...

    def close_round(
        self,
        rr: RoundRecord,
        ode: TeamODE | None,
        ended: str | None,
        y_end: np.ndarray | None,
        targets: dict[str, str],
    ) -> None: ...

    def arrival_event(self, targets: Mapping[str, str], movers: Any = None) -> EventFn: ...

    @staticmethod
    def guarantee_event(ode: TeamODE) -> EventFn: ...


def split_moves(
    moves: Mapping[str, tuple[str, str]], names: Sequence[str]
) -> tuple[dict[str, str], dict[str, str], dict[str, str]]:
    """A schedule round {agent: (from, to)} of plan states → (sources, targets) as regions and
    the actions {agent: action} performed in it (the target states that are sites)."""
    sources, targets, acts = {}, {}, {}
    for a in names:
        src, dst = moves[a]
        sources[a] = split_site(src)[0]
        targets[a], act = split_site(dst)
        if act is not None:
            acts[a] = act
    return sources, targets, acts


def round_kind(moves: Mapping[str, tuple[str, str]]) -> str:
    """How a schedule round is executed: ``"action"`` (some agent performs an action: an
    action round), ``"release"`` (nobody moves or acts, but an agent leaves an action site, so
    the word changes: a short round of :data:`RELEASE_SAMPLES` samples that reads the plain
    letters), ``"move"`` (some agent changes region: an ordinary round) or ``"idle"``."""
    if any(split_site(v)[1] is not None for _, v in moves.values()):
        return "action"
    if any(split_site(u)[0] != v for u, v in moves.values()):
        return "move"
    if any(u != v for u, v in moves.values()):
        return "release"
    return "idle"


def staying_next_sites(
    rest: Sequence[tuple[str, Mapping[str, tuple[str, str]]]], names: Sequence[str]
) -> set[str]:
    """``staying_next`` over plan states: the agents that stay in their region in the next
    round that is executed (an action round counts: its agents stay in their regions)."""
    for _phase, moves in rest:
        if round_kind(moves) in ("action", "move"):
            return {a for a in names if split_site(moves[a][0])[0] == split_site(moves[a][1])[0]}
    return set()


def action_letters(
    trace: Trace, letters: dict[str, list[str | None]]
) -> dict[str, list[str | None]]:
    """The executed letters (region names per sample, :func:`executed_letters
    <ltlabs.verification.words.executed_letters>`) with the action propositions: a sample in
    [t_reach, t_end] of an action the agent performed, in the action's region, reads the site
    ``region@action`` (its labels are the region's and the action's)."""
    recs = getattr(trace, "actions", None) or []
    if not recs:
        return letters
    t = np.asarray(trace.t, float)
    out = {a: list(v) for a, v in letters.items()}
    for r in recs:
        rec = r if isinstance(r, dict) else asdict(r)  # unrounded times
        row = out.get(rec["agent"])
        if row is None or len(row) != len(t):
            continue
        # summary.json rounds the times to 1 µs
        sel = np.flatnonzero((t >= rec["t_reach"] - 1e-6) & (t <= rec["t_end"] + 1e-6))
        for s in sel:
            if row[s] == rec["region"]:
                row[s] = site_name(rec["region"], rec["action"])
    return out


def _terminal(fn: EventFn) -> EventFn:
    fn.terminal = True  # type: ignore[attr-defined]
    fn.direction = -1  # type: ignore[attr-defined]
    return fn


class _Actor:
    """One acting agent of the round: robot, frame, target, its tolerance and duration."""

    def __init__(self, run: ActionRun, agent: str, action_name: str, region: str) -> None:
        m = run.mission
        self.agent, self.i = agent, run.names.index(agent)
        self.robot = run.team.robots[self.i]
        self.spec = action_of(m, action_name)
        self.region = region
        self.frame = end_effector_frame(self.robot, self.spec.end_effector)
        self.frame_name = self.spec.end_effector or self.robot.model.frames[self.frame].name
        self.target = action_target(m, self.spec, region)
        self.ik_error = float("nan")  # set when the goal is solved
        off = run.team.q_off
        self.q_at = slice(int(off[self.i]), int(off[self.i + 1]))
        nq = int(off[-1])
        self.v_at = slice(nq + int(off[self.i]), nq + int(off[self.i + 1]))

    def error(self, y: np.ndarray) -> float:
        p = end_effector_position(self.robot, y[self.q_at], self.frame)
        return float(np.linalg.norm(p - self.target))


def _ellipsoids(robot: Robot, q: np.ndarray) -> list[Ellipsoid]:
    """The robot's link ellipsoids at ``q``."""
    from ltlabs.geometry import Ellipsoid

    k = robot.kinematics(q)
    return [
        Ellipsoid(robot.link_semi_axes[n], k.rotations[n], k.centers[n])
        for n in range(len(robot.link_names))
    ]


def _goal_acceptor(run: ActionRun, actor: _Actor, goals: Goals) -> Callable[[np.ndarray], str]:
    """``accept(q)`` for the actor's IK: "" when ``q`` is a usable goal (goal_problem, its
    must-stay neighbours' goals within d_con − margin, goal_clearance from the other agents'
    goals), else why not."""
    from ltlabs.geometry import clearance

    m, g = run.mission, run.ctrl.gains
    robot = actor.robot
    others_regions = [r for r in m.regions if r.name != actor.region]
    i = run.names.index(actor.agent)
    partners = [
        (run.names.index(b), float(run.team.d_con[i, run.names.index(b)]))
        for b in m.neighbours[actor.agent]
    ]
    theirs = [
        e
        for j, a in enumerate(run.names)
        if a != actor.agent
        for e in _ellipsoids(run.team.robots[j], goals[a])
    ]

    def accept(q: np.ndarray) -> str:
        why = goal_problem(
            robot,
            q,
            regions=others_regions,
            workspace_radius=m.workspace.radius,
            min_manipulability=g.goal_min_manipulability,
        )
        if why:
            return why
        base = robot.base_position(q)
        for j, d_con in partners:  # must-stay neighbours: as goal placement keeps them
            far = float(
                np.linalg.norm(base - run.team.robots[j].base_position(goals[run.names[j]]))
            )
            if far > d_con - m.planner.connectivity_margin:
                return f"{far:.3f} m from {run.names[j]}'s goal (d_con {d_con:g} − margin)"
        mine = _ellipsoids(robot, q)
        gap = min((clearance(a, b) for a in mine for b in theirs), default=np.inf)
        if gap < g.goal_clearance:
            return f"{gap:.3f} m from another agent's goal (< goal_clearance {g.goal_clearance:g})"
        return ""

    return accept


def _solve_goal(
    run: ActionRun, actor: _Actor, goals: Goals, q_now: Mapping[str, np.ndarray]
) -> tuple[np.ndarray | None, str]:
    """The actor's goal configuration (module docstring), or None and why."""
    m, robot = run.mission, actor.robot
    centre, radius = goal_disc(
        m, actor.region, robot.d_B_bar, robot.base_height, run.ctrl.gains.epsilon
    )
    res = solve_ik(
        robot,
        actor.target,
        frame=actor.frame,
        disc=(centre, radius),
        q0=np.asarray(q_now[actor.agent], float),
        tol=IK_FRACTION * actor.spec.tolerance,
        accept=_goal_acceptor(run, actor, goals),
        seed=m.simulation.seed,
        starts=[goals[actor.agent]],  # the round's own goal: its base is placed connected
        nearest=np.sqrt(run.ctrl.round.scale2[actor.i]),  # γ_i's metric: least pull at the start
    )
    actor.ik_error = res.error
    if not res.ok:
        return None, (
            f"no goal configuration puts {actor.frame_name} within "
            f"{IK_FRACTION * actor.spec.tolerance:g} m of the target: nearest {res.error:.3f} m "
            f"({res.seeds} IK seeds){'; ' + res.reason if res.reason else ''}"
        )
    return res.q, ""


def run_action_round(
    run: ActionRun,
    index: int,
    n_rounds: int,
    phase: str,
    sources: dict[str, str],
    targets: dict[str, str],
    acts: Mapping[str, str],
) -> RoundRecord:
    """One round in which the agents of ``acts`` ({agent: action}) perform their actions, on the
    :class:`~ltlabs.sim.execute.Execution` ``run`` (module docstring). Appends the round record
    to ``run.records`` and the actions to ``run.action_records``; sets ``run.violation`` when a
    guarantee (``end effector held`` among them) is violated."""
    records = run.action_records
    run.action_progress = (index, n_rounds)
    rr, t_limit = run.new_record(index, phase, sources, targets)
    actors = [_Actor(run, a, act, targets[a]) for a, act in acts.items()]
    goals = _round_goals(run, actors, sources, targets, rr, t_limit)
    if goals is None:  # the round ended before its motion (run.violation says why)
        run.records.append(rr)
        return rr
    q_now = dict(zip(run.names, run.q, strict=True))
    run.use_round(goals, sources, targets, q_now)
    run.predict_start_torques(index)
    if run.progress is not None:
        run.progress(index, n_rounds, run.t)
    if actors:
        ode, status, y_end = _reach_and_hold(run, actors, rr, targets, t_limit, records)
    else:  # a release round: the letters change, nobody moves
        ode, ts, ys, ended = _integrate(run, [], run.t + RELEASE_SAMPLES * run.sim.sample_dt, rr)
        y_end = run.check_samples(ode, ts, ys, rr)
        _advance(run, ode, y_end, rr)
        status = "arrived" if ended is None else ended
    rr.c_tilde_final = {n: float(run.c_hat[i] - run.c_true[i]) for i, n in enumerate(run.names)}
    run.close_round(rr, ode, status, y_end, targets)
    run.records.append(rr)
    return rr


def _round_goals(
    run: ActionRun,
    actors: Sequence[_Actor],
    sources: dict[str, str],
    targets: dict[str, str],
    rr: RoundRecord,
    t_limit: float,
) -> Goals | None:
    """The round's goal configurations, the actors' solved by IK after they settle and with the
    waypoints driven; None when the round ended first (a violation; ``rr`` is closed)."""
    if actors:
        _settle(run, actors, sources, targets, rr)
        if run.violation is not None:
            run.close_round(rr, None, None, None, targets)
            return None
    q_now = dict(zip(run.names, run.q, strict=True))
    goals = goal_configurations(run.team, q_now, targets, gains=run.ctrl.gains, seed=run.sim.seed)
    for actor in actors:
        q_goal, why = _solve_goal(run, actor, goals, q_now)
        if q_goal is None:
            run.violation = Violation(
                actor.agent, float(run.t), "action reachable", f"{actor.spec.name}: {why}"
            )
            rr.status = "violated"
            return None
        goals[actor.agent] = q_goal
    if actors:
        _waypoints(run, actors, goals, sources, targets, q_now, rr, t_limit)
    if run.violation is not None:
        run.close_round(rr, None, None, None, targets)
        return None
    return goals


def _reach_and_hold(
    run: ActionRun,
    actors: Sequence[_Actor],
    rr: RoundRecord,
    targets: dict[str, str],
    t_limit: float,
    records: list[ActionRecord],
) -> tuple[TeamODE, str | None, np.ndarray]:
    """Drive until every actor's end effector is on its target and at rest (and the team at its
    goals), then hold for the longest duration; the holds go to ``records``. Returns (ode, the
    round's status, the final state)."""
    arrived = run.arrival_event(targets)

    def reached(t: float, y: np.ndarray) -> float:
        worst = max(
            max(
                a.error(y) / (REACH_FRACTION * a.spec.tolerance),
                float(np.linalg.norm(y[a.v_at])) / REACH_SPEED,
            )
            for a in actors
        )
        return max(arrived(t, y), worst - 1.0)

    ode, ts, ys, ended = _integrate(run, [_terminal(reached)], t_limit, rr)
    y_end = run.check_samples(ode, ts, ys, rr)
    _advance(run, ode, y_end, rr)
    t_reach = float(run.t)
    holds = _action_records(run, actors, rr, t_reach)
    if run.violation is None and ended == "reached":
        hold_for = max(a.spec.duration for a in actors)
        if hold_for > 0:
            ode, ts, ys, h_end = _integrate(run, [], run.t + hold_for, rr)
            y_end = run.check_samples(ode, ts, ys, rr)
            _advance(run, ode, y_end, rr)
            ended = "reached" if h_end is None else h_end
            hold_ts, hold_ys = ts, ys
        else:
            hold_ts, hold_ys = [t_reach], [y_end]
        _monitor_holds(run, actors, holds, np.asarray(hold_ts), hold_ys, t_reach)
    records.extend(holds)
    return ode, "arrived" if ended == "reached" else ended, y_end


def _action_records(
    run: ActionRun, actors: Sequence[_Actor], rr: RoundRecord, t_reach: float
) -> list[ActionRecord]:
    """One record per actor, reached at ``t_reach`` (the hold's end set by the monitor)."""
    return [
        ActionRecord(
            agent=a.agent,
            action=a.spec.name,
            region=a.region,
            round=len(run.records),
            t_start=rr.t_start,
            t_reach=t_reach,
            t_end=t_reach,
            duration=a.spec.duration,
            target=[float(x) for x in a.target],
            tolerance=a.spec.tolerance,
            frame=a.frame_name,
            ik_error=float(a.ik_error),
        )
        for a in actors
    ]


def _depth(run: ActionRun, actor: _Actor, y: np.ndarray) -> float:
    """How far inside its region's Definition-1 disc the actor's base is [m]."""
    r = run.mission.region(actor.region)
    base = actor.robot.base_position(y[actor.q_at])
    return float(rules.depth(base, r.center, r.radius, actor.robot.d_B_bar))


def _settle(
    run: ActionRun,
    actors: Sequence[_Actor],
    sources: dict[str, str],
    targets: dict[str, str],
    rr: RoundRecord,
) -> None:
    """Before the arm reaches: the round's own goals (:func:`goal_configurations`, bases ε inside
    the Definition-1 discs, joints kept) until every actor's base is :data:`SETTLE_FRACTION` × ε
    inside its disc. An agent arrives only STAY_DEPTH·ε inside a region it stays in, where the
    stay factor's gradient is ≈ 1/depth; the arm's distance to its goal multiplies it in τ_i
    (measured: 1.2·10⁶ N at 0.025 m on a planar arm, under the alarm from 0.09 m)."""
    depth_goal = SETTLE_FRACTION * run.ctrl.gains.epsilon
    y0 = np.concatenate([*run.q, *run.dq, run.c_hat])
    if all(_depth(run, a, y0) >= depth_goal for a in actors):
        return
    q_now = dict(zip(run.names, run.q, strict=True))
    goals = goal_configurations(run.team, q_now, targets, gains=run.ctrl.gains, seed=run.sim.seed)
    run.use_round(goals, sources, targets, q_now)

    def settled(t: float, y: np.ndarray) -> float:
        return max(depth_goal - _depth(run, a, y) for a in actors)

    ode, ts, ys, _ended = _integrate(
        run, [_terminal(settled)], rr.t_start + run.sim.max_time_per_round, rr
    )
    y_end = run.check_samples(ode, ts, ys, rr)
    _advance(run, ode, y_end, rr)


def _gamma_distance(run: ActionRun, actor: _Actor, q_from: Any, q_to: Any) -> float:
    """‖q_to − q_from‖ in the metric of the controller's γ_i for a round of this goal: base
    coordinates / L_i, joints d̄_B / L_i, L_i = max(length_factor × base distance, r_target)
    (:func:`ltlabs.control.round.round_setup`)."""
    g, robot = run.ctrl.gains, actor.robot
    dq = np.asarray(q_to, float) - np.asarray(q_from, float)
    nb = robot.n_base
    L = g.length or max(g.length_factor * float(np.linalg.norm(dq[:nb])), _radius(run, actor))
    w = np.full(robot.nq, robot.d_B_bar / L)
    w[:nb] = 1.0 / L
    return float(np.linalg.norm(w * dq))


def _radius(run: ActionRun, actor: _Actor) -> float:
    return float(run.mission.region(actor.region).radius)


def _waypoints(
    run: ActionRun,
    actors: Sequence[_Actor],
    goals: Goals,
    sources: dict[str, str],
    targets: dict[str, str],
    q_now: Mapping[str, np.ndarray],
    rr: RoundRecord,
    t_limit: float,
) -> None:
    """Intermediate goals on the straight line from each actor's configuration to its IK goal,
    each at most 1 / ``length_factor`` away in γ_i's metric: every sub-goal starts at
    γ_i ≤ 1/f², as an ordinary round does. (One jump to an IK goal 2 rad of arm motion away
    starts at γ_i ≈ 1.3; its pull, times a stay or singularity factor below 1, gave 2.7·10⁴ N on
    a planar arm and a predicted 4·10⁷ N on a spatial arm.) A sub-goal is left when the actors
    are within half a step of it, or after :data:`WAYPOINT_TIME` s."""
    step = WAYPOINT_STEP / run.ctrl.gains.length_factor
    final = {a.agent: np.asarray(goals[a.agent], float) for a in actors}
    start = {a.agent: np.asarray(q_now[a.agent], float) for a in actors}
    n = max(
        int(np.ceil(_gamma_distance(run, a, start[a.agent], final[a.agent]) / step)) for a in actors
    )
    for k in range(1, n):
        sub = dict(goals)
        for a in actors:
            sub[a.agent] = start[a.agent] + (k / n) * (final[a.agent] - start[a.agent])
        here = dict(zip(run.names, run.q, strict=True))
        run.use_round(sub, sources, targets, here)

        def near(t: float, y: np.ndarray, sub: Goals = sub) -> float:
            return max(
                _gamma_distance(run, a, y[a.q_at], sub[a.agent]) - 0.5 * step for a in actors
            )

        until = min(t_limit, run.t + WAYPOINT_TIME)
        ode, ts, ys, ended = _integrate(run, [_terminal(near)], until, rr)
        y_end = run.check_samples(ode, ts, ys, rr)
        _advance(run, ode, y_end, rr)
        if run.violation is not None or ended == "guarantee":
            if run.violation is None:
                i = int(np.argmin(ode.evaluate(np.array(y_end)).beta))
                run.violation = Violation(run.names[i], rr.t_end, "beta positive", "β_i reached 0")
            return


def _integrate(
    run: ActionRun, events: Sequence[EventFn], t_limit: float, rr: RoundRecord
) -> tuple[TeamODE, list[float], list[np.ndarray], str | None]:
    """solve_ivp from the run's state to ``t_limit`` with the guarantee event and ``events``;
    samples every ``sample_dt`` plus the terminal event's state."""
    sim, t0 = run.sim, run.t
    tick, report = run.action_progress, run.progress  # (index, n_rounds) of the round
    progress = None
    if report is not None and tick is not None:
        index, n_rounds = tick

        def progress(tt: float) -> None:
            report(index, n_rounds, tt)

    ode = TeamODE(run.ctrl, run.c_true, progress=progress, perturbation=run.pert)
    run.current = (ode, rr)
    y0 = np.concatenate([*run.q, *run.dq, run.c_hat])
    run.round_method, run.round_stiffness = choose_method(run.method, ode, t0, y0)
    ode.discard_pending()
    grid = t0 + np.arange(0.0, max(t_limit - t0, 0.0), sim.sample_dt)
    if t_limit - t0 <= 0:
        return ode, [float(t0)], [y0], None
    all_events = [run.guarantee_event(ode), *events]
    sol = solve_ivp(
        ode,
        (t0, t_limit),
        y0,
        method=accepting(run.round_method, ode),
        rtol=sim.rtol,
        atol=sim.atol,
        events=all_events,
        t_eval=np.append(grid, t_limit) if grid[-1] < t_limit - 1e-9 else grid,
    )
    ts, ys = [float(x) for x in sol.t], list(sol.y.T)
    ended = None
    for name, t_ev, y_ev in zip(
        ("guarantee", "reached")[: len(all_events)], sol.t_events, sol.y_events, strict=True
    ):
        if t_ev.size:
            ended = name
            ts.append(float(t_ev[0]))
            ys.append(y_ev[0])
            break
    if not ts:
        ts, ys = [float(t0)], [y0]
    rr.rhs_evaluations += ode.evaluations
    rr.rhs_seconds += ode.rhs_seconds
    rr.method, rr.stiffness = run.round_method, run.round_stiffness
    rr.t_end = ts[-1]
    return ode, ts, ys, ended


def _advance(run: ActionRun, ode: TeamODE, y_end: np.ndarray, rr: RoundRecord) -> None:
    """The run's state after an integration (``check_samples`` set ``rr.t_end`` to its last
    sample, or to the first violating one)."""
    q, dq, c_hat = ode.unpack(np.array(y_end))
    run.q, run.dq, run.c_hat = [x.copy() for x in q], [x.copy() for x in dq], c_hat.copy()
    run.t = float(rr.t_end)
    run.current = None


def _monitor_holds(
    run: ActionRun,
    actors: Sequence[_Actor],
    holds: Sequence[ActionRecord],
    ts: np.ndarray,
    ys: Sequence[np.ndarray],
    t_reach: float,
) -> None:
    """The guarantee ``end effector held``: every sample of [t_reach, t_reach + duration] within
    the tolerance (sets ``run.violation`` at the first sample that is not)."""
    for a, h in zip(actors, holds, strict=True):
        inside = ts <= t_reach + a.spec.duration + 1e-9
        errs = np.array([a.error(y) for y, ok in zip(ys, inside, strict=True) if ok])
        t_in = ts[inside]
        h.t_end = float(t_in[-1]) if t_in.size else t_reach
        h.max_error = float(errs.max()) if errs.size else a.error(ys[0])
        bad = np.flatnonzero(errs > a.spec.tolerance)
        h.held = bool(bad.size == 0 and h.t_end >= t_reach + a.spec.duration - 1e-6)
        if bad.size and run.violation is None:
            k = int(bad[0])
            run.violation = Violation(
                a.agent,
                float(t_in[k]),
                "end effector held",
                f"{a.spec.name} at {a.region}: {a.frame_name} {errs[k]:.4f} m from the target "
                f"(> tolerance {a.spec.tolerance:g} m) {t_in[k] - t_reach:.3f} s into the hold "
                f"of {a.spec.duration:g} s",
            )
