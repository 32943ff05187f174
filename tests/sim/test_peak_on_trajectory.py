"""The peak ‖τ_i‖ of a round is a figure of the trajectory, whatever the integrator: under LSODA
(Newton iterates and finite-difference Jacobian columns evaluated at states off the trajectory)
it agrees with RK45's accepted stages on the same run. Before, LSODA's figure folded every
evaluation in and raised a torque alarm (2.7e5) on the paper spec under adversarial friction ×10,
whose RK45 peak is 8.5e3."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest


@pytest.mark.slow
def test_lsoda_peak_torque_agrees_with_rk45_on_the_same_trajectory(paper_mission):
    from ltlabs.planning import plan_mission
    from ltlabs.sim import execute
    from ltlabs.sweep.runs import apply_params

    params = (("friction-scale", 10.0), ("simulation.friction_model", "adversarial"))
    m = apply_params(paper_mission, params, np.random.default_rng(0))
    # the first 2 s of round 0 (where a1, pushed by the friction, reaches 50 m/s): a timeout
    m = dataclasses.replace(m, simulation=dataclasses.replace(m.simulation, max_time_per_round=2))
    plan = plan_mission(m)
    peaks, samples = {}, {}
    for method in ("LSODA", "RK45"):
        run = dataclasses.replace(m, simulation=dataclasses.replace(m.simulation, method=method))
        tr = execute(run, plan)
        assert tr.rounds[0].method == method and tr.rounds[0].status == "timeout"
        peaks[method] = np.array([tr.rounds[0].max_tau[a] for a in tr.agents])
        samples[method] = np.array([np.linalg.norm(tr.tau[a], axis=1).max() for a in tr.agents])
    # the same trajectory (the samples agree to the tolerances) and the same peak over it
    np.testing.assert_allclose(samples["LSODA"], samples["RK45"], rtol=1e-2)
    np.testing.assert_allclose(peaks["LSODA"], peaks["RK45"], rtol=2e-2)
    assert np.all(peaks["LSODA"] >= samples["LSODA"] * (1 - 1e-12))
    assert np.all(peaks["LSODA"] < m.simulation.torque_alarm)
