import copy

import pytest


def _base() -> dict:
    """A small valid spec (as yaml.safe_load would return it)."""
    return {
        "name": "t",
        "workspace": {"radius": 15.0, "dim": 2},
        "regions": {
            "pi1": {"center": [-6, 0], "radius": 3},
            "pi2": {"center": [6, 0], "radius": 3, "labels": ["pi2", "dock"]},
        },
        "agents": {
            "a1": {
                "start": {"base": [-6, 0], "joints": [3.14]},
                "sensing_radius": 13,
                "connected_to": ["a2"],
                "task": "F pi2",
            },
            "a2": {"start": {"base": [6, 0]}, "sensing_radius": 13},
        },
    }


@pytest.fixture
def spec() -> dict:
    return copy.deepcopy(_base())
