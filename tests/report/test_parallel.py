"""The report's figures drawn in forked processes (``ltlabs.report.parallel``) are the same files
as those drawn in the run's own process; the run's process then never imports matplotlib; a
failure in a drawing process reaches the run as its own exception, with no temporary file left."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ltlabs.cli import main
from ltlabs.report import parallel

ROOT = Path(__file__).resolve().parents[2]
SWAP = """\
name: parallel swap
workspace: {radius: 10}
regions:
  left: {center: [-4, 0], radius: 2.5}
  right: {center: [4, 0], radius: 2.5}
agents:
  a1:
    start: {base: [-4, 0.5]}
    sensing_radius: 12
    task: F right
  a2:
    start: {base: [4, -0.5]}
    sensing_radius: 12
    task: F left
"""
FIGURES = ("workspace.png", "beta.png", "tau.png", "c_tilde.png", "V.png", "animation.gif")

CHILD = """
import sys
from ltlabs.cli import main
rc = main(["run", sys.argv[1], "--out", sys.argv[2], "--quiet"])
print(rc, "matplotlib" in sys.modules, "PIL" in sys.modules)
"""


@pytest.mark.slow
def test_parallel_figures_are_the_serial_ones(tmp_path, monkeypatch):
    spec = tmp_path / "swap.yaml"
    spec.write_text(SWAP)
    env = {**__import__("os").environ, parallel.ENV_PROCESSES: "2"}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(spec), str(tmp_path / "par")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    # the run's own process drew nothing: neither matplotlib nor Pillow was imported there
    assert out[-3:] == ["0", "False", "False"]
    monkeypatch.setenv(parallel.ENV_PROCESSES, "0")
    assert main(["run", str(spec), "--out", str(tmp_path / "ser"), "--quiet"]) == 0
    for name in (*FIGURES, "view.html"):
        par, ser = tmp_path / "par" / name, tmp_path / "ser" / name
        assert par.read_bytes() == ser.read_bytes(), name
    assert not list((tmp_path / "par").glob(".*partial*"))


def test_enabled_follows_the_variable_and_the_load(monkeypatch):
    if parallel.processors() < 2:
        pytest.skip("one processor: the drawing processes are never used")
    monkeypatch.setenv(parallel.ENV_PROCESSES, "0")
    assert not parallel.enabled()
    monkeypatch.setenv(parallel.ENV_PROCESSES, "2")
    assert parallel.enabled()
    monkeypatch.delenv(parallel.ENV_PROCESSES)
    monkeypatch.setattr(parallel.os, "getloadavg", lambda: (2.0 * parallel.processors(), 0, 0))
    assert not parallel.enabled()
    monkeypatch.setattr(parallel.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert parallel.enabled()


@pytest.mark.slow
def test_a_failing_figure_fails_the_run_with_its_error(tmp_path, monkeypatch, capsys):
    """plot_tau raises in the drawing process (a fork of this one, so it has the patch): the
    run reports that error as a bug (exit 3, the child's ValueError and message in the
    traceback), the summary says interrupted and lists no file that was not written."""
    import json

    from ltlabs.report import plots

    if parallel.processors() < 2:
        pytest.skip("one processor: the drawing processes are never used")

    def broken(*args, **kwargs):
        raise ValueError("tau plot broke on purpose")

    monkeypatch.setattr(plots, "plot_tau", broken)
    monkeypatch.setenv(parallel.ENV_PROCESSES, "2")
    spec = tmp_path / "swap.yaml"
    spec.write_text(SWAP)
    out = tmp_path / "run"
    assert main(["run", str(spec), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "ValueError: tau plot broke on purpose" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert "tau.png" not in summary["files"] and "view.html" not in summary["files"]
    for name in summary["files"]:
        assert (out / name).is_file()
    # the figures the drawing processes finished are listed (the directory holds one run)
    assert {n for n in FIGURES if (out / n).exists()} <= set(summary["files"])
    assert not (out / "tau.png").exists() and not (out / "view.html").exists()
    assert not list(out.glob(".*partial*"))
