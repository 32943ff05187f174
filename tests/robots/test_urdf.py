"""TIAGo from the PyPI package example-robot-data: loading, locked joints, and link ellipsoids that
enclose every collision geometry (checked by evaluating points, at several configurations)."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
from robot_oracles import inside, skew, sphere_directions, surface_points, tiago_urdf

from ltlabs.errors import SpecError
from ltlabs.robots import build_robot
from ltlabs.robots.urdf import ellipsoids_separated
from ltlabs.spec.model import RobotSpec


@pytest.fixture(scope="module")
def tiago():
    return build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_joints=()), 3)


def _geometry_points(obj, rng):
    """Points of a collision object in its own frame: all mesh vertices, or points on the surface
    of a primitive (box corners and faces, cylinder rims and caps, sphere surface)."""
    g = obj.geometry
    if isinstance(g, coal.Box):
        h = np.asarray(g.halfSide)
        P = rng.uniform(-1, 1, (500, 3))
        ax = rng.integers(0, 3, 500)
        P[np.arange(500), ax] = np.sign(P[np.arange(500), ax])
        corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
        return np.vstack([P, corners]) * h
    if isinstance(g, coal.Cylinder):
        t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        rim = np.stack([g.radius * np.cos(t), g.radius * np.sin(t)], axis=1)
        return np.vstack(
            [np.column_stack([rim, np.full(len(t), z)]) for z in (-g.halfLength, g.halfLength)]
        )
    if isinstance(g, coal.Sphere):
        return g.radius * sphere_directions(2000, 3)
    V = np.asarray(g.vertices(), dtype=float)
    assert len(V) > 0
    return V


def test_tiago_loads_on_the_planar_base(tiago):
    assert tiago.nq == tiago.model.nv
    assert tiago.n_base == 2
    assert tiago.model.names[1] == "base_x" and tiago.model.names[2] == "base_y"
    assert {"wheel_left_joint", "wheel_right_joint", "torso_lift_joint"} <= set(tiago.locked_joints)
    assert tiago.link_names[0] == "base_footprint"
    assert {"arm_1_link", "arm_7_link", "head_2_link"} <= set(tiago.link_names)
    assert tiago.task_rows == (0, 1, 2, 3, 4, 5)  # 7-joint arm on a mobile base: full rank
    assert tiago.nq == 2 + 7 + 2 + len([n for n in tiago.model.names if n.startswith("hand_")])
    # Every base-to-link path is a chain of joints, so adjacency is a tree over the links.
    assert len(tiago.adjacent_pairs) == len(tiago.link_names) - 1


def test_every_collision_geometry_is_inside_its_link_ellipsoid(tiago):
    model, geom = tiago.model, tiago.collision_model
    gdata = geom.createData()
    data = model.createData()
    # Link of each joint, independently of how the loader grouped geometry.
    link_of_joint = {model.frames[f].parentJoint: l for l, f in enumerate(tiago.link_frames)}
    rng = np.random.default_rng(0)
    local = [_geometry_points(o, rng) for o in geom.geometryObjects]
    assert geom.ngeoms >= 60
    for q in [np.zeros(tiago.nq), *rng.uniform(-2, 2, (3, tiago.nq))]:
        pin.updateGeometryPlacements(model, data, geom, gdata, q)
        k = tiago.kinematics(q)
        for i, obj in enumerate(geom.geometryObjects):
            assert obj.parentJoint in link_of_joint, obj.name
            l = link_of_joint[obj.parentJoint]
            M = gdata.oMg[i]
            P = local[i] @ M.rotation.T + M.translation
            val = inside(P, k.centers[l], k.rotations[l], tiago.link_semi_axes[l])
            assert val.max() <= 1.0 + 1e-9, (obj.name, tiago.link_names[l], val.max())


def test_tiago_d_B_bar_bounds_sampled_reach(tiago):
    dirs = sphere_directions(200, 3)
    rng = np.random.default_rng(1)
    best = 0.0
    for q in rng.uniform(-np.pi, np.pi, (60, tiago.nq)):
        k = tiago.kinematics(q)
        for c, R, s in zip(k.centers, k.rotations, tiago.link_semi_axes, strict=True):
            P = surface_points(c, R, s, dirs)
            best = max(best, float(np.linalg.norm(P - k.base, axis=1).max()))
    assert best <= tiago.d_B_bar
    assert not tiago.d_B_bar_exact


def test_tiago_jacobians_and_manipulability_gradient(tiago):
    rng = np.random.default_rng(2)
    q = rng.uniform(-1, 1, tiago.nq)
    k = tiago.kinematics(q)
    h = 1e-6
    det, grad = tiago.manipulability(q)
    assert det > 0
    for j in rng.choice(tiago.nq, 6, replace=False):
        e = np.zeros(tiago.nq)
        e[j] = h
        kp, km = tiago.kinematics(q + e), tiago.kinematics(q - e)
        np.testing.assert_allclose((kp.centers - km.centers) / (2 * h), k.J_lin[:, :, j], atol=1e-7)
        # Rotation rate of every link frame: (R(q + h e_j) − R(q − h e_j)) / 2h · Rᵀ = [ω]×.
        dR = np.einsum("lab,lcb->lac", (kp.rotations - km.rotations) / (2 * h), k.rotations)
        om = k.J_ang[:, :, j]
        np.testing.assert_allclose(dR, np.stack([skew(w) for w in om]), atol=1e-7)
        fd = (tiago.manipulability(q + e)[0] - tiago.manipulability(q - e)[0]) / (2 * h)
        assert grad[j] == pytest.approx(fd, abs=1e-7 * max(1.0, det))


def test_touching_pairs_overlap_and_self_collision_pairs_do_not_at_rest(tiago):
    model = tiago.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(tiago.nq))
    pairs = set(tiago.self_collision_pairs)
    assert pairs.isdisjoint(tiago.adjacent_pairs) and pairs.isdisjoint(tiago.touching_pairs)
    k = tiago.kinematics(np.zeros(tiago.nq))
    ell = [(k.centers[l], k.rotations[l], tiago.link_semi_axes[l]) for l in range(len(k.centers))]
    # coal's signed distance is the oracle for the pencil test used by the loader.
    for a, b in [*tiago.touching_pairs[:10], *tiago.self_collision_pairs[:40]]:
        ea, eb = ell[a], ell[b]
        res = coal.DistanceResult()
        coal.distance(
            coal.Ellipsoid(*ea[2]),
            coal.Transform3s(ea[1], ea[0]),
            coal.Ellipsoid(*eb[2]),
            coal.Transform3s(eb[1], eb[0]),
            coal.DistanceRequest(),
            res,
        )
        if abs(res.min_distance) > 1e-6:
            assert ellipsoids_separated(ea, eb) == (res.min_distance > 0)
            assert ((a, b) in pairs) == (res.min_distance > 0)


def test_urdf_errors(tmp_path):
    with pytest.raises(SpecError, match="no such file"):
        build_robot(RobotSpec(model="urdf", urdf=str(tmp_path / "none.urdf")), 3)
    with pytest.raises(SpecError, match="dim: 3"):
        build_robot(RobotSpec(model="urdf", urdf=tiago_urdf()), 2)
    with pytest.raises(SpecError, match="no such joints"):
        build_robot(
            RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf")),
            3,
            lock_joints=["elbow"],
        )


def test_lock_joints_and_length_fallback():
    robot = build_robot(
        RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf"), ellipsoids_from="length"),
        3,
        lock_joints=["head_1_joint", "head_2_joint"],
        end_effector="arm_tool_link",
    )
    assert robot.nq == 2 + 7
    assert robot.model.frames[robot.ee_frame].name == "arm_tool_link"
    assert "head_1_link" not in robot.link_names


def test_urdf_build_is_cached_with_fresh_data(tiago):
    again = build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_joints=()), 3)
    assert again.model is tiago.model and again.data is not tiago.data
    np.testing.assert_array_equal(again.link_semi_axes, tiago.link_semi_axes)


def test_ellipsoids_enclose_the_geometry_of_an_independent_load(tiago):
    """Pinocchio loads the URDF again, untouched (wheels and torso at neutral): every collision
    object is there, and its points, placed by this independent model at q = 0 and lifted to
    the base height, lie in the ellipsoid of the link it belongs to."""
    path = tiago_urdf()
    model = pin.buildModelFromUrdf(path)
    pkg = [str(p) for p in Path(path).resolve().parents]
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION, package_dirs=pkg)
    data, gdata = model.createData(), geom.createData()
    pin.updateGeometryPlacements(model, data, geom, gdata, pin.neutral(model))
    assert sorted(o.name for o in geom.geometryObjects) == sorted(
        o.name for o in tiago.collision_model.geometryObjects
    )
    k = tiago.kinematics(np.zeros(tiago.nq))
    link_of_joint = {tiago.model.frames[f].parentJoint: l for l, f in enumerate(tiago.link_frames)}
    ours = {o.name: link_of_joint[o.parentJoint] for o in tiago.collision_model.geometryObjects}
    lift = np.array([0.0, 0.0, tiago.base_height])
    rng = np.random.default_rng(3)
    for i, obj in enumerate(geom.geometryObjects):
        M = gdata.oMg[i]
        P = _geometry_points(obj, rng) @ M.rotation.T + M.translation + lift
        l = ours[obj.name]
        val = inside(P, k.centers[l], k.rotations[l], tiago.link_semi_axes[l])
        assert val.max() <= 1.0 + 1e-9, (obj.name, val.max())
