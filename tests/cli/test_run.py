"""``ltlabs run``: output-directory safety, progress line, and the paper spec end to end."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ltlabs.cli import main
from ltlabs.commands.run import ProgressLine, default_out_dir

ROOT = Path(__file__).resolve().parents[2]
TINY = """\
name: tiny
workspace: {radius: 10}
regions:
  home: {center: [0, 0], radius: 3}
agents:
  a1:
    start: {base: [0.5, 0]}
    sensing_radius: 4
    task: G home
"""


def snapshot(d: Path) -> dict:
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in d.rglob("*") if p.is_file()}


def test_run_refuses_a_foreign_directory(tmp_path, capsys):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    out = tmp_path / "results"
    out.mkdir()
    (out / "thesis.tex").write_text("\\section{mine}")
    (out / "sub").mkdir()
    (out / "sub" / "data.csv").write_text("1,2\n")
    before = snapshot(out)
    assert main(["run", str(spec), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert f"ltlabs: --out {str(out)!r}: directory is not empty and holds no summary.json" in err
    assert snapshot(out) == before
    assert sorted(p.name for p in out.iterdir()) == ["sub", "thesis.tex"]


def test_run_refuses_a_file_as_out(tmp_path, capsys):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    target = tmp_path / "out.txt"
    target.write_text("x")
    assert main(["run", str(spec), "--out", str(target)]) == 1
    assert "exists and is not a directory" in capsys.readouterr().err
    assert target.read_text() == "x"


def test_run_invalid_spec_exits_1(tmp_path, capsys):
    spec = tmp_path / "bad.yaml"
    spec.write_text(TINY.replace("sensing_radius: 4", "sensing_radius: far"))
    assert main(["run", str(spec), "--out", str(tmp_path / "o")]) == 1
    assert "agents.a1.sensing_radius" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_progress_line_rewrites_one_line():
    buf = io.StringIO()
    p = ProgressLine(buf, min_interval=0.0)
    p(0, 3, 1.5)
    p(2, 3, 12.25)
    p.close()
    text = buf.getvalue()
    assert "\n" not in text
    parts = text.split("\r")
    # rounds numbered from 0, as in the plan and the per-round table
    assert "executing: round 0 (rounds 0–2), t =     1.50 s simulated" in parts[1]
    assert "executing: round 2 (rounds 0–2), t =    12.25 s simulated" in parts[2]
    assert parts[-1] == "" and parts[-2].strip() == ""  # cleared at the end


def test_default_out_dir():
    assert default_out_dir("paper-cdc2017") == Path("out/paper-cdc2017")
    assert default_out_dir("my mission/2") == Path("out/my_mission_2")


@pytest.mark.slow
def test_paper_spec_end_to_end(tmp_path):
    out = tmp_path / "paper"
    proc = subprocess.run(
        [
            sys.executable,
            "-X",
            "importtime",  # every module imported, one line each on stderr
            "-m",
            "ltlabs",
            "run",
            "specs/paper_cdc2017.yaml",
            "--out",
            str(out),
            "--no-animation",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "\r" not in proc.stderr  # not a terminal: no progress line
    imported = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()}
    # the plots were drawn; without an animation its module and matplotlib's are never loaded
    assert {"ltlabs.report.plots", "matplotlib.figure"} <= imported
    assert not imported & {"ltlabs.report.animation", "matplotlib.animation"}
    names = {p.name for p in out.iterdir()}
    assert names == {
        "summary.json",
        "trace.npz",
        "workspace.png",
        "beta.png",
        "tau.png",
        "c_tilde.png",
        "V.png",
        "view.html",
        "run.log",
    }
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["status"] == "ok" and summary["violation"] is None
    # off a terminal the progress goes to the log (every 10 s of wall time, the first at once)
    assert "INFO executing: round 0 (rounds 0–" in (out / "run.log").read_text()
    assert summary["complete"] is True
    lines = proc.stdout.strip().splitlines()
    assert lines[-3].startswith(f"plots are in {out}/: workspace.png, beta.png")
    assert lines[-2] == f"run viewer (open in a browser, offline): {out}/view.html"
    # the last line: Spot's verdict on the executed run (issue 8)
    assert lines[-1] == (
        "verification (Spot): the executed run satisfies every task (a1, a2, a3, team)"
    )
    assert summary["verification"]["status"] == "satisfied"
    with np.load(out / "trace.npz") as z:
        beta, rounds = z["beta"], z["round"]
    assert len(summary["rounds"]) == len(np.unique(rounds))
    for k, r in enumerate(summary["rounds"]):
        assert r["status"] == "ok"
        sel = rounds == k
        assert min(r["min_beta"].values()) == pytest.approx(beta[sel].min(), rel=1e-12)
        assert min(r["min_beta"].values()) > 0
        assert r["min_clearance"] > 0 and r["min_connectivity_margin"] > 0
    for name in ("workspace.png", "beta.png", "V.png"):
        with Image.open(out / name) as im:
            assert im.format == "PNG" and min(im.size) > 300

    # Running again into its own directory is allowed and keeps a user's file.
    (out / "notes.txt").write_text("mine")
    again = subprocess.run(
        [
            sys.executable,
            "-m",
            "ltlabs",
            "run",
            "specs/paper_cdc2017.yaml",
            "--out",
            str(out),
            "--no-animation",
            "--json",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["status"] == "ok"
    assert (out / "notes.txt").read_text() == "mine"


def test_run_exits_3_when_a_round_runs_out_of_time(tmp_path, capsys):
    """The paper spec with a 0.5 s time limit per round: the first transition cannot finish,
    the monitors report it, the report is still written and the exit code is 3."""
    spec = tmp_path / "short.yaml"
    text = (ROOT / "specs" / "paper_cdc2017.yaml").read_text()
    spec.write_text(text.replace("simulation:\n", "simulation:\n  max_time_per_round: 0.5\n"))
    out = tmp_path / "short"
    assert main(["run", str(spec), "--out", str(out), "--no-animation", "--quiet"]) == 3
    captured = capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    t_v = summary["violation"]["time"]
    assert 0.0 < t_v <= 0.5
    assert f"ltlabs: guarantee violated: agent team at t = {t_v:.3f} s: time limit" in captured.err
    assert summary["status"] == "timeout"
    assert summary["violation"]["guarantee"] == "time limit"
    assert [r["status"] for r in summary["rounds"]] == ["timeout"]
    assert (out / "workspace.png").is_file() and (out / "trace.npz").is_file()
    assert "execution: timeout; 1 round simulated" in captured.out


def test_a_second_run_into_a_locked_directory_is_refused(tmp_path, capsys):
    import fcntl
    import os

    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    out = tmp_path / "o"
    out.mkdir()
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)  # what a running `ltlabs run` holds
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["run", str(spec), "--out", str(out), "--quiet"]) == 1
    finally:
        os.close(fd)
    assert capsys.readouterr().err == (
        f"ltlabs: --out {str(out)!r}: another ltlabs run is writing into this directory (it "
        "holds its lock); wait for it or choose another --out\n"
    )
    assert list(out.iterdir()) == []


def test_a_crafted_summary_does_not_make_run_overwrite(tmp_path, capsys):
    from ltlabs.report.summary import SUMMARY_FORMAT

    spec = tmp_path / "tiny.yaml"
    spec.write_text(TINY)
    out = tmp_path / "o"
    out.mkdir()
    (out / "workspace.png").write_bytes(b"my own figure")
    (out / "summary.json").write_text(json.dumps({"format": SUMMARY_FORMAT}))
    before = snapshot(out)
    assert main(["run", str(spec), "--out", str(out), "--quiet"]) == 1
    assert "holds no summary.json of a previous ltlabs run" in capsys.readouterr().err
    # a summary that lists its files, but not this one
    (out / "summary.json").write_text(json.dumps({"format": SUMMARY_FORMAT, "files": []}))
    before = snapshot(out)
    assert main(["run", str(spec), "--out", str(out), "--quiet"]) == 1
    assert capsys.readouterr().err == (
        f"ltlabs: --out {str(out)!r}: holds workspace.png, which its summary.json does not list "
        "as written by ltlabs; refusing to overwrite (choose another --out)\n"
    )
    assert snapshot(out) == before


def test_writes_are_atomic(tmp_path):
    from ltlabs.report.writer import _atomic

    target = tmp_path / "beta.png"
    target.write_bytes(b"previous run")

    def half_written(tmp):
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _atomic(target, half_written)
    assert target.read_bytes() == b"previous run"
    assert [p.name for p in tmp_path.iterdir()] == ["beta.png"]  # no temporary left
    _atomic(target, lambda tmp: tmp.write_bytes(b"new"))
    assert target.read_bytes() == b"new" and len(list(tmp_path.iterdir())) == 1


def test_run_prints_the_non_fatal_check_warnings(tmp_path, capsys):
    # d_con = 2.0 = 2 max d̄_B fails Section III's strict inequality (a warning); --out "" then
    # stops the run before planning, so the test shows the warning without simulating.
    spec = tmp_path / "warn.yaml"
    spec.write_text(TINY.replace("sensing_radius: 4", "sensing_radius: 2.0"))
    assert main(["run", str(spec), "--out", ""]) == 1
    assert capsys.readouterr().err.splitlines() == [
        f"ltlabs: warning: {spec}: agents.a1.sensing_radius: a1: d_con = 2.000 m, need more "
        "than 2 max d̄_B = 2.000 m (sensing radius (Section III))",
        "ltlabs: --out: expected a directory name, got an empty string",
    ]
