"""Optimal connectivity-feasible team lasso plans (issue 2 §4) and diagnosis when none exists.

Semantics. Synchronous rounds: in every round each agent makes one transition of its T_i (paper
eq. (TS)), possibly staying. A plan is a lasso prefix · suffix^ω with the same lengths for all
agents. The cost of a round is Σ_i ‖p_k'i − p_ki‖ (region centres), a stay costs ``stay_cost``;
the cost of a plan is prefix + ``suffix_weight`` · suffix (one cycle).

Decomposition. Agents are grouped by the connected components of the must-stay graph Ñ, merged
with the set of agents a ``team_task`` mentions. An uncoupled agent plans alone on T_i ⊗ B_i; a
coupled group plans on the synchronous product of its T_i restricted to rounds that are feasible
for every must-stay pair of the group (:mod:`ltlabs.abstraction.feasibility`), against one Büchi
automaton for the conjunction of its tasks (:mod:`ltlabs.logic.buchi`). The plan of each group is
an optimal lasso of its product (:mod:`ltlabs.planning.lasso`): optimal among the lassos whose
cycle closes in the product automaton, i.e. the suffix is a cycle of product states (the usual
prefix–suffix optimality). That lasso is then shortened to the cheapest lasso of the same
ω-word (:func:`shorten`): Spot's automata often need one lap of the cycle before the run settles
(``GF a & GF c`` from a: product optimum a c a (c a)^ω, reported as a (c a)^ω), and the
region lasso is what the cost of issue 2 §4 counts. A word whose run needs several laps of a
short region cycle to close may still have a cheaper region lasso than the one found, so each
group's plan is then certified or improved by an exact search over region lassos
(:mod:`ltlabs.planning.exact`, Dijkstra over lap relations) that runs under a budget and the
time limit: :attr:`GroupPlan.optimality` says ``"exact"`` when it finished, ``"bounded"`` when it
ran out and the fast plan was kept.

Large groups. A coupled group with too many feasible joint regions (:data:`EXACT_MAX_JOINT`) or
tasked agents (:data:`EXACT_MAX_TASKED`) is planned without its product, by the anytime search
of :mod:`ltlabs.planning.anytime` (a prioritised rollout, then best responses until the time
limit) on the agents' own products T_i ⊗ B_i; its plan is checked by Spot and the feasibility
test before it is returned.

Bounds. Every group reports an admissible ``lower_bound`` on its optimal cost and the relative
``gap``: Σ of its agents' own optima with connectivity relaxed; for anytime groups also each
agent bound by its neighbours' monotone tasks dilated along the must-stay graph
(:func:`_dilated_bounds`) and a matching of must-stay pairs planned alone (:func:`_pair_bound`);
the exact pass's frontier when it stopped early. A plan whose cost meets its bound is
``"exact"``.

Replanning. ``plan_mission(mission, history=...)`` plans the rest of the tasks from the agents'
current regions, with every automaton started in the states reached by reading the executed
word (:meth:`ltlabs.logic.buchi.Buchi.states_after`).

Alignment. Groups are independent, but a team plan has one prefix and one suffix length: the
team prefix has the length of the longest group prefix (shorter groups continue around their
cycle) and the team suffix is lcm of the group cycle lengths (each group's cycle repeated). This
changes neither any agent's ω-word of regions nor any group's optimality; the team's reported
cost is that of the aligned lists (so a repeated cycle counts as many times as it appears in the
suffix), and each group's own optimal cost is in :attr:`TeamPlan.groups`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar

import numpy as np
import spot

from ltlabs.abstraction.feasibility import explain_pair, feasibility_matrix
from ltlabs.abstraction.placement import place_round
from ltlabs.abstraction.transition_system import (
    TransitionSystem,
    must_stay_neighbours,
    transition_system,
)
from ltlabs.errors import InfeasibleError, LtlabsError, PlacementError, UnsatisfiableError
from ltlabs.logic.buchi import parse_formula, rename_aps, translate
from ltlabs.logic.product import Product, product, team_product
from ltlabs.planning.exact import exact_lasso
from ltlabs.planning.lasso import ROUND_TIE, optimal_lasso
from ltlabs.spec.model import Mission

if TYPE_CHECKING:
    from ltlabs.planning.anytime import AgentModel

#: A joint region: one region name per agent of a group, in group order.
Joint = tuple[str, ...]
#: Validated executed words (:func:`_history`): agent → regions, start first, current last.
_Hist = dict[str, tuple[str, ...]]
_T = TypeVar("_T")


#: What "exact" is optimal over (printed by ``ltlabs plan`` and in its JSON).
EXACT_OVER = (
    "lassos of joint regions whose every round passes the pairwise connectivity test and "
    "place_round (a sufficient placement test: a round it cannot place is never planned, "
    "even when some placement exists)"
)


@dataclass(frozen=True)
class AgentPlan:
    """One agent's regions: ``prefix`` (``prefix[0]`` = start region), then ``suffix`` forever;
    ``prefix[-1] == suffix[-1]``."""

    prefix: tuple[str, ...]
    suffix: tuple[str, ...]


@dataclass(frozen=True)
class PlanCost:
    prefix: float
    suffix: float
    total: float
    suffix_weight: float


@dataclass(frozen=True)
class GroupPlan:
    """The optimal plan of one group before alignment, and the size of its product."""

    agents: tuple[str, ...]
    formula: str
    plans: dict[str, AgentPlan]
    cost: PlanCost
    product_states: int
    product_edges: int
    product_cost: float = 0.0
    #: "exact": optimal over all region lassos (the exact search of :mod:`ltlabs.planning.exact`
    #: finished, or the cost meets the lower bound); "bounded": within ``gap`` of the optimum.
    optimality: str = "bounded"
    #: Admissible lower bound on the group's optimal cost (module docstring, "Bounds").
    lower_bound: float = 0.0
    #: "product": searched on the group's product automaton; "anytime": rollout and best
    #: responses on the agents' own products (:mod:`ltlabs.planning.anytime`).
    method: str = "product"

    @property
    def gap(self) -> float:
        """(cost − lower_bound) / cost, 0 when the cost is 0."""
        return _gap(self.cost.total, self.lower_bound)


#: Relative tolerance of "the cost meets the bound".
_TOL = 1e-9


def _gap(cost: float, lower: float) -> float:
    if cost <= 0:
        return 0.0
    return max(0.0, (cost - lower) / cost)


@dataclass(frozen=True)
class TeamPlan:
    """The team's plan (see the module docstring for alignment)."""

    agents: dict[str, AgentPlan]
    cost: PlanCost
    groups: tuple[GroupPlan, ...]
    neighbours: dict[str, tuple[str, ...]]
    seconds: float = 0.0
    connectivity: str = "exists"

    @property
    def product_states(self) -> int:
        return sum(g.product_states for g in self.groups)

    @property
    def product_edges(self) -> int:
        return sum(g.product_edges for g in self.groups)

    def states(self) -> list[dict[str, str]]:
        """Team states {agent: region}: the prefix, then one suffix cycle."""
        names = list(self.agents)
        n_p = len(self.agents[names[0]].prefix)
        n_s = len(self.agents[names[0]].suffix)
        seq = {a: list(p.prefix) + list(p.suffix) for a, p in self.agents.items()}
        return [{a: seq[a][k] for a in names} for k in range(n_p + n_s)]

    def rounds(self) -> list[dict[str, tuple[str, str]]]:
        """The rounds to execute, each ``{agent: (from_region, to_region)}``: the prefix rounds,
        then one cycle of the suffix (``prefix[-1] → suffix[0] → … → suffix[-1]``)."""
        st = self.states()
        return [{a: (st[k][a], st[k + 1][a]) for a in st[k]} for k in range(len(st) - 1)]

    @property
    def num_prefix_rounds(self) -> int:
        return len(next(iter(self.agents.values())).prefix) - 1

    def F(self, agent: str, state: Mapping[str, str]) -> tuple[str, ...]:
        """F_i (paper eq. (TS)): the regions of agent i's must-stay neighbours in ``state``."""
        return tuple(state[j] for j in self.neighbours[agent])

    @property
    def optimality(self) -> str:
        """ "exact" when every group's plan is optimal over region lassos (see
        :attr:`GroupPlan.optimality`) and aligning them cost nothing (the team's cost is the sum
        of the groups' costs), else "bounded"."""
        ok = all(g.optimality == "exact" for g in self.groups)
        return "exact" if ok and self.alignment_cost <= _TOL * max(1.0, self.cost.total) else (
            "bounded"
        )

    @property
    def alignment_cost(self) -> float:
        """What the team plan costs more than its groups' own plans: repeated cycles and prefix
        rounds that alignment added (0 when the cycles could be padded for free)."""
        return max(0.0, self.cost.total - float(sum(g.cost.total for g in self.groups)))

    @property
    def lower_bound(self) -> float:
        """Σ of the groups' lower bounds: the team plan restricted to a group is a plan of the
        group, so no team plan costs less."""
        return float(sum(g.lower_bound for g in self.groups))

    @property
    def gap(self) -> float:
        """(cost − :attr:`lower_bound`) / cost, of the team plan as printed."""
        return _gap(self.cost.total, self.lower_bound)

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": "ok",
            "cost": {
                "prefix": round(self.cost.prefix, 9),
                "suffix": round(self.cost.suffix, 9),
                "total": round(self.cost.total, 9),
                "suffix_weight": self.cost.suffix_weight,
            },
            "agents": {
                a: {"prefix": list(p.prefix), "suffix": list(p.suffix)}
                for a, p in self.agents.items()
            },
            "product": {"states": self.product_states, "edges": self.product_edges},
            "seconds": round(self.seconds, 4),
            "connectivity": self.connectivity,
            "optimality": self.optimality,
            "lower_bound": round(self.lower_bound, 9),
            "gap": round(self.gap, 9),
            "alignment_cost": round(self.alignment_cost, 9),
            "exact_over": EXACT_OVER,
            "groups": [
                {
                    "agents": list(g.agents),
                    "formula": g.formula,
                    "cost": {
                        "prefix": round(g.cost.prefix, 9),
                        "suffix": round(g.cost.suffix, 9),
                        "total": round(g.cost.total, 9),
                    },
                    "product": {"states": g.product_states, "edges": g.product_edges},
                    "method": g.method,
                    "optimality": g.optimality,
                    "lower_bound": round(g.lower_bound, 9),
                    "gap": round(g.gap, 9),
                }
                for g in self.groups
            ],
        }


