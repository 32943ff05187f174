"""Hybrid execution of a team plan (paper Section IV-B): every round of the plan is one run of the
continuous controller, ended when every agent is in its target region (Definition 1).

Rounds: the plan's prefix rounds, then its suffix cycle ``mission.simulation.suffix_repeats``
times; rounds in which no agent changes region are skipped. q̇ and ĉ carry over from one round to
the next (the paper's remark: the Lyapunov argument covers one transition; the monitors check
each round separately).

Per round: goal configurations (:mod:`ltlabs.sim.goals`), then ``solve_ivp`` with three terminal
conditions: ``arrived`` (every agent satisfies Definition 1, ‖p_B − p_k'‖ ≤ r_k' − d̄_B),
``guarantee`` (some β_i ≤ 1e-200, i.e. the controller left its domain) and the time limit
``max_time_per_round``. Samples every ``sample_dt`` of the dense output (plus the event) are
checked by :class:`ltlabs.sim.monitors.Monitor`; the first violation ends the run.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from ltlabs.control.controller import TeamController
from ltlabs.control.params import Gains
from ltlabs.errors import GuaranteeViolation
from ltlabs.robots import build_robot
from ltlabs.sim.dynamics import TeamODE
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.monitors import Monitor
from ltlabs.sim.perturbation import Perturbation, lyapunov_applies
from ltlabs.sim.trace import Event, RoundRecord, Trace, Violation

LN_BETA_MIN = np.log(1e-200)


def schedule(mission, plan) -> list[tuple[str, dict[str, tuple[str, str]]]]:
    """(phase, {agent: (from, to)}) of every round to execute, idle rounds included."""
    rounds = plan.rounds()
    n_p = getattr(plan, "num_prefix_rounds", len(rounds))
    out = [("prefix", r) for r in rounds[:n_p]]
    for _ in range(mission.simulation.suffix_repeats):
        out.extend(("suffix", r) for r in rounds[n_p:])
    return out


def build_team(mission, gains: Gains | None = None):
    """The robots and the :class:`TeamController` of a mission."""
    robots = [build_robot(a.robot, mission.workspace.dim) for a in mission.agents]
    return robots, TeamController(mission, robots, gains)


def lyapunov(ctrl, q, dq, c_hat, c_true, phi):
    """V = Σ φ_i + ½ q̇_iᵀ M_i q̇_i + c̃_i² / (2σ_i) (paper, proof of the theorem).

    With σ = 0 (no adaptation, ĉ constant) the last term is dropped: V is then only recorded,
    the paper's argument does not cover that case (:func:`lyapunov_applies`)."""
    kin = sum(
        0.5 * float(v @ r.mass_matrix(qi) @ v) for r, qi, v in zip(ctrl.robots, q, dq, strict=True)
    )
    if ctrl.gains.sigma <= 0.0:
        return float(np.sum(phi)) + kin
    ct = np.asarray(c_hat) - c_true
    return float(np.sum(phi)) + kin + float(np.sum(ct * ct)) / (2.0 * ctrl.gains.sigma)


