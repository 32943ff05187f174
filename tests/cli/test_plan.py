"""``ltlabs plan`` and ``ltlabs product`` end to end."""

import json
from pathlib import Path

import spot

from ltlabs.cli import main

SPECS = Path(__file__).resolve().parents[2] / "specs"
PAPER = str(SPECS / "paper_cdc2017.yaml")


def test_plan_json(capsys):
    assert main(["plan", PAPER, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    assert out["agents"]["a1"] == {"prefix": ["pi1", "pi2", "pi1"], "suffix": ["pi1"]}
    assert out["agents"]["a3"] == {"prefix": ["pi1", "pi3", "pi2"], "suffix": ["pi2"]}
    assert set(out["cost"]) == {"prefix", "suffix", "total", "suffix_weight"}
    assert out["cost"]["total"] == out["cost"]["prefix"] + 10 * out["cost"]["suffix"]
    assert out["product"]["states"] > 0 and "seconds" in out


def test_plan_table(capsys):
    assert main(["plan", PAPER]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    row1 = next(x for x in lines if x.startswith("1 "))
    # a1 in pi2 with F_1 = (a2's region); a2 in pi1 with F_2 = (a1's, a3's)
    assert row1.split() == ["1", "prefix", "pi2", "F=(pi1)", "pi1", "F=(pi2,pi3)", "pi3", "F=(pi1)"]
    assert "cost: prefix 68.815 + 10 × suffix 0.000 = 68.815" in out


def test_plan_no_plan_exit_code_and_json(capsys):
    spec = str(SPECS / "infeasible" / "unsatisfiable_agent.yaml")
    assert main(["plan", spec, "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "unsatisfiable" and out["diagnosis"]["agent"] == "a1"
    assert main(["plan", spec]) == 2
    assert "a1's task is unsatisfiable" in capsys.readouterr().err


def test_product_formats(capsys):
    assert main(["product", PAPER, "--agent", "a1", "--format", "hoa"]) == 0
    aut = spot.automaton(capsys.readouterr().out)
    # a1 alone: pi1 · pi2 · pi1^ω is its only accepted word
    assert aut.intersects(
        spot.parse_word(
            "pi1 & !pi2 & !pi3; pi2 & !pi1 & !pi3; cycle{pi1 & !pi2 & !pi3}"
        ).as_automaton()
    )
    assert main(["product", PAPER, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (g,) = data["groups"]
    assert g["agents"] == ["a1", "a2", "a3"]
    assert [s["regions"] for s in g["states"] if s["initial"]] == [["pi1", "pi2", "pi1"]]
    assert main(["product", PAPER, "--format", "dot"]) == 0
    assert capsys.readouterr().out.startswith("digraph")
    assert main(["product", PAPER, "--agent", "a7"]) == 1
