"""The compiled team kinematics (ltlabs.robots.compiled) equals Pinocchio's: link centres,
rotations and LOCAL_WORLD_ALIGNED frame Jacobians (``Robot.kinematics``: computeJointJacobians
and getFrameJacobian) at seeded random configurations of every robot kind, also in one team."""

import numpy as np
import pinocchio as pin
import pytest
from robot_oracles import tiago_urdf

from ltlabs.errors import SpecError
from ltlabs.robots import build_robot
from ltlabs.robots.compiled import TeamKinematics, kinematic_tables
from ltlabs.spec.model import LinkSpec, RobotSpec

CASES = {
    "paper": (RobotSpec(model="paper"), 2),
    "planar2": (RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.06),) * 2), 2),
    "planar3": (RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.06),) * 3), 2),
    "spatial": (RobotSpec(model="spatial_arm", base_height=0.3), 3),
    "tiago_no_hand": (RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf")), 3),
}


def _check(robot, kin, row, q):
    d = robot.dim
    k = robot.kinematics(q)
    L = len(robot.link_names)
    sl = slice(row, row + L)
    assert np.allclose(kin.centers[sl, :d], k.centers, atol=1e-12, rtol=0)
    assert np.allclose(kin.rotations[sl, :d, :d], k.rotations, atol=1e-12, rtol=0)
    n = robot.nq
    assert np.allclose(kin.J_lin[sl, :d, :n], k.J_lin, atol=1e-12, rtol=0)
    ang = slice(2, 3) if d == 2 else slice(0, 3)
    assert np.allclose(kin.J_ang[sl, ang, :n], k.J_ang, atol=1e-12, rtol=0)
    assert not np.any(kin.J_lin[sl, :, n:]) and not np.any(kin.J_ang[sl, :, n:])


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_kinematics_equal_pinocchio(case):
    spec, dim = CASES[case]
    robot = build_robot(spec, dim)
    kin = TeamKinematics([robot], [0, robot.nq])
    rng = np.random.default_rng(3)
    for _ in range(6):
        q = rng.uniform(-3.0, 3.0, robot.nq)
        _check(robot, kin(q), 0, q)


def test_compiled_kinematics_of_a_mixed_team():
    """Agents of different kinds and sizes in one call: each agent's rows equal its own model."""
    robots = [build_robot(*CASES[c]) for c in ("spatial", "tiago_no_hand", "spatial")]
    n = [r.nq for r in robots]
    q_off = np.concatenate([[0], np.cumsum(n)])
    kin = TeamKinematics(robots, q_off)
    rng = np.random.default_rng(5)
    q = rng.uniform(-2.0, 2.0, q_off[-1])
    kin(q)
    row = 0
    for i, r in enumerate(robots):
        _check(r, kin, row, q[q_off[i] : q_off[i + 1]])
        row += len(r.link_names)


def test_joint_kinds_used_by_the_shipped_robots():
    """What the compiled kinematics must support (and does): the built-in kinds and TIAGo."""
    kinds = set()
    for spec, dim in CASES.values():
        m = build_robot(spec, dim).model
        kinds |= {m.joints[j].shortname() for j in range(1, m.njoints)}
    assert kinds <= {
        "JointModelPX",
        "JointModelPY",
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
    }


def test_unsupported_joint_is_refused():
    robot = build_robot(*CASES["paper"])
    model = pin.Model(robot.model)
    model.addJoint(model.njoints - 1, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")

    class Fake:
        kind = "test"
        link_frames = robot.link_frames
        nq = model.nq

    Fake.model = model
    with pytest.raises(SpecError, match=r"ball.*JointModelSpherical"):
        kinematic_tables([Fake()])
