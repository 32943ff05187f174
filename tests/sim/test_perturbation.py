"""Perturbation models: Assumption 1's bound met with equality by both friction models, the sign
of the energy flow, disturbance and noise bounds, seeded reproducibility, the spec keys, and the
V monitor switched to recording outside the paper's assumptions."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ltlabs.errors import SpecError
from ltlabs.sim.perturbation import Perturbation, friction_matrix, lyapunov_applies
from ltlabs.spec import parse_mission
from ltlabs.spec.model import SimulationOptions


def team(sim, n=(3, 5), c=(0.5, 2.0)):
    coord = np.concatenate([np.full(k, i) for i, k in enumerate(n)])
    return Perturbation(sim, n, coord, c)


@pytest.mark.parametrize("model", ["dissipative", "adversarial"])
def test_friction_meets_assumption_1_with_equality_and_its_energy_sign(model):
    p = team(SimulationOptions(friction_model=model))
    rng = np.random.default_rng(1)
    for _ in range(50):
        y = rng.normal(size=2 * p.nq)
        f = p.friction(y)
        for i, (a, b) in enumerate(zip(p.off[:-1], p.off[1:], strict=True)):
            q, dq = y[a:b], y[p.nq + a : p.nq + b]
            bound = p.c_true[i] * np.linalg.norm(q) * np.linalg.norm(dq)
            assert np.linalg.norm(f[a:b]) == pytest.approx(bound, rel=1e-12)
            power = float(dq @ f[a:b])  # the power the friction force takes out of the agent
            if model == "adversarial":
                assert power == pytest.approx(-bound * np.linalg.norm(dq), rel=1e-12)
            else:
                assert power >= 0.0


def test_unknown_friction_model_is_refused():
    with pytest.raises(ValueError, match="adversarial"):
        friction_matrix("sticky", 3)


@pytest.mark.parametrize("kind", ["sinusoidal", "random"])
def test_disturbance_stays_within_its_bound_and_reaches_it(kind):
    sim = SimulationOptions(disturbance_kind=kind, disturbance_bound=5.0, seed=3)
    p = team(sim)
    ts = np.linspace(0.0, 200.0, 20001)
    norms = np.array(
        [
            [
                np.linalg.norm(p.disturbance(t)[a:b])
                for a, b in zip(p.off[:-1], p.off[1:], strict=True)
            ]
            for t in ts
        ]
    )
    assert norms.max() <= 5.0 + 1e-12
    if kind == "sinusoidal":
        assert norms.max() > 4.99  # |sin| reaches 1 on this grid
    else:
        assert norms.max() > 2.0  # a sum of sinusoids: far from zero, never above the bound


def test_sensing_noise_bound_per_coordinate():
    p = team(SimulationOptions(sensing_noise=0.05, seed=4))
    ts = np.linspace(0.0, 100.0, 5001)
    n = np.array([p.noise(t) for t in ts])
    assert np.abs(n).max() <= 0.05 + 1e-12
    assert np.abs(n).max() > 0.01


def test_seeded_and_each_model_on_its_own_stream():
    a = team(SimulationOptions(initial_velocity=0.3, seed=7))
    b = team(
        SimulationOptions(
            initial_velocity=0.3, seed=7, disturbance_kind="random", disturbance_bound=1.0
        )
    )
    c = team(SimulationOptions(initial_velocity=0.3, seed=8))
    va, vb, vc = a.initial_velocities(), b.initial_velocities(), c.initial_velocities()
    for x, y in zip(va, vb, strict=True):
        np.testing.assert_array_equal(x, y)  # the disturbance did not shift the velocity stream
    assert not np.allclose(va[0], vc[0])
    assert max(np.abs(v).max() for v in va) <= 0.3
    assert a.disturbance(1.0) is None


def test_lyapunov_applies_only_within_the_papers_assumptions():
    assert lyapunov_applies(SimulationOptions(friction_model="adversarial"), 0.01) == (True, "")
    assert lyapunov_applies(SimulationOptions(initial_velocity=1.0), 0.01)[0]
    ok, why = lyapunov_applies(SimulationOptions(), 0.0)
    assert not ok and "σ = 0" in why
    ok, why = lyapunov_applies(
        SimulationOptions(disturbance_kind="sinusoidal", disturbance_bound=5.0), 0.01
    )
    assert not ok and "bound 5" in why
    assert not lyapunov_applies(SimulationOptions(sensing_noise=0.01), 0.01)[0]


BASE = {
    "name": "t",
    "workspace": {"radius": 15.0, "dim": 2},
    "regions": {"pi1": {"center": [-6, 0], "radius": 3}, "pi2": {"center": [6, 0], "radius": 3}},
    "agents": {"a1": {"start": {"base": [-6, 0], "joints": [3.14]}, "sensing_radius": 13}},
}


def parse(**sections):
    d = copy.deepcopy(BASE)
    d.update(sections)
    return parse_mission(d, source="x.yaml")


def test_spec_keys_of_the_perturbations():
    m = parse(
        controller={"sigma": 0},
        simulation={
            "friction_model": "adversarial",
            "initial_velocity": 0.2,
            "disturbance": {"kind": "random", "bound": 5, "frequency": 1.5},
            "sensing_noise": 0.01,
            "stall": {"window": 5, "replan": False},
        },
    )
    s = m.simulation
    assert m.controller.sigma == 0.0
    assert (s.friction_model, s.initial_velocity, s.sensing_noise) == ("adversarial", 0.2, 0.01)
    assert (s.disturbance_kind, s.disturbance_bound, s.disturbance_frequency) == ("random", 5, 1.5)
    assert (s.stall_window, s.replan) == (5.0, False)


@pytest.mark.parametrize(
    ("sim", "text"),
    [
        (
            {"friction_model": "sticky"},
            "simulation.friction_model: expected 'dissipative' or 'adversarial', got 'sticky'",
        ),
        (
            {"disturbance": {"kind": "sinus"}},
            "simulation.disturbance.kind: expected one of 'none', 'sinusoidal', 'random', "
            "got 'sinus'; did you mean 'sinusoidal'?",
        ),
        (
            {"disturbance": {"bound": -1}},
            "simulation.disturbance.bound: expected a non-negative number, got -1",
        ),
        (
            {"disturbance": {"amplitude": 1}},
            "simulation.disturbance: unknown key 'amplitude' (expected one of: kind, bound, "
            "frequency)",
        ),
        (
            {"stall": {"replan": "yes"}},
            "simulation.stall.replan: expected true or false, got 'yes'",
        ),
    ],
)
def test_spec_errors_of_the_perturbations(sim, text):
    with pytest.raises(SpecError) as info:
        parse(simulation=sim)
    assert str(info.value) == "x.yaml: " + text


def test_negative_sigma_is_still_refused():
    with pytest.raises(SpecError) as info:
        parse(controller={"sigma": -0.1})
    assert str(info.value) == "x.yaml: controller.sigma: expected a non-negative number, got -0.1"
