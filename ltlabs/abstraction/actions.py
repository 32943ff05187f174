"""Actions in the abstraction: the action self-loops of T_i, their costs, and the planning view.

An action a that can be done at region π (``actions.a.regions``) is a self-loop of T_i at π
labelled a (issue 17 §2): the agent stays in π for the round and its end effector reaches the
target. In a state-labelled T_i (paper eq. (TS); the product reads the label of the state
entered, Baier & Katoen Def. 4.62) a labelled self-loop is a state of its own, the *site*
``π@a``: located at π (same centre and radius), labelled L(π) ∪ {a}, entered only from a state
located at π (π itself or another site of π), at the round cost ``actions.a.cost``; leaving it
costs what leaving π costs (π@a → π is a stay). An agent that may not do a
(``actions.a.agents``) never enters π@a. So a run of T_i that does a at π reads the letter
L(π) ∪ {a} in exactly the round the action is performed, which is the proposition's meaning.

:func:`planning_mission` is the mission the planner searches: the regions, then one region per
site (named ``π@a``, a name no spec can give, so it never collides); every region-based part of
the planner (feasibility of rounds, placement, bounds) then treats a site as its region, which
it geometrically is. :func:`site_costs` is the part that is not geometric: the round costs and
who may enter. A plan's states may be sites; :func:`split_site` gives (region, action).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from ltlabs import rules
from ltlabs.spec.model import ActionSpec, Mission, Region

__all__ = [
    "SITE",
    "action_of",
    "action_target",
    "goal_disc",
    "has_sites",
    "plan_step",
    "planning_mission",
    "site_costs",
    "site_name",
    "split_site",
]

#: Separator of a site's name, ``region@action`` (not a character of any spec name).
SITE = "@"


def site_name(region: str, action: str) -> str:
    """>>> site_name("shelf", "pick")
    'shelf@pick'
    """
    return f"{region}{SITE}{action}"


def split_site(state: str) -> tuple[str, str | None]:
    """(region, action) of a state of T_i; action None for a plain region.

    >>> split_site("shelf@pick"), split_site("dock")
    (('shelf', 'pick'), ('dock', None))
    """
    region, sep, action = state.partition(SITE)
    return region, (action if sep else None)


def has_sites(mission: Mission) -> bool:
    """Whether ``mission`` is already a planning view (its regions include sites)."""
    return any(SITE in r.name for r in mission.regions)


def planning_mission(mission: Mission) -> Mission:
    """The mission with one region per site ``π@a`` after its own regions (module docstring);
    ``mission`` itself when it has no actions (or is already a planning view)."""
    if not mission.actions or has_sites(mission):
        return mission
    return _planning_mission(mission)


@lru_cache(maxsize=8)
def _planning_mission(mission: Mission) -> Mission:
    extra = []
    for act in mission.actions:
        for rname in act.regions:
            r = mission.region(rname)
            extra.append(
                Region(
                    name=site_name(r.name, act.name),
                    center=r.center,
                    radius=r.radius,
                    labels=frozenset(r.labels | {act.name}),
                )
            )
    return dataclasses.replace(mission, regions=(*mission.regions, *extra))


def _action(mission: Mission, name: str) -> ActionSpec:
    return next(a for a in mission.actions if a.name == name)


def site_costs(
    mission: Mission, agent: str, states: tuple[str, ...], base: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Round costs over ``states`` (regions and sites) and which states ``agent`` may enter.

    ``base`` is the region cost matrix C[k, k'] = ‖p_k' − p_k‖ with the stay cost on the
    diagonal over the same states. Entering π@a costs a's cost from a state located at π and
    is impossible (∞) from anywhere else; π@a → π is a stay. Returns (C, enterable).

    >>> from ltlabs.spec.model import AgentSpec, RobotSpec, Workspace
    >>> from ltlabs.abstraction.system import cost_matrix
    >>> rs = (Region("a", (0.0, 0.0), 2.0, frozenset({"a"})),
    ...       Region("b", (6.0, 0.0), 2.0, frozenset({"b"})))
    >>> ag = AgentSpec("r", RobotSpec(), (0.0, 0.0), (0.0,), 8.0)
    >>> m = Mission("m", Workspace(20.0, 2), rs, (ag,),
    ...             actions=(ActionSpec("pick", ("b",), ("r",), (0.5, 0.0), cost=2.0),))
    >>> v = planning_mission(m)
    >>> C, ok = site_costs(m, "r", v.region_names, cost_matrix(
    ...     np.array([r.center for r in v.regions]), 0.0))
    >>> v.region_names, C.tolist(), ok.tolist()
    (('a', 'b', 'b@pick'), [[0.0, 6.0, inf], [6.0, 0.0, 2.0], [6.0, 0.0, 2.0]], [True, True, True])
    """
    C = np.array(base, dtype=float, copy=True)
    k = len(states)
    where = [split_site(s) for s in states]
    enterable = np.ones(k, dtype=bool)
    stay = float(mission.planner.stay_cost)
    for v, (region, act) in enumerate(where):
        if act is None:
            continue
        spec = _action(mission, act)
        enterable[v] = agent in spec.agents
        for u, (region_u, _) in enumerate(where):
            C[u, v] = spec.cost if region_u == region else math.inf
    for u, (region, act) in enumerate(where):
        if act is not None:
            for v, (region_v, act_v) in enumerate(where):
                if region_v == region and act_v is None:
                    C[u, v] = stay
    return C, enterable


def plan_step(mission: Mission, step: Callable[[str, str], float]) -> Callable[[str, str], float]:
    """``step(u, v)`` (the region round cost of a plan) with the cost of the action rounds:
    the action's cost into a site, a stay from a site into its region."""
    if not mission.actions:
        return step

    def with_actions(u: str, v: str) -> float:
        ru, au = split_site(u)
        rv, av = split_site(v)
        if av is not None:
            return _action(mission, av).cost if ru == rv else math.inf
        if au is not None and rv == ru:
            return float(mission.planner.stay_cost)
        return step(ru, rv)

    return with_actions


def action_of(mission: Mission, name: str) -> ActionSpec:
    """The action called ``name``."""
    return _action(mission, name)


def action_target(mission: Mission, action: ActionSpec, region: str) -> np.ndarray:
    """The end-effector target of ``action`` at ``region``: its centre + ``reach``."""
    target: np.ndarray = np.asarray(mission.region(region).center, float) + np.asarray(
        action.reach, float
    )
    return target


def goal_disc(
    mission: Mission, region: str, d_bar: float, base_height: float, epsilon: float
) -> tuple[np.ndarray, float]:
    """(centre (2,), radius) of the goal bases in ``region``: Definition 1 with the ε of the goal
    condition, ‖p_B − p_k‖ ≤ r_k − d̄_B − ε, cut by the base plane in 3-D (radius < 0: empty)."""
    r = mission.region(region)
    c = np.asarray(r.center, float)
    dz = base_height - c[2] if mission.workspace.dim == 3 else None
    return c[:2], float(rules.goal_disc_radius(r.radius, d_bar, epsilon, height_offset=dz))