class _Recorder:
    def __init__(self, ctrl):
        self.ctrl = ctrl
        self.rows = {k: [] for k in ("t", "round", "c_hat", "beta", "gamma", "V", "lc", "lr")}
        self.q = [[] for _ in range(ctrl.N)]
        self.dq = [[] for _ in range(ctrl.N)]
        self.tau = [[] for _ in range(ctrl.N)]

    def add(self, t, r, q, dq, c_hat, ev, V):
        R = self.rows
        R["t"].append(t)
        R["round"].append(r)
        R["c_hat"].append(np.array(c_hat))
        R["beta"].append(ev.beta)
        R["gamma"].append(ev.gamma)
        R["V"].append(V)
        R["lc"].append(ev.centers)
        R["lr"].append(ev.rotations)
        for i, tau in enumerate(ev.tau):
            self.q[i].append(np.array(q[i]))
            self.dq[i].append(np.array(dq[i]))
            self.tau[i].append(tau)

    def trace(self, mission, c_true, rounds, violation, wall):
        c, R, N = self.ctrl, self.rows, self.ctrl.N
        names = mission.agent_names
        d = c.dim

        def arr(key, shape):
            return np.array(R[key]) if R[key] else np.zeros((0, *shape))

        return Trace(
            agents=tuple(names),
            t=np.array(R["t"], float),
            round=np.array(R["round"], int),
            q={n: np.array(self.q[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            dq={n: np.array(self.dq[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            tau={n: np.array(self.tau[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            c_hat=arr("c_hat", (N,)),
            c_true=np.asarray(c_true, float),
            beta=arr("beta", (N,)),
            gamma=arr("gamma", (N,)),
            V=np.array(R["V"], float),
            link_center=arr("lc", (c.Lt, d)),
            link_rotation=arr("lr", (c.Lt, d, d)),
            link_semi_axes=c.semi.copy(),
            link_agent=c.link_agent.copy(),
            link_name=tuple(
                f"{n}/{ln}" for n, r in zip(names, c.robots, strict=True) for ln in r.link_names
            ),
            rounds=rounds,
            violation=violation,
            wall_seconds=wall,
        )


def execute(mission, plan, *, progress=None, gains: Gains | None = None, method=None) -> Trace:
    """Execute every round of ``plan`` on the team's dynamics and return the :class:`Trace`.

    Ctrl-C (``KeyboardInterrupt``) does not lose the run: the trace so far is returned with
    ``partial = True`` and an ``"interrupt"`` event (the round in progress ends at the last state
    the integrator evaluated, with status ``"interrupted"``).

    Parameters
    ----------
    mission : Mission
    plan : TeamPlan (``rounds()``, ``num_prefix_rounds``)
    progress : callable(round_index, n_rounds, t_sim), optional, called now and then
    gains : Gains, optional; the mission's controller options by default
    method : str, optional; ``solve_ivp`` method (default ``mission.simulation.method``)

    A violated guarantee ends the run: ``trace.violation`` says which (agent, time, guarantee);
    :func:`raise_on_violation` turns it into :class:`GuaranteeViolation` (exit code 3).
    """
    state: dict = {}
    try:
        return _execute(mission, plan, progress, gains, method, state)
    except KeyboardInterrupt:
        return _interrupted_trace(mission, state)


def _interrupted_trace(mission, state) -> Trace:
    """The trace of a run stopped by Ctrl-C, up to the last state the integrator evaluated."""
    if "rec" not in state:
        raise KeyboardInterrupt  # before anything was simulated: nothing to keep
    rec, records, log, ctrl = state["rec"], state["records"], state["log"], state["ctrl"]
    t_stop = records[-1].t_end if records else 0.0
    ode, meta = state.get("ode"), state.get("round")
    if ode is not None and meta is not None and getattr(ode, "last_rhs_y", None) is not None:
        index, phase, sources, targets, t0 = meta
        if not records or records[-1].index != index:
            y = np.array(ode.last_rhs_y)
            qs, dqs, ch = ode.unpack(y)
            ev = ode.evaluate(y)
            t_stop = float(getattr(ode, "last_t", t0))
            rec.add(
                t_stop,
                len(records),
                qs,
                dqs,
                ch,
                ev,
                lyapunov(ctrl, qs, dqs, ch, state["c_true"], ev.phi),
            )
            names = mission.agent_names
            records.append(
                RoundRecord(
                    index=index,
                    phase=phase,
                    sources=sources,
                    targets=targets,
                    t_start=float(t0),
                    t_end=t_stop,
                    status="interrupted",
                    rhs_evaluations=ode.evaluations,
                    min_beta={n: float(ev.beta[i]) for i, n in enumerate(names)},
                    max_tau={n: float(np.linalg.norm(ev.tau[i])) for i, n in enumerate(names)},
                    c_tilde_final={
                        n: float(ch[i] - state["c_true"][i]) for i, n in enumerate(names)
                    },
                )
            )
    log.append(
        Event("interrupt", t_stop, len(records) - 1, "interrupted (Ctrl-C): the trace ends here")
    )
    trace = rec.trace(mission, state["c_true"], records, None, time.perf_counter() - state["wall0"])
    trace.events = log
    trace.partial = True
    return trace


def _execute(mission, plan, progress, gains, method, state) -> Trace:
    wall0 = time.perf_counter()
    sim = mission.simulation
    robots, ctrl = build_team(mission, gains)
    names = mission.agent_names
    N = len(names)
    c_true = np.array([sim.friction_of(n) for n in names], float)
    q = [
        r.q_from(a.start_base, a.start_joints) for r, a in zip(robots, mission.agents, strict=True)
    ]
    pert = Perturbation(sim, ctrl.n, ctrl.coord_agent, c_true)
    dq = pert.initial_velocities()
    c_hat = np.full(N, ctrl.gains.c_hat0)
    v_applies, v_why = lyapunov_applies(sim, ctrl.gains.sigma)
    monitor = Monitor(mission, ctrl, check_lyapunov=v_applies)
    log: list[Event] = []
    if not v_applies:
        log.append(Event("lyapunov unchecked", 0.0, -1, f"V recorded, not checked: {v_why}"))
    rec = _Recorder(ctrl)
    records: list[RoundRecord] = []
    state.update(rec=rec, records=records, log=log, ctrl=ctrl, c_true=c_true, wall0=wall0)
    violation = None
    plan_rounds = schedule(mission, plan)
    n_rounds = len(plan_rounds)
    t0 = 0.0
    for index, (phase, moves) in enumerate(plan_rounds):
        sources = {a: moves[a][0] for a in names}
        targets = {a: moves[a][1] for a in names}
        if all(sources[a] == targets[a] for a in names):
            continue
        goals = goal_configurations(mission, robots, dict(zip(names, q, strict=True)), targets)
        ctrl.set_round(goals, sources, targets, dict(zip(names, q, strict=True)))
        monitor.new_round(sources, targets)
        ri = len(records)
        if progress is not None:
            progress(index, n_rounds, t0)
        ode = TeamODE(
            ctrl,
            c_true,
            progress=(lambda tt, _i=index: progress(_i, n_rounds, tt)) if progress else None,
            perturbation=pert,
        )
        state.update(ode=ode, round=(index, phase, sources, targets, t0))
        tgt_c = [np.asarray(mission.region(targets[a]).center, float) for a in names]
        tgt_r = [
            mission.region(targets[a]).radius - r.d_B_bar
            for a, r in zip(names, robots, strict=True)
        ]

        def arrived(t, y, _c=tgt_c, _r=tgt_r):
            return max(
                float(np.linalg.norm(r.base_position(y[ctrl.q_off[i] : ctrl.q_off[i + 1]]) - _c[i]))
                - _r[i]
                for i, r in enumerate(robots)
            )

        def guarantee(t, y, _ode=ode):
            ev = _ode.evaluate(y)
            with np.errstate(divide="ignore"):
                lb = np.log(np.maximum(ev.beta, 0.0))
            m = float(np.min(lb))
            return max(m, 2.0 * LN_BETA_MIN) - LN_BETA_MIN

        arrived.terminal = True
        arrived.direction = -1
        guarantee.terminal = True
        guarantee.direction = -1
        y0 = np.concatenate([*q, *dq, c_hat])
        T = sim.max_time_per_round
        t_eval = t0 + np.arange(0.0, T, sim.sample_dt)
        sol = solve_ivp(
            ode,
            (t0, t0 + T),
            y0,
            method=method or sim.method,
            rtol=sim.rtol,
            atol=sim.atol,
            events=[arrived, guarantee],
            t_eval=t_eval,
        )
        ts, ys = [float(x) for x in sol.t], list(sol.y.T)
        ended = None
        if sol.t_events[0].size:
            ended = "arrived"
            ts.append(float(sol.t_events[0][0]))
            ys.append(sol.y_events[0][0])
        elif sol.t_events[1].size:
            ended = "guarantee"
            ts.append(float(sol.t_events[1][0]))
            ys.append(sol.y_events[1][0])
        rr = RoundRecord(
            index=index,
            phase=phase,
            sources=sources,
            targets=targets,
            t_start=float(t0),
            t_end=ts[-1],
            rhs_evaluations=ode.evaluations,
        )
        min_beta = np.full(N, np.inf)
        max_tau = np.zeros(N)
        for t, y in zip(ts, ys, strict=True):
            qs, dqs, ch = ode.unpack(y)
            ev = ode.evaluate(y)
            V = lyapunov(ctrl, qs, dqs, ch, c_true, ev.phi)
            rec.add(t, ri, qs, dqs, ch, ev, V)
            # det J Jᵀ from the robot model, not the controller's (it caches a constant one)
            manip = [r.manipulability(x)[0] for r, x in zip(robots, qs, strict=True)]
            chk = monitor.check(t, ev.centers, ev.rotations, ev.base, ev.beta, manip, V)
            min_beta = np.minimum(min_beta, ev.beta)
            max_tau = np.maximum(max_tau, [np.linalg.norm(x) for x in ev.tau])
            rr.min_clearance = min(rr.min_clearance, chk.min_clearance)
            rr.min_connectivity_margin = min(
                rr.min_connectivity_margin, chk.min_connectivity_margin
            )
            if chk.violation is not None:
                violation = chk.violation
                rr.t_end = t
                break
        y_end = ys[-1] if violation is None else y
        q, dq, c_hat = ode.unpack(np.array(y_end))
        q, dq, c_hat = [x.copy() for x in q], [x.copy() for x in dq], c_hat.copy()
        rr.min_beta = {n: float(min_beta[i]) for i, n in enumerate(names)}
        rr.max_tau = {n: float(max_tau[i]) for i, n in enumerate(names)}
        rr.c_tilde_final = {n: float(c_hat[i] - c_true[i]) for i, n in enumerate(names)}
        if violation is None and ended != "arrived":
            if ended == "guarantee":
                i = int(np.argmin(ode.evaluate(np.array(y_end)).beta))
                violation = Violation(names[i], rr.t_end, "beta positive", "β_i reached 0")
            else:
                violation = Violation(
                    "team",
                    rr.t_end,
                    "time limit",
                    f"round {index} did not end within {T} s (targets {targets})",
                )
        rr.status = "ok" if violation is None else "violated"
        if violation is not None and violation.guarantee == "time limit":
            rr.status = "timeout"
        records.append(rr)
        t0 = rr.t_end
        if violation is not None:
            break
    trace = rec.trace(mission, c_true, records, violation, time.perf_counter() - wall0)
    trace.events = log
    return trace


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
