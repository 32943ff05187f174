"""The paper's assumption checks on hand-computed cases, each at its limit ± 1e-6 m.

Oracle: the paper's agent (one link of 1.0 m on a base of semi-axes 0.3 m) has d̄_B = 1.0 m, the
distance from the base centre to the link's tip; all limits below follow from that by hand.
"""

import math

import coal
import numpy as np
import pytest

from ltlabs.abstraction.assumptions import check_assumptions, require_valid
from ltlabs.errors import SpecError
from ltlabs.spec import parse_mission

EPS = 1e-6


def mission(regions, agents, *, radius=20.0, dim=2, **extra):
    data = {"workspace": {"radius": radius, "dim": dim}, "regions": regions, "agents": agents}
    data.update(extra)
    return parse_mission(data, source="x.yaml")


def agent(base, joints=(0.0,), d_con=8.0, **extra):
    return {"start": {"base": list(base), "joints": list(joints)}, "sensing_radius": d_con, **extra}


def result(m, name):
    (c,) = [c for c in check_assumptions(m) if c.name == name]
    return c


def two_regions(dx):
    """Regions of radius 4 at (-5, 0) and (5 + dx, 0), one agent at each centre."""
    return mission(
        {"p": {"center": [-5, 0], "radius": 4}, "q": {"center": [5 + dx, 0], "radius": 4}},
        {"a1": agent([-5, 0]), "a2": agent([5 + dx, 0])},
    )


@pytest.mark.parametrize(("dx", "passed"), [(EPS, True), (0.0, False), (-EPS, False)])
def test_region_separation_limit(dx, passed):
    # Assumption 2(ii): ‖p_k − p_k'‖ ≥ 2·1.0 + 4 + 4 + ε_p, ε_p > 0: 10 m is not enough.
    c = result(two_regions(dx), "regions disjoint and separated (Assumption 2(ii))")
    assert c.passed is passed


def test_region_separation_message():
    c = result(two_regions(-1.5), "regions disjoint and separated (Assumption 2(ii))")
    assert c.failures == (
        (
            "regions.q.center",
            "p and q are too close: ‖p_k − p_k'‖ = 8.500 m, need more than "
            "2 max d̄_B + r_k + r_k' = 10.000 m",
        ),
    )
    c = result(two_regions(-4.0), "regions disjoint and separated (Assumption 2(ii))")
    assert c.detail.startswith("p and q overlap")


@pytest.mark.parametrize(("dr", "inside", "margin"), [(EPS, False, True), (-EPS, True, False)])
def test_region_inside_and_boundary_margin(dr, inside, margin):
    # r0 = 20. Region a (radius 3) at distance 17 + dr: inside iff r0 − ‖p‖ ≥ 3.
    # Region b (radius 1.5) at distance 18 − dr: margin iff r0 − ‖p‖ ≥ 2 max d̄_B = 2.
    m = mission(
        {
            "a": {"center": [17 + dr, 0], "radius": 3},
            "b": {"center": [0, 18 - dr], "radius": 1.5},
        },
        {"a1": agent([17 + dr, 0])},
    )
    assert result(m, "regions inside workspace").passed is inside
    assert result(m, "region-boundary margin (Assumption 2(ii))").passed is margin


@pytest.mark.parametrize(("d", "passed"), [(3.0 - EPS, True), (3.0, True), (3.0 + EPS, False)])
def test_definition_1_limit(d, passed):
    # ‖p_B − p_k‖ ≤ r_k − d̄_B = 4 − 1 = 3 (the paper's agent 2 sits exactly on it).
    m = mission(
        {"pi2": {"center": [6, -4], "radius": 4}},
        {"a2": agent([6 - d, -4])},
    )
    assert result(m, "agents start in a region (Definition 1)").passed is passed


def test_require_valid_names_the_agent():
    m = mission(
        {"pi1": {"center": [-6, 0], "radius": 4}, "pi2": {"center": [6, 0], "radius": 4}},
        {"a1": agent([-6, 0]), "a2": agent([2.5, 0])},
    )
    with pytest.raises(SpecError) as info:
        require_valid(m)
    assert str(info.value) == (
        "x.yaml: agents.a2.start.base: a2 is in no region: nearest is pi2, base 3.500 m from "
        "its centre, more than r_k − d̄_B = 3.000 m (agents start in a region (Definition 1))"
    )


