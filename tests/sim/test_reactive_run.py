"""``ltlabs run`` on the shipped reactive patrol (issue 18): executed with the controller round by
round, recorded, and verified by Spot against ``assume -> tasks`` with the inputs; the same
trace read with the door closed in a round that ends in pi3 is refused."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

import ltlabs
from ltlabs.cli import main
from ltlabs.planning.strategy import ReactivePlan
from ltlabs.sim.trace import Trace
from ltlabs.verification import verify_trace

PATROL = Path(__file__).resolve().parents[2] / "specs" / "reactive" / "door_patrol.yaml"


@pytest.mark.slow
def test_patrol_runs_and_verifies(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(PATROL), "--out", str(out), "--no-animation", "--no-view"]) == 0
    text = capsys.readouterr().out
    assert "reactive play:" in text and "inputs call" in text
    assert "verification (Spot): the executed run satisfies every task (a1, a2, team)" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["verification"]["status"] == "satisfied"
    team = summary["verification"]["team"]
    assert team["formula"].startswith("FGdoor | G(") and team["word"] == "rounds"
    rounds = summary["plan"]["reactive"]["rounds"]
    assert rounds and all(set(r) == {"round", "inputs", "memory", "choice"} for r in rounds)

    # the recorded trace, verified again with the door closed where a1 enters pi3: violated
    m = ltlabs.load_mission(PATROL)
    plan = ltlabs.plan_mission(m)
    assert isinstance(plan, ReactivePlan)
    assert [r["choice"] for r in rounds] == [
        {a: d for a, (_, d) in st.items()} for st in plan.rounds()
    ]
    trace = Trace.load(out / "trace.npz")
    assert trace.reactive == rounds  # the inputs and choices are in the trace too
    assert verify_trace(m, plan, trace)["satisfied"]
    enter = [k for k, st in enumerate(plan.rounds()) if st["a1"] == ("pi2", "pi3")]
    enter += [k for k, st in enumerate(plan.rounds()) if st["a1"][1] == "pi3"]
    assert enter
    k = enter[0]
    bad_inputs = list(plan.inputs)
    bad_inputs[k] = bad_inputs[k] | {"door"}
    if k == plan.num_prefix_rounds or k == len(plan.inputs) - 1:  # keep the lasso consistent
        bad_inputs[-1] = bad_inputs[plan.num_prefix_rounds]
    bad = dataclasses.replace(plan, inputs=tuple(bad_inputs))
    ver = verify_trace(m, bad, trace)
    assert not ver["satisfied"] and ver["team"]["status"] == "violated"
    assert ver["agents"]["a1"]["status"] == "violated"
    assert ver["agents"]["a2"]["status"] == "satisfied"


def test_synthesize_is_in_the_facade():
    from ltlabs.planning.strategy import synthesize

    assert ltlabs.synthesize is synthesize


@pytest.mark.slow
def test_tiago_fetch_runs_and_verifies():
    """Two TIAGo (11 coordinates each): one request, t1 fetches from the shelf and returns while
    t2 keeps the pair connected from the dock; two moving rounds (≈ 12 s simulated)."""
    from ltlabs.sim import execute

    m = ltlabs.load_mission(PATROL.parent / "tiago_fetch.yaml")
    plan = ltlabs.plan_mission(m)
    moving = [st for st in plan.rounds() if any(s != d for s, d in st.values())]
    assert moving == [
        {"t1": ("desk", "shelf"), "t2": ("dock", "dock")},
        {"t1": ("shelf", "desk"), "t2": ("dock", "dock")},
    ]
    trace = execute(m, plan, replan=False)
    assert trace.violation is None and all(r.status == "ok" for r in trace.rounds)
    ver = verify_trace(m, plan, trace)
    assert ver["status"] == "satisfied" and ver["team"]["formula"].startswith("G(!request")
