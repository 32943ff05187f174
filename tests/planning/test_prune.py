"""The pruned single-agent product (no moves between distinct regions of one label set, stay
cost 0) keeps the optimum once prefixes may end with one such move
(:func:`ltlabs.planning.lasso.prefix_distances`)."""

from __future__ import annotations

import random

import pytest
import spot

from ltlabs.abstraction import transition_system
from ltlabs.logic import product, translate
from ltlabs.planning.solve import solve
from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace


def _mission(regions: tuple[Region, ...], task: str, start: int = 0) -> Mission:
    ag = AgentSpec("r", RobotSpec(), regions[start].center, (0.0,), 8.0, (), task)
    return Mission("m", Workspace(60.0, 2), regions, (ag,))


def test_loop_point_reached_by_a_same_label_move():
    """A and B carry a, C carries b, 12 m apart on a line, start A, GF a & GF b, w = 10: the
    optimum moves A → B in the prefix (a same-label move) and cycles (C B): 12 + 10 · 24 = 252.
    The pruned product alone gave 264 (A → C, then (B C)) and called it exact."""
    regs = tuple(
        Region(n, (12.0 * i, 0.0), 2.0, frozenset(lab))
        for i, (n, lab) in enumerate((("A", {"a"}), ("B", {"a"}), ("C", {"b"})))
    )
    m = _mission(regs, "GF a & GF b")
    ts = transition_system(m, "r", d_bar=0.5)
    b = translate("GF a & GF b")
    for prune in (False, True):
        res = solve(product(ts, b, prune=prune), 10.0, exact=True)
        assert res is not None
        assert res.cost.total == pytest.approx(252.0)
        assert res.optimality == "exact"
        assert res.plans["r"].prefix == ("A", "B")


@pytest.mark.parametrize("w", [1.0, 10.0])
def test_pruned_optimum_equals_full_optimum_on_random_maps(w):
    """Random maps of 6 regions where most share a label set or have none the task mentions,
    random start, random formulas: the same optimal cost with and without pruning, and the
    pruned plan's word is accepted (Spot)."""
    rng = random.Random(11)
    gen = spot.randltl(["a", "b"], seed=7, tree_size=(4, 12), simplify=3)
    checked = 0
    for f in gen:
        if checked == 40:
            break
        regions = tuple(
            Region(
                f"x{i}",
                (rng.uniform(-25, 25), rng.uniform(-25, 25)),
                1.0,
                frozenset(rng.choice(([], [], ["a"], ["a"], ["b"], ["a", "b"]))),
            )
            for i in range(6)
        )
        m = _mission(regions, str(f), start=rng.randrange(6))
        ts = transition_system(m, "r", d_bar=0.5)
        b = translate(f)
        full = solve(product(ts, b), w, exact=True)
        pruned = solve(product(ts, b, prune=True), w, exact=True)
        assert (full is None) == (pruned is None), str(f)
        if full is None:
            continue
        assert pruned.cost.total == pytest.approx(full.cost.total, abs=1e-6), str(f)
        plan = pruned.plans["r"]
        lab = {r.name: r.labels for r in regions}
        assert b.accepts(
            [lab[x] for x in plan.prefix], [lab[x] for x in plan.suffix], ignore_unknown=True
        ), str(f)
        checked += 1
    assert checked == 40
