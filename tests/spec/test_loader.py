"""What a valid spec becomes: defaults, symmetric connectivity, options."""

import pytest

from ltlabs.spec import LinkSpec, load_mission, parse_mission


def test_defaults(spec):
    m = parse_mission(spec, source="dir/t.yaml")
    a1, a2 = m.agents
    # The paper's agent: one 1.0 m link (d̄_B = 1.0 m), base semi-axes 0.3 m, base mass 10 kg.
    assert a1.robot.model == "paper"
    assert a1.robot.links == (LinkSpec(length=1.0, mass=1.0, width=0.1, pad=0.0),)
    assert a1.robot.base_semi_axes[:2] == (0.3, 0.3) and a1.robot.base_mass == 10.0
    assert a2.start_joints == (0.0,)
    assert m.region("pi1").labels == frozenset({"pi1"})
    assert m.region("pi2").labels == frozenset({"pi2", "dock"})
    assert m.planner.suffix_weight == 10.0 and m.planner.connectivity == "exists"
    assert m.team_task is None and a2.task is None
    assert m.source == "dir/t.yaml"


def test_connectivity_is_symmetric(spec):
    spec["agents"]["a3"] = {"start": {"base": [-5, 1]}, "sensing_radius": 8, "connected_to": ["a1"]}
    m = parse_mission(spec, source="t.yaml")
    assert m.agent("a1").connected_to == ("a2", "a3")
    assert m.agent("a1").declared_connected_to == ("a2",)
    assert m.agent("a2").connected_to == ("a1",)
    assert m.agent("a2").declared_connected_to == ()
    assert m.agent("a3").connected_to == ("a1",)
    assert m.connectivity_pairs == (("a1", "a2"), ("a1", "a3"))


def test_options(spec):
    spec["planner"] = {"suffix_weight": 3, "stay_cost": 0.5, "connectivity": "strict"}
    spec["controller"] = {"k": 4, "lambda": 7, "epsilon": 0.1}
    spec["simulation"] = {"friction": 0.2, "seed": 7, "method": "RK45"}
    m = parse_mission(spec, source="t.yaml")
    assert (m.planner.suffix_weight, m.planner.stay_cost, m.planner.connectivity) == (
        3.0,
        0.5,
        "strict",
    )
    assert (m.controller.k, m.controller.lambda_, m.controller.epsilon) == (4.0, 7.0, 0.1)
    assert m.controller.rho == 1.0 and m.controller.sigma == 0.01
    assert m.simulation.friction == (("a1", 0.2), ("a2", 0.2))
    assert m.simulation.seed == 7 and m.simulation.method == "RK45"
    spec["simulation"] = {"friction": {"a2": 0.7}}
    m = parse_mission(spec, source="t.yaml")
    assert m.simulation.friction_of("a2") == 0.7 and m.simulation.friction_of("a1") == 0.0


def test_robot_sections(spec):
    spec["agents"]["a1"]["robot"] = {
        "model": "planar_arm",
        "links": [{"length": 0.6, "mass": 2, "width": 0.08, "pad": 0.01}, {"length": 0.4}],
        "base_semi_axes": [0.4, 0.3],
        "base_mass": 12,
    }
    spec["agents"]["a1"]["start"]["joints"] = [0.1, 0.2]
    r = parse_mission(spec, source="t.yaml").agent("a1").robot
    assert r.links == (LinkSpec(0.6, 2.0, 0.08, 0.01), LinkSpec(0.4, 1.0, 0.1, 0.0))
    assert r.base_semi_axes == (0.4, 0.3, 0.3) and r.base_mass == 12.0


def test_robot_model_shorthand(spec):
    spec["agents"]["a1"]["robot"] = "planar_arm"
    spec["agents"]["a1"]["start"]["joints"] = [0.0, 0.0, 0.0]
    r = parse_mission(spec, source="t.yaml").agent("a1").robot
    assert r.model == "planar_arm" and len(r.links) == 3


def test_urdf_path_is_resolved_against_the_spec(tmp_path, spec):
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "arm.urdf").write_text("<robot name='x'/>")
    spec["workspace"]["dim"] = 3
    for r in spec["regions"].values():
        r["center"].append(0)
    for a in spec["agents"].values():
        a["start"]["base"].append(0)
    spec["agents"]["a1"]["robot"] = {"urdf": "robots/arm.urdf", "ellipsoids_from": "length"}
    spec["agents"]["a1"]["start"]["joints"] = [0.0, 0.0]
    r = parse_mission(spec, source=str(tmp_path / "s.yaml")).agent("a1").robot
    assert r.model == "urdf" and r.urdf == str(tmp_path / "robots" / "arm.urdf")
    assert r.ellipsoids_from == "length" and r.urdf_base == "planar"


def test_yaml_12_floats(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text(
        "workspace: {radius: 1e1}\n"
        "regions: {r: {center: [0, 0], radius: 4.5E0}}\n"
        "agents: {a: {start: {base: [0, 0]}, sensing_radius: 3, task: G r}}\n"
    )
    m = load_mission(p)
    assert m.workspace.radius == 10.0 and m.region("r").radius == 4.5
    assert m.name == "f"


def test_mission_is_frozen(spec):
    m = parse_mission(spec, source="t.yaml")
    with pytest.raises(AttributeError):
        m.name = "other"
    hash(m)


def test_one_connectivity_margin_and_its_deprecated_alias(spec):
    from ltlabs.errors import SpecError
    from ltlabs.spec.model import ControllerOptions

    assert parse_mission(spec, source="t.yaml").planner.connectivity_margin == 0.1
    assert not hasattr(ControllerOptions(), "goal_connect_margin")  # one source
    spec["controller"] = {"goal_connect_margin": 0.35}  # the alias alone sets the one margin
    assert parse_mission(spec, source="t.yaml").planner.connectivity_margin == 0.35
    spec["planner"] = {"connectivity_margin": 0.35}  # both, equal: fine
    assert parse_mission(spec, source="t.yaml").planner.connectivity_margin == 0.35
    spec["planner"] = {"connectivity_margin": 0.1}
    with pytest.raises(SpecError) as exc:
        parse_mission(spec, source="t.yaml")
    assert str(exc.value) == (
        "t.yaml: controller.goal_connect_margin: 0.35 differs from planner.connectivity_margin "
        "= 0.1: they are one setting (the margin inside d_con of must-stay goal bases, for the "
        "planner and goal placement alike); keep planner.connectivity_margin only "
        "(goal_connect_margin is a deprecated alias)"
    )
    spec["planner"] = {}
    spec["controller"] = {"goal_connect_margin": -1}
    with pytest.raises(SpecError, match=r"controller\.goal_connect_margin: expected a non-neg"):
        parse_mission(spec, source="t.yaml")
