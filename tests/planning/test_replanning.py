"""Replanning from an execution's current state (``plan_mission(..., history=...)``)."""

from pathlib import Path

import pytest

from ltlabs.errors import LtlabsError, UnsatisfiableError
from ltlabs.planning import plan_mission
from ltlabs.planning.planner import reached_states
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"


def test_paper_replanned_after_the_first_round_is_the_second_transition():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    done = {"a1": ["pi1", "pi2"], "a2": ["pi2", "pi1"], "a3": ["pi1", "pi3"]}
    plan = plan_mission(m, history=done)
    states = [tuple(st[a] for a in ("a1", "a2", "a3")) for st in plan.states()]
    assert states[:2] == [("pi2", "pi1", "pi3"), ("pi1", "pi2", "pi2")]
    # the whole plan costs 33.271 + 35.544; the rest is the second transition alone
    assert plan.cost.total == pytest.approx(35.544346, abs=1e-5)
    assert plan.optimality == "exact"
    # the group automaton reading the executed word is in exactly one state (the task pins it)
    (qs,) = reached_states(m, done).values()
    assert len(qs) == 1


def test_replanning_after_a_word_that_breaks_a_task_is_unsatisfiable():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    wrong = {"a1": ["pi1", "pi3"], "a2": ["pi2", "pi1"], "a3": ["pi1", "pi3"]}
    with pytest.raises(UnsatisfiableError, match="after the executed word"):
        plan_mission(m, history=wrong)
    assert reached_states(m, wrong) == {("a1", "a2", "a3"): frozenset()}


def test_start_regions_restart_the_tasks_from_other_regions():
    m = load_mission(SPECS / "sequenced_visits.yaml")
    here = {a.name: m.region_names[-1] for a in m.agents}
    plan = plan_mission(m, start_regions=here)
    assert all(p.prefix[0] == here[a] for a, p in plan.agents.items())


def test_bad_histories_are_refused_with_the_reason():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    with pytest.raises(LtlabsError, match="different lengths"):
        plan_mission(m, history={"a1": ["pi1", "pi2"], "a2": ["pi2"]})
    with pytest.raises(LtlabsError, match="regions of the mission"):
        plan_mission(m, history={"a1": ["nowhere"]})
    with pytest.raises(LtlabsError, match="no agent named"):
        plan_mission(m, history={"zz": ["pi1"]})
