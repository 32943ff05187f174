"""``ltlabs check``: exit codes, output, and no traceback on bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

from ltlabs.cli import main

ROOT = Path(__file__).resolve().parents[2]


def run(*args):
    env = {**os.environ, "PYTHONIOENCODING": "utf-8", "PYTHONWARNINGS": "ignore"}
    return subprocess.run(
        [sys.executable, "-m", "ltlabs", "check", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        encoding="utf-8",
        env=env,
        check=False,
    )


def test_bad_input_exits_1_without_traceback():
    p = run("specs/invalid/wrong_type.yaml")
    assert p.returncode == 1
    assert p.stdout == ""
    assert p.stderr == (
        "ltlabs: specs/invalid/wrong_type.yaml: agents.a2.sensing_radius: "
        "expected a positive number, got 'far'\n"
    )


def test_paper_spec_passes_as_json():
    p = run("--json", "specs/paper_cdc2017.yaml")
    assert p.returncode == 0, p.stderr
    checks = json.loads(p.stdout)
    assert all(c["passed"] for c in checks)
    names = [c["name"] for c in checks]
    assert names[0] == "spec file valid"
    assert "regions disjoint and separated (Assumption 2(ii))" in names
    (d1,) = [c for c in checks if c["name"] == "agents start in a region (Definition 1)"]
    assert d1["detail"] == (
        "a1 in pi1 (2.236 m ≤ 3.000 m), a2 in pi2 (3.000 m ≤ 3.000 m), "
        "a3 in pi1 (1.000 m ≤ 3.000 m)"
    )


def test_text_output_and_verdict(capsys):
    assert main(["check", str(ROOT / "specs/paper_cdc2017.yaml")]) == 0
    lines = capsys.readouterr().out.splitlines()
    # the checks, the predicted start torques (a heading and one line per agent), the verdict
    cut = next(k for k, line in enumerate(lines) if line.startswith("predicted start torques"))
    torques = lines[cut:-1]
    lines = [*lines[:cut], lines[-1]]
    assert all(line.startswith("✓ ") for line in lines[:-1])
    assert lines[-1] == f"{ROOT / 'specs/paper_cdc2017.yaml'}: all {len(lines) - 1} checks passed"
    assert [t.split(":")[0].strip() for t in torques[1:]] == ["a1", "a2", "a3"]


def test_failed_check_exits_1(capsys):
    path = ROOT / "specs/invalid/neighbour_out_of_range.yaml"
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert (
        "✗ initial neighbours within sensing radius (Problem 1): a2 is 12.000 m from a1 at the "
        "start, beyond the sensing radius 8.000 m"
    ) in out
    assert out[-1] == f"{path}: 1 of 12 checks failed"


def test_invalid_spec_as_json(capsys):
    path = ROOT / "specs/invalid/unknown_key.yaml"
    assert main(["check", "--json", str(path)]) == 1
    (c,) = json.loads(capsys.readouterr().out)
    assert c["passed"] is False and c["name"] == "spec file valid"
    assert c["failures"] == [
        {
            "location": "agents.a2",
            "message": "unknown key 'sensing_radus'; did you mean 'sensing_radius'?",
        }
    ]


def test_yaml_error_and_missing_file(capsys):
    assert main(["check", str(ROOT / "specs/invalid/yaml_syntax.yaml")]) == 1
    assert main(["check", "no/such/spec.yaml"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.splitlines()[-1] == "ltlabs: no/such/spec.yaml: no such file"
