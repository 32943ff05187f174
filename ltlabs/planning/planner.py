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
(:mod:`ltlabs.planning.exact`, Dijkstra over lap relations) that runs under a budget:
:attr:`GroupPlan.optimality` says ``"exact"`` when it finished, ``"product-lasso"`` when it ran out
and the fast plan was kept.

Alignment. Groups are independent, but a team plan has one prefix and one suffix length: the
team prefix has the length of the longest group prefix (shorter groups continue around their
cycle) and the team suffix is lcm of the group cycle lengths (each group's cycle repeated). This
changes neither any agent's ω-word of regions nor any group's optimality; the team's reported
cost is that of the aligned lists (so a repeated cycle counts as many times as it appears in the
suffix), and each group's own optimal cost is in :attr:`TeamPlan.groups`.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import spot

from ltlabs.abstraction.feasibility import explain_pair, feasibility_matrix
from ltlabs.abstraction.transition_system import (
    TransitionSystem,
    must_stay_neighbours,
    transition_system,
)
from ltlabs.errors import InfeasibleError, UnsatisfiableError
from ltlabs.logic.buchi import parse_formula, rename_aps, translate
from ltlabs.logic.product import Product, product, team_product
from ltlabs.planning.exact import exact_lasso
from ltlabs.planning.lasso import optimal_lasso
from ltlabs.spec.model import Mission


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
    #: "exact": optimal over all region lassos (:mod:`ltlabs.planning.exact` finished within its
    #: budget); "product-lasso": optimal among lassos whose cycle closes in the product.
    optimality: str = "product-lasso"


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
        """ "exact" when every group's plan is optimal over region lassos, else
        "product-lasso" (see :attr:`GroupPlan.optimality`)."""
        ok = all(g.optimality == "exact" for g in self.groups)
        return "exact" if ok else "product-lasso"

    def to_dict(self) -> dict:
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
                    "optimality": g.optimality,
                }
                for g in self.groups
            ],
        }


# -- building blocks ------------------------------------------------------------------------


def d_bars_of(mission: Mission) -> dict[str, float]:
    """d̄_B_i of every agent, from its robot model (``ltlabs.robots.build_robot``)."""
    from ltlabs.robots import build_robot

    dim = mission.workspace.dim
    return {a.name: float(build_robot(a.robot, dim).d_B_bar) for a in mission.agents}


def must_stay_pairs(mission: Mission) -> list[tuple[str, str]]:
    """Unordered must-stay pairs (i, j), i before j in spec order (Mission.connectivity_pairs)."""
    return list(mission.connectivity_pairs)


def team_task_agents(mission: Mission) -> tuple[str, ...]:
    """The agents whose propositions (``agent.label``) the team task mentions."""
    if not mission.team_task:
        return ()
    f = parse_formula(mission.team_task, location="team_task", source=mission.source)
    names = {str(p).partition(".")[0] for p in spot.atomic_prop_collect(f)}
    return tuple(a for a in mission.agent_names if a in names)


def groups_of(mission: Mission) -> list[tuple[str, ...]]:
    """Connected components of the must-stay graph, with the team task's agents merged into one
    group; in spec order."""
    parent = {a: a for a in mission.agent_names}

    def find(a):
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


def group_formula(mission: Mission, agents: Sequence[str], *, tasks=True, team=True):
    """The LTL formula a group plans against: the conjunction of its agents' tasks (renamed
    ``agent.label`` when the group has more than one agent) and of the team task if it concerns
    the group."""
    parts = []
    single = len(agents) == 1
    tt = _has_team_task(mission, agents, team)
    for a in agents:
        task = mission.agent(a).task
        if tasks and task:
            f = parse_formula(task, location=f"agents.{a}.task", source=mission.source)
            parts.append(f if single and not tt else rename_aps(f, a))
    if tt:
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
) -> Product:
    """The product a group plans on. One agent without the team task: T_i ⊗ B_i. Otherwise the
    synchronous product restricted to rounds feasible for ``pairs`` (default: the group's
    must-stay pairs) ⊗ B of :func:`group_formula`."""
    f = group_formula(mission, agents, tasks=tasks, team=team)
    if len(agents) == 1 and not _has_team_task(mission, agents, team):
        return product(tss[agents[0]], translate(f))
    if pairs is None:
        pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    feas = {(i, j): feasibility_matrix(mission, d_bars, i, j, mode) for i, j in pairs}
    return team_product([tss[a] for a in agents], translate(f), feas)


