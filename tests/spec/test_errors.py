"""Error messages of the spec loader, asserted word for word (file: location: message)."""

import pytest

from ltlabs.errors import SpecError
from ltlabs.spec import load_mission, parse_mission


def message(data, source="x.yaml") -> str:
    with pytest.raises(SpecError) as info:
        parse_mission(data, source=source)
    return str(info.value)


def test_wrong_type(spec):
    spec["agents"]["a2"]["sensing_radius"] = "far"
    assert message(spec, "specs/x.yaml") == (
        "specs/x.yaml: agents.a2.sensing_radius: expected a positive number, got 'far'"
    )


@pytest.mark.parametrize(
    ("value", "shown"), [(-3, "-3"), (0, "0"), (True, "true"), (None, "nothing"), ([3], "[3]")]
)
def test_not_a_positive_number(spec, value, shown):
    spec["regions"]["pi1"]["radius"] = value
    assert message(spec) == f"x.yaml: regions.pi1.radius: expected a positive number, got {shown}"


def test_unknown_key_with_suggestion(spec):
    spec["agents"]["a2"]["sensing_radus"] = spec["agents"]["a2"].pop("sensing_radius")
    assert message(spec) == (
        "x.yaml: agents.a2: unknown key 'sensing_radus'; did you mean 'sensing_radius'?"
    )


def test_unknown_top_level_key(spec):
    spec["regoins"] = spec.pop("regions")
    assert message(spec) == "x.yaml: unknown key 'regoins'; did you mean 'regions'?"


def test_unknown_key_without_close_match(spec):
    spec["agents"]["a1"]["colour"] = "red"
    assert message(spec) == (
        "x.yaml: agents.a1: unknown key 'colour' "
        "(expected one of: robot, start, sensing_radius, connected_to, task, soft_task)"
    )


def test_missing_key(spec):
    del spec["agents"]["a1"]["sensing_radius"]
    assert message(spec) == "x.yaml: agents.a1: missing required key 'sensing_radius'"


def test_ltl_syntax_error_shows_spots_carets(spec):
    spec["agents"]["a1"]["task"] = "F (pi2 & F pi1"
    assert message(spec) == (
        "x.yaml: agents.a1.task: LTL syntax error\n"
        ">>> F (pi2 & F pi1\n"
        "      ^^^^^^^^^^^^\n"
        "missing closing parenthesis"
    )


def test_ltl_error_that_spot_recovers_from_is_still_an_error(spec):
    # Spot returns a formula for "pi1 &&& pi2" (and reports errors): refused.
    spec["agents"]["a1"]["task"] = "pi1 &&& pi2"
    assert message(spec).startswith("x.yaml: agents.a1.task: LTL syntax error\n>>> pi1 &&& pi2\n")


def test_unknown_proposition(spec):
    spec["agents"]["a1"]["task"] = "F pi3 & G !dock"
    assert message(spec) == (
        "x.yaml: agents.a1.task: proposition 'pi3' is not a label of any region; "
        "did you mean 'pi2'? (labels: dock, pi1, pi2)"
    )


def test_label_that_spot_reads_as_an_operator(spec):
    spec["regions"]["pi2"]["labels"] = ["Fred"]
    spec["agents"]["a1"]["task"] = "F Fred"
    assert message(spec) == (
        "x.yaml: agents.a1.task: proposition 'red' is not a label of any region; did you mean "
        "'Fred'? (Spot reads Fred as an operator applied to a name: write \"Fred\") "
        "(labels: Fred, pi1)"
    )
    spec["agents"]["a1"]["task"] = 'F "Fred"'
    assert parse_mission(spec, source="x.yaml").agent("a1").task == 'F "Fred"'


def test_constant_label_and_dotted_agent_task(spec):
    spec["regions"]["pi2"]["labels"] = ["pi2", "true"]
    assert message(spec) == (
        "x.yaml: regions.pi2.labels[1]: 'true' is a constant in LTL, not usable as a label"
    )
    spec["regions"]["pi2"]["labels"] = ["pi2"]
    spec["agents"]["a1"]["task"] = "F a1.pi2"
    assert message(spec) == (
        "x.yaml: agents.a1.task: proposition 'a1.pi2': an agent's task uses plain region labels "
        "(write pi2); agent.label propositions belong in team_task"
    )


