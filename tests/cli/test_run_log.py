"""``run.log``: ``ltlabs run`` logs its steps and its progress into the output directory, on a
terminal or not; a directory left with only a log (the run ended before its report) is reused."""

from __future__ import annotations

import logging

from ltlabs.cli import main
from ltlabs.commands.run import RUN_LOG, ProgressLog

TINY = """\
name: tiny
workspace: {radius: 10}
regions:
  home: {center: [0, 0], radius: 3}
  far: {center: [7, 0], radius: 2}
agents:
  a1:
    start: {base: [0.5, 0]}
    sensing_radius: 4
    task: TASK
"""


def test_run_writes_its_log_and_reuses_a_directory_with_only_a_log(tmp_path, capsys):
    bad, good = tmp_path / "bad.yaml", tmp_path / "good.yaml"
    bad.write_text(TINY.replace("TASK", "G home & F far"))  # unsatisfiable: exit 2
    good.write_text(TINY.replace("TASK", "G home"))
    out = tmp_path / "o"
    assert main(["run", str(bad), "--out", str(out), "--quiet"]) == 2
    assert [p.name for p in out.iterdir()] == [RUN_LOG]
    first = (out / RUN_LOG).read_text(encoding="utf-8")
    assert f"INFO ltlabs run {bad}: mission tiny" in first
    assert "ERROR ended by UnsatisfiableError: agent a1's task is unsatisfiable" in first
    capsys.readouterr()
    # the log alone does not make the directory foreign: the next run writes there
    assert main(["run", str(good), "--out", str(out), "--quiet", "--no-animation"]) == 0
    text = (out / RUN_LOG).read_text(encoding="utf-8")
    assert "UnsatisfiableError" not in text  # replaced, not appended to
    lines = [ln.split(" ", 3)[3] for ln in text.splitlines() if ln[:2] == "20"]
    assert lines[0].startswith(f"ltlabs run {good}: mission tiny")
    assert lines[1].startswith("plan: cost ")
    assert any(ln.startswith("execution: ok; files: summary.json, trace.npz") for ln in lines)
    assert "verification (Spot): the executed run satisfies every task (a1, team)" in lines
    assert lines[-1] == "exit code 0"
    assert f"  {RUN_LOG}" in capsys.readouterr().out  # listed with the files written


def test_progress_log_throttles_to_its_interval_and_passes_calls_on(caplog):
    seen = []
    logger = logging.getLogger("ltlabs.test-progress")
    with caplog.at_level(logging.INFO, logger="ltlabs.test-progress"):
        p = ProgressLog(logger, interval=3600.0, then=lambda *a: seen.append(a))
        p(0, 3, 1.5)
        p(1, 3, 2.5)  # within the interval: no second record
        q = ProgressLog(logger, interval=0.0)
        q(2, 3, 12.25)
    msgs = [r.getMessage() for r in caplog.records]
    assert msgs[0].startswith("executing: round 0 (rounds 0–2), t = 1.50 s simulated")
    assert msgs[1].startswith("executing: round 2 (rounds 0–2), t = 12.25 s simulated")
    assert len(msgs) == 2
    assert seen == [(0, 3, 1.5), (1, 3, 2.5)]
