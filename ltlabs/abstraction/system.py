"""The finite transition system T_i of one agent (paper eq. (TS)).

T_i = (Π, Π_i0, →_i, AP_i, L_i, F_i):

- Π: the regions of interest π_k = B(p_k, r_k) of the mission (paper eq. (region matrix));
- Π_i0 ⊆ Π: the regions agent i starts in, by Definition 1 (def:in region): the start base lies in
  the disc ‖p_B_i − p_k‖ ≤ r_k − d̄_B_i. Regions are disjoint (Assumption 2(ii)), so there is at
  most one;
- →_i: a transition between every ordered pair of regions, including staying (k → k). The
  decentralized controller of the paper establishes any transition of Definition 2
  (def:agent transition) whose goal is connectivity-feasible, so the abstraction is complete;
  feasibility is a property of a *team* round and is enforced by the planner
  (:mod:`ltlabs.abstraction.feasibility`), not by removing transitions here;
- AP_i, L_i: the region labels of the spec (a region's labels default to its name);
- F_i: the paper writes F_i: Π → Π^|Ñ_i|, "the regions the initial neighbours of agent i are at".
  That is not a function of agent i's region alone; it is a function of the team state. Here
  ``F(team_state)`` returns the regions of agent i's must-stay neighbours Ñ_i (sorted by name) in
  a team state {agent: region}.

Ñ_i is the symmetric closure of ``connected_to``: if a1 lists a2, a2 must stay connected to a1
too (paper Section V lists Ñ_1 = {2}, Ñ_2 = {1, 3}, Ñ_3 = {2}, which is symmetric).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ltlabs import rules
from ltlabs.abstraction.actions import SITE, has_sites, site_costs
from ltlabs.errors import SpecError
from ltlabs.spec.model import Mission


def must_stay_neighbours(mission: Mission) -> dict[str, tuple[str, ...]]:
    """Ñ_i for every agent: the symmetric closure of ``connected_to``, in agent order
    (:attr:`Mission.neighbours <ltlabs.spec.model.Mission.neighbours>`, the one derivation).

    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> ag = lambda n, c: AgentSpec(n, RobotSpec(), (0.0, 0.0), (0.0,), 8.0, c)
    >>> m = Mission("m", Workspace(10.0, 2), (), (ag("a1", ("a2",)), ag("a2", ()), ag("a3", ())))
    >>> must_stay_neighbours(m)
    {'a1': ('a2',), 'a2': ('a1',), 'a3': ()}
    """
    return mission.neighbours


def start_regions(mission: Mission, agent: str, d_bar: float) -> frozenset[str]:
    """Π_i0: the regions whose Definition-1 disc ‖p_B_i − p_k‖ ≤ r_k − d̄_B_i holds the start
    base."""
    a = mission.agent(agent)
    base = np.asarray(a.start_base, dtype=float)
    inside = set()
    for r in mission.regions:
        c = np.asarray(r.center, dtype=float)
        if rules.in_region(base[: c.size], c, r.radius, d_bar):
            inside.add(r.name)
    return frozenset(inside)


@dataclass(frozen=True, eq=False)
class TransitionSystem:
    """T_i = (Π, Π_i0, →_i, AP_i, L_i, F_i) of paper eq. (TS), as the arrays the product and the
    planner read: ``states`` (Π in spec order), ``labels[k]`` = L_i(π_k), ``centers`` (K, d) and
    the round cost matrix C[k, k'] = ‖p_k' − p_k‖, ``stay_cost`` on the diagonal (issue 2 §4).
    →_i is complete (every ordered pair, staying included), so it is not stored as edges.
    """

    agent: str
    states: tuple[str, ...]
    labels: tuple[frozenset[str], ...]
    centers: np.ndarray
    initial: frozenset[str]
    ap: frozenset[str]
    neighbours: tuple[str, ...]
    d_bar: float
    stay_cost: float = 0.0
    #: With actions (:mod:`ltlabs.abstraction.actions`): the round costs over ``states`` (sites
    #: included, ∞ where there is no transition) and the states this agent may enter.
    costs: np.ndarray | None = None
    enterable: np.ndarray | None = None

    @property
    def transitions(self) -> set[tuple[str, str]]:
        """→_i as a set of (from, to) region pairs (all of them: K² pairs)."""
        return {(u, v) for u in self.states for v in self.states}

    def index(self, region: str) -> int:
        return self.states.index(region)

    def label(self, region: str) -> frozenset[str]:
        """L_i(π_k)."""
        return self.labels[self.states.index(region)]

    def cost(self, u: str, v: str) -> float:
        if self.costs is not None:
            return float(self.costs[self.index(u), self.index(v)])
        if u == v:
            return float(self.stay_cost)
        return float(np.linalg.norm(self.centers[self.index(u)] - self.centers[self.index(v)]))

    def F(self, team_state: Mapping[str, str]) -> tuple[str, ...]:
        """F_i: the regions of agent i's must-stay neighbours Ñ_i (sorted by name) in a team state.

        >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
        >>> rs = (Region("p", (0.0, 0.0), 2.0, frozenset({"p"})),)
        >>> ags = tuple(AgentSpec(n, RobotSpec(), (0.0, 0.0), (0.0,), 8.0, c)
        ...             for n, c in (("a1", ("a2",)), ("a2", ())))
        >>> ts = transition_system(Mission("m", Workspace(10.0, 2), rs, ags), "a2", d_bar=1.0)
        >>> ts.F({"a1": "p", "a2": "p"})
        ('p',)
        """
        return tuple(team_state[j] for j in self.neighbours)

    def cost_matrix(self) -> np.ndarray:
        """(K, K) round costs C[k, k'] of one agent, in :attr:`states` order."""
        if self.costs is not None:
            return self.costs
        return cost_matrix(self.centers, self.stay_cost)

    def starting_in(self, region: str) -> TransitionSystem:
        """The same T_i with Π_i0 = {region} (replanning from where an execution stands)."""
        import dataclasses

        return dataclasses.replace(self, initial=frozenset({region}))


def cost_matrix(centers: np.ndarray, stay_cost: float) -> np.ndarray:
    """C[k, k'] = ‖p_k' − p_k‖ for k ≠ k', ``stay_cost`` on the diagonal."""
    # numpy, not scipy.spatial.distance.cdist: importing scipy.spatial costs 0.5 s of start-up
    centers = np.asarray(centers, dtype=float)
    if centers.size == 0:
        return np.zeros((0, 0))
    c: np.ndarray = np.sqrt(((centers[:, None, :] - centers[None, :, :]) ** 2).sum(axis=-1))
    np.fill_diagonal(c, stay_cost)
    return c


def d_bars_of(mission: Mission) -> dict[str, float]:
    """d̄_B_i of every agent, from its robot model (the mission's ``Team``, built once): the
    abstraction is where the robot models enter the discrete half (the planner reads d̄_B from
    here, never from ``ltlabs.robots``)."""
    from ltlabs.robots.team import build_team

    return build_team(mission).d_bar


def _initial_states(mission: Mission, agent: str, d_bar: float) -> frozenset[str]:
    """Π_i0 without the action sites (a site is no start); SpecError when the start base is in
    no region (Definition 1)."""
    initial = start_regions(mission, agent, d_bar)
    if not initial:
        raise SpecError(
            f"agents.{agent}.start.base",
            f"the base {list(mission.agent(agent).start_base)} is in no region: Definition 1 "
            f"needs ‖p_B − p_k‖ ≤ r_k − d̄_B = r_k − {d_bar:g} for some region",
            source=mission.source,
        )
    return frozenset(r for r in initial if SITE not in r)


def transition_system(
    mission: Mission, agent: str, *, d_bar: float | None = None
) -> TransitionSystem:
    """Build T_i of paper eq. (TS) for ``agent``.

    Parameters
    ----------
    mission : Mission
    agent : str
    d_bar : float, optional
        d̄_B_i, the largest distance from the base to a point of the agent (paper Section II);
        computed from the robot model (``ltlabs.robots.build_robot``) when omitted.

    Raises
    ------
    SpecError
        If the agent does not start in a region (Definition 1), so that Π_i0 is empty.

    Examples
    --------
    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> rs = (Region("p1", (0.0, 0.0), 2.0, frozenset({"p1"})),
    ...       Region("p2", (6.0, 0.0), 2.0, frozenset({"p2", "dock"})))
    >>> a = AgentSpec("a1", RobotSpec(), (0.5, 0.0), (0.0,), 8.0)
    >>> ts = transition_system(Mission("m", Workspace(10.0, 2), rs, (a,)), "a1", d_bar=1.0)
    >>> ts.initial, ts.cost("p1", "p2"), sorted(ts.label("p2"))
    (frozenset({'p1'}), 6.0, ['dock', 'p2'])
    >>> sorted(ts.transitions)
    [('p1', 'p1'), ('p1', 'p2'), ('p2', 'p1'), ('p2', 'p2')]
    """
    if d_bar is None:
        d_bar = d_bars_of(mission)[agent]
    initial = _initial_states(mission, agent, d_bar)
    stay = float(mission.planner.stay_cost)
    ap = frozenset().union(*(r.labels for r in mission.regions)) if mission.regions else frozenset()
    ts = TransitionSystem(
        agent=agent,
        states=mission.region_names,
        labels=tuple(frozenset(r.labels) for r in mission.regions),
        centers=np.array([r.center for r in mission.regions], dtype=float).reshape(
            len(mission.regions), -1
        ),
        initial=initial,
        ap=ap,
        neighbours=must_stay_neighbours(mission)[agent],
        d_bar=float(d_bar),
        stay_cost=stay,
    )
    if has_sites(mission):  # the action self-loops (ltlabs.abstraction.actions)
        costs, enterable = site_costs(mission, agent, ts.states, ts.cost_matrix())
        ts = dataclasses.replace(ts, costs=costs, enterable=enterable)
    return ts