def test_team_task_propositions(spec):
    spec["team_task"] = "G !(a1.dock & a3.dock)"
    assert message(spec) == (
        "x.yaml: team_task: proposition 'a3.dock': 'a3' is not an agent (agents: a1, a2)"
    )
    spec["team_task"] = "G !(a1.dock & a2.dok)"
    assert message(spec) == (
        "x.yaml: team_task: proposition 'a2.dok': label 'dok' is not a label of any region; "
        "did you mean 'dock'? (labels: dock, pi1, pi2)"
    )
    spec["team_task"] = "G !dock"
    assert message(spec) == (
        "x.yaml: team_task: proposition 'dock' must name an agent: write agent.label (e.g. a1.dock)"
    )


def test_team_task_dotted_names_quoted_or_not(spec):
    for text in ('G !("a1.dock" & "a2.dock")', "G !(a1.dock & a2.dock)"):
        spec["team_task"] = text
        assert parse_mission(spec, source="x.yaml").team_task == text


def test_connected_to_unknown_agent_and_itself(spec):
    spec["agents"]["a1"]["connected_to"] = ["a22"]
    assert message(spec) == (
        "x.yaml: agents.a1.connected_to: 'a22' is not an agent; did you mean 'a2'? (agents: a1, a2)"
    )
    spec["agents"]["a1"]["connected_to"] = ["a1"]
    assert message(spec) == "x.yaml: agents.a1.connected_to: 'a1' cannot be connected to itself"
    spec["agents"]["a1"]["connected_to"] = ["a2", "a2"]
    assert message(spec) == "x.yaml: agents.a1.connected_to: 'a2' is listed twice"


def test_dimension_mismatch(spec):
    spec["regions"]["pi1"]["center"] = [1, 2, 3]
    assert message(spec) == (
        "x.yaml: regions.pi1.center: expected 2 coordinates "
        "(the region's centre; workspace.dim is 2), got 3"
    )
    spec["regions"]["pi1"]["center"] = [-6, 0]
    spec["agents"]["a2"]["start"]["base"] = [6]
    assert message(spec) == (
        "x.yaml: agents.a2.start.base: expected 2 coordinates "
        "(the base position; workspace.dim is 2), got 1"
    )


def test_joint_count(spec):
    spec["agents"]["a1"]["start"]["joints"] = [0.0, 1.0]
    assert message(spec) == (
        "x.yaml: agents.a1.start.joints: expected 1 joint angle (one per link), got 2"
    )
    spec["agents"]["a1"]["robot"] = {"model": "planar_arm", "links": [{"length": 0.5}] * 3}
    spec["agents"]["a1"]["start"]["joints"] = [0.0]
    assert message(spec) == (
        "x.yaml: agents.a1.start.joints: expected 3 joint angles (one per link), got 1"
    )


def test_robot_errors(spec, tmp_path):
    spec["agents"]["a1"]["robot"] = {"model": "planar"}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.model: expected one of 'paper', 'planar_arm', 'spatial_arm', "
        "got 'planar'; did you mean 'planar_arm'?"
    )
    spec["agents"]["a1"]["robot"] = {"ellipsoids_from": "visual"}
    assert message(spec) == (
        "x.yaml: agents.a1.robot: key 'ellipsoids_from' applies to URDF robots only (robot.urdf)"
    )
    spec["agents"]["a1"]["robot"] = 3
    assert message(spec) == "x.yaml: agents.a1.robot: expected a mapping or a model name, got 3"
    spec["agents"]["a1"]["robot"] = {"model": "spatial_arm"}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.model: 'spatial_arm' needs workspace.dim 3, got 2"
    )
    spec["agents"]["a1"]["robot"] = {"links": [{"length": 1}, {"length": 1}]}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.links: the 'paper' model has exactly one link, got 2"
    )
    spec["agents"]["a1"]["robot"] = {"links": [{"length": 1, "widht": 0.1}]}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.links[0]: unknown key 'widht'; did you mean 'width'?"
    )
    spec["workspace"]["dim"] = 3
    for r in spec["regions"].values():
        r["center"].append(0)
    for a in spec["agents"].values():
        a["start"]["base"].append(0)
    spec["agents"]["a1"]["robot"] = {"urdf": "missing.urdf"}
    expected = tmp_path / "missing.urdf"
    assert message(spec, str(tmp_path / "x.yaml")) == (
        f"{tmp_path / 'x.yaml'}: agents.a1.robot.urdf: no such file: '{expected}'"
    )


