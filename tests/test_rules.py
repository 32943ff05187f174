"""The domain rules (ltlabs.rules): one Definition-1 test, one goal disc, one pair d_con, one
tolerance, and every stage that decides them reads this module."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ltlabs import rules
from ltlabs.abstraction.assumptions import check_assumptions
from ltlabs.abstraction.system import start_regions
from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

PACKAGE = Path(rules.__file__).parent


def test_membership_at_the_limit_and_one_tolerance_beyond():
    c, r, d = np.array([1.0, -2.0]), 4.0, 1.25
    u = np.array([0.6, 0.8])
    limit = c + u * (r - d)
    assert rules.in_region(limit, c, r, d)
    assert rules.in_region(c + u * (r - d + 0.5 * rules.TOL), c, r, d)
    assert not rules.in_region(c + u * (r - d + 2 * rules.TOL), c, r, d)
    # asking for depth: inside by 0.1 m needs the base 0.1 m further in
    assert not rules.in_region(c + u * (r - d - 0.05), c, r, d, inside=0.1)
    assert rules.in_region(c + u * (r - d - 0.1), c, r, d, inside=0.1)
    # the open disc of the stay factor has no tolerance, and an empty disc holds nothing
    assert not rules.strictly_inside(limit, c, r, d)
    assert rules.strictly_inside(c + u * (r - d - 1e-6), c, r, d)
    assert not rules.strictly_inside(c, c, 1.0, 1.0)
    # vectorised: the same answers row by row
    pts = np.stack([limit, c + u * (r - d + 2 * rules.TOL), c])
    assert rules.in_region(pts, c, r, d).tolist() == [True, False, True]


def test_goal_disc_plane_cut_and_pair_rule():
    assert rules.goal_disc_radius(4.0, 1.0, 0.25) == pytest.approx(2.75)
    # 3-D: a plane 1.65 m from the centre of a ball of radius 2.75 cuts a disc of radius 2.2
    assert rules.goal_disc_radius(4.0, 1.0, 0.25, height_offset=-1.65) == pytest.approx(2.2)
    assert rules.goal_disc_radius(4.0, 1.0, 0.25, height_offset=3.0) == -1.0
    radii = rules.goal_disc_radius(np.array([4.0, 1.0]), 1.0, 0.25)
    assert radii.tolist() == pytest.approx([2.75, -0.25])
    assert rules.pair_d_con(8.0, 6.0) == 6.0
    d = np.array([8.0, 6.0, 7.0])
    assert rules.pair_d_con(d[:, None], d[None, :]).tolist() == [
        [8.0, 6.0, 7.0],
        [6.0, 6.0, 6.0],
        [7.0, 6.0, 7.0],
    ]


def _mission(offset):
    """One agent whose start base is ``offset`` m beyond region A's Definition-1 limit."""
    region = Region("A", (0.0, 0.0), 4.0, frozenset({"a"}))
    agent = AgentSpec("a1", RobotSpec(), (0.0, 0.0), (0.0,), 8.0)
    mission = Mission("m", Workspace(12.0, 2), (region,), (agent,))
    from ltlabs.robots.team import build_team

    d_bar = float(build_team(mission).d_B[0])
    start = (rules.definition1_radius(4.0, d_bar) + offset, 0.0)
    agent = AgentSpec("a1", RobotSpec(), start, (0.0,), 8.0)
    return Mission("m", Workspace(12.0, 2), (region,), (agent,)), d_bar


@pytest.mark.parametrize("offset, inside", [(0.0, True), (0.5e-9, True), (2e-9, False)])
def test_abstraction_and_assumptions_agree_at_the_limit(offset, inside):
    mission, d_bar = _mission(offset)
    assert (start_regions(mission, "a1", d_bar) == {"A"}) is inside
    starts = next(c for c in check_assumptions(mission) if "start in a region" in c.name)
    assert starts.passed is inside


# What the rules module replaced: a Definition-1 radius, goal disc or pair d_con written out
# (``radius - d_B``, ``radius - d_bar``, ``min(... sensing_radius ...)``, ``np.minimum(d_con``).
RECOMPUTED = re.compile(
    r"radius\s*-\s*[\w.\[\]()]*d_?b|radii[^\n]*-\s*[\w.\[\]()]*d_?b"
    r"|min\(\s*[\w.\[\]]*sensing_radius\s*,|min\(d_con\[|np\.minimum\(d_con",
    re.IGNORECASE,
)


def test_no_stage_recomputes_a_rule():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "rules.py":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if RECOMPUTED.search(line.split("#")[0]):
                found.append(f"{path.relative_to(PACKAGE.parent)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


def test_every_stage_reads_the_rules():
    users = {
        "abstraction/system.py",
        "abstraction/assumptions.py",
        "abstraction/feasibility.py",
        "abstraction/placement.py",
        "abstraction/actions.py",
        "control/round.py",
        "robots/team.py",
        "sim/execute.py",
        "sim/goals.py",
        "sim/actions.py",
        "sim/monitors.py",
        "sim/recovery.py",
        "sweep/runs.py",
        "verification/words.py",
    }
    for rel in users:
        assert "from ltlabs import rules" in (PACKAGE / rel).read_text(), rel
