"""A round that cannot be placed is a planning-level outcome (exit 2), not an invalid spec.

Three agents whose tasks keep them all in ``dock`` for good; ``dock`` (radius 2.5 m) gives each
paper agent (d̄_B = 1 m) a goal disc of radius 2.5 − 1 − 0.25 = 1.25 m, and three bases 1 + 1 +
0.3 = 2.3 m apart need a disc of radius 2.3 / √3 = 1.33 m: two fit, three never do. The spec is
valid (``check`` exits 0); ``plan`` and ``run`` exit 2 naming the round, agents, region and what
did not fit. With ``F dock`` instead (visit once) the planner sends them in turns.
"""

import json

import numpy as np
import pytest

from ltlabs.cli import main

SPEC = """\
name: crowd
workspace: {{radius: 20}}
regions:
  home: {{center: [-8, 0], radius: 5}}
  dock: {{center: [8, 0], radius: 2.5}}
agents:
  a1: {{start: {{base: [-10, 0], joints: [3.14]}}, sensing_radius: 14, task: {task}}}
  a2: {{start: {{base: [-8, 2.5], joints: [1.57]}}, sensing_radius: 14, task: {task}}}
  a3: {{start: {{base: [-8, -2.5], joints: [-1.57]}}, sensing_radius: 14, task: {task}}}
"""

WHY = (
    "a3 cannot be placed in dock: its goal disc has radius 1.250 m; 2 agents already there "
    "(a1, a2) need bases ≥ d̄_B + d̄_B' + controller.goal_clearance (0.3 m) apart"
)


@pytest.fixture
def crowd(tmp_path):
    def write(task):
        p = tmp_path / "crowd.yaml"
        p.write_text(SPEC.format(task=task))
        return str(p)

    return write


def test_an_unplaceable_round_exits_2_from_plan_and_run(crowd, capsys, tmp_path):
    spec = crowd("F G dock")
    assert main(["check", spec]) == 0
    capsys.readouterr()
    assert main(["plan", spec]) == 2
    err = capsys.readouterr().err
    assert "round 0 of the plan (into row 1 of its table: a1 → dock, a2 → dock, a3 → dock)" in err
    assert WHY in err and "Traceback" not in err
    assert main(["plan", spec, "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "unplaceable"
    assert out["diagnosis"]["kind"] == "placement" and out["diagnosis"]["region"] == "dock"
    assert out["diagnosis"]["targets"] == {"a1": "dock", "a2": "dock", "a3": "dock"}
    assert main(["run", spec, "--out", str(tmp_path / "out")]) == 2
    assert WHY in capsys.readouterr().err


def test_visits_in_turns_when_the_region_holds_fewer(crowd, capsys):
    assert main(["plan", crowd("F dock"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = [[out["agents"][a]["prefix"][k] for a in ("a1", "a2", "a3")] for k in range(3)]
    rows += [[out["agents"][a]["suffix"][0] for a in ("a1", "a2", "a3")]]
    assert all(r.count("dock") <= 2 for r in rows)  # never three there at once
    assert all(any(r[i] == "dock" for r in rows) for i in range(3))  # each visits


def test_goal_placement_of_an_unplaceable_round_raises_a_planning_level_error(tmp_path):
    """A round given by hand that no placement satisfies: a1 must stay within 6 − 0.1 m of a2,
    whose goal disc in dock is 16 − 3.75 − 1.25 = 11 m from a1's disc in home."""
    from ltlabs.errors import PlacementError
    from ltlabs.sim import GoalError, build_team, goal_configurations
    from ltlabs.spec import load_mission

    text = SPEC.format(task="F home").replace("sensing_radius: 14", "sensing_radius: 6")
    text = text.replace("a1: {start", "a1: {connected_to: [a2], start")
    p = tmp_path / "pair.yaml"
    p.write_text(text)
    m = load_mission(p)
    team = build_team(m)
    q = {
        a.name: r.q_from(np.asarray(a.start_base), np.asarray(a.start_joints))
        for a, r in zip(m.agents, team.robots, strict=True)
    }
    with pytest.raises(GoalError) as exc:
        goal_configurations(team, q, {"a1": "home", "a2": "dock", "a3": "home"})
    assert isinstance(exc.value, PlacementError) and exc.value.exit_code == 2
    assert "a1 → home, a2 → dock, a3 → home" in str(exc.value)
    assert "a1 cannot be placed in home" in str(exc.value)
    assert "must-stay partners (a2 in dock within 5.900 m)" in str(exc.value)
