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
from ltlabs.robots.team import build_team
from ltlabs.sim.dynamics import TeamODE, accepting
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.integrator import choose_method
from ltlabs.sim.monitors import Monitor
from ltlabs.sim.trace import RoundRecord, Trace, Violation

LN_BETA_MIN = np.log(1e-200)


def schedule(mission, plan) -> list[tuple[str, dict[str, tuple[str, str]]]]:
    """(phase, {agent: (from, to)}) of every round to execute, idle rounds included."""
    rounds = plan.rounds()
    n_p = getattr(plan, "num_prefix_rounds", len(rounds))
    out = [("prefix", r) for r in rounds[:n_p]]
    for _ in range(mission.simulation.suffix_repeats):
        out.extend(("suffix", r) for r in rounds[n_p:])
    return out


def lyapunov(ctrl, q, dq, c_hat, c_true, phi):
    """V = Σ φ_i + ½ q̇_iᵀ M_i q̇_i + c̃_i² / (2σ_i) (paper, proof of the theorem)."""
    kin = sum(
        0.5 * float(v @ r.mass_matrix(qi) @ v) for r, qi, v in zip(ctrl.robots, q, dq, strict=True)
    )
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
            link_name=c.team.link_names,
            rounds=rounds,
            violation=violation,
            wall_seconds=wall,
        )