def _joint_cost(prod: Product, pre, cyc, w) -> PlanCost:
    names = prod.system.region_names
    c = prod.system.C

    def step(x, y):
        return float(sum(c[names.index(u), names.index(v)] for u, v in zip(x, y, strict=True)))

    p = sum(step(x, y) for x, y in itertools.pairwise(pre))
    q = sum(step(x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
    return PlanCost(p, q, p + w * q, w)


def shorten(prefix: list, cycle: list) -> tuple[list, list]:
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


def _cycle_accepted_from(
    prod: Product, q: int, cycle: Sequence[tuple[str, ...]], sys_of: Mapping[tuple, int]
) -> bool:
    """Whether the Büchi automaton, started in state q, accepts the word L(cycle)^ω (Spot's
    emptiness check on the intersection with the one-word automaton). ``sys_of`` maps a tuple
    of region indices to its system state."""
    b = prod.buchi
    idx = {r: k for k, r in enumerate(prod.system.region_names)}
    aut = spot.make_twa_graph(b.aut, spot.twa_prop_set.all())
    aut.set_init_state(int(q))
    word = spot.make_twa_graph(b.aut.get_dict())
    word.copy_ap_of(b.aut)
    word.set_buchi()
    n = len(cycle)
    word.new_states(n)
    word.set_init_state(0)
    for k, t in enumerate(cycle):
        s = sys_of[tuple(idx[r] for r in t)]
        val = b.valuation_bdd(prod.system.valuations[prod.system.valuation[s]])
        word.new_edge(k, (k + 1) % n, val, [0])
    return bool(aut.intersects(word))


def reprefix(prod: Product, pre: list, cyc: list, w: float) -> tuple[list, list]:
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
    g.data = g.data + 1e-7  # fewer rounds among equal costs (as in the lasso search)
    d0, pred, _ = dijkstra(g, indices=prod.initial, min_only=True, return_predecessors=True)
    here = _joint_cost(prod, pre, cyc, w)
    best = (here.total, pre, cyc)
    sys_of = {tuple(t): n for n, t in enumerate(prod.system.tuples.tolist())}
    idx = {r: k for k, r in enumerate(prod.system.region_names)}
    reached = np.isfinite(d0)
    for r in range(len(cyc)):
        rot = cyc[r + 1 :] + cyc[: r + 1]  # ends in cyc[r]
        last = sys_of[tuple(idx[x] for x in rot[-1])]
        cands = np.flatnonzero(reached & (prod.state_sys == last))
        for x in cands[np.argsort(d0[cands], kind="stable")].tolist():
            if d0[x] + w * here.suffix >= best[0] - 1e-9:
                break
            if _cycle_accepted_from(prod, int(prod.state_q[x]), rot, sys_of):
                path = [x]
                while pred[path[-1]] >= 0:
                    path.append(int(pred[path[-1]]))
                p2, c2 = shorten([prod.regions(s) for s in path[::-1]], list(rot))
                total = _joint_cost(prod, p2, c2, w).total
                if total < best[0] - 1e-9:
                    best = (total, p2, c2)
                break
    return best[1], best[2]


def _solve(prod: Product, w: float, *, exact: bool = False):
    """(plans, cost of the shortened plan, lasso cost in the product, optimality) or None.

    With ``exact`` the plan is then certified (or improved) by the search over region lassos of
    :mod:`ltlabs.planning.exact`: optimality ``"exact"`` when it finished within its budget,
    ``"product-lasso"`` otherwise (and always without ``exact``)."""
    lasso = optimal_lasso(prod, w)
    if lasso is None:
        return None
    pre = [prod.regions(s) for s in lasso.prefix]
    cyc = [prod.regions(s) for s in lasso.cycle]
    pre, cyc = shorten(pre, cyc)
    pre, cyc = reprefix(prod, pre, cyc, w)
    cost = _joint_cost(prod, pre, cyc, w)
    optimality = "product-lasso"
    if exact:
        res = exact_lasso(prod, w, cost.total)
        if res.complete:
            optimality = "exact"
        if res.cycle:
            p2 = [prod.regions(s) for s in res.prefix]
            names = prod.system.region_names
            c2 = [tuple(names[k] for k in prod.system.tuples[s]) for s in res.cycle]
            p2, c2 = shorten(p2, c2)
            cost2 = _joint_cost(prod, p2, c2, w)
            if cost2.total < cost.total - 1e-9:
                pre, cyc, cost = p2, c2, cost2
    plans = {
        a: AgentPlan(tuple(r[i] for r in pre), tuple(r[i] for r in cyc))
        for i, a in enumerate(prod.system.agents)
    }
    return plans, cost, lasso.prefix_cost + w * lasso.suffix_cost, optimality


def align(plans: Sequence[Mapping[str, AgentPlan]]) -> dict[str, AgentPlan]:
    """One prefix length (the longest) and one suffix length (lcm of the cycle lengths) for all
    groups, without changing any agent's ω-word (module docstring)."""
    n_p = max(len(next(iter(p.values())).prefix) for p in plans)
    n_s = math.lcm(*[len(next(iter(p.values())).suffix) for p in plans])
    out = {}
    for p in plans:
        for a, ap in p.items():
            pre, cyc = list(ap.prefix), list(ap.suffix)

            def at(k, pre=pre, cyc=cyc):
                return pre[k] if k < len(pre) else cyc[(k - len(pre)) % len(cyc)]

            out[a] = AgentPlan(
                tuple(at(k) for k in range(n_p)), tuple(at(k) for k in range(n_p, n_p + n_s))
            )
    return out


def plan_cost(mission: Mission, plans: Mapping[str, AgentPlan]) -> PlanCost:
    """Cost of aligned plans: rounds inside the prefix, and one cycle
    ``prefix[-1] → suffix[0] → … → suffix[-1]``."""
    idx = {r: k for k, r in enumerate(mission.region_names)}
    p = np.array([r.center for r in mission.regions], dtype=float)
    stay = mission.planner.stay_cost

    def step(u, v):
        return stay if u == v else float(np.linalg.norm(p[idx[u]] - p[idx[v]]))

    pre = suf = 0.0
    for ap in plans.values():
        pre += sum(step(u, v) for u, v in itertools.pairwise(ap.prefix))
        cyc = [ap.prefix[-1], *ap.suffix]
        suf += sum(step(u, v) for u, v in itertools.pairwise(cyc))
    w = mission.planner.suffix_weight
    return PlanCost(pre, suf, pre + w * suf, w)


# -- diagnosis ---------------------------------------------------------------------------------


def _unsat_agent(mission, a, ts):
    task = mission.agent(a).task
    raise UnsatisfiableError(
        f"agent {a}'s task is unsatisfiable on its own: no run of T_{a} (regions "
        f"{', '.join(ts.states)}) satisfies {task!r}",
        diagnosis={"kind": "agent-task", "agent": a, "task": task},
    )


def _diagnose_group(mission, agents, tss, d_bars):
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
        raise _infeasible(mission, d_bars, [(i, j)], loose[0] if loose else {}, mode)
    if free is None:
        free = _solve(group_product(mission, agents, tss, d_bars, pairs=()), w)
    raise _infeasible(mission, d_bars, pairs, free[0] if free else {}, mode, joint=True)


def _infeasible(mission, d_bars, pairs, loose_plans, mode, *, joint=False):
    """InfeasibleError naming the pair(s) and the region pairs that block, read off the plan the
    agents would follow without connectivity constraints."""
    blocks, lines = [], []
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


def plan_mission(mission: Mission, *, d_bars: Mapping[str, float] | None = None) -> TeamPlan:
    """An optimal connectivity-feasible team lasso plan (module docstring).

    Parameters
    ----------
    mission : Mission
    d_bars : mapping agent → d̄_B_i, optional
        Computed from the robot models when omitted.

    Raises
    ------
    UnsatisfiableError
        An agent's task has no run on its own T_i, or the team task is unsatisfiable or
        conflicts with the agents' tasks.
    InfeasibleError
        The tasks are satisfiable, but not under the connectivity constraints; the diagnosis
        names the pair(s) and the regions that block.
    """
    t0 = time.perf_counter()
    if d_bars is None:
        d_bars = d_bars_of(mission)
    d_bars = dict(d_bars)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    w = mission.planner.suffix_weight
    alone = {}
    for a in mission.agent_names:
        if mission.agent(a).task:
            prod = group_product(mission, (a,), tss, d_bars, team=False)
            res = _solve(prod, w, exact=True)
            if res is None:
                _unsat_agent(mission, a, tss[a])
            alone[a] = (res, prod)
    groups = []
    for agents in groups_of(mission):
        single_alone = len(agents) == 1 and agents[0] in alone
        # a team task over no agent ("false") concerns every group, so no shortcut then
        if single_alone and not _has_team_task(mission, agents):
            res, prod = alone[agents[0]]
        else:
            prod = group_product(mission, agents, tss, d_bars)
            res = _solve(prod, w, exact=True)
            if res is None:
                _diagnose_group(mission, agents, tss, d_bars)
        plans, cost, product_cost, optimality = res
        groups.append(
            GroupPlan(
                agents,
                prod.buchi.formula,
                plans,
                cost,
                prod.num_states,
                prod.num_edges,
                product_cost,
                optimality,
            )
        )
    aligned = align([g.plans for g in groups])
    aligned = {a: aligned[a] for a in mission.agent_names}
    return TeamPlan(
        agents=aligned,
        cost=plan_cost(mission, aligned),
        groups=tuple(groups),
        neighbours=must_stay_neighbours(mission),
        seconds=time.perf_counter() - t0,
        connectivity=mission.planner.connectivity,
    )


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
    "team_task_agents",
]
