"""The team's one Pinocchio model (ltlabs.robots.team_model): its coordinate layout is the team's
concatenation and one ``pin.aba`` on it equals ``pin.aba`` on every agent's own model (the
independent check: Pinocchio's forward dynamics of each robot alone, default convention)."""

import numpy as np
import pinocchio as pin
import pytest
from robot_oracles import tiago_urdf

from ltlabs.robots import build_robot
from ltlabs.robots.team_model import TeamDynamics
from ltlabs.spec.model import LinkSpec, RobotSpec

KINDS = {
    "paper": (RobotSpec(model="paper"), 2),
    "planar2": (RobotSpec(model="planar_arm", links=(LinkSpec(0.6, 1.0, 0.06),) * 2), 2),
    "planar3": (
        RobotSpec(
            model="planar_arm",
            links=(LinkSpec(0.5, 1.0, 0.06), LinkSpec(0.4, 0.6, 0.05), LinkSpec(0.3, 0.4, 0.04)),
        ),
        2,
    ),
    "spatial": (RobotSpec(model="spatial_arm", base_height=0.3), 3),
    "tiago_no_hand": (RobotSpec(model="urdf", urdf=tiago_urdf("tiago_no_hand.urdf")), 3),
}

TEAMS = {
    "paper x5": ["paper"] * 5,
    "mixed": ["paper", "planar2", "spatial", "planar3", "tiago_no_hand", "paper", "spatial"],
    "one tiago": ["tiago_no_hand"],
}


def _team(kinds):
    robots = [build_robot(*KINDS[k]) for k in kinds]
    q_off = np.concatenate([[0], np.cumsum([r.nq for r in robots])])
    return robots, q_off


@pytest.mark.parametrize("max_coords", [None, 12])
@pytest.mark.parametrize("team", list(TEAMS))
def test_one_team_aba_equals_aba_of_every_agent(team, max_coords):
    """One model for the team (None: the default block size holds these teams) and blocks of at
    most 12 coordinates (several ABA calls, an agent larger than a block alone in its own)."""
    robots, q_off = _team(TEAMS[team])
    dyn = TeamDynamics(robots, q_off, max_coords)
    assert sum(m.nq for m in dyn.models) == sum(m.nv for m in dyn.models) == q_off[-1]
    if max_coords is None:
        assert len(dyn.blocks) == 1
    else:  # a block over the limit holds one agent (TIAGo: 11 coordinates, spatial arm 5)
        for m in dyn.models:
            agents = {name.split("/")[0] for name in list(m.names)[1:]}
            assert m.nq <= max_coords or len(agents) == 1
        assert len(dyn.blocks) > 1 or len(robots) == 1
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-3.0, 3.0, q_off[-1])
        v = rng.normal(scale=2.0, size=q_off[-1])
        tau = rng.normal(scale=20.0, size=q_off[-1])
        ddq = dyn.forward_dynamics(q, v, tau).copy()
        for i, r in enumerate(robots):
            sl = slice(q_off[i], q_off[i + 1])
            own = pin.aba(r.model, r.model.createData(), q[sl], v[sl], tau[sl])
            scale = max(1.0, float(np.max(np.abs(own))))
            assert np.max(np.abs(ddq[sl] - own)) <= 1e-10 * scale, (team, i)


def test_team_layout_is_the_concatenation_of_the_agents():
    """Every joint of agent i, by name, sits at q_off[i] + its own index (the names are
    prefixed with the agent's index)."""
    robots, q_off = _team(TEAMS["mixed"])
    (model,) = TeamDynamics(robots, q_off).models
    for i, r in enumerate(robots):
        for j in range(1, r.model.njoints):
            team_joint = model.joints[model.getJointId(f"{i}/{r.model.names[j]}")]
            assert team_joint.idx_q == q_off[i] + r.model.joints[j].idx_q
            assert team_joint.idx_v == q_off[i] + r.model.joints[j].idx_v


def test_gravity_acts_on_the_team_as_on_each_agent():
    """At rest with τ = 0 the team's q̈ is each agent's free fall under its own gravity
    (−M⁻¹ g from crba and computeGeneralizedGravity of the agent's model)."""
    robots, q_off = _team(["spatial", "tiago_no_hand", "spatial"])
    dyn = TeamDynamics(robots, q_off)
    q = np.random.default_rng(1).uniform(-1.0, 1.0, q_off[-1])
    ddq = dyn.forward_dynamics(q, np.zeros_like(q), np.zeros_like(q)).copy()
    for i, r in enumerate(robots):
        sl = slice(q_off[i], q_off[i + 1])
        d = r.model.createData()
        M = pin.crba(r.model, d, q[sl])
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(r.model, d, q[sl])
        assert np.allclose(M @ ddq[sl], -g, rtol=1e-9, atol=1e-9)
        assert np.any(np.abs(g) > 1e-3)  # the check has something to check
