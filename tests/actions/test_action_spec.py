"""``actions:`` in the spec: parsed, and every kind of bad input a located error, exit 1."""

from pathlib import Path

import pytest
import yaml

from ltlabs.cli import main
from ltlabs.errors import SpecError
from ltlabs.spec import load_mission, parse_mission

ROOT = Path(__file__).resolve().parents[2]
PLANAR = ROOT / "specs" / "planar_pick_place.yaml"


def spec(**changes):
    data = yaml.safe_load(PLANAR.read_text())
    for path, value in changes.items():
        node = data
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return data


def error_of(data) -> SpecError:
    with pytest.raises(SpecError) as exc:
        parse_mission(data, source="m.yaml")
    return exc.value


def test_shipped_planar_spec_parses_with_defaults():
    m = load_mission(PLANAR)
    pick = next(a for a in m.actions if a.name == "pick")
    assert pick.regions == ("shelf",)
    assert pick.agents == m.agent_names  # default: every agent
    assert pick.reach == (-1.0, 0.6)
    assert pick.end_effector is None


def test_unknown_action_in_task_is_located():
    data = spec(agents__arm__task="F (shelf & pik)")
    e = error_of(data)
    assert e.location == "agents.arm.task"
    assert "'pik'" in e.message and "did you mean 'pick'" in e.message


def test_action_at_no_region():
    e = error_of(spec(actions__pick__regions=[]))
    assert (e.location, e.message) == (
        "actions.pick.regions",
        "an action at no region: list at least one region",
    )
    e = error_of(spec(actions__pick__regions=["shelve"]))
    assert e.location == "actions.pick.regions[0]"
    assert "'shelve' is not a region; did you mean 'shelf'?" in e.message


@pytest.mark.parametrize("key", ["duration", "tolerance", "cost"])
def test_negative_numbers_are_located(key):
    e = error_of(spec(**{f"actions__pick__{key}": -0.5}))
    assert e.location == f"actions.pick.{key}"
    assert "got -0.5" in e.message


def test_zero_tolerance_refused_zero_duration_allowed():
    assert error_of(spec(actions__pick__tolerance=0)).location == "actions.pick.tolerance"
    m = parse_mission(spec(actions__pick__duration=0), source="m.yaml")
    assert m.actions[0].duration == 0.0


def test_reach_needs_the_workspace_dimension():
    e = error_of(spec(actions__pick__reach=[1.0, 0.0, 0.5]))
    assert e.location == "actions.pick.reach"
    assert "expected 2 coordinates" in e.message


def test_action_named_like_a_region_label_or_operator():
    data = spec()
    data["actions"]["dock"] = data["actions"].pop("place")
    assert error_of(data).location == "actions.dock"
    data = spec()
    data["actions"]["X"] = data["actions"].pop("place")
    assert "operator" in error_of(data).message


def test_task_names_an_action_its_agent_may_not_do():
    data = spec(actions__pick__agents=["arm"])
    data["agents"]["arm2"] = {**data["agents"]["arm"], "task": "F pick"}
    data["agents"]["arm2"]["start"] = {"base": [4.5, 0.5], "joints": [1.0, 0.5, 0.5]}
    e = error_of(data)
    assert e.location == "agents.arm2.task"
    assert "action 'pick' is not one arm2 can do" in e.message


def _cli(tmp_path, data, capsys, command="check"):
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    code = main([command, str(path)])
    return code, capsys.readouterr()


@pytest.mark.parametrize(
    ("change", "location"),
    [
        ({"agents__arm__task": "F pik"}, "agents.arm.task"),
        ({"actions__pick__regions": []}, "actions.pick.regions"),
        ({"actions__pick__duration": -1}, "actions.pick.duration"),
        ({"actions__pick__tolerance": -0.01}, "actions.pick.tolerance"),
    ],
)
@pytest.mark.parametrize("command", ["check", "plan"])
def test_bad_input_exits_1_with_the_place(tmp_path, capsys, change, location, command):
    code, out = _cli(tmp_path, spec(**change), capsys, command)
    assert code == 1
    assert f"m.yaml: {location}: " in out.err
    assert "Traceback" not in out.err


@pytest.mark.parametrize("command", ["check", "plan"])
def test_unreachable_reach_exits_1_with_numbers(tmp_path, capsys, command):
    # 4 m from the shelf's centre: the base disc has radius 3 − 1.5 − 0.25 = 1.25 m and the arm
    # reaches 1.5 m, so the nearest the end effector can get is 4 − 1.25 − 1.5 = 1.25 m
    code, out = _cli(tmp_path, spec(actions__pick__reach=[-4.0, 0.0]), capsys, command)
    assert code == 1
    text = out.err + out.out
    if command == "plan":  # check lists the failed checks; plan and run stop at the first
        assert "m.yaml: actions.pick.reach: pick at shelf" in out.err
    else:  # under the failed check, the place in the file
        assert f"    at {tmp_path / 'm.yaml'}: actions.pick.reach" in out.out.splitlines()
    assert "pick at shelf: arm cannot put ee within 0.005 m of the target (-9.000, 0.000)" in text
    assert "nearest 1.250 m" in text
    assert "goal disc (radius 1.250 m" in text


def test_unknown_end_effector_link(tmp_path, capsys):
    code, out = _cli(tmp_path, spec(actions__pick__end_effector="hand"), capsys, "plan")
    assert code == 1
    assert out.err == (
        f"ltlabs: {tmp_path / 'm.yaml'}: actions.pick.end_effector: arm: 'hand' is not a link "
        "of the robot (links: base, ee, link1, link2, link3) (actions reachable (inverse "
        "kinematics))\n"
    )
