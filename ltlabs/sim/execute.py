"""Hybrid execution of a team plan (paper Section IV-B): every round of the plan is one run of the
continuous controller, ended when every agent is in its target region (Definition 1).

Rounds: the plan's prefix rounds, then its suffix cycle ``mission.simulation.suffix_repeats``
times; rounds in which no agent changes region are skipped. q̇ and ĉ carry over from one round to
the next (the paper's remark: the Lyapunov argument covers one transition; the monitors check
each round separately).

Per round: goal configurations (:mod:`ltlabs.sim.goals`), then ``solve_ivp`` with three terminal
conditions: ``arrived`` (every agent satisfies Definition 1, ‖p_B − p_k'‖ ≤ r_k' − d̄_B, one
that stays in its region next round ``STAY_DEPTH``·ε inside that),
``guarantee`` (some β_i ≤ 1e-200, i.e. the controller left its domain) and the time limit
``max_time_per_round``. Samples every ``sample_dt`` of the dense output (plus the event) are
checked by :class:`ltlabs.sim.monitors.Monitor`; the first violation ends the run.

A fourth terminal condition, ``stalled`` (:mod:`ltlabs.sim.recovery`), ends an attempt that
stopped progressing; the round is retried with new goals, then with an arrival order, and
finally (``simulation.stall.replan``) the rest of the task is replanned. Perturbations
(friction model, initial velocities, disturbance, sensing noise) are
:mod:`ltlabs.sim.perturbation`. Ctrl-C returns the trace so far, marked partial.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.integrate import solve_ivp

from ltlabs import rules
from ltlabs.control.controller import TeamController
from ltlabs.control.params import Gains, with_gains
from ltlabs.errors import GuaranteeViolation
from ltlabs.robots.team import build_team
from ltlabs.sim.actions import (
    ActionRecord,
    round_kind,
    run_action_round,
    split_moves,
    staying_next_sites,
)
from ltlabs.sim.dynamics import TeamODE, accepting
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.integrator import choose_method
from ltlabs.sim.monitors import (
    Monitor,
    lyapunov,
    lyapunov_samples,
    model_manipulability,
    task_energy,
)
from ltlabs.sim.perturbation import Perturbation, lyapunov_applies
from ltlabs.sim.recorder import Recorder
from ltlabs.sim.recovery import (
    GOAL_SEED_STRIDE,
    MAX_REPLANS,
    RETRIES,
    StallDetector,
    arrival_order,
    executed_history,
    retry_anchor,
)
from ltlabs.sim.trace import Event, RoundRecord, Trace, Violation

if TYPE_CHECKING:
    from ltlabs.control.evaluation import TeamEval
    from ltlabs.planning.results import TeamPlan
    from ltlabs.spec.model import Mission

#: a round of the schedule: {agent: (from, to)} (plan states: regions or action sites π@a)
Moves = dict[str, tuple[str, str]]
#: (phase, moves) of every round to execute
Schedule = list[tuple[str, Moves]]
#: progress(round index, number of rounds, simulated time)
Progress = Callable[[int, int, float], None]
#: agent → region name (a round's sources or targets)
Regions = dict[str, str]
#: a terminal ``solve_ivp`` event of (t, y)
EventFn = Callable[[float, np.ndarray], float]

log = logging.getLogger("ltlabs.sim")
LN_BETA_MIN = float(np.log(1e-200))
# An agent that stays in its region in the next round (source = target there) arrives only
# STAY_DEPTH·ε inside its target's Definition-1 disc, ‖p_B − p_k'‖ ≤ r_k' − d̄_B − STAY_DEPTH·ε
# (goals lie ε inside, so it is reached); the others on the disc itself (Definition 1, the
# paper's round end). The staying round then starts with the agent's stay factor
# (ltlabs.control.controller, β_i,stay ≈ 2 STAY_DEPTH·ε / (r − d̄_B)) away from 0: on the edge it
# would be 0 (β_i = 0), and its gradient, ≈ 1/depth, sets the input at that round's start
# (docs/robustness.md: ε/100 gave peaks of 2.5·10⁵ N).
STAY_DEPTH = 0.1
ROOT_TOL = rules.TOL  # m: the arrival event's root is found to rounding, a base there counts as in


def terminal_event(
    fn: Callable[[float, np.ndarray], float],
) -> Callable[[float, np.ndarray], float]:
    """``fn`` marked as a terminal ``solve_ivp`` event that fires when it crosses 0 downwards."""
    fn.terminal = True  # type: ignore[attr-defined]
    fn.direction = -1  # type: ignore[attr-defined]
    return fn


def schedule(mission: Mission, plan: TeamPlan) -> Schedule:
    """(phase, {agent: (from, to)}) of every round to execute, idle rounds included."""
    rounds = plan.rounds()
    n_p = getattr(plan, "num_prefix_rounds", len(rounds))
    out = [("prefix", r) for r in rounds[:n_p]]
    for _ in range(mission.simulation.suffix_repeats):
        out.extend(("suffix", r) for r in rounds[n_p:])
    return out


def staying_next(rest: Schedule, names: Sequence[str]) -> set[str]:
    """The agents that stay in their region (source = target) in the first round of ``rest``
    (schedule entries) in which some agent moves."""
    for _phase, moves in rest:
        if any(moves[a][0] != moves[a][1] for a in names):
            return {a for a in names if moves[a][0] == moves[a][1]}
    return set()


def execute(
    mission: Mission,
    plan: TeamPlan,
    *,
    progress: Progress | None = None,
    gains: Gains | None = None,
    method: str | None = None,
    replan: bool | None = None,
) -> Trace:
    """Execute every round of ``plan`` on the team's dynamics and return the :class:`Trace`.

    Parameters
    ----------
    mission : Mission
    plan : TeamPlan (``rounds()``, ``num_prefix_rounds``)
    progress : callable(round_index, n_rounds, t_sim), optional, called now and then
    gains : Gains, optional; the mission's controller options by default
    method : str, optional; ``solve_ivp`` method (default ``mission.simulation.method``)
    replan : bool, optional; replan the rest of the task when a stalled round cannot be
        recovered (default ``mission.simulation.replan``)

    A violated guarantee ends the run: ``trace.violation`` says which (agent, time, guarantee);
    :func:`raise_on_violation` turns it into :class:`GuaranteeViolation` (exit code 3).
    Ctrl-C (``KeyboardInterrupt``) does not lose the run: the trace so far is returned with
    ``partial = True`` and an ``"interrupt"`` event (the round in progress ends at the last state
    the integrator evaluated, with status ``"interrupted"``).
    """
    wall0 = time.perf_counter()
    run = Execution(mission, gains=gains, method=method, progress=progress)
    replan = mission.simulation.replan if replan is None else replan
    try:
        plan_rounds = schedule(mission, plan)
        k = 0
        while k < len(plan_rounds):
            index, (phase, moves) = k, plan_rounds[k]
            k += 1
            # plan states may be action sites π@a (ltlabs.sim.actions): regions + actions
            sources, targets, acts = split_moves(moves, run.names)
            kind = round_kind(moves)
            if kind == "idle":
                continue
            run.staying_next = staying_next_sites(plan_rounds[k:], run.names)
            at = (index + run.index_offset, len(plan_rounds), phase, sources, targets)
            rr = run.run_round(*at) if kind == "move" else run_action_round(run, *at, acts)
            if rr.status == "stalled":
                new = run.after_stall(rr, plan_rounds[k - 1 :], replan)
                if new is None:
                    break
                plan_rounds, k = new, 0
                continue
            if run.violation is not None:
                break
    except KeyboardInterrupt:
        run.interrupted()
    return run.trace(time.perf_counter() - wall0)


class Execution:
    """The state of one run (team, controller, monitors, the team state between rounds) and its
    named steps; :func:`execute` drives it round by round."""

    def __init__(
        self,
        mission: Mission,
        *,
        gains: Gains | None = None,
        method: str | None = None,
        progress: Progress | None = None,
    ) -> None:
        # one set of gains for the whole run: goals, replanning and the controller read it
        self.mission = mission = with_gains(mission, Gains.resolve(mission, gains))
        self.sim = sim = mission.simulation
        self.team = team = build_team(mission)
        self.ctrl = TeamController(team, gains)
        self.names = team.names
        self.method = method or sim.method
        self.progress = progress
        self.c_true = np.array([sim.friction_of(n) for n in self.names], float)
        self.q = team.start_configurations()
        self.pert = Perturbation(sim, team.n, self.ctrl.coord_agent, self.c_true)
        self.dq = self.pert.initial_velocities()
        self.c_hat = np.full(team.N, self.ctrl.gains.c_hat0)
        v_applies, v_why = lyapunov_applies(sim, self.ctrl.gains.sigma)
        self.monitor = Monitor(self.ctrl, check_lyapunov=v_applies)
        self.recorder = Recorder(self.ctrl)
        self.records: list[RoundRecord] = []
        self.events: list[Event] = []
        if not v_applies:
            self.events.append(
                Event("lyapunov unchecked", 0.0, -1, f"V recorded, not checked: {v_why}")
            )
        self.violation: Violation | None = None
        self.partial = False
        self.t = 0.0
        self.replans = 0
        self.index_offset = 0  # schedule indices of a replanned rest continue after the old ones
        self.staying_next: set[str] = set()  # agents arriving STAY_DEPTH·ε inside
        # (ode, RoundRecord) of the attempt being integrated
        self.current: tuple[TeamODE, RoundRecord] | None = None
        self.stay_reported: set[tuple[int, str]] = set()  # (round, agent) "stay unguaranteed"
        self.start_torques: list[dict[str, Any]] = []  # predicted ‖τ_i‖ at each round's start
        self.final_plan: TeamPlan | None = None  # set by a replan: the plan the run ended on
        self.action_records: list[ActionRecord] = []  # ltlabs.sim.actions
        self.action_progress: tuple[int, int] | None = None  # (index, n_rounds) of its round
        self.round_method: str = self.method
        self.round_stiffness: float | None = None

    def trace(self, wall: float) -> Trace:
        tr = self.recorder.trace(self.mission, self.c_true, self.records, self.violation, wall)
        tr.events = list(self.events)
        tr.partial = self.partial
        tr.replan_offset = self.index_offset
        tr.final_plan = self.final_plan  # the plan the run ended on (not saved)
        tr.start_torques = list(self.start_torques)  # predicted at each round start (summary)
        tr.actions = list(self.action_records)  # ltlabs.sim.actions (summary)
        return tr

    def event(self, kind: str, message: str, agents: Sequence[str] = ()) -> None:
        self.events.append(Event(kind, float(self.t), len(self.records), message, tuple(agents)))

    def new_record(
        self, index: int, phase: str, sources: Regions, targets: Regions
    ) -> tuple[RoundRecord, float]:
        """The record of a round starting now and the time by which it must end
        (``max_time_per_round`` from now): how every kind of round starts."""
        t = float(self.t)
        rr = RoundRecord(
            index=index, phase=phase, sources=sources, targets=targets, t_start=t, t_end=t
        )
        return rr, self.t + self.sim.max_time_per_round

    def run_round(
        self, index: int, n_rounds: int, phase: str, sources: Regions, targets: Regions
    ) -> RoundRecord:
        """One round: goals, integration to arrival, checks of every sample, the round record.
        A stalled attempt is retried (:data:`ltlabs.sim.recovery.RETRIES`) from where it
        stopped; after the last retry the round's status is ``"stalled"``."""
        rr, t_limit = self.new_record(index, phase, sources, targets)
        self.start_round(sources, targets)
        self.predict_start_torques(index)
        attempt, queue, ended = 0, None, None
        ode, y_end = None, np.concatenate([*self.q, *self.dq, self.c_hat])
        progress = self.progress
        while True:
            if progress is not None:
                progress(index, n_rounds, self.t)
            ode = TeamODE(
                self.ctrl,
                self.c_true,
                progress=(lambda tt: progress(index, n_rounds, tt)) if progress else None,
                perturbation=self.pert,
            )
            self.current = (ode, rr)
            movers = queue[:1] if queue else list(self.names)
            if t_limit - self.t < self.sim.sample_dt:  # the round's time is up
                ended = None
                break
            ended, stall, y_end = self.run_attempt(ode, rr, targets, movers, t_limit)
            if self.violation is not None:
                break
            if ended == "arrived" and queue:  # one agent of the arrival order is in: next one
                queue = [a for a in queue[1:] if not self.in_target(a, targets)]
                if queue:
                    self.hold_all_but(queue[0], sources, targets)
                    continue
                if not self.all_arrived(targets):
                    self.start_round(sources, targets, seed_offset=attempt)
                    queue = None
                    continue
                ended = "arrived"
            if ended != "stalled":
                break
            pending = [a for a in self.names if not self.in_target(a, targets)]
            self.event("stall", f"round {index}: {stall.reason}", pending)
            if attempt >= len(RETRIES):
                rr.status = "stalled"
                break
            attempt += 1
            queue = (
                self.retry(RETRIES[attempt - 1], index, attempt, pending, sources, targets) or queue
            )
        self.end_round(rr, ode, ended, y_end, targets, attempt)
        return rr

    def end_round(
        self,
        rr: RoundRecord,
        ode: TeamODE | None,
        ended: str | None,
        y_end: np.ndarray,
        targets: Regions,
        attempt: int,
    ) -> None:
        """The round's record: c̃ at its end, its status (unless it stalled) and, after
        retries, whether it recovered."""
        index = rr.index
        rr.c_tilde_final = {
            n: float(self.c_hat[i] - self.c_true[i]) for i, n in enumerate(self.names)
        }
        if rr.status != "stalled":
            self.close_round(rr, ode, ended, y_end, targets)
            # the stall is recovered when the round completes (arrived, no guarantee broken);
            # a torque status (``torque alarm`` / ``torque limit``) is about the inputs, not this
            if attempt and self.violation is None:
                self.event(
                    "recovered",
                    f"round {index} completed after {attempt} retr{'y' if attempt == 1 else 'ies'}",
                )
        self.records.append(rr)

    def run_attempt(
        self,
        ode: TeamODE,
        rr: RoundRecord,
        targets: Regions,
        movers: Sequence[str],
        t_limit: float,
    ) -> tuple[str | None, StallDetector, np.ndarray]:
        """Integrate one attempt of a round and check its samples; the team state moves to its
        end. Returns (how it ended, the stall if it stalled, the end state)."""
        ts, ys, ended, stall = self.integrate(ode, targets, movers, t_limit)
        rr.rhs_evaluations += ode.evaluations
        rr.rhs_seconds += ode.rhs_seconds
        rr.method, rr.stiffness = self.round_method, self.round_stiffness
        rr.t_end = ts[-1]
        y_end = self.check_samples(ode, ts, ys, rr)
        q, dq, c_hat = ode.unpack(np.array(y_end))
        self.q, self.dq, self.c_hat = ([x.copy() for x in q], [x.copy() for x in dq], c_hat.copy())
        self.t = rr.t_end
        self.current = None
        return ended, stall, y_end

    def retry(
        self,
        how: str,
        index: int,
        attempt: int,
        pending: Sequence[str],
        sources: Regions,
        targets: Regions,
    ) -> list[str] | None:
        """Retry ``attempt`` of a stalled round (:data:`ltlabs.sim.recovery.RETRIES`): new goals,
        or an arrival order (returned: the queue of agents, one moving at a time; else None,
        and the queue is kept)."""
        if how == "new goals":
            self.start_round(sources, targets, seed_offset=attempt)
            self.event(
                "retry",
                f"round {index}: new goal configurations (seed offset "
                f"{attempt * GOAL_SEED_STRIDE})",
                pending,
            )
            return None
        dist = [-self.target_depth(a, targets) for a in self.names]
        queue = arrival_order(self.names, dist, [a in pending for a in self.names])
        self.event("retry", f"round {index}: arrival order {' → '.join(queue)}", pending)
        self.hold_all_but(queue[0], sources, targets)
        return queue

    def predict_start_torques(self, index: int) -> None:
        """The controller's ‖τ_i‖ at the round's start and what drives it
        (:mod:`ltlabs.sim.start_torque`): logged, kept for the summary (``start_torques``), and
        an event ``start torque`` for the agents predicted over ``simulation.torque_alarm``."""
        from ltlabs.sim.start_torque import predict_start_torques

        preds = predict_start_torques(self.ctrl, self.q, self.dq, self.c_hat, self.sim.torque_alarm)
        self.start_torques.append({"round": index, "agents": [p.to_dict() for p in preds]})
        log.info("round %d start: predicted %s", index, "; ".join(p.text() for p in preds))
        over = [p for p in preds if p.over_alarm]
        if over:
            self.event("start torque", "; ".join(p.text() for p in over), [p.agent for p in over])

    def arrival_depth(self, a: str) -> float:
        """How far inside its target's Definition-1 disc agent a arrives (``STAY_DEPTH``)."""
        return STAY_DEPTH * float(self.ctrl.gains.epsilon) if a in self.staying_next else 0.0

    def in_target(self, a: str, targets: Mapping[str, str]) -> bool:
        """Arrived (:meth:`arrival_depth` inside the target's Definition-1 disc, to 1e-9 m: the
        arrival event's root is found to rounding)."""
        return self.target_depth(a, targets) >= self.arrival_depth(a) - ROOT_TOL

    def in_region(self, a: str, region: str) -> bool:
        """Definition 1 for agent a in ``region`` (to the arrival event's rounding)."""
        return self.target_depth(a, {a: region}) >= -ROOT_TOL

    def all_arrived(self, targets: Mapping[str, str]) -> bool:
        return all(self.in_target(a, targets) for a in self.names)

    def target_depth(self, a: str, targets: Mapping[str, str]) -> float:
        """(r_k' − d̄_B) − ‖p_B − p_k'‖: ≥ 0 when agent a is in its target (Definition 1)."""
        i = self.names.index(a)
        reg = self.mission.region(targets[a])
        p = self.team.robots[i].base_position(self.q[i])
        return float(rules.depth(p, reg.center, reg.radius, self.team.d_B[i]))

    def hold_all_but(self, mover: str, sources: Regions, targets: Regions) -> None:
        """Goals of an arrival-order step: ``mover`` to its goal, every other agent holds its
        current configuration."""
        q_now = dict(zip(self.names, self.q, strict=True))
        goals = goal_configurations(self.team, q_now, targets, gains=self.ctrl.gains)
        goals = {a: (goals[a] if a == mover else np.array(q_now[a])) for a in self.names}
        self.use_round(goals, sources, targets, q_now)

    def use_round(
        self,
        goals: Mapping[str, np.ndarray],
        sources: Regions,
        targets: Regions,
        q_now: Mapping[str, np.ndarray],
    ) -> None:
        """The round set-up (:func:`ltlabs.control.round.round_setup`: from ``q_now`` it decides
        which staying agents get their stay guaranteed), given to the controller and the
        monitors; a staying agent without it is an event."""
        setup = self.ctrl.round_setup(goals, sources, targets, q_now)
        self.ctrl.start_round(setup)
        self.monitor.start_round(setup)
        for a in setup.stay_dropped:
            if (len(self.records), a) in self.stay_reported:
                continue  # an attempt of the same round: said once
            self.stay_reported.add((len(self.records), a))
            self.event(
                "stay unguaranteed",
                f"{a} starts the round on the edge of {sources[a]}'s Definition-1 disc: no "
                "stay factor, its staying in the region is not guaranteed",
                (a,),
            )

    def after_stall(self, rr: RoundRecord, rest: Schedule, replan: bool) -> Schedule | None:
        """A round stalled after its retries: the rest of the task replanned (the new
        schedule), or None when the run ends here (replanning off, ``MAX_REPLANS`` reached, or
        no new plan)."""
        if not replan:
            self.give_up(rr)
            return None
        if self.replans >= MAX_REPLANS:
            self.give_up(rr, f"stalled again after {MAX_REPLANS} replans")
            return None
        self.replans += 1
        return self.replan(rest, rr)

    def give_up(self, rr: RoundRecord, why: str = "replanning off") -> None:
        """A stalled round that is not replanned ends the run like a timeout."""
        self.violation = Violation(
            "team",
            rr.t_end,
            "time limit",
            f"round {rr.index} stalled and was not recovered ({why})",
        )
        rr.status = "timeout"

    def replan(self, rest: Schedule, rr: RoundRecord) -> Schedule | None:
        """A new schedule for the rest of the task from the team's current regions and the
        reached automaton states; None (and the run ends as timed out) when there is none."""
        from ltlabs.errors import PlanningError
        from ltlabs.planning import plan_mission

        names = self.names
        start = dict(self.records[0].sources) if self.records else dict(rr.sources)
        hist = executed_history(self.records, start, names)
        # an agent in transit counts as still in the round's source region (where it came from)
        current = {}
        for a in names:
            inside = [r.name for r in self.mission.regions if self.in_region(a, r.name)]
            current[a] = inside[0] if inside else rr.sources[a]
        for a in names:
            if hist[a][-1] != current[a]:
                hist[a].append(current[a])
        n = max(len(h) for h in hist.values())
        for a in names:  # one length: an agent that did not move repeats its letter
            hist[a] += [hist[a][-1]] * (n - len(hist[a]))
        try:
            plan = plan_mission(self.mission, history=hist)
        except (PlanningError, TypeError) as exc:
            self.event("replan", f"no new plan from {current}: {exc}")
            self.give_up(rr, "no new plan")
            return None
        self.event(
            "replan",
            f"new plan from {current} (cost {plan_cost_of(plan):g}, {len(plan.rounds())} rounds)",
            names,
        )
        self.index_offset = rr.index + 1
        self.final_plan = plan
        return schedule(self.mission, plan)

    def interrupted(self) -> None:
        """Ctrl-C: close the round in progress at the last state the integrator evaluated."""
        self.partial = True
        if self.current is not None:
            ode, rr = self.current
            y = getattr(ode, "last_rhs_y", None)
            if y is not None:
                y = np.array(y)
                qs, dqs, ch = ode.unpack(y)
                ev = ode.evaluate(y)
                t = float(getattr(ode, "last_t", rr.t_end))
                V = lyapunov(self.ctrl, qs, dqs, ch, self.c_true, ev.phi)
                self.recorder.add(t, len(self.records), qs, dqs, ch, ev, V)
                rr.t_end = t
                rr.min_beta = {
                    n: min(rr.min_beta.get(n, np.inf), float(ev.beta[i]))
                    for i, n in enumerate(self.names)
                }
                rr.c_tilde_final = {
                    n: float(ch[i] - self.c_true[i]) for i, n in enumerate(self.names)
                }
                self.t = t
            rr.status = "interrupted"
            self.records.append(rr)
            self.current = None
        self.event("interrupt", "interrupted (Ctrl-C): the trace ends here")

    def start_round(self, sources: Regions, targets: Regions, seed_offset: int = 0) -> None:
        """Goal configurations of the round; the controller's and monitors' round constants.
        ``seed_offset`` > 0 (a retry): other goal points, the ones the sampler finds nearest to a
        random point of each target disc instead of nearest to the agent (the sampler's first
        choice, which a stalled agent would get again)."""
        q_now = dict(zip(self.names, self.q, strict=True))
        seed = self.sim.seed + GOAL_SEED_STRIDE * seed_offset
        near = q_now
        if seed_offset:
            # new anchors only for the agents outside their target's Definition-1 disc: one that
            # is inside but short of its arrival depth keeps its goal (a random anchor sent a
            # staying agent across its region into its stay factor's edge, 10⁷ N)
            pending = [a for a in self.names if not self.in_region(a, targets[a])]
            rng = np.random.default_rng(seed)
            near = retry_anchor(self.team, q_now, targets, rng, pending)
        goals = goal_configurations(self.team, near, targets, gains=self.ctrl.gains, seed=seed)
        self.use_round(goals, sources, targets, q_now)

    def arrival_event(
        self, targets: Mapping[str, str], movers: Collection[str] | None = None
    ) -> EventFn:
        """max_i (‖p_B − p_k'‖ − (r_k' − d̄_B − δ_i)) over ``movers`` (all agents by default),
        δ_i = :meth:`arrival_depth`: crosses 0 downwards when the last of them arrives
        (Definition 1; δ_i inside for an agent that stays next round)."""
        mission, team = self.mission, self.team
        tgt_c = [np.asarray(mission.region(targets[a]).center, float) for a in self.names]
        tgt_r = [
            rules.definition1_radius(mission.region(targets[a]).radius, d) - self.arrival_depth(a)
            for a, d in zip(self.names, team.d_B, strict=True)
        ]
        who = [i for i, a in enumerate(self.names) if movers is None or a in movers]
        # p_B of the movers in one array op (evaluated on every step): the robot contract puts
        # the base x, y first in q_i; the rest of p_B (3-D: the base height) is constant
        base = np.array([team.robots[i].base_position(np.zeros(team.n[i])) for i in who])
        x_at = np.asarray(team.q_off, int)[who]
        centre = np.array([tgt_c[i] for i in who])
        radius = np.array([tgt_r[i] for i in who])

        def arrived(t: float, y: np.ndarray) -> float:
            base[:, 0] = y[x_at]
            base[:, 1] = y[x_at + 1]
            return float(np.max(np.sqrt(np.sum((base - centre) ** 2, axis=1)) - radius))

        return terminal_event(arrived)

    @staticmethod
    def guarantee_event(ode: TeamODE) -> EventFn:
        """ln min_i β_i − ln 1e-200: crosses 0 when the controller leaves its domain."""

        def guarantee(t: float, y: np.ndarray) -> float:
            ev = ode.evaluate(y)
            with np.errstate(divide="ignore"):
                lb = np.log(np.maximum(ev.beta, 0.0))
            return max(float(np.min(lb)), 2.0 * LN_BETA_MIN) - LN_BETA_MIN

        return terminal_event(guarantee)

    def stall_event(self, ode: TeamODE, targets: Regions) -> StallDetector:
        """The ``stalled`` terminal event of :mod:`ltlabs.sim.recovery` for this attempt."""
        ctrl, sim, off = self.ctrl, self.sim, self.team.q_off
        nq = int(off[-1])
        arrived = self.arrival_event(targets)
        per = [self.arrival_event(targets, [a]) for a in self.names]

        def V_of(y: np.ndarray) -> float:
            # progress is measured on Σ φ_i + ½ q̇ᵀMq̇, V without c̃²/(2σ): that term does not
            # vanish on arrival (ĉ only grows) and hid real progress (patrol, round 4: 72 of
            # V = 75.5 J while φ fell by half in 10 s, a stall was declared 0.09 s before arrival)
            qs, dqs, _ch = ode.unpack(y)
            return task_energy(ctrl, qs, dqs, ode.evaluate(y).phi)

        def speeds_of(y: np.ndarray) -> np.ndarray:  # ‖q̇_i‖ of every agent
            v = y[nq : 2 * nq]
            return np.sqrt(np.add.reduceat(v * v, np.asarray(off[:-1], int)))

        def pending(y: np.ndarray) -> np.ndarray:
            if arrived(0.0, y) <= 0.0:
                return np.zeros(self.team.N, bool)
            return np.array([f(0.0, y) > 0.0 for f in per])

        return StallDetector(
            self.t,
            V_of,
            speeds_of,
            pending,
            window=sim.stall_window,
            progress=sim.stall_progress,
            speed=sim.stall_speed,
        )

    def integrate(
        self,
        ode: TeamODE,
        targets: Regions,
        movers: Sequence[str] | None = None,
        t_limit: float | None = None,
    ) -> tuple[list[float], list[np.ndarray], str | None, StallDetector]:
        """solve_ivp of the round (or of one attempt of it, until ``t_limit``); the samples every
        ``sample_dt`` plus the terminal event's state, how it ended (``arrived``, ``guarantee``,
        ``stalled`` or None: time limit) and the stall detector."""
        sim, t0 = self.sim, self.t
        y0 = np.concatenate([*self.q, *self.dq, self.c_hat])
        t_limit = t0 + sim.max_time_per_round if t_limit is None else t_limit
        # simulation.method, or RK45 / LSODA by the stiffness at the attempt's start
        self.round_method, self.round_stiffness = choose_method(self.method, ode, t0, y0)
        ode.discard_pending()  # the probes' perturbed states are no step of the trajectory
        stall = self.stall_event(ode, targets)
        # samples on the attempt's grid (every sample_dt from its start)
        grid = np.arange(0.0, t_limit - t0, sim.sample_dt)
        sol = solve_ivp(
            ode,
            (t0, t_limit),
            y0,
            method=accepting(self.round_method, ode),
            rtol=sim.rtol,
            atol=sim.atol,
            events=[self.arrival_event(targets, movers), self.guarantee_event(ode), stall],
            t_eval=t0 + grid,
        )
        ts, ys = [float(x) for x in sol.t], list(sol.y.T)
        ended = None
        for name, t_ev, y_ev in zip(
            ("arrived", "guarantee", "stalled"), sol.t_events, sol.y_events, strict=True
        ):
            if t_ev.size:
                ended = name
                ts.append(float(t_ev[0]))
                ys.append(y_ev[0])
                break
        if not ts:  # an attempt that ended at once (an event at t0)
            ts, ys = [float(t0)], [y0]
        return ts, ys, ended, stall

    def check_samples(
        self, ode: TeamODE, ts: Sequence[float], ys: Sequence[np.ndarray], rr: RoundRecord
    ) -> np.ndarray:
        """Record and monitor every sample; fill the round's minima and maxima. Returns the
        state the round ends in (the first violating sample, or the last one).

        The controller's evaluation (τ, β, φ, link poses) is per sample; V, det J Jᵀ (from the
        robot model, not the controller's, which caches a constant one) and every monitor run
        on all samples at once (:meth:`Monitor.check_samples`)."""
        robots, off, N = self.team.robots, self.team.q_off, self.team.N
        evs = [ode.evaluate(y) for y in ys]
        Y = np.array(ys, float)
        q = [Y[:, off[i] : off[i + 1]] for i in range(N)]
        dq = [Y[:, ode.nq + off[i] : ode.nq + off[i + 1]] for i in range(N)]
        beta = np.array([ev.beta for ev in evs])
        phi = np.array([ev.phi for ev in evs])
        V = lyapunov_samples(self.ctrl, q, dq, Y[:, 2 * ode.nq : 2 * ode.nq + N], self.c_true, phi)
        manip = np.stack([model_manipulability(r, qi) for r, qi in zip(robots, q, strict=True)], 1)
        chk = self.monitor.check_samples(
            np.asarray(ts, float),
            np.array([ev.centers for ev in evs]),
            np.array([ev.rotations for ev in evs]),
            np.array([ev.base for ev in evs]),
            beta,
            manip,
            V,
        )
        end = chk.end
        round_index = len(self.records)
        for k in range(end + 1):
            qs, dqs, ch = ode.unpack(ys[k])
            self.recorder.add(ts[k], round_index, qs, dqs, ch, evs[k], float(V[k]))
        rr.min_clearance = min(rr.min_clearance, chk.min_clearance)
        rr.min_connectivity_margin = min(rr.min_connectivity_margin, chk.min_connectivity_margin)
        if chk.violation is not None:
            self.violation = chk.violation
            rr.t_end = ts[end]
        self.round_extrema(rr, ode, ts, evs[: end + 1], beta[: end + 1])
        return ys[end]

    def round_extrema(
        self,
        rr: RoundRecord,
        ode: TeamODE,
        ts: Sequence[float],
        evs: Sequence[TeamEval],
        beta: np.ndarray,
    ) -> None:
        """min β_i, max ‖τ_i‖ (and when) and the saturation count of the round's record, over
        the checked samples ``evs`` (and their β) and the integration's peak stage, accumulated
        over every attempt of the round (a retried round has several)."""
        names, off = self.names, self.team.q_off
        tau = np.array([ev.tau_all for ev in evs])
        tau_norm = np.stack(
            [np.linalg.norm(tau[:, off[i] : off[i + 1]], axis=1) for i in range(self.team.N)], 1
        )
        min_beta = beta.min(axis=0)
        rr.min_beta = {
            n: min(rr.min_beta.get(n, np.inf), float(min_beta[i])) for i, n in enumerate(names)
        }
        max_tau = np.maximum(tau_norm.max(axis=0), ode.peak_tau)
        # when: the integration's peak stage, or the sample if a sample is as high
        at = np.where(
            tau_norm.max(axis=0) >= ode.peak_tau,
            np.asarray(ts, float)[np.argmax(tau_norm, axis=0)],
            ode.peak_tau_t,
        )
        for i, n in enumerate(names):
            if float(max_tau[i]) > rr.max_tau.get(n, -1.0):
                rr.max_tau_time[n] = float(at[i])
        rr.max_tau = {
            n: max(rr.max_tau.get(n, 0.0), float(max_tau[i])) for i, n in enumerate(names)
        }
        rr.tau_saturated = {
            n: rr.tau_saturated.get(n, 0) + int(ode.saturated[i]) for i, n in enumerate(names)
        }

    def close_round(
        self,
        rr: RoundRecord,
        ode: TeamODE | None,
        ended: str | None,
        y_end: np.ndarray | None,
        targets: Regions,
    ) -> None:
        """The round's status: ``ok``, ``violated`` (a guarantee, or β reached 0) or ``timeout``."""
        if self.violation is None and ended != "arrived":
            if ended == "guarantee":
                assert ode is not None  # "guarantee" is how an integration ended
                i = int(np.argmin(ode.evaluate(np.array(y_end)).beta))
                self.violation = Violation(
                    self.names[i], rr.t_end, "beta positive", "β_i reached 0"
                )
            else:
                self.violation = Violation(
                    "team",
                    rr.t_end,
                    "time limit",
                    f"round {rr.index} did not end within {self.sim.max_time_per_round} s "
                    f"(targets {targets})",
                )
        rr.status = "ok" if self.violation is None else "violated"
        if self.violation is not None and self.violation.guarantee == "time limit":
            rr.status = "timeout"
        if rr.status == "ok" and any(rr.tau_saturated.values()):
            rr.status = "torque limit"
        elif rr.status == "ok" and max(rr.max_tau.values(), default=0.0) > self.sim.torque_alarm:
            rr.status = "torque alarm"


def plan_cost_of(plan: TeamPlan) -> float:
    cost: Any = plan.cost
    return float(cost.total) if hasattr(cost, "total") else float(cost)


def raise_on_violation(trace: Trace) -> Trace:
    """Raise :class:`GuaranteeViolation` (exit code 3) if the run violated a guarantee."""
    v = trace.violation
    if v is not None:
        raise GuaranteeViolation(
            f"{v.guarantee} violated by {v.agent} at t = {v.time:.3f} s: {v.message}",
            agent=v.agent,
            time=v.time,
            guarantee=v.guarantee,
        )
    return trace