def test_names_and_labels(spec):
    spec["regions"]["pi2"]["labels"] = ["pi2", "dock-1"]
    assert message(spec) == (
        "x.yaml: regions.pi2.labels[1]: label 'dock-1' is not a valid name "
        "(letters, digits and '_', not starting with a digit)"
    )


def test_options(spec):
    spec["planner"] = {"connectivity": "loose"}
    assert message(spec) == (
        "x.yaml: planner.connectivity: expected 'exists' or 'strict', got 'loose'"
    )
    spec["planner"] = {}
    spec["simulation"] = {"friction": {"a3": 0.1}}
    assert message(spec) == ("x.yaml: simulation.friction: 'a3' is not an agent (agents: a1, a2)")
    spec["simulation"] = {"seed": 1.5}
    assert message(spec) == "x.yaml: simulation.seed: expected an integer ≥ 0, got 1.5"
    spec["simulation"] = {}
    spec["controller"] = {"lamda": 10}
    assert message(spec) == "x.yaml: controller: unknown key 'lamda'; did you mean 'lambda'?"


def test_top_level_shape():
    assert (
        message(None)
        == "x.yaml: the file is empty; expected a mapping with workspace, regions, agents"
    )
    assert message([1, 2]) == "x.yaml: expected a mapping at the top level, got [1, 2]"


def write(tmp_path, text: str):
    p = tmp_path / "s.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def load_message(path) -> str:
    with pytest.raises(SpecError) as info:
        load_mission(path)
    return str(info.value)


def test_yaml_syntax_error_has_line_and_column(tmp_path):
    p = write(
        tmp_path, "workspace: {radius: 1}\nagents:\n  a1:\n    start: {base: [0, 0]}\n   x: 1\n"
    )
    assert load_message(p) == (
        f"{p}:5:4: YAML syntax error: expected <block end>, but found '<block mapping start>' "
        "(check the indentation, and quote values that contain ': ')"
    )


def test_yaml_unquoted_negation(tmp_path):
    p = write(tmp_path, "agents:\n  a1:\n    task: !pi1\n")
    assert load_message(p) == (
        f"{p}:3:11: YAML syntax error: could not determine a constructor for the tag '!pi1' "
        "(a value starting with '!', '&' or '*' means something else in YAML: quote it, "
        'e.g. task: "!pi1 & F pi2")'
    )


def test_yaml_duplicate_key(tmp_path):
    p = write(tmp_path, "workspace: {radius: 1}\nworkspace: {radius: 2}\n")
    assert load_message(p) == f"{p}:2:1: YAML syntax error: duplicate key 'workspace'"


def test_missing_file(tmp_path):
    assert load_message(tmp_path / "nope.yaml") == f"{tmp_path / 'nope.yaml'}: no such file"


def test_3d_base_height(spec):
    spec["workspace"]["dim"] = 3
    for r in spec["regions"].values():
        r["center"].append(0)
    spec["agents"]["a1"]["start"]["base"].append(0)
    spec["agents"]["a2"]["start"]["base"].append(0.5)
    assert message(spec) == (
        "x.yaml: agents.a2.start.base: z = 0.5, but the base moves in the plane at "
        "robot.base_height = 0"
    )


# -- found by the adversarial review: each asserts the message of a case that used to crash or
# -- to pass absurd input through


