"""Non-physical URDF inertias are refused when the robot is built (``ltlabs check``), naming the
link (issue 21: mass −5 and a negative inertia passed all 12 checks, then the run reached
‖τ‖ = 10²⁰); urdfdom's own stderr output does not reach the user."""

from __future__ import annotations

import numpy as np
import pytest

from ltlabs.errors import SpecError
from ltlabs.robots.urdf import build_urdf
from ltlabs.spec.model import RobotSpec

URDF = """\
<robot name="arm">
  <link name="base_link">
    <inertial><mass value="10"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="arm_link"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="arm_link">
    <inertial><origin xyz="0.25 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision>
  </link>
</robot>
"""


def build(tmp_path, **inertial):
    values = {"mass": 1.0, "ixx": 0.001, "iyy": 0.02, "izz": 0.02, "ixy": 0.0, **inertial}
    path = tmp_path / "arm.urdf"
    path.write_text(URDF.format(**values))
    return build_urdf(RobotSpec(model="urdf", links=(), urdf=str(path)), 3), path


def refusal(tmp_path, **inertial) -> str:
    with pytest.raises(SpecError) as info:
        build(tmp_path, **inertial)
    assert info.value.location == "robot.urdf"
    return info.value.message


def test_physical_inertia_builds(tmp_path):
    robot, _ = build(tmp_path)
    assert robot.nq == 3  # base x, y and j1
    assert np.all(np.linalg.eigvalsh(robot.mass_matrix(np.zeros(robot.nq))) > 0)


def test_negative_mass_is_refused_with_the_link(tmp_path):
    msg = refusal(tmp_path, mass=-5, ixx=-0.01)
    assert msg.endswith("arm.urdf: link 'arm_link': mass -5 kg; a link's mass must be ≥ 0")


def test_negative_principal_moment_is_refused(tmp_path):
    msg = refusal(tmp_path, ixx=-0.01)
    assert msg.endswith(
        "link 'arm_link': inertia ixx = -0.01; a principal moment of inertia is never negative"
    )


def test_massless_moving_body_is_refused(tmp_path):
    msg = refusal(tmp_path, mass=0, ixx=0, iyy=0, izz=0)
    assert msg.endswith(
        "link 'arm_link' (the body moved by joint 'j1'): mass 0 kg, 0 kg with the bodies it "
        "carries; a moving body needs a positive mass (the mass matrix M(q) would be singular)"
    )


def test_indefinite_tensor_is_refused(tmp_path):
    # positive diagonal, but ixy makes one principal moment negative (numpy: the oracle)
    tensor = np.array([[0.02, 0.05, 0], [0.05, 0.02, 0], [0, 0, 0.02]])
    assert np.linalg.eigvalsh(tensor)[0] < 0
    msg = refusal(tmp_path, ixx=0.02, ixy=0.05)
    assert (
        "link 'arm_link' (the body moved by joint 'j1'): inertia about the centre of mass " in msg
    )
    assert msg.endswith("not positive definite (principal moments -0.03, 0.02, 0.07 kg·m²)")


def test_triangle_inequality_is_refused(tmp_path):
    msg = refusal(tmp_path, ixx=0.1)
    assert msg.endswith(
        "link 'arm_link' (the body moved by joint 'j1'): principal moments of inertia 0.02, "
        "0.02, 0.1 kg·m² break the triangle inequality I1 + I2 ≥ I3 that every rigid body keeps"
    )
    # the limit itself (a thin disc: I1 + I2 = I3) is physical
    build(tmp_path, ixx=0.04)


def test_urdfdom_output_is_kept_off_stderr(tmp_path, capfd):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x">\n  <link name="a">\n  <link name="b"/>\n</robot>\n')
    with pytest.raises(SpecError) as info:
        build_urdf(RobotSpec(model="urdf", links=(), urdf=str(path)), 3)
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")  # urdfdom printed "Error: … at line 103 in /project/…" here
    assert "does not contain a valid URDF model. (Error=XML_ERROR_MISMATCHED_ELEMENT" in str(
        info.value
    )
    assert "/project/urdfdom" not in str(info.value)


def test_a_urdf_pinocchio_cannot_mount_is_a_spec_error():
    # example-robot-data's z1 names a link and a joint alike: Pinocchio's appendModel raises
    # ValueError, which was an internal error (a traceback)
    from ltlabs.spec.packages import resolve_example

    path = resolve_example("z1")
    with pytest.raises(SpecError) as info:
        build_urdf(RobotSpec(model="urdf", links=(), urdf=str(path)), 3)
    assert info.value.message.startswith(
        f"{path.resolve()}: Pinocchio cannot mount it on the planar base: Several frames match"
    )
