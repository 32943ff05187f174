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

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ltlabs.errors import SpecError
from ltlabs.spec.model import Mission

if TYPE_CHECKING:
    import networkx as nx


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
        if np.linalg.norm(base[: c.size] - c) <= r.radius - d_bar + 1e-9:
            inside.add(r.name)
    return frozenset(inside)


@dataclass(frozen=True)
class TransitionSystem:
    """T_i = (Π, Π_i0, →_i, AP_i, L_i, F_i) of paper eq. (TS), backed by a networkx DiGraph.

    ``graph`` has one node per region (attributes ``label`` (frozenset), ``center``, ``radius``)
    and an edge for every ordered pair of regions, self-loops included, with attribute ``cost``:
    ‖p_k' − p_k‖ between centres, or ``stay_cost`` on a self-loop (the cost model of issue 2 §4).
    """

    agent: str
    graph: nx.DiGraph
    initial: frozenset[str]
    ap: frozenset[str]
    neighbours: tuple[str, ...]
    d_bar: float
    stay_cost: float = 0.0
    _order: tuple[str, ...] = field(default=(), repr=False)

    @property
    def states(self) -> tuple[str, ...]:
        """Π, in spec order."""
        return self._order

    @property
    def transitions(self) -> set[tuple[str, str]]:
        """→_i as a set of (from, to) region pairs."""
        return set(self.graph.edges)

    def label(self, region: str) -> frozenset[str]:
        """L_i(π_k)."""
        return self.graph.nodes[region]["label"]

    def cost(self, u: str, v: str) -> float:
        return float(self.graph.edges[u, v]["cost"])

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

    @property
    def centers(self) -> np.ndarray:
        """(K, d) region centres, in :attr:`states` order."""
        return np.array([self.graph.nodes[r]["center"] for r in self._order], dtype=float)

    def cost_matrix(self) -> np.ndarray:
        """(K, K) round costs C[k, k'] of one agent, in :attr:`states` order."""
        return cost_matrix(self.centers, self.stay_cost)


def cost_matrix(centers: np.ndarray, stay_cost: float) -> np.ndarray:
    """C[k, k'] = ‖p_k' − p_k‖ for k ≠ k', ``stay_cost`` on the diagonal."""
    c = np.linalg.norm(centers[:, None, :] - centers[None, :, :], axis=-1)
    np.fill_diagonal(c, stay_cost)
    return c


def _d_bar_of(mission: Mission, agent: str) -> float:
    from ltlabs.robots import build_robot

    return float(build_robot(mission.agent(agent).robot, mission.workspace.dim).d_B_bar)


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
    spec = mission.agent(agent)
    if d_bar is None:
        d_bar = _d_bar_of(mission, agent)
    initial = start_regions(mission, agent, d_bar)
    if not initial:
        raise SpecError(
            f"agents.{agent}.start.base",
            f"the base {list(spec.start_base)} is in no region: Definition 1 needs "
            f"‖p_B − p_k‖ ≤ r_k − d̄_B = r_k − {d_bar:g} for some region",
            source=mission.source,
        )
    stay = float(mission.planner.stay_cost)
    import networkx as nx  # lazily: 0.35 s of start-up that `ltlabs check` does not need

    g = nx.DiGraph(agent=agent)
    for r in mission.regions:
        g.add_node(r.name, label=frozenset(r.labels), center=tuple(r.center), radius=r.radius)
    order = mission.region_names
    c = cost_matrix(np.array([r.center for r in mission.regions], dtype=float), stay)
    k = len(order)
    ii, jj = np.divmod(np.arange(k * k), k)
    g.add_weighted_edges_from(
        zip([order[i] for i in ii], [order[j] for j in jj], c.ravel().tolist(), strict=True),
        weight="cost",
    )
    ap = frozenset().union(*(r.labels for r in mission.regions)) if mission.regions else frozenset()
    return TransitionSystem(
        agent=agent,
        graph=g,
        initial=initial,
        ap=ap,
        neighbours=must_stay_neighbours(mission)[agent],
        d_bar=float(d_bar),
        stay_cost=stay,
        _order=order,
    )
