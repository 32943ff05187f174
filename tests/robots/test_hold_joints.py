"""robot.hold_joints: TIAGo's hand held rigid at its start angles (the default for hands), checked
against Pinocchio's own full model of the URDF (every joint free) at the same configuration."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml
from robot_oracles import inside, tiago_urdf

from ltlabs.errors import SpecError
from ltlabs.robots import build_robot
from ltlabs.robots.team import held_joint_notes
from ltlabs.spec import load_mission
from ltlabs.spec.model import RobotSpec

N_HAND = 36  # tiago.urdf's hand_* joints (Hey5: 3 motors; the rest coupled or virtual)


def _full_urdf_model():
    """tiago.urdf loaded by Pinocchio alone (no ltlabs): its joint names and the index of each
    ltlabs start joint (the URDF's joints but the wheels and the torso lift) in its q."""
    path = tiago_urdf()
    model = pin.buildModelFromUrdf(path)
    pkg = [str(p) for p in __import__("pathlib").Path(path).resolve().parents]
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION, package_dirs=pkg)
    return model, geom


def _start_names(model):
    skip = {"wheel_left_joint", "wheel_right_joint", "torso_lift_joint"}
    return [model.names[j] for j in range(1, model.njoints) if model.names[j] not in skip]


@pytest.fixture(scope="module")
def held():
    """The default build at a start whose hand is not at 0 (so "held at the start angles" is
    distinguishable from "locked at neutral")."""
    model, _ = _full_urdf_model()
    names = _start_names(model)
    start = tuple(0.2 + 0.01 * k if n.startswith("hand_") else 0.0 for k, n in enumerate(names))
    return build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_at=start), 3), start


def test_the_hand_is_held_by_default_and_the_rest_is_free(held):
    robot, start = held
    model, _ = _full_urdf_model()
    names = _start_names(model)
    assert robot.start_joint_names == tuple(names) and len(names) == 45
    assert sorted(robot.held_joints) == sorted(n for n in names if n.startswith("hand_"))
    assert len(robot.held_joints) == N_HAND and robot.held_by_default
    assert robot.nq == 2 + 7 + 2 and robot.n_start_joints == 45
    assert [robot.model.names[j] for j in range(3, robot.model.njoints)] == [
        n for n in names if not n.startswith("hand_")
    ]
    for k, value in robot.held_start:
        assert names[k].startswith("hand_") and value == pytest.approx(start[k])
    # start.joints lists all 45: the held entries are dropped, and must be the held angles
    q = robot.q_from([1.0, 2.0, 0.0], start)
    assert q.shape == (11,) and np.all(q[2:] == 0.0)
    bad = list(start)
    bad[robot.held_start[0][0]] += 0.1
    with pytest.raises(SpecError, match="is held at"):
        robot.q_from([1.0, 2.0, 0.0], bad)


def test_held_model_is_the_full_model_with_the_hand_fixed(held):
    """At seeded configurations of the free joints (hand at its start angles in the full
    model): every collision object is placed where the full URDF model places it, and lies in
    its link's ellipsoid; the mass matrix is the full one's block of the free coordinates (a
    rigid hand: its inertia carried by the wrist); gravity torques agree."""
    robot, start = held
    model, geom = _full_urdf_model()
    data, gdata = model.createData(), geom.createData()
    names = _start_names(model)
    free = [n for n in names if not n.startswith("hand_")]
    idx_v = [model.joints[model.getJointId(n)].idx_v for n in free]
    col = robot.collision_model
    assert col.ngeoms == geom.ngeoms  # the hand's collision geometry is kept
    cdata = col.createData()
    link_of_joint = {robot.model.frames[f].parentJoint: l for l, f in enumerate(robot.link_frames)}
    rng = np.random.default_rng(4)
    for _ in range(4):
        q = np.zeros(robot.nq)
        q[:2] = rng.uniform(-3, 3, 2)
        q[2:] = rng.uniform(-1.5, 1.5, robot.nq - 2)
        # the full model: base at the origin, wheels and torso at neutral, the hand at its start
        qf = pin.neutral(model)
        for n, x in zip(names, start, strict=True):
            qf[model.joints[model.getJointId(n)].idx_q] = x
        for n, x in zip(free, q[2:], strict=True):
            qf[model.joints[model.getJointId(n)].idx_q] = x
        pin.updateGeometryPlacements(model, data, geom, gdata, qf)
        pin.updateGeometryPlacements(robot.model, robot.data, col, cdata, q)
        k = robot.kinematics(q)
        lift = np.array([q[0], q[1], robot.base_height])
        for i, obj in enumerate(col.geometryObjects):
            j = geom.getGeometryId(obj.name)
            want = gdata.oMg[j]
            got = cdata.oMg[i]
            assert np.allclose(got.translation, want.translation + lift, atol=1e-9), obj.name
            assert np.allclose(got.rotation, want.rotation, atol=1e-9), obj.name
            # its vertices (or its centre) inside the ellipsoid of the link that carries it
            g = obj.geometry
            P = np.asarray(g.vertices(), float) if hasattr(g, "vertices") else np.zeros((1, 3))
            P = P @ got.rotation.T + got.translation
            link = link_of_joint[obj.parentJoint]
            val = inside(P, k.centers[link], k.rotations[link], robot.link_semi_axes[link])
            assert val.max() <= 1.0 + 1e-9, obj.name
        M_full = pin.crba(model, data, qf)
        M_full = np.triu(M_full) + np.triu(M_full, 1).T
        # the base's x, y are not in the fixed-root URDF model: compare the arm/head block
        assert np.allclose(robot.mass_matrix(q)[2:, 2:], M_full[np.ix_(idx_v, idx_v)], atol=1e-9)
        g_full = pin.computeGeneralizedGravity(model, data, qf)
        assert np.allclose(robot.gravity(q)[2:], g_full[idx_v], atol=1e-8)