@pytest.mark.parametrize(
    ("where", "value", "loc", "text"),
    [
        (
            ("workspace", "radius"),
            10**400,
            "workspace.radius",
            "expected a positive number, got an integer of 401 digits",
        ),
        (
            ("workspace", "radius"),
            1e308,
            "workspace.radius",
            "expected a positive number of at most 1e+06, got 1e+308",
        ),
        (
            ("regions", "pi1", "radius"),
            2e6,
            "regions.pi1.radius",
            "expected a positive number of at most 1e+06, got 2000000.0",
        ),
        (
            ("planner", "suffix_weight"),
            1e300,
            "planner.suffix_weight",
            "expected a non-negative number of at most 1e+06, got 1e+300",
        ),
    ],
)
def test_huge_numbers(spec, where, value, loc, text):
    node = spec
    for key in where[:-1]:
        node = node.setdefault(key, {})
    node[where[-1]] = value
    assert message(spec) == f"x.yaml: {loc}: {text}"


def test_huge_coordinates_and_tiny_links(spec):
    spec["regions"]["pi1"]["center"] = [-6, 1e200]
    assert message(spec) == (
        "x.yaml: regions.pi1.center[1]: expected a number of at most 1e+06, got 1e+200"
    )
    spec["regions"]["pi1"]["center"] = [-6, 0]
    spec["agents"]["a1"]["start"]["joints"] = [1e300]
    assert message(spec) == (
        "x.yaml: agents.a1.start.joints[0]: expected a number of at most 1e+06, got 1e+300"
    )
    spec["agents"]["a1"]["start"]["joints"] = [0.0]
    spec["agents"]["a1"]["robot"] = {"links": [{"length": 1.0, "width": 1e-300}]}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.links[0].width: expected a positive number of at least 0.0001, "
        "got 1e-300"
    )


def test_empty_sections_say_empty(spec):
    spec["agents"] = {}
    assert message(spec) == (
        "x.yaml: agents: expected a mapping of agent names, got an empty mapping"
    )


def test_label_that_is_an_operator_gets_a_hint_on_syntax_error(spec):
    spec["regions"]["X"] = spec["regions"].pop("pi1")
    spec["agents"]["a1"]["task"] = "F X"
    text = message(spec)
    assert text.startswith("x.yaml: agents.a1.task: LTL syntax error\n>>> F X\n")
    assert text.endswith("\n(label 'X' is an LTL operator to Spot: quote it, e.g. F \"X\")")
    spec["agents"]["a1"]["task"] = 'F "X"'
    assert parse_mission(spec, source="x.yaml").agent("a1").task == 'F "X"'


def test_urdf_path_that_is_a_directory(spec, tmp_path):
    spec["workspace"]["dim"] = 3
    for r in spec["regions"].values():
        r["center"].append(0)
    for a in spec["agents"].values():
        a["start"]["base"].append(0)
    (tmp_path / "robot.urdf").mkdir()
    spec["agents"]["a1"]["robot"] = {"urdf": "robot.urdf"}
    assert message(spec, str(tmp_path / "x.yaml")) == (
        f"{tmp_path / 'x.yaml'}: agents.a1.robot.urdf: is a directory, expected a URDF file: "
        f"'{tmp_path / 'robot.urdf'}'"
    )


def test_yaml_nested_too_deeply_and_nul_character(tmp_path):
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(SpecError) as info:
        load_mission(deep)
    assert str(info.value) == (
        f"{deep}: YAML nested too deeply (hundreds of levels); expected a spec file"
    )
    nul = tmp_path / "nul.yaml"
    nul.write_text("workspace:\n  radius: 1\x00\n")
    with pytest.raises(SpecError) as info:
        load_mission(nul)
    assert str(info.value) == (
        f"{nul}:2:12: YAML syntax error: unacceptable character #x0000 "
        "(special characters are not allowed)"
    )


def test_tiny_mass(spec):
    spec["agents"]["a1"]["robot"] = {"base_mass": 1e-300}
    assert message(spec) == (
        "x.yaml: agents.a1.robot.base_mass: expected a positive number of at least 0.0001, "
        "got 1e-300"
    )
