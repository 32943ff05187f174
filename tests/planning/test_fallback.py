"""When the anytime search finds nothing (issue 16): the product search takes over when the group
fits, the message says whether more time would help, and crowded rounds are repaired."""

import math

import pytest
from test_planner import _mission
from test_scale import _assert_valid

import ltlabs.planning.anytime as anytime
import ltlabs.planning.large as large
import ltlabs.planning.planner as planner
from ltlabs.errors import PlanningError
from ltlabs.planning import plan_mission
from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

TASKS = ["GF b", None, "GF c"]


def _chain():
    return _mission(TASKS, connected=True, w=3.0, d_con=8.0)


class _NoProgrammes:
    """The time-expanded programmes finding nothing (they would plan these chains)."""

    def __init__(self, *args, **kwargs):
        pass

    def poll(self, wait=0.0, **kwargs):
        return []

    def stop(self):
        pass


def test_failed_rollouts_fall_back_to_the_product_search(monkeypatch):
    m = _chain()
    d = dict.fromkeys(m.agent_names, 1.0)
    reference = plan_mission(m, d_bars=d)  # 3 agents on 3 regions: the product search
    assert reference.groups[0].method == "product" and reference.optimality == "exact"
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)  # force the anytime search …
    monkeypatch.setattr(anytime, "rollout", lambda *a, **k: None)  # … and make it find nothing
    monkeypatch.setattr(large, "MilpJob", _NoProgrammes)
    plan = plan_mission(m, d_bars=d)
    (g,) = plan.groups
    assert g.method == "product"  # the fallback
    assert plan.cost.total == pytest.approx(reference.cost.total)
    assert plan.optimality == "exact"
    _assert_valid(m, plan, d)


def test_a_group_beyond_the_fallback_says_more_time_does_not_help(monkeypatch):
    m = _chain()
    d = dict.fromkeys(m.agent_names, 1.0)
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)
    monkeypatch.setattr(large, "FALLBACK_MAX_JOINT", 0)
    monkeypatch.setattr(anytime, "rollout", lambda *a, **k: None)
    monkeypatch.setattr(large, "MilpJob", _NoProgrammes)
    with pytest.raises(PlanningError) as err:
        plan_mission(m, d_bars=d, time_limit=300.0)
    text = str(err.value)
    assert "More time does not help" in text and "Raise the time limit" not in text
    assert "more than the 0 of the complete product search" in text
    assert err.value.diagnosis["kind"] == "search-limit"
    assert err.value.diagnosis["out_of_time"] is False
    assert err.value.diagnosis["rollouts"] == 2 * anytime.MAX_ROLLOUTS


def _pentagon(n):
    """Five regions of radius 3 on a pentagon of radius 6, three of them labelled; n agents in
    a must-stay cycle, all starting in region x0 (more than it holds)."""
    labs = ["a", "b", "c", "", ""]
    regions = tuple(
        Region(
            f"x{i}",
            (6 * math.cos(2 * math.pi * i / 5), 6 * math.sin(2 * math.pi * i / 5)),
            3.0,
            frozenset([labs[i]] if labs[i] else []),
        )
        for i in range(5)
    )
    tasks = ["F(c & X X a)"] + ["GF(a|b|c)"] * (n - 1)
    agents = tuple(
        AgentSpec(f"r{i}", RobotSpec(), regions[0].center, (0.0,), 9.0, (f"r{(i + 1) % n}",), t)
        for i, t in enumerate(tasks)
    )
    return Mission(
        "pentagon", Workspace(20.0, 2), regions, agents, planner=PlannerOptions(suffix_weight=3.0)
    )


def test_seven_agents_in_a_must_stay_cycle_crowded_at_the_start_get_a_plan():
    """Issue 16: every rollout died in round 1 ("no plan … after 12 rollouts … Raise the time
    limit", and the same with 300 s): the DP kept all seven agents in x0, which holds fewer. The
    group (5⁷ = 78,125 joint regions) is beyond the product fallback, so the repair must do it."""
    m = _pentagon(7)
    d = dict.fromkeys(m.agent_names, 1.0)
    plan = plan_mission(m, d_bars=d)
    (g,) = plan.groups
    assert g.method == "anytime"
    _assert_valid(m, plan, d)
    assert 0 < plan.lower_bound <= plan.cost.total
