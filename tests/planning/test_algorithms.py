"""The planner-algorithm seam (:mod:`ltlabs.planning.algorithms`): registered algorithms are
found without being listed anywhere else, tried in order, skipped when not applicable, and
``plan_mission(algorithm=...)`` forces one."""

from __future__ import annotations

import dataclasses

import pytest

from ltlabs.planning import algorithms as alg
from ltlabs.planning import plan_mission
from ltlabs.planning.algorithms.product_search import plan_on_product
from ltlabs.planning.families import chain_spec
from ltlabs.spec.loader import parse_mission


def _chain():
    m = parse_mission(chain_spec(3, 3), source="chain-3x3")
    return m, dict.fromkeys(m.agent_names, 1.0)


def test_the_shipped_algorithms_are_registered_in_order():
    names = [a.name for a in alg.algorithms()]
    assert names[:2] == ["product", "anytime"] or names.index("product") < names.index("anytime")
    assert {"product", "anytime"} <= set(names)


def test_forcing_an_algorithm_and_an_unknown_name():
    m, d = _chain()
    ref = plan_mission(m, d_bars=d)
    assert ref.groups[0].method == "product" and ref.optimality == "exact"
    forced = plan_mission(m, d_bars=d, algorithm="anytime")
    assert forced.groups[0].method == "anytime"
    assert forced.cost.total >= ref.cost.total - 1e-9  # the anytime plan is never cheaper
    assert forced.lower_bound <= ref.cost.total + 1e-9  # its bound is admissible
    with pytest.raises(ValueError, match=r"unknown planner algorithm 'nope'.*product"):
        plan_mission(m, d_bars=d, algorithm="nope")


def test_a_new_algorithm_is_one_registration(monkeypatch):
    """A newcomer's algorithm (here: the product search under another name, first in order) is
    used for the groups it applies to; one that raises NotApplicable passes to the next."""
    monkeypatch.setattr(alg, "_REGISTRY", dict(alg._REGISTRY))
    calls: list[str] = []

    def refuse(p: alg.GroupProblem):
        calls.append("refuse")
        raise alg.NotApplicable("not this one")

    def mine(p: alg.GroupProblem):
        calls.append("mine")
        g = plan_on_product(p)
        return dataclasses.replace(g, method="mine")

    alg.register("refuser", order=0, applies=lambda p: True, summary="test")(refuse)
    alg.register("mine", order=1, applies=lambda p: len(p.agents) == 3, summary="test")(mine)
    m, d = _chain()
    plan = plan_mission(m, d_bars=d)
    assert calls == ["refuse", "mine"]
    assert plan.groups[0].method == "mine"
    with pytest.raises(ValueError, match="registered twice"):
        alg.register("mine", order=1, applies=lambda p: True, summary="x")(refuse)