def test_opt_out_and_no_hand():
    full = build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_joints=()), 3)
    assert full.nq == 47 and full.held_joints == () and full.n_start_joints == 45
    no_hand = build_robot(RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf")), 3)
    assert no_hand.held_joints == () and no_hand.nq == 11
    # named joints, a glob pattern: held, not by default
    head = build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_joints=("head_*",)), 3)
    assert head.held_joints == ("head_1_joint", "head_2_joint") and not head.held_by_default
    assert head.nq == 47 - 2
    with pytest.raises(SpecError, match=r"no joint of .* matches 'wrist_\*'") as err:
        build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_joints=("wrist_*",)), 3)
    assert err.value.location == "robot.hold_joints[0]"


def _spec(tmp_path, robot_extra, joints):
    spec = {
        "name": "hold",
        "workspace": {"radius": 12.0, "dim": 3},
        "regions": {"dock": {"center": [-5, 0, 0], "radius": 3}},
        "agents": {
            "t": {
                "robot": {"urdf": tiago_urdf(), **robot_extra},
                "start": {"base": [-5, 0, 0], "joints": joints},
                "sensing_radius": 10.0,
                "task": "G dock",
            }
        },
    }
    path = tmp_path / "hold.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_spec_field_the_run_note_and_the_start_count(tmp_path, capsys):
    from ltlabs.cli import main

    mission = load_mission(_spec(tmp_path, {}, [0.0] * 45))
    (note,) = held_joint_notes(mission)
    assert note.startswith("t: 36 joints held rigid at their start angles (hand_")
    assert "own servos" in note and "robot.hold_joints: []" in note
    assert mission.agents[0].robot.hold_at == (0.0,) * 45
    assert main(["check", str(_spec(tmp_path, {}, [0.0] * 45))]) == 0
    assert "t: urdf (9 links, 36 joints held rigid, d̄_B = " in capsys.readouterr().out
    opted_out = load_mission(_spec(tmp_path, {"hold_joints": []}, [0.0] * 45))
    assert held_joint_notes(opted_out) == []
    # start.joints counts the held joints too: 9 (the free ones only) is refused by check
    assert main(["check", str(_spec(tmp_path, {}, [0.0] * 9))]) == 1
    out = capsys.readouterr()
    assert "the robot has 45 joints, start.joints gives 9" in out.out + out.err
    with pytest.raises(SpecError, match="expected a list of joint names"):
        load_mission(_spec(tmp_path, {"hold_joints": "hand_*"}, [0.0] * 45))


def test_models_are_shared_when_the_held_angles_agree():
    """The held angles are part of the model, the other start joints are not: two starts that
    differ in the arm share one model, two that differ in the hand do not."""
    model, _ = _full_urdf_model()
    names = _start_names(model)
    arm = tuple(0.3 if n == "arm_1_joint" else 0.0 for n in names)
    hand = tuple(0.3 if n == "hand_index_joint" else 0.0 for n in names)
    zero = (0.0,) * len(names)
    build = [
        build_robot(RobotSpec(model="urdf", urdf=tiago_urdf(), hold_at=s), 3)
        for s in (zero, arm, hand)
    ]
    assert build[0].model is build[1].model
    assert build[2].model is not build[0].model
    assert dict(build[2].held_start)[names.index("hand_index_joint")] == 0.3
