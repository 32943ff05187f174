"""Nothing lost on interrupt: Ctrl-C during a run returns the trace so far (partial, with an
interrupt event), and an interrupt while a trace is being saved leaves the previous file whole."""

from __future__ import annotations

import os

import numpy as np
import pytest

from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.sim.trace import Trace


class StopAt:
    """A progress callback that presses Ctrl-C once the simulated time passes ``t_stop``."""

    def __init__(self, t_stop):
        self.t_stop = t_stop

    def __call__(self, round_index, n_rounds, t_sim):
        if t_sim > self.t_stop:
            raise KeyboardInterrupt


@pytest.mark.slow
def test_interrupt_keeps_the_trace_so_far(paper_mission, tmp_path):
    plan = plan_mission(paper_mission)
    trace = execute(paper_mission, plan, progress=StopAt(15.0))  # in round 2 (12.1 s … 27.8 s)
    assert trace.partial
    assert [e.kind for e in trace.events][-1] == "interrupt"
    assert [r.status for r in trace.rounds] == ["ok", "interrupted"]
    # the samples run up to the interrupt, in order, and the first round is whole
    assert np.all(np.diff(trace.t) >= 0)
    assert 15.0 < trace.t[-1] < 20.0
    assert trace.rounds[0].t_end == pytest.approx(12.06, abs=0.01)
    trace.save(tmp_path / "trace.npz")
    back = Trace.load(tmp_path / "trace.npz")
    assert back.partial and back.events[-1].kind == "interrupt"
    np.testing.assert_array_equal(back.t, trace.t)


def test_interrupted_save_leaves_the_previous_trace_whole(tmp_path, monkeypatch):
    from ltlabs.sim.trace import Event

    t = np.linspace(0.0, 1.0, 5)
    old = Trace(
        agents=("a1",),
        t=t,
        round=np.zeros(5, int),
        q={"a1": np.zeros((5, 3))},
        dq={"a1": np.zeros((5, 3))},
        tau={"a1": np.zeros((5, 3))},
        c_hat=np.zeros((5, 1)),
        c_true=np.zeros(1),
        beta=np.ones((5, 1)),
        gamma=np.zeros((5, 1)),
        V=np.zeros(5),
        link_center=np.zeros((5, 0, 2)),
        link_rotation=np.zeros((5, 0, 2, 2)),
        link_semi_axes=np.zeros((0, 2)),
        link_agent=np.zeros(0, int),
        link_name=(),
        events=[Event("stall", 0.5, 0, "test")],
    )
    path = tmp_path / "trace.npz"
    old.save(path)
    new = Trace(**{**old.__dict__, "t": t + 10.0})

    def interrupted_fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted_fsync)
    with pytest.raises(KeyboardInterrupt):
        new.save(path)
    monkeypatch.undo()
    back = Trace.load(path)
    np.testing.assert_array_equal(back.t, t)
    assert back.events[0].kind == "stall"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.npz"]
    # the saved trace is as readable as a file open() writes (mkstemp alone would make it 0600)
    plain = tmp_path / "plain"
    plain.write_bytes(b"")
    assert (path.stat().st_mode & 0o777) == (plain.stat().st_mode & 0o777)
