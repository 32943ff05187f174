"""Soft tasks from the command line: ``ltlabs plan`` (table, ``--json``, exit codes) and
``ltlabs run`` of the shipped spec whose soft task is violated by design."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import spot
import yaml

from ltlabs.cli import main
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"
SOFT = SPECS / "soft_violated.yaml"


def accepts(text: str, regions: list[str], labels) -> bool:
    """Spot on the word of a plan (prefix · suffix^ω of region names), own translation."""
    aut = spot.translate(spot.formula(text), "Buchi", "sbacc")
    aps = [p.ap_name() for p in aut.ap()]

    def letter(r):
        return " & ".join(p if p in labels[r] else f"!{p}" for p in aps) or "1"

    pre, suf = regions
    word = "; ".join(letter(r) for r in pre) + "; cycle{" + "; ".join(letter(r) for r in suf) + "}"
    return bool(aut.intersects(spot.parse_word(word, aut.get_dict()).as_automaton()))


def test_plan_json_reports_each_soft_task(capsys):
    assert main(["plan", str(SOFT), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = load_mission(SOFT)
    labels = {r.name: r.labels for r in m.regions}
    soft = out["soft"]
    tasks = {t["subject"]: t for t in soft["tasks"]}
    assert tasks["a1"]["verdict"] == "violated" and tasks["a2"]["verdict"] == "satisfied"
    # a1 enters the hazard zone once per lap: 1 flip per cycle × suffix_weight 10
    assert tasks["a1"]["violation"] == 10.0 and tasks["a1"]["cycle_flips"] == 1.0
    assert soft["violation"] == 10.0 and soft["hard_tasks_relaxed"] is False
    assert soft["plan_cost"] == {k: out["cost"][k] for k in ("prefix", "suffix", "total")}
    assert soft["objective_cost"]["total"] == pytest.approx(out["cost"]["total"] + 1000 * 10.0)
    assert out["optimality"] == "exact" and out["gap"] == 0
    for a in m.agents:  # hard tasks hold (Spot on the plan's word); the soft verdicts are true
        p = out["agents"][a.name]
        word = [p["prefix"], p["suffix"]]
        assert accepts(a.task, word, labels)
        assert accepts(a.soft_task, word, labels) == (tasks[a.name]["verdict"] == "satisfied")


def test_plan_table_says_soft_satisfied_or_violated(capsys):
    assert main(["plan", str(SOFT)]) == 0
    out = capsys.readouterr().out
    assert (
        "a1: soft: violated, violation 10 = 0 prefix flips + 10 × 1 cycle flips (G !hazard)" in out
    )
    assert "a2: soft: satisfied  (GF shelf)" in out
    assert "objective: plan cost 600.000 + soft_weight 1000 × violation 10 = 10600.000" in out


def _min_violation(tmp_path: Path) -> Path:
    data = yaml.safe_load((SPECS / "infeasible" / "connectivity.yaml").read_text())
    data["planner"] = {"on_infeasible": "min-violation"}
    path = tmp_path / "mv.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_min_violation_is_loud_and_exits_4(tmp_path, capsys):
    path = _min_violation(tmp_path)
    assert main(["plan", str(SPECS / "infeasible" / "connectivity.yaml")]) == 2  # default kept
    capsys.readouterr()
    assert main(["plan", str(path)]) == 4
    io = capsys.readouterr()
    assert "ltlabs: WARNING: no plan satisfies the hard tasks (infeasible)" in io.err
    assert "WARNING: the hard tasks are infeasible; planned with them treated as soft" in io.out
    assert "hard (relaxed): violated" in io.out
    assert main(["plan", str(path), "--json"]) == 4
    out = json.loads(capsys.readouterr().out)
    assert out["soft"]["hard_tasks_relaxed"] is True and out["soft"]["hard_status"] == "infeasible"
    assert "pair a1–a2 blocks" in out["soft"]["relaxed_because"]
    kinds = {t["subject"]: (t["kind"], t["verdict"]) for t in out["soft"]["tasks"]}
    assert sorted(kinds.values()) == [("hard", "satisfied"), ("hard", "violated")]


@pytest.mark.slow
def test_run_soft_spec(tmp_path, capsys):
    """The run: status ok, Spot verifies the hard tasks, and reports the soft verdicts apart
    (a1's violated by design, not counted); the soft verdicts of the run are checked again here
    on the executed regions of the trace."""
    out_dir = tmp_path / "run"
    rc = main(["run", str(SOFT), "--out", str(out_dir), "--no-animation", "--no-view", "--quiet"])
    text = capsys.readouterr().out
    assert rc == 0, text
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["status"] == "ok"
    ver = summary["verification"]
    assert ver["satisfied"] and ver["status"] == "satisfied"
    soft = {v["subject"]: v for v in ver["soft"]}
    assert soft["a1"]["status"] == "violated" and soft["a1"]["planned_violation"] == 10.0
    assert soft["a2"]["status"] == "satisfied"
    assert summary["plan"]["soft"]["violation"] == 10.0
    assert "soft task of a1 (G!hazard): violated (planned: violation 10); a soft task, not " in text
    # a1's executed rounds enter the lab (hazard), every round completed
    targets = [r["targets"]["a1"] for r in summary["rounds"]]
    assert "lab" in targets and all(r["status"] == "ok" for r in summary["rounds"])
