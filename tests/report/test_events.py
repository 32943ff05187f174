"""Stall, retry, replan and recovery events of the trace on the time plots and in the table."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest
from report_synthetic import make_mission, make_plan, make_trace

from ltlabs.report import plots
from ltlabs.report.summary import format_table, summary_dict
from ltlabs.sim.trace import Event, Trace

ROOT = Path(__file__).resolve().parents[2]
TIME_PLOTS = {
    "beta": plots.beta_figure,
    "c_tilde": plots.c_tilde_figure,
    "V": plots.V_figure,
    "tau": plots.tau_figure,
}


def with_a_retry(trace: Trace, k: int, events) -> Trace:
    """``trace`` with sample ``k`` recorded twice (as the simulator does at a retry: the state
    before and after the new goals, at the same time) and ``events``."""
    idx = np.insert(np.arange(trace.t.size), k, k)
    per_sample = {
        name: getattr(trace, name)[idx]
        for name in ("t", "round", "c_hat", "beta", "gamma", "V", "link_center", "link_rotation")
    }
    tr = replace(
        trace,
        **per_sample,
        q={a: v[idx] for a, v in trace.q.items()},
        dq={a: v[idx] for a, v in trace.dq.items()},
        tau={a: v[idx] for a, v in trace.tau.items()},
        events=list(events),
    )
    tr.V[k + 1 :] += 3.0  # the retry's new goals: V jumps
    return tr


@pytest.fixture(scope="module")
def stalled():
    tr = make_trace(per_round=100)  # round 0: t = 0…10 s, round 1: t = 10…22 s
    k = 60
    t_stall = float(tr.t[k])
    events = [
        Event("lyapunov unchecked", 0.0, -1, "V recorded, not checked: disturbance"),
        Event("stall", t_stall, 0, "round 0: V fell by …", ("a2",)),
        Event("retry", t_stall, 0, "round 0: new goal configurations", ("a2",)),
        Event("recovered", 9.5, 0, "round 0 completed after 1 retry"),
        Event("replan", 16.0, 1, "new plan from …", ("a1", "a3")),
    ]
    return with_a_retry(tr, k, events), k


def event_lines(ax):
    (coll,) = [c for c in ax.collections if c.get_gid() == "events"]
    xs = [float(seg[0, 0]) for seg in coll.get_segments()]
    return xs, [tuple(np.round(c, 6)) for c in coll.get_colors()]


@pytest.mark.parametrize("name", list(TIME_PLOTS))
def test_every_time_plot_marks_the_events(stalled, name):
    tr, _ = stalled
    fig = TIME_PLOTS[name](tr)
    drawn = [e for e in tr.events if e.kind != "lyapunov unchecked"]  # a run-wide note
    from matplotlib.colors import to_rgba

    for ax in fig.axes:
        if not ax.axison:
            continue
        xs, colors = event_lines(ax)
        assert xs == pytest.approx([e.time for e in drawn])
        assert colors == [tuple(np.round(to_rgba(plots.EVENT_COLORS[e.kind]), 6)) for e in drawn]
    labels = [t.get_text().strip() for t in fig.axes[0].texts if t.get_gid() == "event label"]
    # the stall and its retry at one instant share a label; 9.5 s and 16 s are apart
    assert labels == ["stall + retry", "recovered", "replan"]


def test_no_event_no_marker():
    fig = plots.V_figure(make_trace(per_round=30))
    assert not [c for c in fig.axes[0].collections if c.get_gid() == "events"]
    assert not [t for t in fig.axes[0].texts if t.get_gid() == "event label"]


def test_series_break_where_a_retry_changes_the_goals(stalled):
    tr, k = stalled
    (line,) = plots.V_figure(tr).axes[0].get_lines()
    x, y = line.get_xdata(), line.get_ydata()
    gaps = np.flatnonzero(np.isnan(y))
    # breaks: between the two samples at the stall's time, at the round start, and before the
    # first sample after the replan (each index shifted by the NaNs before it)
    round_start = int(np.flatnonzero(np.diff(tr.round))[0]) + 1
    after_replan = int(np.searchsorted(tr.t, 16.0, side="right"))
    assert gaps.tolist() == [k + 1, round_start + 1, after_replan + 2]
    assert x[k] == x[k + 2] == tr.t[k]  # both samples at the stall's time, NaN between them
    assert y[k + 2] - y[k] == pytest.approx(3.0, abs=0.1)


def test_table_lists_each_rounds_events(stalled):
    tr, _ = stalled
    summary = summary_dict(make_mission(), make_plan(), tr)
    lines = format_table(summary).splitlines()
    assert lines[0].endswith("events [t s]")
    col = lines[0].index("events")
    rows = [ln[col:].strip() for ln in lines[2:]]
    t_stall = tr.events[1].time
    # round 0's first line: the run-wide note (round -1) and its own three; round 1: the replan
    assert rows[0] == (
        f"lyapunov unchecked 0.00, stall {t_stall:.2f}, retry {t_stall:.2f}, recovered 9.50"
    )
    assert rows[1:3] == ["", ""]  # the other agents' lines of round 0
    assert rows[3] == "replan 16.00"
    assert json.loads(json.dumps(summary))["events"] == [
        {**asdict(e), "agents": list(e.agents)} for e in tr.events
    ]


def test_table_without_events_has_no_events_column():
    summary = summary_dict(make_mission(), make_plan(), make_trace(per_round=30))
    assert "events" not in format_table(summary)


SADDLE = """\
name: saddle
workspace: {radius: 10}
regions:
  west: {center: [-6, 0], radius: 2.5}
  middle: {center: [0, 0], radius: 2}
  east: {center: [6, 0], radius: 2.5}
agents:
  a1:
    start: {base: [-6, 0], joints: [0.0]}
    sensing_radius: 14
    task: F east & G !middle
simulation: {friction: 0.0, max_time_per_round: 14, stall: {window: 3}}
"""


@pytest.mark.slow
def test_a_run_with_a_stall_marks_it_on_the_plots(tmp_path):
    """``ltlabs run`` on the stall of tests/sim/test_recovery.py (start, goal and the avoided
    region on one line, no friction), cut at 14 s: the stall and its retry are in summary.json,
    in the table printed, and (redrawn from trace.npz) on the time plots at their times."""
    spec = tmp_path / "saddle.yaml"
    spec.write_text(SADDLE)
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "ltlabs", "run", str(spec), "--out", str(out), "--no-animation"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 3, proc.stderr  # the retry does not arrive within the 14 s
    summary = json.loads((out / "summary.json").read_text())
    kinds = [e["kind"] for e in summary["events"]]
    assert kinds[:2] == ["stall", "retry"]
    t_stall = summary["events"][0]["time"]
    assert f"stall {t_stall:.2f}, retry {t_stall:.2f}" in proc.stdout
    tr = Trace.load(out / "trace.npz")
    # independent of the detector: the agent was at rest when the stall was declared
    k = int(np.searchsorted(tr.t, t_stall)) - 1
    assert np.linalg.norm(tr.dq["a1"][k]) < 0.05
    for build in TIME_PLOTS.values():
        xs, _ = event_lines(build(tr).axes[0])
        assert xs[:2] == pytest.approx([t_stall, t_stall])
