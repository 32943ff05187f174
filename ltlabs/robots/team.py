"""The team of a mission, built once: robots, d̄_B, link and coordinate layout, sensing and
must-stay relations, and the link pairs to monitor.

Feasibility (d̄_B), the assumption checks, goal synthesis, the controller and the monitors all read
the same :class:`Team` (``build_team(mission)`` returns the same object for the same mission), so
the robot models are built once per process and every consumer agrees on the pair sets.

Link pairs (indices into the team's link arrays, link 0 of each agent its base ellipsoid):

- ``inter_a, inter_b``: every pair of links of two different agents (a's agent before b's); the
  controller and the monitors prune them by base distance (sensing radius) on every evaluation;
- ``self_a, self_b``: each robot's ``Robot.self_collision_pairs`` (non-adjacent link pairs minus
  those touching at the reference pose, the SRDF ``disable_collisions`` convention): what β_i keeps
  apart and what the monitors check.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from ltlabs import rules
from ltlabs.robots import Robot, build_robot
from ltlabs.robots.team_model import TeamDynamics
from ltlabs.spec.model import Mission, RobotSpec


@dataclass(frozen=True, eq=False)
class Team:
    """Everything about a mission's agents that does not change during a run (arrays over agents,
    links or coordinates, in ``mission.agents`` order)."""

    mission: Mission
    names: tuple[str, ...]
    robots: tuple[Robot, ...]
    dim: int
    r0: float  # workspace radius
    d_B: np.ndarray  # (N,) d̄_B of every agent
    n: tuple[int, ...]  # coordinates per agent
    q_off: np.ndarray  # (N+1,) offsets of each agent's coordinates in team vectors
    coord_agent: np.ndarray  # (Σ n_i,) agent of every coordinate
    l_off: np.ndarray  # (N+1,) offsets of each agent's links
    link_agent: np.ndarray  # (Lt,) agent of every link
    semi: np.ndarray  # (Lt, d) link semi-axes
    rho: np.ndarray  # (Lt,) bounding-sphere radius of every link (largest semi-axis)
    d_con: np.ndarray  # (N, N) symmetric sensing radius min(d_con_i, d_con_j)
    must: np.ndarray  # (N, N) bool: must[i, j] iff j ∈ Ñ_i (must stay connected)
    inter_a: np.ndarray  # candidate inter-agent link pairs
    inter_b: np.ndarray
    self_a: np.ndarray  # monitored self-collision link pairs
    self_b: np.ndarray
    region_c: np.ndarray  # (K, d) region centres
    region_r: np.ndarray  # (K,) region radii
    J_base: np.ndarray  # (N d, Σ n_i) constant Jacobian of all base positions (p_B = J_B q)

    @property
    def N(self) -> int:
        return len(self.robots)

    @property
    def Lt(self) -> int:
        return int(self.l_off[-1])

    @property
    def nq(self) -> int:
        return int(self.q_off[-1])

    @property
    def d_bar(self) -> dict[str, float]:
        """d̄_B of every agent by name (what the abstraction and the planner need)."""
        return {n: float(d) for n, d in zip(self.names, self.d_B, strict=True)}

    @property
    def link_names(self) -> tuple[str, ...]:
        """``agent/link`` of every team link."""
        return tuple(
            f"{n}/{ln}" for n, r in zip(self.names, self.robots, strict=True) for ln in r.link_names
        )

    @cached_property
    def dynamics(self) -> TeamDynamics:
        """One Pinocchio model of the whole team (forward dynamics of every agent in one call),
        built on first use: ``check`` and ``plan`` never integrate."""
        return TeamDynamics(self.robots, self.q_off)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def split(self, y_q: np.ndarray) -> list[np.ndarray]:
        """Per-agent views of a team coordinate vector."""
        return [y_q[self.q_off[i] : self.q_off[i + 1]] for i in range(self.N)]

    def start_configurations(self) -> list[np.ndarray]:
        """q_i(t0) of every agent, from the spec's start base and joints."""
        return [
            r.q_from(a.start_base, a.start_joints)
            for r, a in zip(self.robots, self.mission.agents, strict=True)
        ]


def build_team(mission: Mission) -> Team:
    """The :class:`Team` of ``mission`` (built once per mission and process; robot models are
    shared by agents with the same robot spec)."""
    return _build_team(mission)


