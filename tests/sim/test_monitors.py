"""The monitors catch what they claim to, on hand-made configurations of the paper's team."""

import numpy as np
import pytest

from ltlabs.control import TeamController
from ltlabs.sim import build_team
from ltlabs.sim.monitors import Monitor

SRC = {"a1": "pi1", "a2": "pi2", "a3": "pi1"}
TGT = {"a1": "pi2", "a2": "pi1", "a3": "pi3"}


def _check(mission, bases, joints=(0.0, 0.0, 0.0), V=(1.0, 1.0)):
    ctrl = TeamController(build_team(mission))
    robots = ctrl.robots
    ctrl.set_round(None, SRC, TGT)
    mon = Monitor(ctrl)
    mon.new_round(SRC, TGT)
    q = [r.q_from(b, (j,)) for r, b, j in zip(robots, bases, joints, strict=True)]
    zero = [np.zeros(3)] * 3
    out = None
    for v in V:
        ev = ctrl.evaluate(q, zero, np.zeros(3))
        out = mon.check(0.0, ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability, v)
    return out


START = ((-3.0, -4.0), (3.0, -4.0), (-4.0, -5.0))


def test_start_is_clean(paper_mission):
    res = _check(paper_mission, START, (0.785398, 0.0, -2.356194))
    assert res.violation is None
    # the closest pair at the start: the bases of a1 and a3, 1.414 − 0.6 m apart
    assert np.isclose(res.min_clearance, np.hypot(1, 1) - 0.6, atol=1e-6)
    # a2–a3 are 7.07 m apart, d_con = 8
    assert np.isclose(res.min_connectivity_margin, 8 - np.hypot(7, 1), atol=1e-9)


@pytest.mark.parametrize(
    ("bases", "joints", "V", "guarantee", "agent"),
    [
        # a3's link points at a1's base, 0.9 m away: the ellipsoids overlap
        (
            ((-3.0, -4.0), (3.0, -4.0), (-3.9, -4.0)),
            (1.57, 0.0, 0.0),
            (1.0,),
            "inter-agent collision",
            "a1",
        ),
        # a2 moved 9 m from a1: connectivity lost
        (
            ((-3.0, -4.0), (6.0, -4.0), (-4.0, -5.0)),
            (0.78, 0.0, -2.36),
            (1.0,),
            "connectivity",
            "a1",
        ),
        # a1's link reaches into pi3 (not its current nor its target)
        (
            ((-3.0, 1.2), (3.0, -4.0), (-4.0, -5.0)),
            (1.57, 0.0, -2.36),
            (1.0,),
            "region intrusion",
            "a1",
        ),
        # a1's base 11.5 m from the centre: ‖p_B‖ + d̄_B = 12.5 m ≥ r0 = 12 m
        (
            ((-11.5, 0.0), (3.0, -4.0), (-4.0, -5.0)),
            (0.0, 0.0, -2.36),
            (1.0,),
            "workspace boundary",
            "a1",
        ),
        # V increased between two samples of one round
        ((START), (0.78, 0.0, -2.36), (1.0, 1.1), "lyapunov", "team"),
    ],
)
def test_violations_are_reported(paper_mission, bases, joints, V, guarantee, agent):
    res = _check(paper_mission, bases, joints, V)
    assert res.violation is not None
    assert res.violation.guarantee == guarantee
    assert res.violation.agent == agent


def test_unsaturated_skipped_pair_is_reported(paper_mission):
    # a3 moved beyond the sensing radius of a1 (8.32 m; d_con = 8), still near a2: the controller
    # skips its pairs with a1 as saturated. With the activation distances forced far beyond what
    # the robots' reach allows (and Δ̄ far above every barrier value), those skipped factors are
    # < 1: the monitor says so.
    bases = (START[0], START[1], (4.0, 0.5))
    ctrl = TeamController(build_team(paper_mission))
    robots = ctrl.robots
    ctrl.set_round(None, SRC, TGT)
    ctrl.inter_act = ctrl.inter_act * 100.0
    ctrl.inter_bar = ctrl.inter_bar * 1e30
    mon = Monitor(ctrl)
    mon.new_round(SRC, TGT)
    q = [r.q_from(b, (j,)) for r, b, j in zip(robots, bases, (0.785, 0.0, -2.356), strict=True)]
    ev = ctrl.evaluate(q, [np.zeros(3)] * 3, np.zeros(3))
    res = mon.check(0.0, ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability, 1.0)
    assert res.violation is not None and res.violation.guarantee == "decentralization"
    # with the activation distances the controller computed, nothing is reported
    ctrl = TeamController(build_team(paper_mission))
    ctrl.set_round(None, SRC, TGT)
    mon = Monitor(ctrl)
    mon.new_round(SRC, TGT)
    ev = ctrl.evaluate(q, [np.zeros(3)] * 3, np.zeros(3))
    res = mon.check(0.0, ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability, 1.0)
    assert res.violation is None
