"""Inverse kinematics (ltlabs.robots.ik) checked with Pinocchio's forward kinematics directly."""

import numpy as np
import pinocchio as pin
import pytest

from ltlabs.robots import build_robot
from ltlabs.robots.ik import solve_ik
from ltlabs.spec.model import RobotSpec


def fk(robot, q, frame):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[frame].translation[: robot.dim]


@pytest.mark.parametrize(
    ("model", "dim", "target"),
    [("planar_arm", 2, [1.2, -0.4]), ("spatial_arm", 3, [0.3, 0.5, 0.6])],
)
def test_reaches_with_the_base_in_its_disc(model, dim, target):
    robot = build_robot(RobotSpec(model=model), dim)
    centre, radius = np.array([0.3, 0.2]), 0.25
    q0 = robot.q_from(list(centre) + ([0.0] if dim == 3 else []))
    res = solve_ik(robot, target, frame=robot.ee_frame, disc=(centre, radius), q0=q0, tol=1e-5)
    assert res.ok
    assert np.linalg.norm(fk(robot, res.q, robot.ee_frame) - target) <= 1e-5
    assert np.linalg.norm(res.q[:2] - centre) <= radius + 1e-12


def test_unreachable_target_reports_the_distance_it_got_to():
    robot = build_robot(RobotSpec(model="planar_arm"), 2)  # three 0.5 m links: reach 1.5 m
    res = solve_ik(
        robot, [3.0, 0.0], frame=robot.ee_frame, disc=(np.zeros(2), 0.5), q0=robot.q_from([0, 0])
    )
    assert not res.ok
    # the nearest point: the base on the disc's rim toward the target, the arm stretched
    assert res.error == pytest.approx(3.0 - 0.5 - 1.5, abs=1e-3)


def test_joint_limits_are_kept_and_accept_is_honoured():
    from ltlabs.robots.team import build_team
    from ltlabs.spec import load_mission

    m = load_mission("specs/tiago_pick_place.yaml")
    robot = build_team(m).robots[0]
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    target = np.array([-5.4, -4.7, 0.8])
    rejected = []

    def accept(q):
        if not rejected:  # refuse the first solution: another seed must give a second one
            rejected.append(q.copy())
            return "refused"
        return ""

    q0 = robot.q_from([-5.0, -3.0, 0.0], [0.0] * 9)
    res = solve_ik(
        robot,
        target,
        frame=robot.ee_frame,
        disc=(np.array([-5.0, -3.5]), 1.1),
        q0=q0,
        tol=1e-4,
        accept=accept,
    )
    assert res.ok and res.seeds >= 2 and rejected
    assert np.linalg.norm(fk(robot, res.q, robot.ee_frame) - target) <= 1e-4
    arm = slice(robot.n_base, robot.nq)
    assert np.all(res.q[arm] >= lo[arm] - 1e-12) and np.all(res.q[arm] <= hi[arm] + 1e-12)
