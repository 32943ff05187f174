"""``ltlabs check`` passes exactly the specs that ``plan`` and ``run`` accept.

Random specs are generated within ±1 mm of every start condition's boundary (and exactly on it):
a must-stay neighbour at the sensing radius, a region touching the workspace boundary with its
agent's link reaching for it, two agents' links touching, a link touching another region, a base
on Definition 1's limit, a region an agent's task sends it to that is just too small for it (in
2D, and in 3D out of reach of its base plane). For each, the verdict of the checks
(:func:`require_valid`) is compared with what planning and execution do without them:
:func:`plan_mission`, then :func:`execute` for a round of 1 µs, whose monitors (independent of
the checks) judge the start, at t = 0. (Within 1 mm of a boundary β_i is 1e-11 and the run may
well fail soon after t = 0: the paper's guarantees need β_i > 0, which is all a start check can
ask.)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ltlabs.abstraction.assumptions import require_valid
from ltlabs.errors import LtlabsError
from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.spec import parse_mission

RNG = np.random.default_rng(20261216)
OFFSETS = [0.0, *RNG.uniform(-1e-3, 1e-3, 3)]


def run_accepts(mission) -> bool:
    """Whether planning succeeds and the run's monitors accept the start (t = 0)."""
    try:
        plan = plan_mission(mission)
    except LtlabsError:
        return False
    short = dataclasses.replace(mission.simulation, max_time_per_round=1e-6, sample_dt=1e-6)
    v = execute(dataclasses.replace(mission, simulation=short), plan).violation
    return v is None or v.time > 0.0 or v.guarantee == "time limit"


def check_accepts(mission) -> bool:
    try:
        require_valid(mission)
    except LtlabsError:
        return False
    return True


def spec(regions, agents, radius=20.0):
    return parse_mission(
        {"workspace": {"radius": radius}, "regions": regions, "agents": agents}, source="x.yaml"
    )


def agent(base, theta=0.0, d_con=14.0, **extra):
    return {"start": {"base": list(base), "joints": [theta]}, "sensing_radius": d_con, **extra}


def neighbour(d):
    # the paper's agents (d̄_B = 1.0 m) 14 m + d apart, must stay connected, d_con = 14 m
    return spec(
        {"p": {"center": [-9, 0], "radius": 4}, "q": {"center": [9, 0], "radius": 4}},
        {
            "a1": agent([-7, 0], connected_to=["a2"], task="F q"),
            "a2": agent([7 + d, 0], task="F p"),
        },
        radius=30.0,
    )


def workspace(d):
    # region p touches the workspace boundary when d = 0; a1's link points at it (‖p_B‖ + d̄_B)
    return spec(
        {"p": {"center": [10, 0], "radius": 4}, "q": {"center": [-8, 0], "radius": 4}},
        {"a1": agent([13, 0], task="F q")},
        radius=14.0 + d,
    )


def collision(d):
    # tips of two links (x = 1.0 m from each base) meet when the bases are 2 m apart
    return spec(
        {"p": {"center": [0, 0], "radius": 5}, "q": {"center": [0, 12], "radius": 4}},
        {"a1": agent([-1, 0], task="F q"), "a2": agent([1 + d, 0], math.pi)},
    )


def intrusion(d):
    # a1's tip at x = 4 + 1 = 5 (p's edge), region r's edge at 5 + d; a1 goes to q
    return spec(
        {
            "p": {"center": [0, 0], "radius": 5},
            "q": {"center": [0, 12], "radius": 4},
            "r": {"center": [9 + d, 0], "radius": 4},
        },
        {"a1": agent([4, 0], task="F q")},
    )


def definition_1(d):
    # ‖p_B − p_k‖ ≤ r_k − d̄_B = 3 (allowed with 1e-9 m of rounding)
    return spec(
        {"p": {"center": [0, 0], "radius": 4}, "q": {"center": [0, 12], "radius": 4}},
        {"a1": agent([3 + d, 0], math.pi, task="F q")},
    )


def region_fit(d):
    # q's goal disc has radius r_q − d̄_B − ε = d (empty for d < 0); a1's task sends it there
    return spec(
        {"p": {"center": [0, 0], "radius": 4}, "q": {"center": [0, 12], "radius": 1.25 + d}},
        {"a1": agent([0, 0], task="F q")},
    )


def region_fit_3d(d):
    # q's centre lies d above the reach of a1's base plane: |z_q − 0| = r_q − d̄_B − ε − d
    return parse_mission(
        {
            "workspace": {"radius": 20.0, "dim": 3},
            "regions": {
                "p": {"center": [0, 0, 0], "radius": 4},
                "q": {"center": [0, 12, 1.75 - d], "radius": 3},
            },
            "agents": {"a1": agent([0, 0, 0], task="F q")},
        },
        source="x.yaml",
    )


@pytest.mark.parametrize("d", OFFSETS)
@pytest.mark.parametrize(
    "build",
    [neighbour, workspace, collision, intrusion, definition_1, region_fit, region_fit_3d],
    ids=lambda f: f.__name__,
)
def test_check_accepts_exactly_what_plan_and_run_accept(build, d):
    m = build(d)
    assert check_accepts(m) == run_accepts(m), (build.__name__, d)