# -- building blocks ------------------------------------------------------------------------


def d_bars_of(mission: Mission) -> dict[str, float]:
    """d̄_B_i of every agent, from its robot model (the mission's ``Team``, built once)."""
    from ltlabs.robots.team import build_team

    return build_team(mission).d_bar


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


def _has_team_task(mission: Mission, agents: Sequence[str], team: bool = True) -> bool:
    return bool(team and mission.team_task and set(team_task_agents(mission)) <= set(agents))


def group_formula(
    mission: Mission, agents: Sequence[str], *, tasks: bool = True, team: bool = True
) -> spot.formula:
    """The LTL formula a group plans against: the conjunction of its agents' tasks (renamed
    ``agent.label`` when the group has more than one agent) and of the team task if it concerns
    the group."""
    parts: list[spot.formula] = []
    single = len(agents) == 1
    tt = _has_team_task(mission, agents, team)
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
    single = len(agents) == 1 and not _has_team_task(mission, agents, team)
    buchi = translate(f, location=f"the group {', '.join(agents)}", **kw)
    start = None
    if history:
        start = buchi.states_after(_letters(mission, agents, history, prefixed=not single))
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


def check_placeable(
    mission: Mission,
    plan: TeamPlan,
    d_bars: Mapping[str, float],
    agents: Sequence[str] | None = None,
) -> None:
    """Every round of the team plan (independent groups together; ``agents``: those of the plan,
    default all) can be placed; raise :class:`PlacementError` naming the first one that cannot."""
    seen: set[tuple[str, ...]] = set()
    rounds = plan.rounds()
    for n, rnd in enumerate(rounds):
        targets = {a: rnd[a][1] for a in agents or mission.agent_names}
        key = tuple(targets.values())
        if key in seen:
            continue
        seen.add(key)
        res = place_round(mission, d_bars, targets)
        if not res.ok:
            shown = ", ".join(f"{a} → {r}" for a, r in targets.items())
            raise PlacementError(
                f"round {n} of the plan (into row {n + 1} of its table: {shown}) cannot be placed: "
                f"{res.reason}. The regions "
                "are too small for the agents sent there together: enlarge them, lower "
                "controller.goal_clearance / planner.connectivity_margin, or give the agents "
                "tasks that do not crowd one region",
                diagnosis={
                    "kind": "placement",
                    "round": n,
                    "targets": targets,
                    "agent": res.agent,
                    "region": res.region,
                    "reason": res.reason,
                },
            )


