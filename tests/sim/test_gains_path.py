"""Gains.resolve: a run's controller parameters are resolved once and every stage of the run
reads the same ones (issue 20: ``execute(gains=...)`` used to place goals with its own ε but
plan, place and check with the mission's)."""

import numpy as np
import pytest

from ltlabs import rules
from ltlabs.abstraction.placement import place_round
from ltlabs.control.params import Gains, with_gains
from ltlabs.errors import SpecError
from ltlabs.sim import goal_configurations
from ltlabs.sim.execute import Execution

TARGETS = {"a1": "pi2", "a2": "pi1", "a3": "pi3"}


def test_resolve_defaults_overrides_and_unknown_names(paper_mission):
    m = paper_mission
    assert Gains.resolve(m) is m.controller
    g = Gains.resolve(m, epsilon=0.6)
    assert g.epsilon == 0.6 and g.k == m.controller.k and m.controller.epsilon == 0.25
    assert Gains.resolve(m, g) is g and Gains.resolve(m, g, k=3.0).epsilon == 0.6
    with pytest.raises(SpecError, match=r"controller\.epsilom"):
        Gains.resolve(m, epsilom=0.6)
    assert with_gains(m, m.controller) is m and with_gains(m, g).controller is g


def test_a_run_with_its_own_gains_places_and_plans_with_one_epsilon(paper_mission):
    m = paper_mission
    g = Gains.resolve(m, epsilon=0.6)
    run = Execution(m, gains=g)
    # one set of gains: the run's mission (what replanning, placement and the assumption
    # checks read), the team's mission (what goal synthesis reads) and the controller
    assert run.mission.controller is g
    assert run.team.mission.controller is g
    assert run.ctrl.gains is g
    q = dict(zip(run.names, run.q, strict=True))
    goals = goal_configurations(run.team, q, TARGETS)  # no gains given: the run's
    for a, r in zip(run.names, run.team.robots, strict=True):
        reg = m.region(TARGETS[a])
        # ε = 0.6 inside the Definition-1 disc, not the mission's 0.25
        depth = rules.depth(r.base_position(goals[a]), reg.center, reg.radius, r.d_B_bar)
        assert depth >= 0.6 - rules.TOL
    # the planner's whole-round placement of the run's mission uses the same discs
    d_bar = dict(zip(run.names, run.team.d_B, strict=True))
    placed = place_round(run.mission, d_bar, TARGETS)
    assert placed.ok
    for a in run.names:
        reg = m.region(TARGETS[a])
        depth = rules.definition1_radius(reg.radius, d_bar[a]) - np.linalg.norm(
            placed.bases[a] - np.asarray(reg.center[:2])
        )
        assert depth >= 0.6 - rules.TOL
    # and without gains the run keeps the mission itself (its caches)
    assert Execution(m).mission is m
