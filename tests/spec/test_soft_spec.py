"""Soft-task keys of the spec: located errors (exit 1) for bad input, and the parsed values."""

import json

import pytest
import yaml

from ltlabs.cli import main
from ltlabs.errors import SpecError
from ltlabs.spec import parse_mission
from ltlabs.spec.schema import spec_schema


def message(data) -> str:
    with pytest.raises(SpecError) as info:
        parse_mission(data, source="x.yaml")
    return str(info.value)


def test_parsed(spec):
    spec["agents"]["a1"]["soft_task"] = "G !dock"
    spec["team_soft_task"] = "GF (a1.pi1 & a2.dock)"
    spec["planner"] = {"soft_weight": 50, "on_infeasible": "min-violation"}
    m = parse_mission(spec, source="x.yaml")
    assert m.agent("a1").soft_task == "G !dock" and m.agent("a2").soft_task is None
    assert m.team_soft_task == "GF (a1.pi1 & a2.dock)"
    assert (m.planner.soft_weight, m.planner.on_infeasible) == (50.0, "min-violation")
    d = parse_mission({k: v for k, v in spec.items() if k != "planner"}, source="x.yaml")
    assert (d.planner.soft_weight, d.planner.on_infeasible) == (1000.0, "error")


@pytest.mark.parametrize(
    ("where", "value", "expected"),
    [
        ("agent", "F (pi2 & ", "x.yaml: agents.a1.soft_task: LTL syntax error"),
        (
            "agent",
            "G !kitchen",
            "x.yaml: agents.a1.soft_task: proposition 'kitchen' is not a label of any region",
        ),
        (
            "agent",
            "G !a2.pi1",
            "x.yaml: agents.a1.soft_task: proposition 'a2.pi1': an agent's "
            "task uses plain region labels",
        ),
        ("agent", 3, "x.yaml: agents.a1.soft_task: expected an LTL formula (a string), got 3"),
        (
            "agent",
            "F pi1 & G !pi1",
            "x.yaml: agents.a1.soft_task: the soft task 'F pi1 & G !pi1' is unsatisfiable",
        ),
        ("team", "G !a3.pi1", "x.yaml: team_soft_task: proposition 'a3.pi1': 'a3' is not an agent"),
        ("team", "G !pi1", "x.yaml: team_soft_task: proposition 'pi1' must name an agent"),
        ("team", "G (a1.pi1", "x.yaml: team_soft_task: LTL syntax error"),
        ("weight", 0, "x.yaml: planner.soft_weight: expected a positive number, got 0"),
        ("weight", -2.5, "x.yaml: planner.soft_weight: expected a positive number, got -2.5"),
        ("weight", "heavy", "x.yaml: planner.soft_weight: expected a positive number, got 'heavy'"),
        ("weight", True, "x.yaml: planner.soft_weight: expected a positive number, got true"),
        (
            "mode",
            "maybe",
            "x.yaml: planner.on_infeasible: expected 'error' or 'min-violation', got 'maybe'",
        ),
        ("zero_w", 0, "x.yaml: planner.suffix_weight: 0 with soft tasks"),
    ],
)
def test_bad_input_is_located(spec, where, value, expected):
    if where == "agent":
        spec["agents"]["a1"]["soft_task"] = value
    elif where == "team":
        spec["team_soft_task"] = value
    elif where == "weight":
        spec["planner"] = {"soft_weight": value}
    elif where == "mode":
        spec["planner"] = {"on_infeasible": value}
    else:
        spec["agents"]["a1"]["soft_task"] = "G !dock"
        spec["planner"] = {"suffix_weight": value}
    assert message(spec).startswith(expected), message(spec)


def test_cli_exit_1_without_traceback(spec, tmp_path, capsys):
    spec["planner"] = {"soft_weight": "heavy"}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spec))
    for cmd in (["check", str(path)], ["plan", str(path)], ["plan", str(path), "--json"]):
        assert main(cmd) == 1
        io = capsys.readouterr()
        assert "planner.soft_weight: expected a positive number" in io.err + io.out
        assert "Traceback" not in io.err + io.out
    main(["plan", str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "invalid" and out["location"] == "planner.soft_weight"


def test_schema_has_the_keys():
    s = spec_schema()
    assert "team_soft_task" in s["properties"]
    agent = s["properties"]["agents"]["additionalProperties"]["properties"]
    assert "soft_task" in agent
    planner = s["properties"]["planner"]["properties"]
    assert planner["soft_weight"]["exclusiveMinimum"] == 0
    assert planner["on_infeasible"]["enum"] == ["error", "min-violation"]


@pytest.mark.parametrize("key", ["agent", "team", "relax"])
def test_soft_tasks_refused_in_reactive_missions(spec, key):
    # a reactive strategy satisfies hard tasks only: soft tasks there would be ignored silently
    spec["environment"] = {"inputs": ["door"], "script": [["door"], []]}
    if key == "agent":
        spec["agents"]["a1"]["soft_task"] = "G !dock"
        where = "agents.a1.soft_task"
    elif key == "team":
        spec["team_soft_task"] = "GF a1.pi1"
        where = "team_soft_task"
    else:
        spec["planner"] = {"on_infeasible": "min-violation"}
        where = "planner.on_infeasible"
    text = message(spec)
    assert text.startswith(f"x.yaml: {where}: ") and "reactive (environment:)" in text
    del spec["environment"]
    parse_mission(spec, source="x.yaml")  # the same keys are fine in a closed mission
