"""A group's plan on its product automaton: the product lasso (:mod:`ltlabs.planning.lasso`),
shortened to the cheapest lasso of its ω-word (:func:`shorten`), re-prefixed for its cycle
(:func:`reprefix`) and certified or improved by the exact search over region lassos
(:mod:`ltlabs.planning.exact`)."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from ltlabs.logic.product import Product
from ltlabs.planning.exact import exact_lasso
from ltlabs.planning.lasso import optimal_lasso, prefix_distances
from ltlabs.planning.results import AgentPlan, GroupPlan, Joint, PlanCost

_T = TypeVar("_T")


def joint_cost(prod: Product, pre: Sequence[Joint], cyc: Sequence[Joint], w: float) -> PlanCost:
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


def cycle_accepted_from(prod: Product, q: int, cycle: Sequence[tuple[str, ...]]) -> bool:
    """Whether the Büchi automaton, started in state q, accepts the word L(cycle)^ω (Spot:
    :meth:`ltlabs.logic.buchi.Buchi.accepts`, ``parse_word(...).as_automaton()``)."""
    return prod.buchi.accepts([], [prod.label_of(t) for t in cycle], start=q, ignore_unknown=True)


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
    d0, pred = prefix_distances(prod)  # fewer rounds among equal costs (ROUND_TIE)
    here = joint_cost(prod, pre, cyc, w)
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
            if cycle_accepted_from(prod, int(prod.state_q[x]), rot):
                path = [x]
                while pred[path[-1]] >= 0:
                    path.append(int(pred[path[-1]]))
                p2, c2 = shorten([prod.regions(s) for s in path[::-1]], list(rot))
                total = joint_cost(prod, p2, c2, w).total
                if total < best[0] - 1e-9:
                    best = (total, p2, c2)
                break
    return best[1], best[2]


@dataclass(frozen=True)
class Solved:
    plans: dict[str, AgentPlan]
    cost: PlanCost
    product_cost: float
    optimality: str
    lower_bound: float


def solve(
    prod: Product, w: float, *, exact: bool = False, deadline: float = math.inf
) -> Solved | None:
    """The group's plan on its product (:class:`Solved`) or None when the product has no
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
    cost = joint_cost(prod, pre, cyc, w)
    optimality, lower = "bounded", 0.0
    if exact:
        res = exact_lasso(prod, w, cost.total, deadline=deadline)
        if res.cycle:
            p2 = [prod.regions(s) for s in res.prefix]
            names = prod.system.region_names
            c2 = [tuple(names[k] for k in prod.system.tuples[s]) for s in res.cycle]
            p2, c2 = shorten(p2, c2)
            cost2 = joint_cost(prod, p2, c2, w)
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
    return Solved(plans, cost, lasso.prefix_cost + w * lasso.suffix_cost, optimality, lower)


def group_plan(
    agents: tuple[str, ...],
    prod: Product | None,
    res: Solved,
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


__all__ = [
    "Solved",
    "cycle_accepted_from",
    "drop_idle_rounds",
    "group_plan",
    "joint_cost",
    "reprefix",
    "shorten",
    "solve",
]
