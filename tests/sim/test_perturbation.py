"""Perturbation models: Assumption 1's bound met with equality by both friction models, the sign
of the energy flow, disturbance and noise bounds, seeded reproducibility, the spec keys, and the
V monitor switched to recording outside the paper's assumptions."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from reference_law import evaluate_reference

from ltlabs.errors import SpecError
from ltlabs.sim.perturbation import (
    DISTURBANCES,
    FRICTION_MODELS,
    Perturbation,
    friction_matrix,
    lyapunov_applies,
)
from ltlabs.spec import model as spec_model
from ltlabs.spec import parse_mission
from ltlabs.spec.model import SimulationOptions


def team(sim, n=(3, 5), c=(0.5, 2.0)):
    coord = np.concatenate([np.full(k, i) for i, k in enumerate(n)])
    return Perturbation(sim, n, coord, c)


def test_the_registries_hold_the_names_the_spec_accepts():
    assert tuple(FRICTION_MODELS) == spec_model.FRICTION_MODELS
    assert ("none", *DISTURBANCES) == spec_model.DISTURBANCE_KINDS


@pytest.mark.parametrize("model", sorted(FRICTION_MODELS))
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
            elif model == "dissipative":
                assert power >= 0.0


def test_unknown_friction_model_is_refused():
    with pytest.raises(ValueError, match="adversarial"):
        friction_matrix("sticky", 3)


@pytest.mark.parametrize("kind", sorted(DISTURBANCES))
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
    elif kind == "random":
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


def _noise_team(a2_base):
    """a1 and a2 (paper agents, d_con 5 m, no friction) with sensing noise 0.05; a3 far away;
    a2 bound to a1 (a must-stay pair: a1's connectivity factor reads a2's base) when near."""
    spec = {
        "name": "noise",
        "workspace": {"radius": 14.0, "dim": 2},
        "regions": {
            "A": {"center": [0.0, 0.0], "radius": 4.0},
            "B": {"center": [9.0, 0.0], "radius": 4.0},
        },
        "agents": {
            a: {"start": {"base": b, "joints": [j]}, "sensing_radius": 5.0, "task": "F B"}
            for a, b, j in (("a1", [0.0, 0.0], 0.3), ("a2", a2_base, 2.0), ("a3", [9.0, 0.0], 1.0))
        },
        "simulation": {"sensing_noise": 0.05, "seed": 3, "friction": 0.0},
    }
    if np.linalg.norm(a2_base) < 5.0:
        spec["agents"]["a2"]["connected_to"] = ["a1"]
    return parse_mission(spec, source="noise")


@pytest.mark.parametrize(("a2_base", "a1_senses"), [([6.0, 0.0], False), ([2.2, 0.5], True)])
def test_sensing_noise_acts_on_neighbours_only(a2_base, a1_senses):
    """The right-hand side with sensing noise: a1's acceleration is the one of the noise-free
    reference law (``evaluate_reference`` without noise, then Pinocchio ABA) when no neighbour
    is within its sensing radius (its own state is read without noise), and differs from it
    when a2 is (a2's position is sensed with noise)."""
    import pinocchio as pin

    from ltlabs.control import TeamController
    from ltlabs.robots.team import build_team
    from ltlabs.sim.dynamics import TeamODE

    m = _noise_team(a2_base)
    team = build_team(m)
    ctrl = TeamController(team)
    q = team.start_configurations()
    goals = {a: qi + np.r_[1.0, -0.5, 0.2] for a, qi in zip(team.names, q, strict=True)}
    ctrl.start_round(
        ctrl.round_setup(goals, dict.fromkeys(team.names, "A"), dict.fromkeys(team.names, "B"))
    )
    rng = np.random.default_rng(5)
    dq = [rng.normal(scale=0.3, size=x.size) for x in q]
    c_hat = np.full(team.N, 0.1)
    c_true = np.zeros(team.N)
    pert = Perturbation(m.simulation, team.n, ctrl.coord_agent, c_true)
    ode = TeamODE(ctrl, c_true, perturbation=pert)
    nq = int(ctrl.q_off[-1])
    ref = evaluate_reference(ctrl, q, dq, c_hat)  # no noise
    r1 = team.robots[0]
    for t in (0.1, 0.7, 1.3):
        assert np.max(np.abs(pert.noise(t))) > 1e-3  # the noise is on
        acc = ode(t, np.concatenate([*q, *dq, c_hat]))[nq : nq + ctrl.n[0]]
        expected = pin.aba(r1.model, r1.data, q[0], dq[0], ref.tau[0])
        if a1_senses:
            assert not np.allclose(acc, expected, rtol=1e-6, atol=1e-6)
        else:
            np.testing.assert_allclose(acc, expected, rtol=1e-9, atol=1e-9)
