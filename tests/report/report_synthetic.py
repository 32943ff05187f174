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


def make_team(n_agents: int, dim: int = 2, per_round: int = 60, rounds: int = 4, seed: int = 0):
    """A mission and trace of ``n_agents`` agents on a ring of 8 regions, ``rounds`` rounds, each
    agent with a base and two links (the second raised and pitched in 3D): a large team for the
    layout tests."""
    rng = np.random.default_rng(seed)
    pad = (0.8,) if dim == 3 else ()
    names_r = [f"reg{k}" for k in range(8)]
    centre = {
        n: 14.0 * np.array([np.cos(k * np.pi / 4), np.sin(k * np.pi / 4)])
        for k, n in enumerate(names_r)
    }
    regions = tuple(
        Region(n, (*centre[n], *pad), 4.0, frozenset({n, f"{n}_dock"})) for n in names_r
    )
    agents = tuple(f"agent_{i:02d}" for i in range(n_agents))
    where = {a: names_r[i % 8] for i, a in enumerate(agents)}
    specs = tuple(
        AgentSpec(a, RobotSpec(torque_limit=50.0), (*centre[where[a]], *pad), (0.0,), 30.0)
        for a in agents
    )
    mission = Mission(
        "a_team_mission_with_a_rather_long_name_to_wrap", Workspace(20.0, dim), regions, specs
    )
    T = per_round * rounds
    t = np.linspace(0.0, 10.0 * rounds, T)
    rnd = np.repeat(np.arange(rounds), per_round)
    L = 3 * n_agents
    link_center = np.zeros((T, L, dim))
    link_rotation = np.zeros((T, L, dim, dim))
    link_rotation[:] = np.eye(dim)
    recs, q, tau = [], {}, {}
    pos = {a: centre[where[a]] + rng.uniform(-1, 1, 2) for a in agents}
    for k in range(rounds):
        sel = np.flatnonzero(rnd == k)
        targets = {a: names_r[(names_r.index(where[a]) + 1) % 8] for a in agents}
        s = np.linspace(0, 1, sel.size)[:, None]
        for i, a in enumerate(agents):
            goal = centre[targets[a]] + rng.uniform(-1, 1, 2)
            xy = pos[a] + s * (goal - pos[a])
            th = np.linspace(0, 2, sel.size) + i
            link_center[sel, 3 * i, :2] = xy
            link_center[sel, 3 * i + 1, :2] = xy + 0.5 * np.column_stack([np.cos(th), np.sin(th)])
            link_center[sel, 3 * i + 2, :2] = xy + 1.2 * np.column_stack([np.cos(th), np.sin(th)])
            for m in (1, 2):
                link_rotation[sel, 3 * i + m] = np.array([rot(x, dim) for x in th])
            if dim == 3:
                link_center[sel, 3 * i, 2] = 0.8
                link_center[sel, 3 * i + 1, 2] = 1.2
                link_center[sel, 3 * i + 2, 2] = 1.2 + 0.6 * np.sin(th)
            pos[a] = goal
        recs.append(
            RoundRecord(
                index=k,
                phase="prefix",
                sources=dict(where),
                targets=targets,
                t_start=float(t[sel[0]]),
                t_end=float(t[sel[-1]]),
            )
        )
        where = targets
    for i, a in enumerate(agents):
        q[a] = np.column_stack([link_center[:, 3 * i, 0], link_center[:, 3 * i, 1], np.zeros(T)])
        tau[a] = rng.normal(scale=20.0, size=(T, 3))
    semi = np.array(
        [s[:dim] for _ in agents for s in [(0.4, 0.4, 0.3), (0.3, 0.06, 0.06), (0.4, 0.05, 0.05)]]
    )
    return mission, Trace(
        agents=agents,
        t=t,
        round=rnd,
        q=q,
        dq={a: np.zeros((T, 3)) for a in agents},
        tau=tau,
        c_hat=np.zeros((T, n_agents)),
        c_true=np.full(n_agents, 0.1),
        beta=np.exp(rng.normal(size=(T, n_agents))) * 1e-2,
        gamma=rng.uniform(size=(T, n_agents)),
        V=np.linspace(50.0, 1.0, T),
        link_center=link_center,
        link_rotation=link_rotation,
        link_semi_axes=semi,
        link_agent=np.repeat(np.arange(n_agents), 3),
        link_name=tuple(f"{a}/{n}" for a in agents for n in ("base", "link1", "link2")),
        rounds=recs,
        wall_seconds=1.0,
    )
