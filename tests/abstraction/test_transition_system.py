"""T_i of paper eq. (TS) on hand-built missions."""

import pytest

from ltlabs.abstraction import must_stay_neighbours, transition_system
from ltlabs.errors import SpecError
from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace


def _mission(stay_cost=0.0):
    regions = (
        Region("p1", (0.0, 0.0), 2.0, frozenset({"p1"})),
        Region("p2", (3.0, 0.0), 1.5, frozenset({"p2", "dock"})),
        Region("p3", (3.0, 4.0), 2.0, frozenset({"p3"})),
    )
    agents = (
        AgentSpec("a1", RobotSpec(), (0.5, 0.0), (0.0,), 8.0, ("a2",)),
        AgentSpec("a2", RobotSpec(), (3.0, 4.9), (0.0,), 8.0, ("a3",)),
        AgentSpec("a3", RobotSpec(), (1.5, 0.0), (0.0,), 8.0),
    )
    return Mission(
        "t", Workspace(10.0, 2), regions, agents, planner=PlannerOptions(stay_cost=stay_cost)
    )


def test_states_transitions_labels_and_costs():
    ts = transition_system(_mission(stay_cost=0.5), "a1", d_bar=1.0)
    assert ts.states == ("p1", "p2", "p3")
    # every ordered pair, staying included
    assert ts.transitions == {(u, v) for u in ts.states for v in ts.states}
    assert ts.label("p2") == {"p2", "dock"}
    assert ts.ap == {"p1", "p2", "p3", "dock"}
    # 3-4-5 triangle between the centres; staying costs stay_cost
    assert ts.cost("p1", "p2") == pytest.approx(3.0)
    assert ts.cost("p1", "p3") == pytest.approx(5.0)
    assert ts.cost("p3", "p2") == pytest.approx(4.0)
    assert ts.cost("p2", "p2") == 0.5


def test_initial_region_follows_definition_1():
    m = _mission()
    # a1: 0.5 from p1's centre ≤ r − d̄ = 1.0
    assert transition_system(m, "a1", d_bar=1.0).initial == {"p1"}
    # a2: 0.9 from p3's centre; inside with d̄ = 1.1 (0.9 ≤ 0.9), outside with d̄ = 1.2
    assert transition_system(m, "a2", d_bar=1.1).initial == {"p3"}
    with pytest.raises(SpecError, match=r"agents\.a2\.start\.base: .*no region"):
        transition_system(m, "a2", d_bar=1.2)
    # a3: 1.5 from p1 and p2 — Definition 1 fails for both with d̄ = 1
    with pytest.raises(SpecError):
        transition_system(m, "a3", d_bar=1.0)


def test_F_maps_team_state_to_neighbour_regions():
    m = _mission()
    assert must_stay_neighbours(m) == {"a1": ("a2",), "a2": ("a1", "a3"), "a3": ("a2",)}
    ts = transition_system(m, "a2", d_bar=1.0)
    assert ts.F({"a1": "p1", "a2": "p3", "a3": "p2"}) == ("p1", "p2")
