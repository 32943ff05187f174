"""Connectivity feasibility of a round: paper numbers and a sampling oracle."""

import numpy as np
import pytest

from ltlabs.abstraction import feasibility_matrix, round_feasible
from ltlabs.spec.model import (
    AgentSpec,
    ControllerOptions,
    Mission,
    PlannerOptions,
    Region,
    RobotSpec,
    Workspace,
)


def _paper(mode="exists"):
    regions = (
        Region("pi1", (-5.0, -5.0), 4.0, frozenset({"pi1"})),
        Region("pi2", (6.0, -4.0), 4.0, frozenset({"pi2"})),
        Region("pi3", (-3.0, 6.0), 4.0, frozenset({"pi3"})),
    )
    ag = [AgentSpec(f"a{i}", RobotSpec(), (0.0, 0.0), (0.0,), 8.0) for i in (1, 2, 3)]
    return Mission(
        "p", Workspace(12.0, 2), regions, tuple(ag), planner=PlannerOptions(connectivity=mode)
    )


D = {"a1": 1.0, "a2": 1.0, "a3": 1.0}


def test_paper_numbers_exists_mode():
    m = _paper()
    # ρ = 4 − 1 − 0.25 = 2.75; reach = 8 − 0.1 = 7.9
    assert round_feasible(m, D, "a1", "a2", "pi2", "pi1")  # 11.05 − 5.5 = 5.55
    assert round_feasible(m, D, "a2", "a3", "pi1", "pi3")  # 11.18 − 5.5 = 5.68
    assert not round_feasible(m, D, "a2", "a3", "pi2", "pi3")  # 13.45 − 5.5 = 7.95 > 7.9
    assert round_feasible(m, D, "a2", "a3", "pi2", "pi2")  # same region


def test_paper_numbers_strict_mode():
    m = _paper("strict")
    f = feasibility_matrix(m, D, "a1", "a2")
    # the paper's own first transition fails Problem 1's condition: 11.05 + 8 > 8
    assert not f[1, 0]
    # same region: 0 + 4 + 4 ≤ 8
    assert f.diagonal().all()
    assert not f[~np.eye(3, dtype=bool)].any()


def _sample_oracle(c1, rho1, c2, rho2, lo, hi):
    """Exists b1 ∈ B(c1, ρ1), b2 ∈ B(c2, ρ2) with lo ≤ ‖b1 − b2‖ ≤ hi? (dense polar sampling)."""
    ang = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    rad = np.linspace(0, 1, 12)
    pts = lambda c, r: (  # noqa: E731
        np.asarray(c)[None]
        + (r * rad[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], -1)).reshape(-1, 2)
    )
    p1, p2 = pts(c1, rho1), pts(c2, rho2)
    d = np.linalg.norm(p1[:, None] - p2[None], axis=-1)
    return bool(((d >= lo) & (d <= hi)).any())


def test_exists_mode_matches_sampling_oracle():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        r = rng.uniform(1.6, 4.0, size=2)
        c = rng.uniform(-8, 8, size=(2, 2))
        if rng.random() < 0.3:  # same region
            c[1], r[1] = c[0], r[0]
        regions = (
            Region("x", tuple(c[0]), float(r[0]), frozenset({"x"})),
            Region("y", tuple(c[1]), float(r[1]), frozenset({"y"}))
            if not (c[1] == c[0]).all()
            else Region("y", (50.0, 50.0), 1.0, frozenset({"y"})),
        )
        same = (c[1] == c[0]).all()
        dc = float(rng.uniform(2.5, 12))
        dbar = {"a": float(rng.uniform(0.3, 1.2)), "b": float(rng.uniform(0.3, 1.2))}
        ags = (
            AgentSpec("a", RobotSpec(), (0.0, 0.0), (0.0,), dc),
            AgentSpec("b", RobotSpec(), (0.0, 0.0), (0.0,), dc),
        )
        m = Mission(
            "s", Workspace(80.0, 2), regions, ags, controller=ControllerOptions(epsilon=0.2)
        )
        got = round_feasible(m, dbar, "a", "b", "x", "x" if same else "y")
        rho_a = r[0] - dbar["a"] - 0.2
        rho_b = (r[0] if same else r[1]) - dbar["b"] - 0.2
        lo, hi = dbar["a"] + dbar["b"], dc - 0.1
        # skip cases within sampling resolution of a threshold
        dist = 0.0 if same else float(np.linalg.norm(c[0] - c[1]))
        near = min(abs(dist - rho_a - rho_b - hi), abs(dist + rho_a + rho_b - lo), abs(hi - lo))
        if near < 0.15 or rho_a < 0 or rho_b < 0:
            continue
        want = _sample_oracle(c[0], rho_a, c[0] if same else c[1], rho_b, lo, hi)
        assert got == want, (c, r, dc, dbar, same)
        checked += 1
    assert checked > 30


def _plane_points(center, rho, h, n=61):
    """Base positions z = h within distance ρ of ``center`` (3D), on a dense grid."""
    g = np.linspace(-rho, rho, n)
    x, y = np.meshgrid(center[0] + g, center[1] + g)
    pts = np.stack([x.ravel(), y.ravel(), np.full(x.size, h)], -1)
    return pts[np.linalg.norm(pts - np.asarray(center), axis=1) <= rho]


def test_3d_goal_discs_are_cut_by_the_base_plane():
    """In 3D the base keeps to z = base_height: a region whose centre is above that plane
    offers a smaller disc (or none). Oracle: a dense grid of base positions in each plane."""
    regions = (
        Region("p", (0.0, 0.0, 1.0), 3.0, frozenset({"p"})),
        Region("q", (10.0, 0.0, 1.0), 3.0, frozenset({"q"})),
        Region("high", (0.0, 10.0, 2.0), 3.0, frozenset({"high"})),
    )
    ag = [AgentSpec(f"a{i}", RobotSpec(), (0.0, 0.0, 0.0), (0.0,), 7.1) for i in (1, 2)]
    m = Mission("m3", Workspace(30.0, 3), regions, tuple(ag))
    d = {"a1": 1.0, "a2": 1.0}
    rho = 3.0 - 1.0 - 0.25
    reach = 7.1 - 0.1
    pp = _plane_points(regions[0].center, rho, 0.0)
    qq = _plane_points(regions[1].center, rho, 0.0)
    closest = np.min(np.linalg.norm(pp[:, None, :2] - qq[None, :, :2], axis=-1))
    # by hand: cut radius √(1.75² − 1) = 1.436, closest bases 10 − 2.872 = 7.128 > 7.0 (the
    # uncut discs would give 10 − 3.5 = 6.5 and call it feasible)
    assert closest == pytest.approx(10 - 2 * np.sqrt(rho**2 - 1), abs=0.1)
    assert closest > reach
    assert not round_feasible(m, d, "a1", "a2", "p", "q")
    assert round_feasible(m, d, "a1", "a2", "p", "p")
    # the base plane misses B(p_high, 1.75) (dz = 2): no goal there at all
    assert _plane_points(regions[2].center, rho, 0.0).size == 0
    assert not feasibility_matrix(m, d, "a1", "a2")[2].any()
