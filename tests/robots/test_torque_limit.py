"""``robot.torque_limit``: parsed from the spec (one number or one per coordinate of q), refused
with its place in the file, and carried by the built Robot as one bound per coordinate."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ltlabs.errors import SpecError
from ltlabs.robots import build_robot
from ltlabs.spec import parse_mission
from ltlabs.spec.model import RobotSpec

SPEC = {
    "name": "t",
    "workspace": {"radius": 12.0, "dim": 2},
    "regions": {"a": {"center": [-5, 0], "radius": 3}, "b": {"center": [5, 0], "radius": 3}},
    "agents": {
        "r1": {"robot": {"model": "planar_arm"}, "start": {"base": [-5, 0]}, "sensing_radius": 12},
    },
}


def _with_limit(value):
    spec = copy.deepcopy(SPEC)
    spec["agents"]["r1"]["robot"]["torque_limit"] = value
    return spec


def test_one_number_bounds_every_coordinate():
    m = parse_mission(_with_limit(40), source="x.yaml")
    spec = m.agent("r1").robot
    assert spec.torque_limit == 40.0
    robot = build_robot(spec, 2)
    np.testing.assert_array_equal(robot.torque_limit, np.full(5, 40.0))  # x, y, 3 joints


def test_one_bound_per_coordinate():
    m = parse_mission(_with_limit([100, 100, 30, 20, 10]), source="x.yaml")
    robot = build_robot(m.agent("r1").robot, 2)
    np.testing.assert_array_equal(robot.torque_limit, [100, 100, 30, 20, 10])


def test_no_limit_by_default():
    m = parse_mission(SPEC, source="x.yaml")
    assert m.agent("r1").robot.torque_limit is None
    assert build_robot(m.agent("r1").robot, 2).torque_limit is None


@pytest.mark.parametrize(
    ("value", "where", "says"),
    [
        (0, "agents.r1.robot.torque_limit", "expected a positive number, got 0"),
        ("strong", "agents.r1.robot.torque_limit", "expected a positive number or a list"),
        ([10, 10, 5], "agents.r1.robot.torque_limit", "expected 5 numbers (base x, base y"),
        ([10, 10, 5, -1, 2], "agents.r1.robot.torque_limit[3]", "expected a positive number"),
    ],
)
def test_bad_limits_are_placed(value, where, says):
    with pytest.raises(SpecError) as err:
        parse_mission(_with_limit(value), source="x.yaml")
    assert f"x.yaml: {where}: " in str(err.value)
    assert says in str(err.value)


def test_urdf_list_length_checked_at_build():
    from robot_oracles import tiago_urdf

    spec = RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf"), torque_limit=(1.0,) * 4)
    with pytest.raises(SpecError, match=r"robot.torque_limit.*expected one number or 11"):
        build_robot(spec, 3)
