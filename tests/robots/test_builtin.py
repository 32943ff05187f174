"""Built-in agents: kinematics, Jacobians, dynamics and d̄_B against independent oracles
(hand-computed closed forms, finite differences, sampling)."""

from __future__ import annotations

import numpy as np
import pytest
from robot_oracles import skew, sphere_directions, surface_points
from scipy.optimize import minimize

from ltlabs.errors import SpecError
from ltlabs.robots import build_robot
from ltlabs.spec.model import LinkSpec, RobotSpec

CASES = [("paper", 2), ("paper", 3), ("planar_arm", 2), ("planar_arm", 3), ("spatial_arm", 3)]


def _robot(kind, dim, **kw):
    return build_robot(RobotSpec(model=kind, **kw), dim)


def _rng_q(robot, seed):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, robot.nq)


def test_paper_agent_by_hand():
    robot = _robot("paper", 2)
    assert robot.nq == 3 and robot.n_base == 2
    assert robot.link_names == ("base", "link1")
    assert robot.d_B_bar == 1.0
    assert robot.adjacent_pairs == ((0, 1),)
    np.testing.assert_allclose(robot.link_semi_axes, [[0.3, 0.3], [0.5, 0.1]])
    x, y, th = 0.7, -1.2, 0.9
    k = robot.kinematics(robot.q_from((x, y), (th,)))
    c, s = np.cos(th), np.sin(th)
    np.testing.assert_allclose(k.centers, [[x, y], [x + 0.5 * c, y + 0.5 * s]], atol=1e-12)
    np.testing.assert_allclose(k.rotations[0], np.eye(2), atol=1e-12)
    np.testing.assert_allclose(k.rotations[1], [[c, -s], [s, c]], atol=1e-12)
    np.testing.assert_allclose(k.J_lin[1], [[1, 0, -0.5 * s], [0, 1, 0.5 * c]], atol=1e-12)
    np.testing.assert_allclose(k.J_ang[1], [[0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(k.base, [x, y])
    np.testing.assert_allclose(k.J_base, [[1, 0, 0], [0, 1, 0]])
    # Lagrangian of a point-mass-free rigid rod/ellipsoid on a sliding base (m_B = 10, m = 1,
    # link: solid ellipsoid of semi-axes (0.5, 0.1, 0.1) centred 0.5 m from the joint).
    q = np.array([x, y, th])
    m, a, Izz = 1.0, 0.5, 1.0 / 5.0 * (0.5**2 + 0.1**2)
    M = np.array(
        [[11.0, 0.0, -m * a * s], [0.0, 11.0, m * a * c], [-m * a * s, m * a * c, Izz + m * a * a]]
    )
    np.testing.assert_allclose(robot.mass_matrix(q), M, atol=1e-12)
    np.testing.assert_allclose(robot.gravity(q), 0.0, atol=1e-12)
    # Centrifugal force on the base from the spinning link: N(q, v) v = (-m a c w², -m a s w², 0).
    v = np.array([0.0, 0.0, 2.0])
    np.testing.assert_allclose(
        robot.coriolis_matrix(q, v) @ v, [-m * a * c * 4.0, -m * a * s * 4.0, 0.0], atol=1e-12
    )
    # The paper's agent is never singular: J at the tip is square with det 1.
    det, grad = robot.manipulability(q)
    assert det == pytest.approx(1.0)
    np.testing.assert_allclose(grad, 0.0, atol=1e-10)


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_link_pose_gradients_match_finite_differences(kind, dim):
    robot = _robot(kind, dim)
    h = 1e-6
    for seed in range(3):
        q = _rng_q(robot, seed)
        k = robot.kinematics(q)
        L = len(robot.link_names)
        assert k.centers.shape == (L, dim) and k.rotations.shape == (L, dim, dim)
        w = 1 if dim == 2 else 3
        assert k.J_lin.shape == (L, dim, robot.nq) and k.J_ang.shape == (L, w, robot.nq)
        for j in range(robot.nq):
            e = np.zeros(robot.nq)
            e[j] = h
            kp, km = robot.kinematics(q + e), robot.kinematics(q - e)
            np.testing.assert_allclose(
                (kp.centers - km.centers) / (2 * h), k.J_lin[:, :, j], atol=1e-7
            )
            np.testing.assert_allclose((kp.base - km.base) / (2 * h), k.J_base[:, j], atol=1e-7)
            for l in range(L):
                # R(q + h e_j) ≈ exp([h ω]×) R(q): the rotation rate is skew and equals [ω]×.
                dR = (kp.rotations[l] - km.rotations[l]) / (2 * h) @ k.rotations[l].T
                om = k.J_ang[l, :, j]
                expect = np.array([[0, -om[0]], [om[0], 0]]) if dim == 2 else skew(om)
                np.testing.assert_allclose(dR, expect, atol=1e-7)


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_manipulability_gradient_matches_finite_differences(kind, dim):
    robot = _robot(kind, dim)
    h = 1e-6
    for seed in range(4):
        q = _rng_q(robot, seed)
        det, grad = robot.manipulability(q)
        fd = [
            (robot.manipulability(q + h * e)[0] - robot.manipulability(q - h * e)[0]) / (2 * h)
            for e in np.eye(robot.nq)
        ]
        np.testing.assert_allclose(grad, fd, atol=1e-7 * max(1.0, abs(det)))


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_the_det_alone_equals_the_det_with_its_gradient(kind, dim):
    """``manipulability_det`` (numpy's LU, what the start check uses) is the value of
    ``manipulability`` (closed form or LAPACK Cholesky), at random and near-singular q."""
    robot = _robot(kind, dim)
    for seed in range(4):
        q = _rng_q(robot, seed)
        for scale in (1.0, 1e-4):  # scale: joints near the zero (stretched, singular) pose
            qs = q.copy()
            qs[robot.n_base :] *= scale
            det = robot.manipulability(qs)[0]
            assert robot.manipulability_det(qs) == pytest.approx(det, rel=1e-9, abs=1e-12)


def test_planar_arm_manipulability_by_hand():
    lengths = (0.5, 0.4, 0.3)
    links = tuple(LinkSpec(length=l, mass=1.0, width=0.05) for l in lengths)
    robot = _robot("planar_arm", 2, links=links)
    q = np.array([0.3, -0.2, 0.4, -1.1, 0.7])
    phi = np.cumsum(q[2:])
    J = np.zeros((3, 5))
    J[0, 0] = J[1, 1] = 1.0
    for i in range(3):
        J[0, 2 + i] = -sum(lengths[j] * np.sin(phi[j]) for j in range(i, 3))
        J[1, 2 + i] = sum(lengths[j] * np.cos(phi[j]) for j in range(i, 3))
        J[2, 2 + i] = 1.0
    assert robot.manipulability(q)[0] == pytest.approx(np.linalg.det(J @ J.T), rel=1e-12)
    assert robot.d_B_bar == pytest.approx(sum(lengths))


def test_spatial_arm_manipulability_and_gravity_by_finite_differences():
    robot = _robot("spatial_arm", 3)
    assert robot.task_rows == (0, 1, 2, 5)
    model, data = robot.model, robot.data
    import pinocchio as pin

    def ee_pose(q):
        pin.framesForwardKinematics(model, data, q)
        T = data.oMf[robot.ee_frame]
        return T.translation.copy(), T.rotation.copy()

    q = np.array([0.4, -0.3, 0.8, -0.5, 1.1])
    _, R0 = ee_pose(q)
    h = 1e-6
    J = np.zeros((4, 5))
    for j, e in enumerate(np.eye(5) * h):
        (pp, Rp), (pm, Rm) = ee_pose(q + e), ee_pose(q - e)
        J[:3, j] = (pp - pm) / (2 * h)
        W = (Rp - Rm) / (2 * h) @ R0.T
        J[3, j] = W[1, 0]  # ω_z
    assert robot.manipulability(q)[0] == pytest.approx(np.linalg.det(J @ J.T), rel=1e-6)
    # g(q) = ∇U with U = Σ m g z over the link centres of mass (the ellipsoid centres).
    masses = np.array([2.0, 1.0, 0.5])

    def U(q):
        return 9.81 * masses @ robot.kinematics(q).centers[1:, 2]

    fd = [(U(q + e) - U(q - e)) / (2 * h) for e in np.eye(5) * h]
    np.testing.assert_allclose(robot.gravity(q), fd, atol=1e-6)


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_dynamics_properties(kind, dim):
    robot = _robot(kind, dim)
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, robot.nq)
        v = rng.normal(size=robot.nq)
        M = robot.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0
        dM = (robot.mass_matrix(q + h * v) - robot.mass_matrix(q - h * v)) / (2 * h)
        S = dM - 2 * robot.coriolis_matrix(q, v)
        np.testing.assert_allclose(S, -S.T, atol=1e-6)
        tau = rng.normal(size=robot.nq)
        a = robot.forward_dynamics(q, v, tau)
        np.testing.assert_allclose(
            M @ a + robot.coriolis_matrix(q, v) @ v + robot.gravity(q), tau, atol=1e-9
        )


def _sampled_reach(robot, q, dirs):
    k = robot.kinematics(q)
    best = 0.0
    for c, R, s in zip(k.centers, k.rotations, robot.link_semi_axes, strict=True):
        P = surface_points(c, R, s, dirs)
        best = max(best, float(np.max(np.linalg.norm(P - k.base, axis=1))))
    return best


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_d_B_bar_is_the_supremum(kind, dim):
    robot = (
        _robot(kind, dim, links=(LinkSpec(1.0, 1.0, 0.1, 0.05),))
        if kind == "paper"
        else _robot(kind, dim)
    )
    dirs = sphere_directions(400, dim)
    rng = np.random.default_rng(0)
    samples = [
        (_sampled_reach(robot, q, dirs), q) for q in rng.uniform(-np.pi, np.pi, (300, robot.nq))
    ]
    best, q_best = max(samples, key=lambda t: t[0])
    assert best <= robot.d_B_bar + 1e-12
    # Local search from the best sample approaches the supremum from below.
    res = minimize(
        lambda q: -_sampled_reach(robot, q, dirs),
        q_best,
        method="Nelder-Mead",
        options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000},
    )
    assert -res.fun <= robot.d_B_bar + 1e-12
    assert -res.fun >= robot.d_B_bar * (1 - 2e-3)
    assert robot.d_B_bar_exact


def test_spec_errors():
    with pytest.raises(SpecError, match=r"workspace\.dim 3, got 2"):
        _robot("spatial_arm", 2)
    with pytest.raises(SpecError, match="unknown model"):
        _robot("hexapod", 2)
    with pytest.raises(SpecError, match="one link"):
        _robot("paper", 2, links=(LinkSpec(1, 1, 0.1), LinkSpec(1, 1, 0.1)))
    robot = _robot("planar_arm", 2)
    with pytest.raises(SpecError, match="start_joints"):
        robot.q_from((0, 0), (1.0,))
    np.testing.assert_allclose(robot.q_from((1, 2)), [1, 2, 0, 0, 0])
    robot3 = _robot("spatial_arm", 3, base_height=0.25)
    np.testing.assert_allclose(robot3.q_from((1, 2, 0.25)), [1, 2, 0, 0, 0])
    np.testing.assert_allclose(robot3.base_position(robot3.q_from((1, 2))), [1, 2, 0.25])
    with pytest.raises(SpecError, match="fixed height"):
        robot3.q_from((1, 2, 0.0))


def test_self_collision_pairs_exclude_adjacent_links():
    robot = _robot("planar_arm", 2)
    assert robot.adjacent_pairs == ((0, 1), (1, 2), (2, 3))
    assert robot.self_collision_pairs == ((0, 2), (0, 3), (1, 3))


def test_manipulability_at_a_singular_configuration():
    # Arm pointing straight up: the pitch joints cannot move the tip along z, det(J Jᵀ) = 0.
    robot = _robot("spatial_arm", 3)
    q = np.array([0.2, -0.1, 0.3, -np.pi / 2, 0.0])
    det, grad = robot.manipulability(q)
    assert abs(det) < 1e-12
    h = 1e-5
    fd = [
        (robot.manipulability(q + h * e)[0] - robot.manipulability(q - h * e)[0]) / (2 * h)
        for e in np.eye(robot.nq)
    ]
    np.testing.assert_allclose(grad, fd, atol=1e-8)
    # Near the singularity det grows quadratically: along the pitch it is ≈ c h².
    d1 = robot.manipulability(q + 1e-3 * np.eye(5)[3])[0]
    d2 = robot.manipulability(q + 2e-3 * np.eye(5)[3])[0]
    assert d2 / d1 == pytest.approx(4.0, rel=1e-2)


@pytest.mark.parametrize(("kind", "dim"), CASES)
def test_barrier_gradient_in_q_through_frame_jacobians(kind, dim):
    """∇_q of Σ_links barrier(link, obstacle) = Σ J_linᵀ d_c + J_angᵀ d_w (the controller's
    chain rule), against central differences of the barrier of the moved links in q."""
    from ltlabs.geometry import pair_barrier

    robot = _robot(kind, dim)
    rng = np.random.default_rng(11)
    q = _rng_q(robot, 5)
    R_obs = np.linalg.qr(rng.normal(size=(dim, dim)))[0]
    R_obs[:, 0] *= np.sign(np.linalg.det(R_obs))
    c_obs = robot.base_position(q) + np.r_[2.6, 0.4, 0.3][:dim]
    s_obs = np.r_[0.5, 0.3, 0.4][:dim]
    kin_kind = "pencil" if dim == 3 else "auto"

    def value(q_):
        k = robot.kinematics(q_)
        B = pair_barrier(
            k.centers, k.rotations, robot.link_semi_axes, c_obs, R_obs, s_obs, kind=kin_kind
        )
        return B, k

    B, k = value(q)
    assert np.all(B.value > 0)
    grad = np.einsum("ldn,ld->n", k.J_lin, B.d_ca) + np.einsum("lwn,lw->n", k.J_ang, B.d_wa)
    h = 1e-6
    fd = [
        (value(q + h * e)[0].value.sum() - value(q - h * e)[0].value.sum()) / (2 * h)
        for e in np.eye(robot.nq)
    ]
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-7 * np.abs(grad).max())


