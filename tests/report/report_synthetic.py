"""Synthetic missions, plans and traces with the exact array shapes of ``ltlabs.sim.trace``.

The report is tested on these, independently of the simulator: three agents (base ellipse +
one link each), bases moving on straight lines between the paper's regions, two rounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlabs.sim.trace import RoundRecord, Trace
from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

CENTERS = {"p1": (-5.0, -5.0), "p2": (6.0, -4.0), "p3": (-3.0, 6.0)}
ROUNDS = [
    {"a1": ("p1", "p2"), "a2": ("p2", "p1"), "a3": ("p1", "p3")},
    {"a1": ("p2", "p1"), "a2": ("p1", "p2"), "a3": ("p3", "p2")},
]
STARTS = {"a1": (-3.0, -4.0), "a2": (3.0, -4.0), "a3": (-4.0, -5.0)}


def make_mission(dim: int = 2) -> Mission:
    pad = (0.0,) if dim == 3 else ()
    regions = tuple(Region(name, (*c, *pad), 4.0, frozenset({name})) for name, c in CENTERS.items())
    agents = tuple(
        AgentSpec(name, RobotSpec(), (*p, *pad), (0.0,), 8.0, connected_to=())
        for name, p in STARTS.items()
    )
    return Mission("synthetic", Workspace(12.0, dim), regions, agents)


@dataclass
class FakeAgentPlan:
    prefix: tuple[str, ...]
    suffix: tuple[str, ...]


@dataclass
class FakePlan:
    """The attributes of ``ltlabs.planning.TeamPlan`` the report reads (test data only)."""

    agents: dict
    cost: float

    def rounds(self):
        return ROUNDS


def make_plan() -> FakePlan:
    return FakePlan(
        agents={
            "a1": FakeAgentPlan(("p1",), ("p2", "p1")),
            "a2": FakeAgentPlan(("p2",), ("p1", "p2")),
            "a3": FakeAgentPlan(("p1",), ("p3", "p2")),
        },
        cost=42.5,
    )


def rot(theta: float, dim: int) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    R = np.eye(dim)
    R[:2, :2] = [[c, -s], [s, c]]
    return R


def make_trace(dim: int = 2, per_round: int = 200, seed: int = 0) -> Trace:
    """Two rounds of ``per_round`` samples each, 10 s and 12 s long."""
    rng = np.random.default_rng(seed)
    agents = ("a1", "a2", "a3")
    N = len(agents)
    durations = [10.0, 12.0]
    t_parts, r_parts = [], []
    t0 = 0.0
    for k, d in enumerate(durations):
        t_parts.append(np.linspace(t0, t0 + d, per_round))
        r_parts.append(np.full(per_round, k))
        t0 += d
    t = np.concatenate(t_parts)
    rnd = np.concatenate(r_parts)
    T = t.size

    q = {}
    pos = {a: np.array(STARTS[a]) for a in agents}
    for a_idx, a in enumerate(agents):
        rows = []
        for k in range(len(durations)):
            goal = np.array(CENTERS[ROUNDS[k][a][1]]) + 0.5 * np.array([1.0, a_idx - 1.0])
            s = np.linspace(0.0, 1.0, per_round)[:, None]
            xy = pos[a] + s * (goal - pos[a])
            theta = (a_idx + 1) * 0.8 * np.linspace(k, k + 1, per_round)[:, None]
            rows.append(np.hstack([xy, theta]))
            pos[a] = goal
        q[a] = np.vstack(rows)

    semi = [(0.6, 0.5, 0.3), (0.45, 0.15, 0.15)][:]
    link_semi_axes = np.array([s[:dim] for _ in agents for s in semi])
    link_agent = np.repeat(np.arange(N), 2)
    link_name = tuple(f"{a}/{n}" for a in agents for n in ("base", "link1"))
    Lt = len(link_name)
    link_center = np.zeros((T, Lt, dim))
    link_rotation = np.zeros((T, Lt, dim, dim))
    for a_idx, a in enumerate(agents):
        x, y, th = q[a].T
        for k in range(T):
            link_center[k, 2 * a_idx, :2] = (x[k], y[k])
            link_center[k, 2 * a_idx + 1, :2] = (
                x[k] + 0.9 * np.cos(th[k]),
                y[k] + 0.9 * np.sin(th[k]),
            )
            link_rotation[k, 2 * a_idx] = rot(0.0, dim)
            link_rotation[k, 2 * a_idx + 1] = rot(th[k], dim)
        if dim == 3:
            link_center[:, 2 * a_idx, 2] = 0.3
            link_center[:, 2 * a_idx + 1, 2] = 0.6

    beta = np.exp(rng.normal(size=(T, N))) * 1e-2
    gamma = rng.uniform(size=(T, N))
    V = np.concatenate([np.linspace(5.0, 1.0, per_round), np.linspace(6.0, 0.5, per_round)])
    c_true = np.array([0.2, 0.3, 0.4])
    c_hat = np.cumsum(rng.uniform(0, 1e-3, size=(T, N)), axis=0)
    tau = {a: rng.normal(scale=10.0, size=(T, 3)) for a in agents}
    dq = {a: rng.normal(size=(T, 3)) for a in agents}

    rounds = []
    for k in range(len(durations)):
        sel = rnd == k
        rounds.append(
            RoundRecord(
                index=2 * k,  # plan numbering: as if an idle round 1 had been skipped
                phase="prefix" if k == 0 else "suffix",
                sources={a: ROUNDS[k][a][0] for a in agents},
                targets={a: ROUNDS[k][a][1] for a in agents},
                t_start=float(t[sel][0]),
                t_end=float(t[sel][-1]),
                min_beta={},
                min_clearance=0.25 + 0.1 * k,
                min_connectivity_margin=1.5 - 0.2 * k,
                max_tau={},
                c_tilde_final={},
                rhs_evaluations=1000 + k,
            )
        )
    return Trace(
        agents=agents,
        t=t,
        round=rnd,
        q=q,
        dq=dq,
        tau=tau,
        c_hat=c_hat,
        c_true=c_true,
        beta=beta,
        gamma=gamma,
        V=V,
        link_center=link_center,
        link_rotation=link_rotation,
        link_semi_axes=link_semi_axes,
        link_agent=link_agent,
        link_name=link_name,
        rounds=rounds,
        violation=None,
        wall_seconds=1.25,
    )
