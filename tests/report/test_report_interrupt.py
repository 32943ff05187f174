"""Ctrl-C (or SIGTERM) while the report is written: summary.json lists only the files that were
written and does not say "ok" (issue 21: it said ``"status": "ok"`` with six files never
written); the previous run's leftovers go, so the next run may write there again. Also the
mission's name in figure titles: plain text (a ``$`` pair raised matplotlib's mathtext error
after the whole simulation) and shortened."""

from __future__ import annotations

import dataclasses
import json

import pytest
from PIL import Image
from report_synthetic import make_mission, make_plan, make_trace

from ltlabs.report import plots
from ltlabs.report.text import MAX_TITLE_NAME, title_text
from ltlabs.report.writer import prepare_out_dir, write_report


def test_interrupt_while_plotting_leaves_an_honest_summary(tmp_path, monkeypatch):
    mission, plan, trace = make_mission(), make_plan(), make_trace()
    out = tmp_path / "out"
    first = write_report(mission, plan, trace, out, animation=False)
    assert first["complete"] and "tau.png" in first["files"]

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_tau", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_report(mission, plan, trace, out, animation=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["status"] == "interrupted"
    assert summary["execution_status"] == first["status"]
    assert summary["files"] == ["summary.json", "trace.npz", "workspace.png", "beta.png"]
    on_disk = sorted(p.name for p in out.iterdir())
    assert on_disk == sorted(summary["files"])  # the first run's tau.png, V.png, … are gone
    prepare_out_dir(out)  # and the directory is still ltlabs's own, for the next run


@pytest.mark.parametrize(
    "name",
    ["swap of $a_1_2$ arms", "cost $5 and $", "tab\tand\nnewline $x^$", "$" * 500 + "x" * 8000],
)
def test_mission_names_are_plain_short_text_in_plots(tmp_path, name):
    mission, plan, trace = make_mission(), make_plan(), make_trace()
    mission = dataclasses.replace(mission, name=name)
    animation = name.startswith("swap")  # the GIF's title line too, once
    summary = write_report(mission, plan, trace, tmp_path / "o", animation=animation, max_frames=4)
    assert summary["complete"] and summary["mission"] == name  # the summary keeps it whole
    with Image.open(tmp_path / "o" / "workspace.png") as im:
        width, height = im.size
    reference = tmp_path / "ref"
    write_report(make_mission(), plan, trace, reference, animation=False)
    with Image.open(reference / "workspace.png") as im:
        ref_width, ref_height = im.size
    # an 8 kB name made a 545×2968 px workspace.png; shortened, at most a line more of title
    assert width == ref_width and height <= ref_height + 60


def test_title_text():
    assert title_text("swap of $a_1_2$ arms") == r"swap of \$a_1_2\$ arms"
    assert title_text("a\nb\tc") == "a b c"
    long = title_text("y" * 1000)
    assert len(long) == MAX_TITLE_NAME and long.endswith("…")
