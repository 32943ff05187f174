"""Self-collision pairs by the SRDF convention: non-adjacent link pairs minus those that overlap in
the reference pose q = 0. Checked against coal's signed distance between the fitted ellipsoids at
q = 0 (an independent oracle), for the built-in models and both TIAGo URDFs; and the start check
of ``ltlabs check`` uses exactly that set (TIAGo passes with all joints at 0)."""

from __future__ import annotations

from itertools import combinations

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml
from robot_oracles import tiago_urdf

from ltlabs.abstraction.assumptions import check_assumptions
from ltlabs.cli import main
from ltlabs.robots import build_robot
from ltlabs.spec import load_mission
from ltlabs.spec.model import LinkSpec, RobotSpec


def _coal_distance(c1, R1, s1, c2, R2, s2) -> float:
    res = coal.DistanceResult()
    coal.distance(
        coal.Ellipsoid(*s1),
        coal.Transform3s(R1, c1),
        coal.Ellipsoid(*s2),
        coal.Transform3s(R2, c2),
        coal.DistanceRequest(),
        res,
    )
    return float(res.min_distance)


def _ellipsoids_at_rest(robot):
    """(centre, rotation, semi-axes) in 3-D of every link at q = 0, from Pinocchio's frames
    directly (not through Robot.kinematics)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.zeros(robot.nq))
    out = []
    for li in robot.links:
        M = data.oMf[li.frame_id]
        out.append((M.translation.copy(), M.rotation.copy(), np.asarray(li.semi_axes, float)))
    return out


def _touching_by_coal(robot, tol=1e-7):
    """Non-adjacent pairs overlapping at q = 0 by coal; pairs within ``tol`` of contact apart."""
    ell = _ellipsoids_at_rest(robot)
    adjacent = set(robot.adjacent_pairs)
    touching, apart, unsure = set(), set(), set()
    for a, b in combinations(range(len(ell)), 2):
        if (a, b) in adjacent:
            continue
        d = _coal_distance(*ell[a], *ell[b])
        (unsure if abs(d) <= tol else touching if d < 0 else apart).add((a, b))
    return touching, apart, unsure


PLANAR_PADDED = RobotSpec(
    model="planar_arm",
    # Link 2 padded back over the base's rim at rest: (0, 2) touches, (0, 3) and (1, 3) do not.
    links=(LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.5, 1.0, 0.05, pad=0.25), LinkSpec(0.5, 1.0, 0.05)),
    base_semi_axes=(0.3, 0.3, 0.2),
)

CASES = {
    "paper": (RobotSpec(model="paper"), 2),
    "planar_arm": (RobotSpec(model="planar_arm"), 2),
    "planar_arm_padded": (PLANAR_PADDED, 2),
    "spatial_arm": (RobotSpec(model="spatial_arm", base_height=0.3), 3),
    "tiago": (RobotSpec(model="urdf", urdf=tiago_urdf("tiago.urdf"), hold_joints=()), 3),
    "tiago_no_hand": (RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf")), 3),
}


@pytest.mark.parametrize("case", list(CASES))
def test_self_collision_pairs_are_the_pairs_apart_at_rest(case):
    spec, dim = CASES[case]
    robot = build_robot(spec, dim)
    L = len(robot.link_names)
    every = set(combinations(range(L), 2))
    adj, touch, mon = (
        set(robot.adjacent_pairs),
        set(robot.touching_pairs),
        set(robot.self_collision_pairs),
    )
    # A partition of all pairs, each sorted (i < j).
    assert adj | touch | mon == every
    assert len(adj) + len(touch) + len(mon) == len(every)
    assert list(robot.self_collision_pairs) == sorted(mon)
    touching, apart, unsure = _touching_by_coal(robot)
    assert touch - unsure == touching
    assert mon - unsure == apart
    assert len(unsure) <= 1


def test_tiago_has_its_touching_pairs():
    # The figure of the issue: 64 pairs of TIAGo's 46 link ellipsoids touch at rest beyond the 45
    # joint-adjacent ones; here counted by coal independently of the loader.
    robot = build_robot(*CASES["tiago"])
    touching, _, _ = _touching_by_coal(robot)
    assert len(robot.adjacent_pairs) == 45 and len(touching) == 64
    # The hand's fingers touch the palm at rest, the planar padded arm touches base–link 2.
    names = {tuple(robot.link_names[i] for i in p) for p in touching}
    assert any("hand" in a or "hand" in b for a, b in names)
    padded = build_robot(*CASES["planar_arm_padded"])
    assert padded.touching_pairs == ((0, 2),)


def _tiago_spec(tmp_path, urdf_name, joints=None):
    robot = build_robot(*CASES[urdf_name.removesuffix(".urdf")])
    n = robot.nq - robot.n_base
    joints = [0.0] * n if joints is None else joints
    agent = {
        # the full model (the hand's joints not held: robot.hold_joints: [])
        "robot": {"urdf": tiago_urdf(urdf_name), "hold_joints": []},
        "sensing_radius": 13.0,
    }
    spec = {
        "name": "tiago_swap",
        "workspace": {"radius": 14.0, "dim": 3},
        "regions": {
            "west": {"center": [-5, 0, 0], "radius": 3},
            "east": {"center": [5, 0, 0], "radius": 3},
        },
        "agents": {
            "t1": {
                **agent,
                "start": {"base": [-5, 0, 0], "joints": joints},
                "task": "F east",
                "connected_to": ["t2"],
            },
            "t2": {**agent, "start": {"base": [5, 0, 0], "joints": [0.0] * n}, "task": "F west"},
        },
    }
    path = tmp_path / "tiago.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path, robot


@pytest.mark.parametrize("urdf_name", ["tiago.urdf", "tiago_no_hand.urdf"])
def test_tiago_at_rest_passes_check(tmp_path, capsys, urdf_name):
    path, robot = _tiago_spec(tmp_path, urdf_name)
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    n_pairs = 2 * len(robot.self_collision_pairs)
    assert f"{n_pairs} self-collision pairs within agents separated" in out
    assert f"({2 * len(robot.touching_pairs)} touching at q = 0 not monitored)" in out


def test_start_check_flags_exactly_the_monitored_pairs_that_collide(tmp_path):
    # Fold TIAGo's arm (no hand) at random: the start check fails exactly when coal finds one of
    # Robot.self_collision_pairs overlapping at that configuration.
    robot = build_robot(*CASES["tiago_no_hand"])
    rng = np.random.default_rng(3)
    outcomes = set()
    for trial in range(12):
        joints = rng.uniform(-2.5, 2.5, robot.nq - robot.n_base).tolist()
        path, _ = _tiago_spec(tmp_path, "tiago_no_hand.urdf", joints)
        (check,) = [
            c for c in check_assumptions(load_mission(path)) if c.name.startswith("start collision")
        ]
        q = robot.q_from([-5.0, 0.0], joints)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        hits = []
        for a, b in robot.self_collision_pairs:
            Ma, Mb = data.oMf[robot.link_frames[a]], data.oMf[robot.link_frames[b]]
            d = _coal_distance(
                Ma.translation,
                Ma.rotation,
                robot.link_semi_axes[a],
                Mb.translation,
                Mb.rotation,
                robot.link_semi_axes[b],
            )
            if abs(d) > 1e-7:
                hits.append(d < 0)
        assert check.passed == (not any(hits)), (trial, check.detail)
        outcomes.add(check.passed)
    assert outcomes == {True, False}  # both outcomes exercised