@lru_cache(maxsize=64)
def robot_of(spec: RobotSpec, dim: int) -> Robot:
    """The :class:`Robot` of a robot spec, built once per process (agents and missions with the
    same spec share it; its methods are called one agent at a time)."""
    return build_robot(spec, dim)


@lru_cache(maxsize=8)
def _build_team(mission: Mission) -> Team:
    dim = mission.workspace.dim
    robots = [robot_of(a.robot, dim) for a in mission.agents]
    N = len(robots)
    names = tuple(mission.agent_names)
    n = tuple(int(r.nq) for r in robots)
    q_off = np.concatenate([[0], np.cumsum(n)]).astype(int)
    nl = [len(r.link_names) for r in robots]
    l_off = np.concatenate([[0], np.cumsum(nl)]).astype(int)
    link_agent = np.repeat(np.arange(N), nl)
    semi = (
        np.concatenate([np.asarray(r.link_semi_axes, float) for r in robots])
        if robots
        else np.zeros((0, dim))
    )
    d_con_i = np.array([a.sensing_radius for a in mission.agents], float)
    idx = {nm: i for i, nm in enumerate(names)}
    must = np.zeros((N, N), bool)
    for i, a in enumerate(mission.agents):
        for nb in a.connected_to:
            must[i, idx[nb]] = True
    inter_a, inter_b = _inter_pairs(l_off)
    self_a, self_b = _self_pairs(robots, l_off)
    J_base = np.zeros((N * dim, int(q_off[-1])))
    for i, r in enumerate(robots):
        rows = slice(i * dim, (i + 1) * dim)
        J_base[rows, q_off[i] : q_off[i + 1]] = r.kinematics(np.zeros(r.nq)).J_base
    team = Team(
        mission=mission,
        names=names,
        robots=tuple(robots),
        dim=dim,
        r0=float(mission.workspace.radius),
        d_B=np.array([r.d_B_bar for r in robots], float),
        n=n,
        q_off=q_off,
        coord_agent=np.repeat(np.arange(N), n),
        l_off=l_off,
        link_agent=link_agent,
        semi=semi,
        rho=np.max(semi, axis=1) if len(semi) else np.zeros(0),
        d_con=rules.pair_d_con(d_con_i[:, None], d_con_i[None, :]),
        must=must,
        inter_a=inter_a,
        inter_b=inter_b,
        self_a=self_a,
        self_b=self_b,
        region_c=np.array([np.asarray(r.center, float) for r in mission.regions]),
        region_r=np.array([r.radius for r in mission.regions], float),
        J_base=J_base,
    )
    for v in vars(team).values():
        if isinstance(v, np.ndarray):
            v.flags.writeable = False  # shared by every consumer of the mission
    return team


def _inter_pairs(l_off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every (link of agent i, link of agent j), i < j, as two index arrays."""
    ia, ib = [], []
    N = len(l_off) - 1
    for i in range(N):
        a = np.arange(l_off[i], l_off[i + 1])
        for j in range(i + 1, N):
            b = np.arange(l_off[j], l_off[j + 1])
            ia.append(np.repeat(a, b.size))
            ib.append(np.tile(b, a.size))
    if not ia:
        return np.zeros(0, int), np.zeros(0, int)
    return np.concatenate(ia).astype(int), np.concatenate(ib).astype(int)


def _self_pairs(robots: list[Robot], l_off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    sa, sb = [], []
    for i, r in enumerate(robots):
        for m, l in r.self_collision_pairs:
            sa.append(l_off[i] + m)
            sb.append(l_off[i] + l)
    return np.array(sa, int), np.array(sb, int)


def held_joint_notes(mission: Mission) -> list[str]:
    """One line per agent whose robot holds joints rigid (URDF ``robot.hold_joints``): which, and
    why; what the run prints and logs with its plan."""
    lines = []
    for a in mission.agents:
        robot = robot_of(a.robot, mission.workspace.dim)
        held: tuple[str, ...] = getattr(robot, "held_joints", ())
        if not held:
            continue
        shown = ", ".join(held[:3]) + (", …" if len(held) > 3 else "")
        count = f"{len(held)} joint{'s' * (len(held) != 1)}"
        if getattr(robot, "held_by_default", False):
            why = (
                "the hand is driven by its own servos, not by this controller "
                "(robot.hold_joints: [] controls them as joints)"
            )
        else:
            why = "robot.hold_joints"
        lines.append(f"{a.name}: {count} held rigid at their start angles ({shown}): {why}")
    return lines