def test_every_robot_kind_has_an_arm_builder():
    from ltlabs.robots.builtin import ARMS
    from ltlabs.spec.model import BUILTIN_MODELS, ROBOT_KINDS

    assert set(ARMS) == set(ROBOT_KINDS) == set(BUILTIN_MODELS)


def test_a_new_robot_kind_is_one_row_and_one_builder(monkeypatch):
    """The registry's claim (docs/architecture.md, "to add X"): a kind registered in
    ``ROBOT_KINDS`` with its builder in ``ARMS`` is read from a spec, with its link-count rule,
    and built, with no other file knowing it."""
    from ltlabs.robots import builtin
    from ltlabs.spec import parse_mission
    from ltlabs.spec.model import ROBOT_KINDS, RobotKind

    def two_link_arm(model, parent, links, infos, sa):  # the planar arm, at most two links
        return builtin.planar_arm(model, parent, links, infos, sa)

    kind = RobotKind(
        "two_link",
        "a planar arm of one or two links",
        ROBOT_KINDS["paper"].default_links * 2,
        max_links=2,
    )
    monkeypatch.setitem(ROBOT_KINDS, "two_link", kind)
    monkeypatch.setitem(builtin.ARMS, "two_link", two_link_arm)

    def spec(robot):
        return {
            "workspace": {"radius": 10},
            "regions": {"home": {"center": [0, 0], "radius": 4}},
            "agents": {"a1": {"robot": robot, "start": {"base": [0, 0]}, "sensing_radius": 4}},
        }

    mission = parse_mission(spec("two_link"), source="new_kind.yaml")
    robot = build_robot(mission.agent("a1").robot, 2)
    assert robot.kind == "two_link" and robot.link_names == ("base", "link1", "link2")
    assert robot.d_B_bar == pytest.approx(2.0)  # two links of 1 m from the base centre
    three = {"model": "two_link", "links": [{"length": 0.5}] * 3}
    with pytest.raises(SpecError, match="at most 2 links, got 3"):
        parse_mission(spec(three), source="new_kind.yaml")
    with pytest.raises(SpecError, match="expected one of"):
        parse_mission(spec("three_link"), source="new_kind.yaml")