def execute(mission, plan, *, progress=None, gains: Gains | None = None, method=None) -> Trace:
    """Execute every round of ``plan`` on the team's dynamics and return the :class:`Trace`.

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
    wall0 = time.perf_counter()
    run = Execution(mission, gains=gains, method=method, progress=progress)
    plan_rounds = schedule(mission, plan)
    for index, (phase, moves) in enumerate(plan_rounds):
        sources = {a: moves[a][0] for a in run.names}
        targets = {a: moves[a][1] for a in run.names}
        if all(sources[a] == targets[a] for a in run.names):
            continue
        run.run_round(index, len(plan_rounds), phase, sources, targets)
        if run.violation is not None:
            break
    return run.trace(time.perf_counter() - wall0)


class Execution:
    """The state of one run (team, controller, monitors, the team state between rounds) and its
    named steps; :func:`execute` drives it round by round."""

    def __init__(self, mission, *, gains=None, method=None, progress=None):
        self.mission = mission
        self.sim = sim = mission.simulation
        self.team = team = build_team(mission)
        self.ctrl = TeamController(team, gains)
        self.names = team.names
        self.method = method or sim.method
        self.progress = progress
        self.c_true = np.array([sim.friction_of(n) for n in self.names], float)
        self.q = team.start_configurations()
        self.dq = [np.zeros(n) for n in team.n]
        self.c_hat = np.full(team.N, self.ctrl.gains.c_hat0)
        self.monitor = Monitor(self.ctrl)
        self.recorder = _Recorder(self.ctrl)
        self.records: list[RoundRecord] = []
        self.violation = None
        self.t = 0.0

    def trace(self, wall: float) -> Trace:
        return self.recorder.trace(self.mission, self.c_true, self.records, self.violation, wall)

    def run_round(self, index, n_rounds, phase, sources, targets) -> RoundRecord:
        """One round: goals, integration to arrival, checks of every sample, the round record."""
        self.start_round(sources, targets)
        if self.progress is not None:
            self.progress(index, n_rounds, self.t)
        ode = TeamODE(
            self.ctrl,
            self.c_true,
            progress=(lambda tt: self.progress(index, n_rounds, tt)) if self.progress else None,
        )
        ts, ys, ended = self.integrate(ode, targets)
        rr = RoundRecord(
            index=index,
            phase=phase,
            sources=sources,
            targets=targets,
            t_start=float(self.t),
            t_end=ts[-1],
            rhs_evaluations=ode.evaluations,
            rhs_seconds=ode.rhs_seconds,
            method=self.round_method,
            stiffness=self.round_stiffness,
        )
        y_end = self.check_samples(ode, ts, ys, rr)
        q, dq, c_hat = ode.unpack(np.array(y_end))
        self.q, self.dq, self.c_hat = [x.copy() for x in q], [x.copy() for x in dq], c_hat.copy()
        rr.c_tilde_final = {
            n: float(self.c_hat[i] - self.c_true[i]) for i, n in enumerate(self.names)
        }
        self.close_round(rr, ode, ended, y_end, targets)
        self.records.append(rr)
        self.t = rr.t_end
        return rr

    def start_round(self, sources, targets):
        """Goal configurations of the round; the controller's and monitors' round constants."""
        q_now = dict(zip(self.names, self.q, strict=True))
        goals = goal_configurations(self.team, q_now, targets, gains=self.ctrl.gains)
        self.ctrl.set_round(goals, sources, targets, q_now)
        self.monitor.new_round(sources, targets)

    def arrival_event(self, targets):
        """max_i (‖p_B − p_k'‖ − (r_k' − d̄_B)): crosses 0 downwards when the last agent arrives
        (Definition 1)."""
        mission, team = self.mission, self.team
        tgt_c = [np.asarray(mission.region(targets[a]).center, float) for a in self.names]
        tgt_r = [
            mission.region(targets[a]).radius - d for a, d in zip(self.names, team.d_B, strict=True)
        ]
        off = team.q_off

        def arrived(t, y):
            return max(
                float(np.linalg.norm(r.base_position(y[off[i] : off[i + 1]]) - tgt_c[i])) - tgt_r[i]
                for i, r in enumerate(team.robots)
            )

        arrived.terminal = True
        arrived.direction = -1
        return arrived

    @staticmethod
    def guarantee_event(ode):
        """ln min_i β_i − ln 1e-200: crosses 0 when the controller leaves its domain."""

        def guarantee(t, y):
            ev = ode.evaluate(y)
            with np.errstate(divide="ignore"):
                lb = np.log(np.maximum(ev.beta, 0.0))
            return max(float(np.min(lb)), 2.0 * LN_BETA_MIN) - LN_BETA_MIN

        guarantee.terminal = True
        guarantee.direction = -1
        return guarantee

    def integrate(self, ode, targets):
        """solve_ivp of the round; the samples every ``sample_dt`` plus the terminal event's
        state, and how the round ended (``arrived``, ``guarantee`` or None: time limit)."""
        sim, t0 = self.sim, self.t
        y0 = np.concatenate([*self.q, *self.dq, self.c_hat])
        T = sim.max_time_per_round
        # simulation.method, or RK45 / LSODA by the stiffness at the round start
        self.round_method, self.round_stiffness = choose_method(self.method, ode, t0, y0)
        ode.discard_pending()  # the probes' perturbed states are no step of the trajectory
        sol = solve_ivp(
            ode,
            (t0, t0 + T),
            y0,
            method=accepting(self.round_method, ode),
            rtol=sim.rtol,
            atol=sim.atol,
            events=[self.arrival_event(targets), self.guarantee_event(ode)],
            t_eval=t0 + np.arange(0.0, T, sim.sample_dt),
        )
        ts, ys = [float(x) for x in sol.t], list(sol.y.T)
        ended = None
        for name, t_ev, y_ev in zip(
            ("arrived", "guarantee"), sol.t_events, sol.y_events, strict=True
        ):
            if t_ev.size:
                ended = name
                ts.append(float(t_ev[0]))
                ys.append(y_ev[0])
                break
        return ts, ys, ended

    def check_samples(self, ode, ts, ys, rr):
        """Record and monitor every sample; fill the round's minima and maxima. Returns the
        state the round ends in (the first violating sample, or the last one)."""
        N, robots, ctrl = self.team.N, self.team.robots, self.ctrl
        min_beta = np.full(N, np.inf)
        max_tau = np.zeros(N)
        y_end = ys[-1]
        for t, y in zip(ts, ys, strict=True):
            qs, dqs, ch = ode.unpack(y)
            ev = ode.evaluate(y)
            V = lyapunov(ctrl, qs, dqs, ch, self.c_true, ev.phi)
            self.recorder.add(t, len(self.records), qs, dqs, ch, ev, V)
            # det J Jᵀ from the robot model, not the controller's (it caches a constant one)
            manip = [r.manipulability(x)[0] for r, x in zip(robots, qs, strict=True)]
            chk = self.monitor.check(t, ev.centers, ev.rotations, ev.base, ev.beta, manip, V)
            min_beta = np.minimum(min_beta, ev.beta)
            max_tau = np.maximum(max_tau, [np.linalg.norm(x) for x in ev.tau])
            rr.min_clearance = min(rr.min_clearance, chk.min_clearance)
            rr.min_connectivity_margin = min(
                rr.min_connectivity_margin, chk.min_connectivity_margin
            )
            if chk.violation is not None:
                self.violation = chk.violation
                rr.t_end = t
                y_end = y
                break
        rr.min_beta = {n: float(min_beta[i]) for i, n in enumerate(self.names)}
        max_tau = np.maximum(max_tau, ode.peak_tau)
        rr.max_tau = {n: float(max_tau[i]) for i, n in enumerate(self.names)}
        rr.tau_saturated = {n: int(ode.saturated[i]) for i, n in enumerate(self.names)}
        return y_end

    def close_round(self, rr, ode, ended, y_end, targets):
        """The round's status: ``ok``, ``violated`` (a guarantee, or β reached 0) or ``timeout``."""
        if self.violation is None and ended != "arrived":
            if ended == "guarantee":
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
