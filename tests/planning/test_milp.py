"""The time-expanded programmes and the large-neighbourhood search of the anytime search
(:mod:`ltlabs.planning.milp`), and the bounds beside them, against the product search's optimum
on small instances of the benchmark families."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from ltlabs.abstraction.system import transition_system
from ltlabs.logic.buchi import parse_formula
from ltlabs.logic.groups import group_product
from ltlabs.planning import anytime as at
from ltlabs.planning import large, planner
from ltlabs.planning import milp as lm
from ltlabs.planning.bounds import dilated_bounds
from ltlabs.planning.families import FAMILIES
from ltlabs.planning.problem import GroupProblem
from ltlabs.planning.solve import solve
from ltlabs.spec.loader import parse_mission

D_BAR = 1.0
CASES = [
    ("multipatrol", 4, 3),
    ("multipatrol", 5, 3),
    ("tree", 4, 3),
    ("tree", 5, 3),
    ("chain", 4, 3),
    ("team", 4, 4),
]


def _pieces(fam: str, n: int, k: int):
    m = parse_mission(FAMILIES[fam](n, k), source=f"{fam}-{n}x{k}")
    d_bars = dict.fromkeys(m.agent_names, D_BAR)
    tss = {a: transition_system(m, a, d_bar=D_BAR) for a in m.agent_names}
    agents = tuple(m.agent_names)
    w = m.planner.suffix_weight
    alone = {}
    for a in agents:
        if m.agent(a).task:
            prod = group_product(m, (a,), tss, d_bars, team=False, prune=True)
            alone[a] = (solve(prod, w, exact=True), prod)
    relaxed = sum(alone[a][0].lower_bound for a in alone)
    joint = large.joint_count(m, agents, d_bars)
    p = GroupProblem(m, agents, tss, d_bars, None, alone, relaxed, w, math.inf, joint, False)
    models, tree = large._models(p), large._tree(p)
    tasks = [large.milp_task(m, a, tss[a]) for a in agents]
    return m, d_bars, tss, agents, alone, models, tree, tasks, tss[agents[0]].cost_matrix(), w


@pytest.mark.parametrize(("fam", "n", "k"), CASES)
def test_programmes_and_bounds_against_the_product_optimum(fam, n, k, monkeypatch):
    """On each instance: the product search's exact optimum; every programme's plan is valid
    (Spot and the pairwise test, :func:`large.check_plan`) and costs at least the optimum; the
    dilated bound of every agent, their sum and the anytime search's printed lower bound are at
    most the optimum, and its printed gap is (cost − bound) / cost of its printed plan."""
    m, d_bars, tss, agents, alone, models, tree, tasks, C, w = _pieces(fam, n, k)
    opt = planner.plan_mission(m, d_bars=d_bars, time_limit=60)
    assert opt.optimality == "exact"
    best = opt.cost.total
    dil = dilated_bounds(m, agents, tss, d_bars, None, w, time.perf_counter() + 60)
    single = [max(alone[a][0].lower_bound if a in alone else 0.0, dil.get(a, 0.0)) for a in agents]
    assert sum(single) <= best + 1e-6
    found = 0
    for P, L in lm.SHAPES:
        lasso = lm.milp_lasso(models, tasks, C, tree, w, P, L, time.perf_counter() + 30)
        if lasso is None:
            continue
        found += 1
        names = tss[agents[0]].states
        rows = [tuple(names[x] for x in r) for r in lasso.regions]
        large.check_plan(m, agents, models, alone, tss, d_bars, rows[:P], rows[P:], None)
        assert at.lasso_cost(C, lasso.regions, P, w) >= best - 1e-6
        # a window of two agents re-planned with the others fixed: valid, never dearer
        lns = lm.neighbourhood_search(
            models, tasks, C, tree, w, lasso, [0.0] * len(agents), time.perf_counter() + 30
        )
        rows = [tuple(names[x] for x in r) for r in lns.regions]
        large.check_plan(m, agents, models, alone, tss, d_bars, rows[:P], rows[P:], None)
        assert at.lasso_cost(C, lns.regions, P, w) <= at.lasso_cost(C, lasso.regions, P, w)
    assert found  # some shape has a plan on every instance
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)  # the anytime search
    plan = planner.plan_mission(m, d_bars=d_bars, time_limit=30)
    (g,) = plan.groups
    assert g.method == "anytime"
    assert plan.lower_bound <= best + 1e-6
    assert plan.cost.total >= best - 1e-6
    assert plan.gap == pytest.approx((plan.cost.total - plan.lower_bound) / plan.cost.total)
    assert (plan.optimality == "exact") == bool(np.isclose(plan.cost.total, plan.lower_bound))


def test_visits_only_for_conjunctions_of_gf_and_f():
    labs = [frozenset({"a"}), frozenset({"b"})]
    assert lm.visits_of(parse_formula("GF a & GF b & F b"), labs) is not None
    assert lm.visits_of(None, labs) == lm.Visits()
    for f in ("G a", "F(a & X b)", "GF !a", "a U b", "FG a"):
        assert lm.visits_of(parse_formula(f), labs) is None, f


def test_dilated_bound_of_a_follower_whose_loop_point_needs_a_same_label_move():
    """a1 patrols both ends of 4 regions on a line, a2 must stay next to it, both start in r1.
    a2's dilated task is GF {r1, r2} & GF {r3, r4}: its optimum moves r1 → r2 (one region of
    the same renamed label set) and cycles (r3 r2), 12 + 10 · 24 = 252. Solved on the pruned
    product without that move it came out 264 and the group's bound (984) above its optimum
    (972), as on multipatrol 24 × 10 (bound 20,280, a plan of 20,148 exists)."""
    from ltlabs.planning.families import _spec

    spec = _spec("follower", 2, 4, ["GF r1 & GF r4", None], None, starts=[0, 0])
    m = parse_mission(spec, source="follower")
    d_bars = dict.fromkeys(m.agent_names, D_BAR)
    tss = {a: transition_system(m, a, d_bar=D_BAR) for a in m.agent_names}
    opt = planner.plan_mission(m, d_bars=d_bars)
    assert opt.optimality == "exact" and opt.cost.total == pytest.approx(972.0)
    dil = dilated_bounds(m, ("a1", "a2"), tss, d_bars, None, 10.0, time.perf_counter() + 30)
    assert dil["a2"] == pytest.approx(252.0)
    assert dil.get("a1", 0.0) + dil["a2"] <= opt.cost.total + 1e-6