def _letters(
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


def _joint_cost(prod: Product, pre: Sequence[Joint], cyc: Sequence[Joint], w: float) -> PlanCost:
    names = prod.system.region_names
    c = prod.system.C

    def step(x: Joint, y: Joint) -> float:
        return float(sum(c[names.index(u), names.index(v)] for u, v in zip(x, y, strict=True)))

    p = sum(step(x, y) for x, y in itertools.pairwise(pre))
    q = sum(step(x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
    return PlanCost(p, q, p + w * q, w)


def shorten(prefix: list[_T], cycle: list[_T]) -> tuple[list[_T], list[_T]]:
    """The cheapest lasso of the same ω-word: a cycle made of m equal laps becomes one lap, and
    while the prefix's last round equals the cycle's last round the prefix ends one round earlier
    (the cycle rotated). Both keep the word, so acceptance, and never raise the cost.

    >>> shorten(["a", "c", "a"], ["c", "a", "c", "a"])
    (['a'], ['c', 'a'])
    """
    n = len(cycle)
    for p in range(1, n + 1):
        if n % p == 0 and cycle == cycle[:p] * (n // p):
            cycle = cycle[:p]
            break
    while len(prefix) > 1 and (len(cycle) == 1 or prefix[-2] == cycle[-2]):
        if len(cycle) == 1 and prefix[-2] != cycle[-1]:
            break
        prefix = prefix[:-1]
        cycle = [cycle[-1], *cycle[:-1]]
    return prefix, cycle


def drop_idle_rounds(prefix: list[_T], cycle: list[_T]) -> tuple[list[_T], list[_T]]:
    """The lasso without rounds in which nobody moves (consecutive equal states, also around the
    cycle). The ω-word changes only by stuttering, so a plan whose tasks are all stutter
    invariant (Spot's ``is_stutter_invariant``: no X) stays accepted; the rounds are a subset of
    the old ones (feasible), and the cost drops by the stays removed.

    >>> drop_idle_rounds(["a", "a", "b"], ["b", "c", "c", "b"])
    (['a', 'b'], ['c', 'b'])
    """
    pre = [x for t, x in enumerate(prefix) if t == 0 or x != prefix[t - 1]]
    cyc = [x for t, x in enumerate(cycle) if x != cycle[t - 1]]  # cycle[-1] precedes cycle[0]
    return pre, cyc or [cycle[-1]]


def _cycle_accepted_from(prod: Product, q: int, cycle: Sequence[tuple[str, ...]]) -> bool:
    """Whether the Büchi automaton, started in state q, accepts the word L(cycle)^ω (Spot:
    :meth:`ltlabs.logic.buchi.Buchi.accepts`, ``parse_word(...).as_automaton()``)."""
    return prod.buchi.accepts([], [prod.label_of(t) for t in cycle], start=q)


def reprefix(
    prod: Product, pre: list[Joint], cyc: list[Joint], w: float, *, deadline: float = math.inf
) -> tuple[list[Joint], list[Joint]]:
    """The cheapest prefix for the region cycle ``cyc`` (any rotation), keeping the ω-word
    accepted: over the product states x = (c, q) with c the rotation's last joint region and
    L(rotation)^ω accepted from q (Spot), the shortest product path to x.

    The product lasso closes its cycle in the *product*; with a degeneralized automaton the
    counter state at the end of the cheapest prefix may not be the one the cycle closes in, so
    the lasso search can pay for a detour (patrol.yaml: 30 m of prefix where 10 m suffice).
    For a fixed cycle this prefix is optimal; the lasso found is one of the candidates, so the
    cost never rises.
    """
    from scipy.sparse.csgraph import dijkstra

    g = prod.csr().copy()
    g.data = g.data + ROUND_TIE  # fewer rounds among equal costs
    d0, pred, _ = dijkstra(g, indices=prod.initial, min_only=True, return_predecessors=True)
    here = _joint_cost(prod, pre, cyc, w)
    best = (here.total, pre, cyc)
    sys_of = {tuple(t): n for n, t in enumerate(prod.system.tuples.tolist())}
    idx = {r: k for k, r in enumerate(prod.system.region_names)}
    reached = np.isfinite(d0)
    for r in range(len(cyc)):
        if time.perf_counter() > deadline:
            break
        rot = cyc[r + 1 :] + cyc[: r + 1]  # ends in cyc[r]
        last = sys_of[tuple(idx[x] for x in rot[-1])]
        cands = np.flatnonzero(reached & (prod.state_sys == last))
        for x in cands[np.argsort(d0[cands], kind="stable")].tolist():
            if d0[x] + w * here.suffix >= best[0] - 1e-9:
                break
            if _cycle_accepted_from(prod, int(prod.state_q[x]), rot):
                path = [x]
                while pred[path[-1]] >= 0:
                    path.append(int(pred[path[-1]]))
                p2, c2 = shorten([prod.regions(s) for s in path[::-1]], list(rot))
                total = _joint_cost(prod, p2, c2, w).total
                if total < best[0] - 1e-9:
                    best = (total, p2, c2)
                break
    return best[1], best[2]


@dataclass(frozen=True)
class _Solved:
    plans: dict[str, AgentPlan]
    cost: PlanCost
    product_cost: float
    optimality: str
    lower_bound: float


def _solve(
    prod: Product, w: float, *, exact: bool = False, deadline: float = math.inf
) -> _Solved | None:
    """The group's plan on its product (:class:`_Solved`) or None when the product has no
    accepting run (no plan exists).

    With ``exact`` the plan is then certified (or improved) by the search over region lassos of
    :mod:`ltlabs.planning.exact`, until ``deadline``: optimality ``"exact"`` when it finished,
    ``"bounded"`` with the search's lower bound otherwise (and always without ``exact``, with
    lower bound 0)."""
    lasso = optimal_lasso(prod, w)
    if lasso is None:
        return None
    pre = [prod.regions(s) for s in lasso.prefix]
    cyc = [prod.regions(s) for s in lasso.cycle]
    pre, cyc = shorten(pre, cyc)
    pre, cyc = reprefix(prod, pre, cyc, w, deadline=deadline)
    cost = _joint_cost(prod, pre, cyc, w)
    optimality, lower = "bounded", 0.0
    if exact:
        res = exact_lasso(prod, w, cost.total, deadline=deadline)
        if res.cycle:
            p2 = [prod.regions(s) for s in res.prefix]
            names = prod.system.region_names
            c2 = [tuple(names[k] for k in prod.system.tuples[s]) for s in res.cycle]
            p2, c2 = shorten(p2, c2)
            cost2 = _joint_cost(prod, p2, c2, w)
            if cost2.total < cost.total - 1e-9:
                pre, cyc, cost = p2, c2, cost2
        if res.complete:
            optimality, lower = "exact", cost.total
        else:  # the A* keys carry the per-round tie-break: take it off
            lower = min(cost.total, max(0.0, res.lower_bound * (1 - 1e-9) - 1e-6))
    plans = {
        a: AgentPlan(tuple(r[i] for r in pre), tuple(r[i] for r in cyc))
        for i, a in enumerate(prod.system.agents)
    }
    return _Solved(plans, cost, lasso.prefix_cost + w * lasso.suffix_cost, optimality, lower)


def align(
    plans: Sequence[Mapping[str, AgentPlan]],
    *,
    paddable: Sequence[bool] | None = None,
    lap_costs: Sequence[float] | None = None,
    stay_cost: float = 0.0,
    cost_of: Callable[[Mapping[str, AgentPlan]], float] | None = None,
) -> dict[str, AgentPlan]:
    """One prefix length (the longest) and one suffix length L for all groups (module
    docstring, "Alignment"), without changing any agent's ω-word up to stuttering.

    A group whose ``paddable`` flag is set (its tasks are stutter invariant) may have its cycle
    padded with idle rounds (all its agents stay; ``stay_cost`` each, against ``lap_costs``, the
    cost of one lap of each group's cycle) and its prefix lengthened by idling at a round end; the others repeat their cycle (L a multiple of its length) and
    continue around it in the prefix. L is the length of least total suffix cost (one group's
    cycle of 2 rounds and another's of 3 give L = 3 with one idle round at stay cost 0, not
    lcm = 6). ``cost_of`` (aligned plans of one group → its cost) chooses the cheapest prefix
    extension; without it the groups continue around their cycles.

    >>> g1 = {"x": AgentPlan(("a",), ("b", "a"))}
    >>> g2 = {"y": AgentPlan(("a",), ("b", "c", "a"))}
    >>> align([g1, g2])["x"].suffix            # lcm: the 2-round cycle three times
    ('b', 'a', 'b', 'a', 'b', 'a')
    >>> align([g1, g2], paddable=[True, True])["x"].suffix   # one idle round instead
    ('b', 'a', 'a')
    """
    if paddable is None:
        paddable = [False] * len(plans)
    if lap_costs is None:
        lap_costs = [0.0] * len(plans)
    firsts = [next(iter(p.values())) for p in plans]
    n_p = max(len(f.prefix) for f in firsts)
    lens = [len(f.suffix) for f in firsts]
    sizes = [len(p) for p in plans]
    n_s = _cycle_length(sizes, lens, paddable, lap_costs, stay_cost)
    out: dict[str, AgentPlan] = {}
    for p, n_c, pad, lap in zip(plans, lens, paddable, lap_costs, strict=True):
        laps, idle = n_s // n_c, n_s % n_c
        if pad and idle == 0 and laps > 1:
            laps, idle = _laps_or_idle(len(p), n_c, laps, lap, stay_cost)
        elif pad:
            laps, idle = 1, n_s - n_c
        cyc = {a: list(ap.suffix) * laps + [ap.suffix[-1]] * idle for a, ap in p.items()}
        pre = {a: list(ap.prefix) for a, ap in p.items()}
        extra = n_p - len(next(iter(pre.values())))
        # j rounds along the cycle, then extra − j idle rounds in a round end: j ≥ 1 when the
        # prefix is the start alone, which need not be feasible for the group's pairs (one
        # agent has no pair: it may idle at its start)
        lo = 0 if len(next(iter(pre.values()))) > 1 or len(p) == 1 else min(1, extra)
        choices = range(lo, extra + 1) if pad and cost_of is not None else [extra]
        best: tuple[float, dict[str, AgentPlan]] | None = None
        for j in choices:
            cand: dict[str, AgentPlan] = {}
            for a in p:
                c = cyc[a]
                hold = c[j - 1] if j > 0 else pre[a][-1]
                new_pre = pre[a] + c[:j] + [hold] * (extra - j)
                cand[a] = AgentPlan(tuple(new_pre), tuple(c[j:] + c[:j]))
            cost = cost_of(cand) if cost_of is not None and len(choices) > 1 else 0.0
            if best is None or cost < best[0] - 1e-12:
                best = (cost, cand)
        assert best is not None
        out.update(best[1])
    return out


def _laps_or_idle(n_agents: int, n_c: int, laps: int, lap: float, stay_cost: float) -> tuple[int, int]:
    """(laps, idle rounds) filling laps · n_c rounds: the laps, or one lap and idle rounds when
    that is cheaper (a positive stay cost may make repeating the cycle the cheaper)."""
    idle = stay_cost * n_agents * (laps - 1) * n_c
    return (1, (laps - 1) * n_c) if idle < (laps - 1) * lap else (laps, 0)


def _cycle_length(
    sizes: Sequence[int],
    lens: Sequence[int],
    paddable: Sequence[bool],
    laps: Sequence[float],
    stay_cost: float,
) -> int:
    """The team's cycle length: lcm of the cycles that cannot be padded, then the length of
    least Σ suffix cost up to lcm of all (padded groups pay ``stay_cost`` per agent per idle
    round, the others repeat their cycle)."""
    full = math.lcm(*lens)
    if not any(paddable):
        return full
    fixed = math.lcm(*[n for n, pad in zip(lens, paddable, strict=True) if not pad] or [1])
    longest = max(lens)
    best = (math.inf, full)
    n = fixed * max(1, -(-longest // fixed))  # the least multiple of fixed ≥ longest
    for _ in range(10_000):
        if n > full:
            break
        total = 0.0
        for size, n_c, pad, lap in zip(sizes, lens, paddable, laps, strict=True):
            if n % n_c == 0:
                rep = (n // n_c) * lap
                total += min(rep, lap + stay_cost * size * (n - n_c)) if pad else rep
            else:  # only padded groups get here (fixed divides n)
                total += lap + stay_cost * size * (n - n_c)
        if total < best[0] - 1e-12:
            best = (total, n)
        n += fixed
    return best[1]


def plan_cost(mission: Mission, plans: Mapping[str, AgentPlan]) -> PlanCost:
    """Cost of aligned plans: rounds inside the prefix, and one cycle
    ``prefix[-1] → suffix[0] → … → suffix[-1]``."""
    idx = {r: k for k, r in enumerate(mission.region_names)}
    p = np.array([r.center for r in mission.regions], dtype=float)
    stay = mission.planner.stay_cost

    def step(u: str, v: str) -> float:
        return stay if u == v else float(np.linalg.norm(p[idx[u]] - p[idx[v]]))

    pre = suf = 0.0
    for ap in plans.values():
        pre += sum(step(u, v) for u, v in itertools.pairwise(ap.prefix))
        cyc = [ap.prefix[-1], *ap.suffix]
        suf += sum(step(u, v) for u, v in itertools.pairwise(cyc))
    w = mission.planner.suffix_weight
    return PlanCost(pre, suf, pre + w * suf, w)


# -- diagnosis ---------------------------------------------------------------------------------


def _unsat_agent(
    mission: Mission, a: str, ts: TransitionSystem, *, replanning: bool = False
) -> NoReturn:
    task = mission.agent(a).task
    after = " after the executed word" if replanning else ""
    raise UnsatisfiableError(
        f"agent {a}'s task is unsatisfiable on its own{after}: no run of T_{a} (regions "
        f"{', '.join(ts.states)}) satisfies {task!r}",
        diagnosis={"kind": "agent-task", "agent": a, "task": task},
    )


def _diagnose_group(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
) -> NoReturn:
    """Raise the error that says why the group has no plan (called when it has none)."""
    w = mission.planner.suffix_weight
    mode = mission.planner.connectivity
    tt = mission.team_task if set(team_task_agents(mission)) <= set(agents) else None
    free = None
    if tt:
        if _solve(group_product(mission, agents, tss, d_bars, pairs=(), tasks=False), w) is None:
            raise UnsatisfiableError(
                f"the team task is unsatisfiable on its own: no synchronous run of "
                f"{', '.join(agents)} satisfies {tt!r}",
                diagnosis={"kind": "team-task", "team_task": tt, "agents": list(agents)},
            )
        free = _solve(group_product(mission, agents, tss, d_bars, pairs=()), w)
        if free is None:
            tasked = [a for a in agents if mission.agent(a).task]
            raise UnsatisfiableError(
                f"the team task {tt!r} conflicts with the tasks of {', '.join(tasked)}: each is "
                f"satisfiable alone, not together (even without connectivity constraints)",
                diagnosis={"kind": "team-conflict", "team_task": tt, "agents": tasked},
            )
    pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    for i, j in pairs:
        sub = group_product(mission, (i, j), tss, d_bars, pairs=[(i, j)], team=False)
        if _solve(sub, w) is not None:
            continue
        loose = _solve(group_product(mission, (i, j), tss, d_bars, pairs=(), team=False), w)
        raise _infeasible(mission, d_bars, [(i, j)], loose.plans if loose else {}, mode)
    if free is None:
        free = _solve(group_product(mission, agents, tss, d_bars, pairs=()), w)
    _unplaceable_group(mission, agents, tss, d_bars)  # pairwise feasible, but not placeable?
    raise _infeasible(mission, d_bars, pairs, free.plans if free else {}, mode, joint=True)


def _unplaceable_group(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
) -> None:
    """Raise PlacementError when the group has plans whose rounds pass the pairwise tests, but
    none whose rounds can all be placed (agents crowding a region, or a must-stay chain)."""
    w = mission.planner.suffix_weight
    res = _solve(group_product(mission, agents, tss, d_bars, placement=False), w)
    if res is None:
        return
    aligned = {a: res.plans[a] for a in agents}
    plan = TeamPlan(aligned, plan_cost(mission, aligned), (), must_stay_neighbours(mission))
    try:
        check_placeable(mission, plan, d_bars, agents)
    except PlacementError as exc:
        raise PlacementError(
            f"the group {', '.join(agents)} has no plan whose rounds can all be placed; the "
            f"best plan of the pairwise tests fails: {exc}",
            diagnosis=exc.diagnosis,
        ) from None


def _infeasible(
    mission: Mission,
    d_bars: Mapping[str, float],
    pairs: Sequence[tuple[str, str]],
    loose_plans: Mapping[str, AgentPlan],
    mode: str,
    *,
    joint: bool = False,
) -> InfeasibleError:
    """InfeasibleError naming the pair(s) and the region pairs that block, read off the plan the
    agents would follow without connectivity constraints."""
    blocks: list[list[str]] = []
    lines: list[str] = []
    feas = {p: feasibility_matrix(mission, d_bars, *p, mode) for p in pairs}
    names = mission.region_names
    for i, j in pairs:
        if i not in loose_plans or j not in loose_plans:
            continue
        a, b = loose_plans[i], loose_plans[j]
        seq_i, seq_j = list(a.prefix) + list(a.suffix), list(b.prefix) + list(b.suffix)
        for ri, rj in zip(seq_i[1:], seq_j[1:], strict=True):
            if not feas[(i, j)][names.index(ri), names.index(rj)] and [i, j, ri, rj] not in blocks:
                blocks.append([i, j, ri, rj])
                lines.append(explain_pair(mission, d_bars, i, j, ri, rj, mode))
    who = " and ".join(f"{i}–{j}" for i, j in pairs)
    head = f"the tasks are satisfiable alone but not under connectivity ({mode}): " + (
        f"jointly, pairs {who} cannot all stay connected" if joint else f"pair {who} blocks"
    )
    if lines:
        head += "; the unconstrained plan needs " + "; ".join(lines)
    return InfeasibleError(
        head,
        diagnosis={
            "kind": "connectivity",
            "mode": mode,
            "pairs": [list(p) for p in pairs],
            "blocking": [{"agents": [i, j], "regions": [ri, rj]} for i, j, ri, rj in blocks],
        },
    )


# -- the planner -------------------------------------------------------------------------------


#: A coupled group is planned on its product automaton when it has at most this many feasible
#: joint regions (the product has ≥ that number squared edges per Büchi state) and at most
#: :data:`EXACT_MAX_TASKED` agents with tasks (the conjunction's automaton can be exponential in
#: their number); otherwise by the anytime search (:mod:`ltlabs.planning.anytime`).
EXACT_MAX_JOINT = 2_000
EXACT_MAX_TASKED = 6


def _history(
    mission: Mission,
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
) -> _Hist | None:
    """Validated executed words: agent → regions (start first, current last), all one length."""
    if history is None and start_regions is None:
        return None
    hist = {a: tuple(v) for a, v in (history or {}).items()}
    for a, r in (start_regions or {}).items():
        hist.setdefault(a, (r,))
    names = set(mission.region_names)
    for a, word in hist.items():
        if a not in mission.agent_names:
            raise LtlabsError(f"replanning: no agent named {a!r} (agents: {mission.agent_names})")
        bad = [r for r in word if r not in names]
        if not word or bad:
            raise LtlabsError(
                f"replanning: agent {a}'s executed word {list(word)} must be a non-empty list of "
                f"regions of the mission ({', '.join(mission.region_names)})"
            )
    lengths = {len(w) for w in hist.values()}
    if len(lengths) > 1:
        raise LtlabsError(
            f"replanning: executed words of different lengths {sorted(lengths)}: rounds are "
            f"synchronous, every agent's word has one region per round"
        )
    return hist


def reached_states(
    mission: Mission, history: Mapping[str, Sequence[str]]
) -> dict[tuple[str, ...], frozenset[int]]:
    """Per group of :func:`groups_of`, the states of the group's Büchi automaton
    (``translate(group_formula(mission, group))``) reached by reading the executed word
    ``history`` (agent → regions, start first, current last). An empty set means the group's
    tasks can no longer be satisfied. Informative: :func:`plan_mission` with ``history`` computes
    the states it needs itself."""
    hist = _history(mission, None, history)
    assert hist is not None  # history is given
    out: dict[tuple[str, ...], frozenset[int]] = {}
    for agents in groups_of(mission):
        single = len(agents) == 1 and not _has_team_task(mission, agents)
        b = translate(group_formula(mission, agents))
        mask = b.states_after(_letters(mission, agents, hist, prefixed=not single))
        out[agents] = frozenset(np.flatnonzero(mask).tolist())
    return out


def plan_mission(
    mission: Mission,
    *,
    d_bars: Mapping[str, float] | None = None,
    start_regions: Mapping[str, str] | None = None,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
) -> TeamPlan:
    """A connectivity-feasible team lasso plan, optimal or with a stated bound (module docstring).

    Parameters
    ----------
    mission : Mission
    d_bars : mapping agent → d̄_B_i, optional
        Computed from the robot models when omitted.
    start_regions : mapping agent → region, optional
        Plan from these regions instead of the spec's start (Π_i0); the tasks start afresh.
    history : mapping agent → sequence of regions, optional
        Replanning: the executed word of every agent (its region at the start and after every
        executed round, the current region last; all words one length). The plan starts in the
        last regions and each automaton in the states reached by reading the word, so the rest
        of the tasks is planned under the same connectivity rules. ``prefix[0]`` of the new plan
        is the current region; its cost counts the rounds still to go.
    time_limit : float, optional
        Seconds (default ``mission.planner.time_limit``) after which the search stops improving
        and returns the best plan with its bound; Spot's translations share it.

    Raises
    ------
    UnsatisfiableError
        An agent's task has no run on its own T_i, or the team task is unsatisfiable or
        conflicts with the agents' tasks.
    InfeasibleError
        The tasks are satisfiable, but not under the connectivity constraints; the diagnosis
        names the pair(s) and the regions that block.
    PlanningError
        (kind ``search-limit``) the anytime search of a large group found no plan in time.
    """
    t0 = time.perf_counter()
    if time_limit is None:
        time_limit = mission.planner.time_limit
    deadline = t0 + float(time_limit)
    if d_bars is None:
        d_bars = d_bars_of(mission)
    d_bars = dict(d_bars)
    hist = _history(mission, start_regions, history)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if hist:
        tss = {a: (ts.starting_in(hist[a][-1]) if a in hist else ts) for a, ts in tss.items()}
        missing = [a for a in mission.agent_names if a not in hist]
        if missing:  # the others stay where the spec starts them, word of the same length
            n = len(next(iter(hist.values())))
            for a in missing:
                hist[a] = (sorted(tss[a].initial)[0],) * n
    w = mission.planner.suffix_weight
    alone: dict[str, tuple[_Solved, Product]] = {}
    for a in mission.agent_names:
        if mission.agent(a).task:
            prod = group_product(
                mission,
                (a,),
                tss,
                d_bars,
                team=False,
                history=_sub(hist, (a,)),
                time_limit=max(1.0, deadline - time.perf_counter()),
                prune=True,
            )
            res = _solve(prod, w, exact=True, deadline=deadline)
            if res is None:
                _unsat_agent(mission, a, tss[a], replanning=hist is not None)
            alone[a] = (res, prod)
    done: dict[tuple[str, ...], GroupPlan] = {}
    parts = groups_of(mission)
    while True:
        for agents in parts:
            if agents in done:
                continue
            single_alone = len(agents) == 1 and agents[0] in alone
            # a team task over no agent ("false") concerns every group, so no shortcut then
            if single_alone and not _has_team_task(mission, agents):
                res, prod = alone[agents[0]]
                done[agents] = _group_plan(agents, prod, res, "product")
                continue
            relaxed = float(sum(alone[a][0].lower_bound for a in agents if a in alone))
            done[agents] = _plan_group(
                mission, agents, tss, d_bars, hist, alone, relaxed, w, deadline
            )
        groups = [done[g] for g in parts]
        pad = [_stutter_invariant(mission, g.agents) for g in groups]
        plan = _team_plan(mission, groups, pad, t0)
        # groups planned apart may crowd one region in the same round: plan the groups that
        # meet there as one (its product keeps only placeable rounds), until every round places
        try:
            try:
                check_placeable(mission, plan, d_bars)
            except PlacementError:
                if not any(pad):
                    raise
                plan = _team_plan(mission, groups, [False] * len(groups), t0)  # no idle rounds
                check_placeable(mission, plan, d_bars)
        except PlacementError as exc:
            diag = exc.diagnosis
            crowd = {a for a, r in diag["targets"].items() if r == diag["region"]}
            meet = [g for g in parts if crowd & set(g)]
            if len(meet) < 2:
                raise
            merged = tuple(a for a in mission.agent_names if any(a in g for g in meet))
            parts = [g for g in parts if g not in meet] + [merged]
            parts.sort(key=lambda g: mission.agent_names.index(g[0]))
            continue
        return plan


def _team_plan(
    mission: Mission, groups: Sequence[GroupPlan], pad: Sequence[bool], t0: float
) -> TeamPlan:
    """The groups' plans aligned (:func:`align`, idle rounds where ``pad`` allows) as one."""

    def cost_of(plans: Mapping[str, AgentPlan]) -> float:
        return plan_cost(mission, plans).total

    aligned = align(
        [g.plans for g in groups],
        paddable=pad,
        lap_costs=[g.cost.suffix for g in groups],
        stay_cost=mission.planner.stay_cost,
        cost_of=cost_of,
    )
    aligned = {a: aligned[a] for a in mission.agent_names}
    return TeamPlan(
        agents=aligned,
        cost=plan_cost(mission, aligned),
        groups=tuple(groups),
        neighbours=must_stay_neighbours(mission),
        seconds=time.perf_counter() - t0,
        connectivity=mission.planner.connectivity,
    )


def _stutter_invariant(mission: Mission, agents: Sequence[str]) -> bool:
    """Whether the group's formula is stutter invariant (Spot), so that idle rounds of the whole
    group keep every agent's word accepted: each task (and the team task, if it concerns the
    group) is; a conjunction of stutter-invariant formulas is."""
    texts = [mission.agent(a).task for a in agents]
    if _has_team_task(mission, agents):
        texts.append(mission.team_task)
    return all(_stutter_invariant_text(t) for t in texts if t)


_STUTTER: dict[str, bool] = {}


def _stutter_invariant_text(text: str) -> bool:
    if text not in _STUTTER:
        f = parse_formula(text)
        # X-free formulas are stutter invariant (syntactic, instant); others are decided by
        # Spot only when small, else not padded
        _STUTTER[text] = bool(
            f.is_syntactic_stutter_invariant()
            or (spot.length(f) <= 40 and spot.is_stutter_invariant(f))
        )
    return _STUTTER[text]


def _sub(hist: _Hist | None, agents: Sequence[str]) -> _Hist | None:
    return {a: hist[a] for a in agents} if hist else None


def _group_plan(
    agents: tuple[str, ...],
    prod: Product | None,
    res: _Solved,
    method: str,
    lower: float | None = None,
) -> GroupPlan:
    lb = res.lower_bound if lower is None else max(res.lower_bound, lower)
    lb = min(lb, res.cost.total)
    optimality = res.optimality
    if optimality != "exact" and res.cost.total - lb <= 1e-9 * max(1.0, res.cost.total):
        optimality = "exact"  # the plan meets the lower bound
    return GroupPlan(
        agents,
        prod.buchi.formula if prod is not None else "",
        res.plans,
        res.cost,
        prod.num_states if prod is not None else 0,
        prod.num_edges if prod is not None else 0,
        res.product_cost,
        optimality,
        lb,
        method,
    )


def _joint_count(mission: Mission, agents: Sequence[str], d_bars: Mapping[str, float]) -> float:
    """Number of joint regions feasible for the group's must-stay pairs along a spanning forest
    (exact for a tree, an upper bound otherwise), counted without enumerating them."""
    from ltlabs.planning.anytime import _Tree, masks_of

    pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    mode = mission.planner.connectivity
    masks = masks_of(agents, {p: feasibility_matrix(mission, d_bars, *p, mode) for p in pairs})
    tree = _Tree(len(agents), masks)
    k = len(mission.region_names)
    total = 1.0
    for order, parent in tree.orders(0):
        cnt = {v: np.ones(k) for v in order}
        for v in reversed(order[1:]):
            u = parent[v]
            cnt[u] = cnt[u] * (tree.adj[u][v].astype(float) @ cnt[v])
        total *= float(cnt[order[0]].sum())
    return total


def _plan_group(
    mission: Mission,
    agents: tuple[str, ...],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: _Hist | None,
    alone: Mapping[str, tuple[_Solved, Product]],
    relaxed: float,
    w: float,
    deadline: float,
) -> GroupPlan:
    """One coupled group: on its product when that is small enough, else the anytime search."""
    tasked = [a for a in agents if mission.agent(a).task]
    team = _has_team_task(mission, agents)
    joint = _joint_count(mission, agents, d_bars)
    small = joint <= EXACT_MAX_JOINT and len(tasked) <= EXACT_MAX_TASKED
    if small or team:
        left = deadline - time.perf_counter()
        # the conjunction's automaton may blow up: leave the anytime search time when it does
        spot_time = max(1.0, left if team else left / 4)
        try:
            prod = group_product(
                mission, agents, tss, d_bars, history=_sub(hist, agents), time_limit=spot_time
            )
        except LtlabsError as exc:
            if team:
                raise LtlabsError(
                    f"the group {', '.join(agents)} has a team task, which only the product "
                    f"search handles, and its product cannot be built: {exc}"
                ) from None
        else:
            res = _solve(prod, w, exact=True, deadline=deadline)
            if res is None:
                _diagnose_group(mission, agents, tss, d_bars)
            return _group_plan(agents, prod, res, "product", relaxed)
    return _anytime_group(mission, agents, tss, d_bars, hist, alone, relaxed, w, deadline, joint)


def _anytime_group(
    mission: Mission,
    agents: tuple[str, ...],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: _Hist | None,
    alone: Mapping[str, tuple[_Solved, Product]],
    relaxed: float,
    w: float,
    deadline: float,
    joint: float = math.inf,
) -> GroupPlan:
    from ltlabs.planning import anytime as at

    models = []
    for a in agents:
        if a in alone:
            prod = alone[a][1]
        else:
            prod = group_product(
                mission, (a,), tss, d_bars, tasks=False, team=False, history=_sub(hist, (a,))
            )
        models.append(at.agent_model(prod))
    pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    mode = mission.planner.connectivity
    masks = at.masks_of(agents, {p: feasibility_matrix(mission, d_bars, *p, mode) for p in pairs})
    tree = at._Tree(len(agents), masks, placeable_rows(mission, agents, d_bars))
    C = tss[agents[0]].cost_matrix()
    best = None
    tried = 0
    # first plan: the first rollout that succeeds, improved by best responses
    for order, lam in zip(at.orders_to_try(models), itertools.cycle((1.0, 0.5, 0.0))):
        if time.perf_counter() > deadline or tried >= at.MAX_ROLLOUTS:
            break
        tried += 1
        lasso = at.rollout(models, C, tree, order, follower_weight=lam, deadline=deadline)
        if lasso is not None:
            best = at.improve(models, lasso, C, tree, w, deadline)
            break
    if best is not None:
        relaxed = max(relaxed, _pair_bound(mission, agents, tss, d_bars, hist, alone, w, deadline))
        for order, lam in zip(at.orders_to_try(models, seed=1), itertools.cycle((1.0, 0.5, 0.0))):
            if time.perf_counter() > deadline or tried >= at.MAX_ROLLOUTS:
                break
            if at.lasso_cost(C, best.regions, best.n_prefix, w) <= relaxed + 1e-9:
                break
            tried += 1
            lasso = at.rollout(models, C, tree, order, follower_weight=lam, deadline=deadline)
            if lasso is None:
                continue
            lasso = at.improve(models, lasso, C, tree, w, deadline)
            if at.lasso_cost(C, lasso.regions, lasso.n_prefix, w) < at.lasso_cost(
                C, best.regions, best.n_prefix, w
            ):
                best = lasso
    if best is None:
        return _after_failed_rollouts(
            mission, agents, tss, d_bars, hist, relaxed, w, deadline, joint, tried
        )
    names = tss[agents[0]].states
    rows = [tuple(names[k] for k in r) for r in best.regions]
    pre, cyc = shorten(rows[: best.n_prefix], rows[best.n_prefix :])
    tasks = [mission.agent(a).task for a in agents]
    if all(spot.is_stutter_invariant(parse_formula(t)) for t in tasks if t):
        pre, cyc = drop_idle_rounds(pre, cyc)
    _check_plan(mission, agents, models, alone, tss, d_bars, pre, cyc, hist)
    fake = _JointCost(tss[agents[0]])
    cost = fake.cost(pre, cyc, w)
    plans = {
        a: AgentPlan(tuple(r[i] for r in pre), tuple(r[i] for r in cyc))
        for i, a in enumerate(agents)
    }
    res = _Solved(plans, cost, cost.total, "bounded", 0.0)
    g = _group_plan(agents, None, res, "anytime", relaxed)
    n_states = sum(
        int(np.isfinite(md.H).sum()) for md in models
    )  # the agents' own products, all that was searched
    return dataclasses.replace(g, formula=_formula_text(mission, agents), product_states=n_states)


#: When every rollout of the anytime search fails, a group with at most this many feasible joint
#: regions is planned on its product instead (complete: it finds a plan whenever one exists).
FALLBACK_MAX_JOINT = 20_000


def _after_failed_rollouts(
    mission: Mission,
    agents: tuple[str, ...],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: _Hist | None,
    relaxed: float,
    w: float,
    deadline: float,
    joint: float,
    tried: int,
) -> GroupPlan:
    """The rollouts are incomplete (a greedy round choice can lead where no lap closes): fall
    back to the complete product search when the group fits it, else say what stopped."""
    from ltlabs.errors import PlanningError
    from ltlabs.planning import anytime as at

    why = ""
    if joint <= FALLBACK_MAX_JOINT:
        left = max(1.0, deadline - time.perf_counter())
        try:
            prod = group_product(
                mission, agents, tss, d_bars, history=_sub(hist, agents), time_limit=left
            )
        except LtlabsError as exc:
            why = f"; the product search it falls back to could not run: {exc}"
        else:
            res = _solve(prod, w, exact=True, deadline=max(deadline, time.perf_counter() + 1.0))
            if res is None:
                _diagnose_group(mission, agents, tss, d_bars)
            return _group_plan(agents, prod, res, "product", relaxed)
    else:
        why = (
            f"; the group has {joint:,.0f} feasible joint regions, more than the "
            f"{FALLBACK_MAX_JOINT:,} of the complete product search"
        )
    out_of_time = time.perf_counter() > deadline
    stop = (
        "within the time limit (planner.time_limit / --time-limit)"
        if out_of_time
        else f"after all {tried} rollouts it tries (anytime.MAX_ROLLOUTS = {at.MAX_ROLLOUTS})"
    )
    hint = (
        "Raise the time limit, or loosen the must-stay links"
        if out_of_time
        else "More time does not help; loosen the must-stay links or split the group"
    )
    raise PlanningError(
        f"no plan found for the group {', '.join(agents)} ({len(agents)} coupled agents) {stop}: "
        f"the anytime search is incomplete; its tasks are satisfiable alone{why}. {hint}",
        diagnosis={
            "kind": "search-limit",
            "agents": list(agents),
            "rollouts": tried,
            "out_of_time": out_of_time,
        },
    )


def _pair_bound(
    mission: Mission,
    agents: tuple[str, ...],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: _Hist | None,
    alone: Mapping[str, tuple[_Solved, Product]],
    w: float,
    deadline: float,
) -> float:
    """A lower bound at least the relaxed one: for a matching M of must-stay pairs,
    Σ_{(i,j) ∈ M} opt_ij + Σ_{i unmatched} opt_i, opt_ij the optimum of the pair alone (its two
    tasks, connectivity between the two only; a lower bound of it when its exact search stops
    early). The group's plan restricted to a pair is a plan of the pair, so this is admissible;
    the matching of most gain (opt_ij − opt_i − opt_j) among the pairs of a spanning forest of
    the must-stay graph is taken (exact tree DP; on a chain, all pairs)."""
    single = {a: (alone[a][0].lower_bound if a in alone else 0.0) for a in agents}
    dil = _dilated_bounds(mission, agents, tss, d_bars, hist, w, deadline)
    single = {a: max(single[a], dil.get(a, 0.0)) for a in agents}
    gains: dict[tuple[str, str], float] = {}
    pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    for i, j in pairs:
        if time.perf_counter() > deadline:
            break
        left = max(0.5, deadline - time.perf_counter())
        try:
            prod = group_product(
                mission,
                (i, j),
                tss,
                d_bars,
                pairs=[(i, j)],
                team=False,
                history=_sub(hist, (i, j)),
                time_limit=left,
            )
        except LtlabsError:
            continue
        res = _solve(prod, w, exact=True, deadline=deadline)
        if res is None:
            continue
        gain = res.lower_bound - single[i] - single[j]
        if gain > 1e-9:
            gains[(i, j)] = gains[(j, i)] = gain
    return float(sum(single.values()) + _forest_matching(agents, gains))


def _positive(f: spot.formula) -> bool:
    """Whether no proposition occurs negated in the negative normal form of f (f is then
    monotone: making more propositions true keeps a word accepted)."""
    nnf = spot.negative_normal_form(f)
    found: list[spot.formula] = []

    def walk(g: spot.formula) -> None:
        if g.kind() == spot.op_Not:
            found.append(g)
        for c in g:
            walk(c)

    walk(nnf)
    return not found


def _dilated_bounds(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: _Hist | None,
    w: float,
    deadline: float,
) -> dict[str, float]:
    """Per agent j, a lower bound on its own cost in any plan of the group: the largest over
    witnesses i (agents with a task φ_i in which no proposition is negated) of j's optimum for
    φ_j ∧ φ_i dilated along the must-stay path i → j.

    Every round ends feasible for each pair of the path, so when i is in region k', j is in a
    region k with R[k', k], R the composition of the pairs' feasibility matrices along the path.
    Renaming each proposition p of φ_i to one that holds where some p-region relates by R gives
    a formula j's word satisfies whenever i's satisfies φ_i, since φ_i is monotone (the start
    letter, not constrained by feasibility, gets every renamed proposition, which monotonicity
    allows). So j's optimum for the conjunction bounds j's cost: the chain's tip patrolling both
    ends forces the agents behind it to sweep too, which the relaxed bound does not see."""
    mode = mission.planner.connectivity
    nb = {a: [b for b in must_stay_neighbours(mission)[a] if b in agents] for a in agents}
    names = mission.region_names
    k_n = len(names)
    feas: dict[tuple[str, str], np.ndarray] = {}

    def mask(a: str, b: str) -> np.ndarray:
        if (a, b) not in feas:
            feas[(a, b)] = feasibility_matrix(mission, d_bars, a, b, mode)
        return feas[(a, b)]

    out: dict[str, float] = {}
    witnesses: list[tuple[str, spot.formula]] = []
    for i in agents:
        task = mission.agent(i).task
        if task:
            f = parse_formula(task, location=f"agents.{i}.task", source=mission.source)
            if _positive(f):
                witnesses.append((i, f))
    for i, f_i in witnesses:
        parent: dict[str, str | None] = {i: None}  # BFS tree of the must-stay graph from i
        queue = [i]
        for u in queue:
            for v in nb[u]:
                if v not in parent:
                    parent[v] = u
                    queue.append(v)
        rel = {i: np.eye(k_n, dtype=bool)}
        for v in queue[1:]:
            pv = parent[v]
            assert pv is not None  # only i has no parent
            rel[v] = (rel[pv].astype(np.uint8) @ mask(pv, v).astype(np.uint8)) > 0
        labels_i = [r.labels for r in mission.regions]
        aps = sorted(p.ap_name() for p in spot.atomic_prop_collect(f_i))
        for j in queue[1:]:
            if time.perf_counter() > deadline:
                return out
            # where the renamed proposition "@p" holds for j: regions related to a p-region
            holds = {
                p: np.asarray(rel[j][[k for k in range(k_n) if p in labels_i[k]]].any(axis=0))
                for p in aps
            }
            if all(h.all() for h in holds.values()):
                continue  # dilated to "everywhere": nothing to learn
            ren = {p: f"@{i}.{p}" for p in aps}

            def sub(g: spot.formula, ren: dict[str, str] = ren) -> spot.formula:
                if g.kind() == spot.op_ap:
                    return spot.formula.ap(ren[g.ap_name()])
                return g.map(sub)

            parts = [sub(f_i)]
            task_j = mission.agent(j).task
            if task_j:
                parts.append(parse_formula(task_j, location=f"agents.{j}.task"))
            ts = tss[j]
            new_labels = tuple(
                frozenset(ts.labels[k] | {ren[p] for p in aps if holds[p][k]}) for k in range(k_n)
            )
            ts2 = dataclasses.replace(ts, labels=new_labels)
            left = max(0.5, deadline - time.perf_counter())
            try:
                buchi = translate(spot.formula.And(parts), location=f"agents.{j}", time_limit=left)
            except LtlabsError:
                continue
            # the start letter (and any executed round) gets every renamed proposition
            past = [hist[j][t] for t in range(len(hist[j]))] if hist else [sorted(ts.initial)[0]]
            letters = [set(mission.region(r).labels) | set(ren.values()) for r in past]
            start = buchi.states_after(letters)
            res = _solve(product(ts2, buchi, start, prune=True), w, exact=True, deadline=deadline)
            if res is None:  # cannot happen when the group has a plan; no bound from it
                continue
            out[j] = max(out.get(j, 0.0), res.lower_bound)
    return out


def _forest_matching(agents: Sequence[str], gains: Mapping[tuple[str, str], float]) -> float:
    """Largest total gain of a matching among the edges of a BFS spanning forest of the graph
    ``gains`` (both directions listed): the tree DP "v matched to a child or not"."""
    adj: dict[str, list[str]] = {a: [] for a in agents}
    for i, j in gains:
        adj[i].append(j)
    seen: set[str] = set()
    total = 0.0
    for r in agents:
        if r in seen:
            continue
        order = [r]
        parent: dict[str, str | None] = {r: None}
        seen.add(r)
        for u in order:  # BFS (the list grows while read)
            for v in adj[u]:
                if v not in seen:
                    seen.add(v)
                    parent[v] = u
                    order.append(v)
        free = dict.fromkeys(order, 0.0)  # best of the subtree with v unmatched
        best = dict.fromkeys(order, 0.0)  # best of the subtree
        for v in reversed(order):
            kids = [c for c in adj[v] if parent.get(c) == v]
            free[v] = sum(best[c] for c in kids)
            best[v] = max([free[v]] + [free[v] - best[c] + free[c] + gains[(v, c)] for c in kids])
        total += best[r]
    return total


def _formula_text(mission: Mission, agents: Sequence[str]) -> str:
    return " & ".join(f"({mission.agent(a).task}) for {a}" for a in agents if mission.agent(a).task)


class _JointCost:
    def __init__(self, ts: TransitionSystem) -> None:
        self.names = {r: k for k, r in enumerate(ts.states)}
        self.C = ts.cost_matrix()

    def cost(self, pre: Sequence[Joint], cyc: Sequence[Joint], w: float) -> PlanCost:
        def step(x: Joint, y: Joint) -> float:
            return float(
                sum(self.C[self.names[u], self.names[v]] for u, v in zip(x, y, strict=True))
            )

        p = sum(step(x, y) for x, y in itertools.pairwise(pre))
        q = sum(step(x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
        return PlanCost(p, q, p + w * q, w)


def _check_plan(
    mission: Mission,
    agents: tuple[str, ...],
    models: Sequence[AgentModel],
    alone: Mapping[str, tuple[_Solved, Product]],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    pre: Sequence[Joint],
    cyc: Sequence[Joint],
    hist: _Hist | None,
) -> None:
    """The anytime plan is valid: every agent's ω-word accepted by its automaton (Spot), every
    round feasible for every must-stay pair. A failure is a bug, not bad input."""
    mode = mission.planner.connectivity
    names = tss[agents[0]].states
    idx = {r: k for k, r in enumerate(names)}
    for i, j in [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]:
        mk = feasibility_matrix(mission, d_bars, i, j, mode)
        ia, ib = agents.index(i), agents.index(j)
        for row in [*pre[1:], *cyc]:
            if not mk[idx[row[ia]], idx[row[ib]]]:
                raise AssertionError(f"anytime plan: round ending in {row} infeasible for {i}–{j}")
    for n, a in enumerate(agents):
        if a not in alone:
            continue
        buchi = alone[a][1].buchi
        past = list(hist[a][:-1]) if hist else []
        word_pre = [mission.region(r).labels for r in [*past, *(row[n] for row in pre)]]
        word_cyc = [mission.region(row[n]).labels for row in cyc]
        if not buchi.accepts(word_pre, word_cyc):
            raise AssertionError(f"anytime plan: agent {a}'s word is not accepted by its task")


__all__ = [
    "AgentPlan",
    "GroupPlan",
    "PlanCost",
    "TeamPlan",
    "align",
    "d_bars_of",
    "group_formula",
    "group_product",
    "groups_of",
    "must_stay_pairs",
    "plan_cost",
    "plan_mission",
    "reached_states",
    "team_task_agents",
]
