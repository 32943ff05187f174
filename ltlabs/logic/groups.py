"""Decomposition of a mission into coupled groups and the product automaton each group plans on
(the public route to a team product: :func:`group_product`, :func:`mission_products`).

Agents are grouped by the connected components of the must-stay graph Ñ, merged with the set of
agents a ``team_task`` mentions. An uncoupled agent plans alone on T_i ⊗ B_i; a coupled group on
the synchronous product of its T_i restricted to rounds feasible for every must-stay pair
(:mod:`ltlabs.abstraction.feasibility`) and placeable (:func:`placeable_rows`), against one
Büchi automaton for the conjunction of its tasks (:func:`group_formula`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import spot

from ltlabs.abstraction.actions import planning_mission
from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.placement import place_round
from ltlabs.abstraction.system import TransitionSystem, transition_system
from ltlabs.errors import LtlabsError
from ltlabs.logic.buchi import parse_formula, rename_aps, translate
from ltlabs.logic.product import Product, product, team_product
from ltlabs.spec.model import Mission


def must_stay_pairs(mission: Mission) -> list[tuple[str, str]]:
    """Unordered must-stay pairs (i, j), i before j in spec order (Mission.connectivity_pairs)."""
    return list(mission.connectivity_pairs)


def team_task_agents(mission: Mission) -> tuple[str, ...]:
    """The agents whose propositions (``agent.label``) the team task mentions."""
    if not mission.team_task:
        return ()
    f = parse_formula(mission.team_task, location="team_task", source=mission.source)
    names = {p.ap_name().partition(".")[0] for p in spot.atomic_prop_collect(f)}
    return tuple(a for a in mission.agent_names if a in names)


def groups_of(mission: Mission) -> list[tuple[str, ...]]:
    """Connected components of the must-stay graph, with the team task's agents merged into one
    group; in spec order."""
    parent = {a: a for a in mission.agent_names}

    def find(a: str) -> str:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    links = list(must_stay_pairs(mission))
    tt = team_task_agents(mission)
    links += [(tt[0], b) for b in tt[1:]]
    for i, j in links:
        parent[find(i)] = find(j)
    comps: dict[str, list[str]] = {}
    for a in mission.agent_names:
        comps.setdefault(find(a), []).append(a)
    return [tuple(c) for c in comps.values()]


def has_team_task(mission: Mission, agents: Sequence[str], team: bool = True) -> bool:
    return bool(team and mission.team_task and set(team_task_agents(mission)) <= set(agents))


def group_formula(
    mission: Mission, agents: Sequence[str], *, tasks: bool = True, team: bool = True
) -> spot.formula:
    """The LTL formula a group plans against: the conjunction of its agents' tasks (renamed
    ``agent.label`` when the group has more than one agent) and of the team task if it concerns
    the group."""
    parts: list[spot.formula] = []
    single = len(agents) == 1
    tt = has_team_task(mission, agents, team)
    for a in agents:
        task = mission.agent(a).task
        if tasks and task:
            f = parse_formula(task, location=f"agents.{a}.task", source=mission.source)
            parts.append(f if single and not tt else rename_aps(f, a))
    if tt and mission.team_task:  # tt implies a team task
        parts.append(parse_formula(mission.team_task, location="team_task", source=mission.source))
    if not parts:
        return spot.formula.tt()
    return spot.formula.And(parts)


def group_product(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    *,
    pairs: Sequence[tuple[str, str]] | None = None,
    tasks: bool = True,
    team: bool = True,
    mode: str | None = None,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
    prune: bool = False,
    placement: bool = True,
) -> Product:
    """The product a group plans on. One agent without the team task: T_i ⊗ B_i. Otherwise the
    synchronous product restricted to rounds feasible for ``pairs`` (default: the group's
    must-stay pairs) ⊗ B of :func:`group_formula`.

    ``history`` (agent → regions visited, the current one last; ``tss`` start there) starts the
    automaton in the states reached by reading it (replanning). ``prune``: one agent's product
    without moves between regions of one label set (:func:`ltlabs.logic.product.product`).
    ``placement``: keep only the joint regions :func:`placeable_rows` places (with ``pairs``
    connected); False only to diagnose."""
    f = group_formula(mission, agents, tasks=tasks, team=team)
    kw: dict[str, Any] = {"time_limit": time_limit} if time_limit is not None else {}
    single = len(agents) == 1 and not has_team_task(mission, agents, team)
    buchi = translate(f, location=f"the group {', '.join(agents)}", **kw)
    start = None
    if history:
        start = buchi.states_after(
            history_letters(mission, agents, history, prefixed=not single), ignore_unknown=True
        )
    if single:
        return product(tss[agents[0]], buchi, start, prune=prune)
    if pairs is None:
        pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    feas = {(i, j): feasibility_matrix(mission, d_bars, i, j, mode) for i, j in pairs}
    joint = placeable_rows(mission, agents, d_bars, pairs) if placement else None
    return team_product([tss[a] for a in agents], buchi, feas, start, joint)


def placeable_rows(
    mission: Mission,
    agents: Sequence[str],
    d_bars: Mapping[str, float],
    pairs: Sequence[tuple[str, str]] | None = None,
) -> Callable[[np.ndarray], np.ndarray]:
    """The whole-round test of the product: (N, m) joint regions (indices, ``agents`` order) →
    (N,) bool, True where :func:`ltlabs.abstraction.placement.place_round` places the group's
    agents (the pairwise masks cannot see agents competing for one region, nor an agent that
    must be near two partners)."""
    names = mission.region_names
    memo: dict[tuple[int, ...], bool] = {}

    def one(row: tuple[int, ...]) -> bool:
        if row not in memo:
            targets = dict(zip(agents, (names[k] for k in row), strict=True))
            memo[row] = place_round(mission, d_bars, targets, pairs=pairs).ok
        return memo[row]

    def keep(rows: np.ndarray) -> np.ndarray:
        return np.array([one(tuple(r)) for r in np.asarray(rows).tolist()], dtype=bool)

    return keep


def history_letters(
    mission: Mission, agents: Sequence[str], history: Mapping[str, Sequence[str]], *, prefixed: bool
) -> list[set[str]]:
    """The joint label sets of the executed rounds of ``agents`` (``agent.label`` if
    ``prefixed``)."""
    n = len(history[agents[0]])
    out: list[set[str]] = []
    for t in range(n):
        if prefixed:
            out.append(
                {f"{a}.{lab}" for a in agents for lab in mission.region(history[a][t]).labels}
            )
        else:
            out.append(set(mission.region(history[agents[0]][t]).labels))
    return out


def mission_products(
    mission: Mission,
    d_bars: Mapping[str, float],
    *,
    agent: str | None = None,
) -> list[Product]:
    """The product automata the planner searches, one per group of :func:`groups_of` (spec
    order): for a single agent T_i ⊗ B_i, for a coupled group the synchronous product of its
    T_i restricted to connectivity-feasible, placeable rounds ⊗ B of :func:`group_formula`
    (Baier & Katoen Def. 4.62). With ``agent``: that agent's own T_i ⊗ B_i (its task alone,
    ``true`` without one). ``d_bars``: d̄_B of every agent (``ltlabs.planning.d_bars_of``
    computes them from the robot models). A product beyond the limits of
    :func:`ltlabs.logic.product.team_product` is refused with its size.

    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> at = {"a": (0.0, 0.0), "b": (7.0, 0.0)}
    >>> rs = tuple(Region(n, c, 2.5, frozenset({n})) for n, c in at.items())
    >>> ag = (AgentSpec("r0", RobotSpec(), (0.0, 0.0), (0.0,), 8.0, ("r1",), "GF b"),
    ...       AgentSpec("r1", RobotSpec(), (0.0, 0.0), (0.0,), 8.0, (), "GF a"))
    >>> m = Mission("m", Workspace(20.0, 2), rs, ag)
    >>> (p,) = mission_products(m, {"r0": 1.0, "r1": 1.0})
    >>> p.system.agents, p.buchi.formula
    (('r0', 'r1'), 'G(Fr0.b & Fr1.a)')
    """
    mission = planning_mission(mission)  # actions: the sites π@a (ltlabs.abstraction.actions)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if agent is not None:
        if agent not in mission.agent_names:
            raise LtlabsError(
                f"no agent named {agent!r} (agents: {', '.join(mission.agent_names)})"
            )
        task = mission.agent(agent).task or "true"
        return [product(tss[agent], translate(task, location=f"agents.{agent}.task"))]
    return [group_product(mission, g, tss, d_bars) for g in groups_of(mission)]


__all__ = [
    "group_formula",
    "group_product",
    "groups_of",
    "has_team_task",
    "history_letters",
    "mission_products",
    "must_stay_pairs",
    "placeable_rows",
    "team_task_agents",
]