@pytest.mark.parametrize(("d_con", "passed"), [(2.0 + EPS, True), (2.0, False)])
def test_sensing_radius_limit(d_con, passed):
    # Section III: d_con ≥ 2 max d̄_B + ε_d = 2 + ε_d, ε_d > 0.
    m = mission({"r": {"center": [0, 0], "radius": 4}}, {"a1": agent([0, 0], d_con=d_con)})
    assert result(m, "sensing radius (Section III)").passed is passed


@pytest.mark.parametrize(("gap", "passed"), [(-EPS, True), (0.0, False), (EPS, False)])
def test_initial_neighbours_limit(gap, passed):
    # Strict, as the controller needs it: at ‖p_Bi − p_Bj‖ = d_con, β_ij,c = φ_c(0) = 0.
    m = mission(
        {"r": {"center": [0, 0], "radius": 4}},
        {
            "a1": agent([-2.5, 0], (math.pi,), d_con=5.0, connected_to=["a2"]),
            "a2": agent([2.5 + gap, 0], d_con=5.0),
        },
        radius=20.0,
    )
    c = result(m, "initial neighbours within sensing radius (Problem 1)")
    assert c.passed is passed and c.fatal
    if gap == 0.0:
        assert c.failures == (
            (
                "agents.a1.connected_to",
                "a2 is 5.000 m from a1 at the start, at the sensing radius 5.000 m "
                "(a must-stay pair needs ‖p_Bi − p_Bj‖ < d_con)",
            ),
        )


def test_initial_neighbours_use_the_smaller_radius():
    # a1 (d_con 10) lists a2 (d_con 6) at 8 m: the pair binds a2 too, 8 > 6.
    m = mission(
        {"p": {"center": [-6, 0], "radius": 4}, "q": {"center": [6, 0], "radius": 4}},
        {
            "a1": agent([-4, 0], d_con=10.0, connected_to=["a2"]),
            "a2": agent([4, 0], d_con=6.0),
        },
    )
    with pytest.raises(SpecError) as info:
        require_valid(m)
    assert str(info.value) == (
        "x.yaml: agents.a1.connected_to: a2 is 8.000 m from a1 at the start, beyond the sensing "
        "radius 6.000 m (initial neighbours within sensing radius (Problem 1))"
    )


def _coal_distance(c1, c2, r=0.3):
    s = coal.Sphere(r)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    t1, t2 = coal.Transform3s(), coal.Transform3s()
    t1.setTranslation(np.array([*c1, 0.0]))
    t2.setTranslation(np.array([*c2, 0.0]))
    return coal.distance(s, t1, s, t2, req, res)


@pytest.mark.parametrize(("gap", "passed"), [(EPS, True), (-EPS, False)])
def test_start_collision_at_tangency(gap, passed):
    # Two bases (discs of radius 0.3) 0.6 + gap apart, links pointing away from each other.
    x = 0.3 + gap / 2
    assert (_coal_distance((-x, 0), (x, 0)) > 0) is passed  # independent oracle
    m = mission(
        {"r": {"center": [0, 0], "radius": 4}},
        {"a1": agent([-x, 0], (math.pi,)), "a2": agent([x, 0], (0.0,))},
    )
    c = result(m, "start collision-free (Problem 1)")
    assert c.passed is passed
    if not passed:
        assert c.failures == (("agents.a2.start", "a1.base and a2.base collide"),)


def test_link_into_other_region():
    # p at (0, 0) and q at (7.2, 0), both r = 4 (they overlap; intrusion is its own check).
    # a1's base at (3, 0) is in p by Def. 1 (3 ≤ 4 − 1); its base disc reaches x = 3.3 and its
    # link x = 4.0, both past q's boundary at x = 3.2.
    m = mission(
        {"p": {"center": [0, 0], "radius": 4}, "q": {"center": [7.2, 0], "radius": 4}},
        {"a1": agent([3.0, 0], (0.0,))},
    )
    c = result(m, "start clear of other regions (Def. 3)")
    assert not c.passed and c.detail == "a1 intrudes into q (base, link1)"
    m = mission(
        {"p": {"center": [0, 0], "radius": 4}, "q": {"center": [7.2, 0], "radius": 4}},
        {"a1": agent([-3.0, 0], (math.pi,))},
    )
    assert result(m, "start clear of other regions (Def. 3)").passed


