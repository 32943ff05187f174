"""``ltlabs plan`` / ``product --strategy`` on reactive specs (issue 18), and their bad input."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import spot
import yaml

from ltlabs.cli import main
from ltlabs.spec.schema import spec_schema

SPECS = Path(__file__).resolve().parents[2] / "specs" / "reactive"
PATROL = SPECS / "door_patrol.yaml"


def _with_env(tmp_path, env, *, task=None):
    raw = yaml.safe_load(PATROL.read_text())
    raw["environment"] = env
    if task is not None:
        raw["agents"]["a1"]["task"] = task
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize(
    ("env", "task", "where", "says"),
    [
        ({"inputs": ["pi1"]}, None, "environment.inputs[0]", "also a region name"),
        ({"inputs": ["door", "a2"]}, None, "environment.inputs[1]", "also an agent name"),
        (
            {"inputs": ["door"], "assume": "GF !door & GF opened"},
            None,
            "environment.assume",
            "'opened' is not an input",
        ),
        (
            {"inputs": ["door"], "assume": "GF pi1"},
            None,
            "environment.assume",
            "'pi1' is not an input",
        ),
        (
            {"inputs": ["door", "call"], "script": [["call"], ["dor"]]},
            None,
            "environment.script[1][0]",
            "'dor' is not an input; did you mean 'door'?",
        ),
        (
            {"inputs": ["door"], "random": {"p": 1.5}},
            None,
            "environment.random.p",
            "expected a probability",
        ),
        (
            {"inputs": ["door"], "script": [[]], "random": {}},
            None,
            "environment",
            "either 'script' or 'random'",
        ),
        (
            {"inputs": ["door"]},
            "GF pi3 & G (call -> F pi1)",
            "agents.a1.task",
            "'call' is not a label",
        ),
        ({"inputs": ["door"], "randm": {}}, None, "environment", "unknown key 'randm'"),
    ],
)
def test_bad_environment_is_located_exit_1(tmp_path, capsys, env, task, where, says):
    path = _with_env(tmp_path, env, task=task)
    assert main(["plan", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"ltlabs: {path}: {where}: "), err
    assert says in err and "Traceback" not in err


def test_a_label_shared_with_an_input_is_refused(tmp_path, capsys):
    raw = yaml.safe_load(PATROL.read_text())
    raw["regions"]["pi2"]["labels"] = ["pi2", "counter"]
    raw["environment"]["inputs"] = ["door", "counter"]
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw))
    assert main(["plan", str(path)]) == 1
    assert "environment.inputs[1]: input 'counter' is also a region label" in (
        capsys.readouterr().err
    )


def test_reactive_specs_validate_against_the_schema():
    validator = jsonschema.Draft202012Validator(spec_schema())
    for path in sorted(SPECS.glob("*.yaml")):
        validator.validate(yaml.safe_load(path.read_text()))
        assert (
            path.read_text().splitlines()[0]
            == "# yaml-language-server: $schema=../spec.schema.json"
        )


def test_plan_prints_the_play_with_inputs(capsys):
    assert main(["plan", str(PATROL)]) == 0
    out = capsys.readouterr().out
    assert "group a1,a2: realizable" in out and "round   0: inputs call" in out
    assert main(["plan", str(PATROL), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["optimality"] == "strategy" and data["reactive"]["inputs"] == ["door", "call"]
    (g,) = data["reactive"]["synthesis"]["groups"]
    assert g["realizable"] and g["agents"] == ["a1", "a2"] and g["mealy"]["states"]


def test_unrealizable_exits_2_with_counter_table(capsys, tmp_path):
    path = SPECS / "unrealizable_door.yaml"
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert "unrealizable" in err and "group (a1, a2)" in err and "agents.a1.task" in err
    assert "round    door    call" in err and "← cycle starts" in err
    assert main(["plan", str(path), "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "unrealizable"
    assert data["diagnosis"]["counter_strategy"]["lasso"]["cycle"] == [["door"]]
    assert main(["run", str(path), "--json", "--out", str(tmp_path / "run")]) == 2
    assert json.loads(capsys.readouterr().out)["status"] == "unrealizable"


def test_product_strategy_formats(capsys):
    assert main(["product", str(PATROL), "--strategy"]) == 0
    m = spot.automaton(capsys.readouterr().out)
    assert spot.is_mealy(m) and m.num_states() > 1
    assert main(["product", str(PATROL), "--strategy", "--format", "dot"]) == 0
    assert capsys.readouterr().out.lstrip().startswith("digraph")
    assert main(["product", str(PATROL), "--strategy", "--format", "json", "--agent", "a2"]) == 0
    (g,) = json.loads(capsys.readouterr().out)["groups"]
    assert g["agents"] == ["a1", "a2"]
    closed = Path(__file__).resolve().parents[2] / "specs" / "patrol.yaml"
    assert main(["product", str(closed), "--strategy"]) == 1
    assert "no environment: section" in capsys.readouterr().err


def test_product_of_a_reactive_spec_points_to_strategy(capsys):
    assert main(["product", str(PATROL)]) == 1
    assert "--strategy prints their strategies" in capsys.readouterr().err
    assert main(["product", str(PATROL), "--buchi", "--agent", "a1", "--format", "json"]) == 0
    assert "door" in json.loads(capsys.readouterr().out)["aps"]


def test_a_too_large_game_is_refused_with_its_size():
    import numpy as np

    from ltlabs.errors import LtlabsError
    from ltlabs.logic.synthesis import GameSystem, solve_game

    n = 4000
    labels = tuple(frozenset({"p"}) if k % 2 else frozenset() for k in range(n))
    system = GameSystem(tuple(map(str, range(n))), labels, 0, np.arange(n), lambda s: np.zeros(n))
    with pytest.raises(LtlabsError, match=r"would have up to [\d,]+ edges \(4,000 agent states"):
        solve_game("G(r -> F p) & G(q -> F !p)", ["r", "q"], system, location="group (x)")
