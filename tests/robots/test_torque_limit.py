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


# --- robot.torque_limit: urdf (issue 15) ---------------------------------------------------


def _urdf_efforts(path):
    """{joint name: effort} of every movable joint, read from the URDF's XML (not Pinocchio)."""
    import xml.etree.ElementTree as ET

    out = {}
    for j in ET.parse(path).getroot().findall("joint"):  # not <transmission>'s joints
        if j.get("type") in ("fixed", "floating", "planar"):
            continue
        lim = j.find("limit")
        out[j.get("name")] = None if lim is None else float(lim.get("effort", "0"))
    return out


def test_urdf_limits_are_the_joints_efforts():
    from robot_oracles import tiago_urdf

    path = tiago_urdf("tiago_no_hand.urdf")
    robot = build_robot(RobotSpec(model="urdf", urdf=path, torque_limit="urdf"), 3)
    efforts = _urdf_efforts(path)
    names = list(robot.model.names)[1:]  # base_x, base_y, then the joints kept by the build
    assert names[:2] == ["base_x", "base_y"] and len(names) == robot.nq
    assert np.all(np.isinf(robot.torque_limit[:2]))  # the base is not in the URDF: unlimited
    expected = [efforts[n] for n in names[2:]]
    np.testing.assert_array_equal(robot.torque_limit[2:], expected)
    assert len(set(expected)) > 2  # different joints, different limits (39 … 2.77 N·m)


def test_urdf_limit_from_a_spec(tmp_path):
    import yaml
    from robot_oracles import tiago_urdf

    spec = {
        "name": "t",
        "workspace": {"radius": 12.0, "dim": 3},
        "regions": {
            "a": {"center": [-5, 0, 0], "radius": 3},
            "b": {"center": [5, 0, 0], "radius": 3},
        },
        "agents": {
            "r1": {
                "robot": {"urdf": tiago_urdf("tiago_no_hand.urdf"), "torque_limit": "urdf"},
                "start": {"base": [-5, 0, 0], "joints": [0] * 9},
                "sensing_radius": 12,
            }
        },
    }
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec))
    from ltlabs.spec import load_mission

    m = load_mission(tmp_path / "s.yaml")
    assert m.agent("r1").robot.torque_limit == "urdf"
    assert build_robot(m.agent("r1").robot, 3).torque_limit[2] == 39.0  # arm_1_joint


def test_urdf_limit_refused_for_a_builtin_robot():
    with pytest.raises(SpecError) as err:
        parse_mission(_with_limit("urdf"), source="x.yaml")
    msg = str(err.value)
    assert "x.yaml: agents.r1.robot.torque_limit: " in msg
    assert "not a URDF" in msg and "5 numbers" in msg


_NO_EFFORT_URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="root">
    <inertial><mass value="2"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><origin xyz="0 0 0.25"/><mass value="1"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.25"/><geometry><box size="0.05 0.05 0.5"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><origin xyz="0 0 0.1"/><mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.04 0.04 0.2"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="root"/><child link="arm"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="12.5" velocity="1"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="arm"/><child link="tip"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="1"/>
  </joint>
</robot>
"""


def test_urdf_limit_needs_an_effort_on_every_joint(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(_NO_EFFORT_URDF)
    with pytest.raises(SpecError) as err:
        build_robot(RobotSpec(model="urdf", urdf=str(path), torque_limit="urdf"), 3)
    msg = str(err.value)
    assert "robot.torque_limit" in msg and "wrist (0)" in msg and "shoulder" not in msg
    # with the effort given, the same robot is bounded by it
    path = tmp_path / "two_with_efforts.urdf"  # another file: built URDF models are cached
    path.write_text(_NO_EFFORT_URDF.replace('effort="0"', 'effort="3"'))
    robot = build_robot(RobotSpec(model="urdf", urdf=str(path), torque_limit="urdf"), 3)
    np.testing.assert_array_equal(robot.torque_limit[2:], [12.5, 3.0])