def test_singular_start():
    # A spatial arm folded onto its yaw axis (pitch −90°: links straight up) cannot move its
    # tip vertically: the z row of J is zero, det(J Jᵀ) = 0.
    three_d = {"workspace": {"radius": 20, "dim": 3}}
    arm = {"robot": {"model": "spatial_arm"}, "sensing_radius": 5}
    m = parse_mission(
        {
            **three_d,
            "regions": {"r": {"center": [0, 0, 0], "radius": 4}},
            "agents": {
                "up": {**arm, "start": {"base": [-1.5, 0, 0], "joints": [0, -math.pi / 2, 0]}},
                "bent": {**arm, "start": {"base": [1.5, 0, 0], "joints": [0, 0.5, 0.5]}},
            },
        },
        source="x.yaml",
    )
    c = result(m, "start non-singular (Problem 1)")
    assert not c.passed
    assert [loc for loc, _ in c.failures] == ["agents.up.start.joints"]


INERTIAL = (
    '<inertial><mass value="1"/>'
    '<inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
)
URDF = f"""<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"><collision><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
    {INERTIAL}</link>
  <link name="upper"><collision><origin xyz="0 0 0.25"/>
    <geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>{INERTIAL}</link>
  <link name="fore"><collision><origin xyz="0 0 0.2"/>
    <geometry><cylinder radius="0.04" length="0.4"/></geometry></collision>{INERTIAL}</link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
</robot>
"""


def test_urdf_joint_count_is_checked(tmp_path):
    (tmp_path / "arm.urdf").write_text(URDF)

    def build(joints):
        return parse_mission(
            {
                "workspace": {"radius": 20, "dim": 3},
                "regions": {"r": {"center": [0, 0, 0], "radius": 4}},
                "agents": {
                    "a1": {
                        "robot": {"urdf": "arm.urdf"},
                        "start": {"base": [0, 0, 0], "joints": joints},
                        "sensing_radius": 5,
                    }
                },
            },
            source=str(tmp_path / "s.yaml"),
        )

    with pytest.raises(SpecError) as info:
        require_valid(build([0.3]))
    assert str(info.value) == (
        f"{tmp_path / 's.yaml'}: agents.a1.start.joints: a1: the robot has 2 joints, "
        "start.joints gives 1 (robot models and start joints)"
    )
    assert all(c.passed for c in require_valid(build([0.3, 0.2])))


def test_d_B_bar_comes_from_the_model():
    # A 2-link planar arm of 0.8 + 0.7 m: d̄_B = 1.5 m, so regions 10 m apart (r = 4) no longer
    # satisfy Assumption 2(ii) (need more than 3 + 8 = 11 m).
    arm = {"model": "planar_arm", "links": [{"length": 0.8}, {"length": 0.7}]}
    m = mission(
        {"p": {"center": [-5.25, 0], "radius": 4}, "q": {"center": [5.25, 0], "radius": 4}},
        {"a1": agent([-5.25, 0], (0.0, 0.0), robot=arm)},
    )
    c = result(m, "regions disjoint and separated (Assumption 2(ii))")
    assert not c.passed and "need more than 2 max d̄_B + r_k + r_k' = 11.000 m" in c.detail


def test_overlapping_regions_are_fatal_too_close_is_not():
    # overlap (8 m < 4 + 4): an agent could be in both regions at once, planning is unsound
    name = "regions disjoint and separated (Assumption 2(ii))"
    assert result(two_regions(-4.0), name).fatal is True
    with pytest.raises(SpecError) as exc:
        require_valid(two_regions(-4.0))
    assert str(exc.value) == (
        "x.yaml: regions.q.center: p and q overlap: ‖p_k − p_k'‖ = 6.000 m, need more than "
        "2 max d̄_B + r_k + r_k' = 10.000 m (regions disjoint and separated (Assumption 2(ii)))"
    )
    # too close but disjoint (8.5 m > 8 m): a failed check, not fatal
    assert result(two_regions(-1.5), name).fatal is False
    require_valid(two_regions(-1.5))


def test_3d_region_out_of_the_base_plane_is_reported():
    # ρ = 3 − 1 − 0.25 = 1.75; the region centre 2 m above the base plane z = 0: unreachable
    m = mission(
        {"p": {"center": [0, 0, 0], "radius": 3}, "high": {"center": [0, 10, 2], "radius": 3}},
        {"a1": agent([0, 0, 0])},
        dim=3,
    )
    c = result(m, "regions fit an agent (Assumption 2(i))")
    assert c.failures == (
        (
            "regions.high.center",
            "a1 cannot reach high: its base plane z = 0 is 2.000 m from the centre, more than "
            "r_k − d̄_B − ε = 1.750 m",
        ),
    )
