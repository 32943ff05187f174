"""Portable robot references: ``robot: {example: NAME}`` and ``package://`` URDF paths, resolved
through the installed example-robot-data (checked against the distribution's own file list)."""

from __future__ import annotations

import copy
import importlib.metadata
import shutil

import pytest
import yaml

from ltlabs.cli import main
from ltlabs.errors import SpecError
from ltlabs.spec import packages, parse_mission


def _installed(suffix: str) -> str:
    """The installed file whose path ends with ``suffix``, from the package's RECORD."""
    dist = importlib.metadata.distribution("example-robot-data")
    (f,) = [f for f in dist.files if str(f).endswith(suffix)]
    return str(dist.locate_file(f))


SPEC = {
    "name": "tiago_swap",
    "workspace": {"radius": 14.0, "dim": 3},
    "regions": {
        "west": {"center": [-5, 0, 0], "radius": 3},
        "east": {"center": [5, 0, 0], "radius": 3},
    },
    "agents": {
        "t1": {
            "robot": {"example": "tiago_no_hand"},
            "start": {"base": [-5, 0, 0], "joints": [0.0] * 9},
            "sensing_radius": 13.0,
            "task": "F east",
        },
    },
}


def _with_robot(robot):
    spec = copy.deepcopy(SPEC)
    spec["agents"]["t1"]["robot"] = robot
    return spec


def _urdf_of(robot) -> str:
    return parse_mission(_with_robot(robot), source="x.yaml").agent("t1").robot.urdf


@pytest.mark.parametrize(
    ("robot", "suffix"),
    [
        ({"example": "tiago"}, "tiago_description/robots/tiago.urdf"),
        ({"example": "tiago_no_hand"}, "tiago_description/robots/tiago_no_hand.urdf"),
        ({"example": "panda"}, "panda_description/urdf/panda.urdf"),
        ({"example": "anymal_b_simple/anymal"}, "anymal_b_simple_description/robots/anymal.urdf"),
        (
            {"urdf": "package://example-robot-data/robots/tiago_description/robots/tiago.urdf"},
            "tiago_description/robots/tiago.urdf",
        ),
        (
            {"urdf": "package://tiago_description/robots/tiago_no_hand.urdf"},
            "tiago_description/robots/tiago_no_hand.urdf",
        ),
    ],
)
def test_references_resolve_to_the_installed_file(robot, suffix):
    assert _urdf_of(robot) == _installed(suffix)


def test_every_installed_urdf_has_one_name():
    dist = importlib.metadata.distribution("example-robot-data")
    urdfs = {str(dist.locate_file(f)) for f in dist.files if str(f).endswith(".urdf")}
    names = packages.example_robots()
    assert {str(p) for p in names.values()} == urdfs
    assert len(names) == len(urdfs)


def test_unknown_example_suggests_and_lists_names():
    with pytest.raises(SpecError) as err:
        _urdf_of({"example": "tiagoo"})
    msg = str(err.value)
    assert msg.startswith("x.yaml: agents.t1.robot.example: 'tiagoo' is not a robot of ")
    assert "did you mean 'tiago'" in msg
    assert "available: " in msg and "panda" in msg and "ur5_robot" in msg


def test_bad_package_uris_are_placed():
    with pytest.raises(SpecError, match=r"agents.t1.robot.urdf: no file 'robots/nope.urdf' in"):
        _urdf_of({"urdf": "package://tiago_description/robots/nope.urdf"})
    with pytest.raises(SpecError, match=r"agents.t1.robot.urdf: no package 'nope_description'"):
        _urdf_of({"urdf": "package://nope_description/robots/nope.urdf"})
    with pytest.raises(SpecError, match="not both"):
        _urdf_of({"example": "tiago", "urdf": "x.urdf"})


def test_ros_package_path_is_searched_first(tmp_path, monkeypatch):
    pkg = tmp_path / "my_robot" / "urdf"
    pkg.mkdir(parents=True)
    shutil.copy(_installed("tiago_description/robots/tiago_no_hand.urdf"), pkg / "mine.urdf")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path))
    assert _urdf_of({"urdf": "package://my_robot/urdf/mine.urdf"}) == str(pkg / "mine.urdf")


def test_missing_package_says_how_to_install(monkeypatch):
    # The lookup of the distribution is what fails on a machine without the extra.
    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", not_installed)
    packages._share_dir.cache_clear()
    packages.example_robots.cache_clear()
    try:
        with pytest.raises(SpecError) as err:
            _urdf_of({"example": "tiago"})
        assert "example-robot-data is not installed" in str(err.value)
        assert "pip install 'ltlabs[robots]'" in str(err.value)
        with pytest.raises(SpecError, match=r"ltlabs\[robots\]"):
            _urdf_of({"urdf": "package://tiago_description/robots/tiago.urdf"})
    finally:
        packages._share_dir.cache_clear()
        packages.example_robots.cache_clear()


def test_example_spec_checks_from_any_folder(tmp_path, capsys):
    # No path in the file: the same spec works wherever it is copied.
    path = tmp_path / "far" / "away.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(SPEC))
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("checks passed")
