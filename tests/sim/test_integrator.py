"""Automatic integrator choice: the stiffness estimate against full eigenvalues."""

from pathlib import Path

import numpy as np
import pytest

from ltlabs.control import TeamController
from ltlabs.planning import plan_mission
from ltlabs.robots.team import build_team
from ltlabs.sim.dynamics import TeamODE
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.integrator import STIFF_RATE, choose_method, spectral_radius, stiff_rate
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"


def test_spectral_radius_of_damped_oscillators():
    rng = np.random.default_rng(0)
    n = 6
    K = np.diag(rng.uniform(1, 50, n))
    D = np.diag(rng.uniform(0.5, 400, n))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -D]])
    Q, _ = np.linalg.qr(rng.normal(size=(2 * n, 2 * n)))
    A = Q @ A @ Q.T  # same eigenvalues, no diagonal shortcut
    want = np.max(np.abs(np.linalg.eigvals(A)))
    got = spectral_radius(lambda t, y: A @ y, 0.0, rng.normal(size=2 * n))
    assert got == pytest.approx(want, rel=0.02)


def test_named_method_is_kept_without_probing():
    def f(t, y):
        raise AssertionError("probed")

    assert choose_method("DOP853", f, 0.0, np.ones(3)) == ("DOP853", None)


def _round_start_ode(spec):
    m = load_mission(SPECS / spec)
    team = build_team(m)
    ctrl = TeamController(team)
    (moves, *_) = plan_mission(m).rounds()
    q = dict(zip(team.names, team.start_configurations(), strict=True))
    src = {a: moves[a][0] for a in team.names}
    tgt = {a: moves[a][1] for a in team.names}
    ctrl.start_round(
        ctrl.round_setup(goal_configurations(team, q, tgt, gains=ctrl.gains), src, tgt, q)
    )
    ode = TeamODE(ctrl, [m.simulation.friction_of(n) for n in team.names])
    y0 = np.concatenate([*q.values(), np.zeros(team.nq), np.zeros(team.N)])
    return ode, y0


def _full_spectral_radius(f, y, h=1e-6):
    J = np.empty((y.size, y.size))
    for k in range(y.size):
        e = np.zeros(y.size)
        e[k] = h * max(1.0, abs(y[k]))
        J[:, k] = (f(0.0, y + e) - f(0.0, y - e)) / (2 * e[k])
    return float(np.max(np.abs(np.linalg.eigvals(J))))


@pytest.mark.parametrize(
    ("spec", "method"), [("paper_cdc2017.yaml", "RK45"), ("planar_arms.yaml", "LSODA")]
)
def test_auto_choice_follows_the_eigenvalues(spec, method):
    ode, y0 = _round_start_ode(spec)
    rate = _full_spectral_radius(ode, y0)
    chosen, est = choose_method("auto", ode, 0.0, y0)
    assert est == pytest.approx(rate, rel=0.02)
    assert chosen == method == ("LSODA" if rate > stiff_rate(y0.size) else "RK45")
    assert y0.size > 21 or stiff_rate(y0.size) == STIFF_RATE  # small teams: the measured switch
