"""The controller's split kinematics (poses by forward kinematics, Jacobians of chosen links)
equal ``Robot.kinematics`` — and finite differences of the poses."""

import numpy as np
import pytest

from ltlabs.robots import build_robot
from ltlabs.spec.model import LinkSpec, RobotSpec

ROBOTS = [
    (RobotSpec(), 2),
    (RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.06),) * 3), 2),
    (
        RobotSpec(
            model="spatial_arm",
            links=(LinkSpec(0.3, 1.0, 0.06), LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.4, 0.5, 0.04)),
        ),
        3,
    ),
]


@pytest.mark.parametrize(("spec", "dim"), ROBOTS)
def test_link_poses_and_jacobians_match_kinematics(spec, dim):
    r = build_robot(spec, dim)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-2, 2, r.nq)
        k = r.kinematics(q)
        c, R = r.link_poses(q)
        assert np.allclose(c, k.centers, atol=1e-12) and np.allclose(R, k.rotations, atol=1e-12)
        links = [L for L in range(len(r.link_names)) if rng.random() < 0.7] or [0]
        J_lin, J_ang = r.link_jacobians(q, links)
        assert np.allclose(J_lin, k.J_lin[links], atol=1e-12)
        assert np.allclose(J_ang, k.J_ang[links], atol=1e-12)
        # independent: centre velocities by finite differences of the poses
        v = rng.normal(size=r.nq)
        h = 1e-6
        dc = (r.link_poses(q + h * v)[0] - r.link_poses(q - h * v)[0]) / (2 * h)
        assert np.allclose(dc[links], J_lin @ v, atol=1e-6)
