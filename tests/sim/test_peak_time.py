"""The trace records *when* the integration's torque peak happened (``RoundRecord.max_tau_time``),
and tau.png marks it (issue 15: the README put the paper run's peaks "in the first 0.1 s"; a dense
re-simulation put them at 0.795 s and 0.2745 s; with the connectivity factor of issue 15 a1's and
a2's peaks are at 1.573 s, between two samples).

Oracle: the same round re-sampled every 0.5 ms (``sample_dt``; RK45's steps do not depend on the
sample grid, so the trajectory is the same) — the largest sampled ‖τ_i‖ of the dense samples is
the peak, at the time the normal run recorded from its integration stages.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.spec import load_mission


@pytest.mark.slow
def test_recorded_peak_time_matches_a_dense_resampling():
    mission = load_mission("specs/paper_cdc2017.yaml")
    plan = plan_mission(mission)
    short = dataclasses.replace(
        mission, simulation=dataclasses.replace(mission.simulation, max_time_per_round=2.0)
    )
    coarse = execute(short, plan)  # 0.05 s samples; round 0 times out at 2.0 s
    dense = execute(
        dataclasses.replace(
            short, simulation=dataclasses.replace(short.simulation, sample_dt=0.0005)
        ),
        plan,
    )
    rec = coarse.rounds[0]
    sel = dense.round == 0
    for a in ("a1", "a2", "a3"):
        norms = np.linalg.norm(dense.tau[a][sel], axis=1)
        k = int(np.argmax(norms))
        t_dense = float(dense.t[sel][k])
        coarse_max = float(np.max(np.linalg.norm(coarse.tau[a][coarse.round == 0], axis=1)))
        if a != "a3":  # the coarse samples miss a1's and a2's peak; the recorded one does not
            assert rec.max_tau[a] > 1.05 * coarse_max
        assert rec.max_tau[a] == pytest.approx(norms[k], rel=0.02)
        assert rec.max_tau_time[a] == pytest.approx(t_dense, abs=0.002)
    # a1 and a2 peak between the samples 1.55 s and 1.60 s; a3's peak is its start (a sample)
    assert rec.max_tau_time["a1"] == pytest.approx(1.5733, abs=0.002)
    assert rec.max_tau_time["a3"] == 0.0
