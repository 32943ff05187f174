"""``ltlabs sweep --vary environment.seed=run`` on the reactive door patrol: CI's small variant of
benchmarks/reactive_bench.py sweep (100 runs there)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ltlabs.cli import main

PATROL = Path(__file__).resolve().parents[2] / "specs" / "reactive" / "door_patrol.yaml"


@pytest.mark.slow
def test_reactive_sweep_varies_the_environment(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", str(PATROL), "--runs", "2", "--seed", "1", "--vary", "environment.seed=run"]
    assert main([*args, "--workers", "1", "--out", str(out), "--quiet"]) == 0
    res = json.loads((out / "sweep.json").read_text())["results"]
    assert [r["seed"] for r in res] == [1, 2]
    assert all(r["status"] == "ok" and r["verification"] == "satisfied" for r in res)
    # seeds 1 and 2 draw different inputs, so the strategies play different rounds
    assert res[0]["rounds"] != res[1]["rounds"] or res[0]["plan_cost"] != res[1]["plan_cost"]
