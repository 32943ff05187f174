"""Predicted start torques (``ltlabs.sim.start_torque``; issue 15).

Independent checks: τ_i at rest in 2-D is −∇_{q_i} Σ_j φ_j (eq. control law with q̇ = 0, no
gravity), so central finite differences of the controller's φ (values only, not its gradient
code) must give the predicted ‖τ_i‖; in a run, the simulator's τ at the first sample (the
compiled kernel) must equal the prediction (the numpy law); a start 0.01 m inside the sensing
radius must predict a torque over the alarm driven by that connectivity pair, and moving the
agent to the margin the prediction names brings the torque to the alarm.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from reference_law import evaluate_reference

from ltlabs.control.controller import TeamController
from ltlabs.planning import plan_mission
from ltlabs.robots.team import build_team
from ltlabs.sim.goals import goal_configurations
from ltlabs.sim.start_torque import predict_plan_start, predict_start_torques
from ltlabs.spec import parse_mission

D_CON = 8.0


#: How far inside d_con the near start is: 14,014 N predicted, over the 10⁴ alarm (0.1 m gives
#: 707 N since the connectivity factor acts within ≈ activation of d_con).
NEAR = 0.01


def _pair_spec(inside: float):
    """Two paper agents that must stay connected, starting ``inside`` m within d_con of each
    other (on the inner side of their regions), and swapping regions (they cross)."""
    half = (D_CON - inside) / 2.0
    return {
        "name": "near-dcon",
        "workspace": {"radius": 14.0, "dim": 2},
        "regions": {
            "west": {"center": [-5.5, 0.0], "radius": 3.5},
            "east": {"center": [5.5, 0.0], "radius": 3.5},
        },
        "simulation": {"torque_alarm": 1e4},
        "agents": {
            "a1": {
                "start": {"base": [-half, 0.0], "joints": [1.5708]},
                "sensing_radius": D_CON,
                "connected_to": ["a2"],
                "task": "F east",
            },
            "a2": {
                "start": {"base": [half, 0.0], "joints": [1.5708]},
                "sensing_radius": D_CON,
                "connected_to": ["a1"],
                "task": "F west",
            },
        },
    }


def _controller(mission):
    team = build_team(mission)
    ctrl = TeamController(team)
    q = team.start_configurations()
    q_now = dict(zip(team.names, q, strict=True))
    sources = {"a1": "west", "a2": "east"}
    targets = {"a1": "east", "a2": "west"}
    goals = goal_configurations(team, q_now, targets, gains=ctrl.gains, seed=0)
    ctrl.start_round(ctrl.round_setup(goals, sources, targets, q_now))
    return ctrl, q


def _fd_torque(ctrl, q, i, h=1e-6):
    """−∇_{q_i} Σ_j φ_j by central differences of the controller's φ (values only)."""
    zero = [np.zeros_like(x) for x in q]
    c0 = np.zeros(ctrl.N)
    out = np.zeros_like(q[i])
    for k in range(q[i].size):
        qp = [x.copy() for x in q]
        qm = [x.copy() for x in q]
        qp[i][k] += h
        qm[i][k] -= h
        fp = evaluate_reference(ctrl, qp, zero, c0).phi.sum()
        fm = evaluate_reference(ctrl, qm, zero, c0).phi.sum()
        out[k] = -(fp - fm) / (2 * h)
    return out


@pytest.mark.parametrize("inside", [2.0, 0.1])
def test_prediction_is_the_finite_difference_torque(inside):
    mission = parse_mission(_pair_spec(inside), source="near")
    ctrl, q = _controller(mission)
    zero = [np.zeros_like(x) for x in q]
    preds = predict_start_torques(ctrl, q, zero, np.zeros(2), 1e5)
    for i, p in enumerate(preds):
        fd = np.linalg.norm(_fd_torque(ctrl, q, i))
        assert p.tau_norm == pytest.approx(fd, rel=1e-4), (p, fd)


def test_start_near_dcon_predicts_a_large_torque_named_by_its_pair():
    far = parse_mission(_pair_spec(2.0), source="far")
    near = parse_mission(_pair_spec(NEAR), source="near")
    alarm = 1e4
    ctrl, q = _controller(near)
    zero = [np.zeros_like(x) for x in q]
    preds = predict_start_torques(ctrl, q, zero, np.zeros(2), alarm)
    ctrl_far, q_far = _controller(far)
    relaxed = predict_start_torques(ctrl_far, q_far, zero, np.zeros(2), alarm)
    for p, r in zip(preds, relaxed, strict=True):
        assert p.tau_norm > alarm and p.over_alarm
        assert p.tau_norm > 50 * r.tau_norm  # the same mission 2 m inside: far smaller
        assert p.driver_kind == "connectivity"
        assert p.driver in ("connectivity a1–a2", "connectivity a2–a1")
        assert p.margin == pytest.approx(NEAR, abs=1e-9)
        assert p.needed_margin is not None and p.needed_margin > p.margin
    # the margin it names: a1 moved toward a2 until d_con − ‖p1 − p2‖ = needed_margin gives
    # ‖τ_a1‖ at the alarm, 1 cm less gives more (finite differences, not the predictor's law)
    p = preds[0]
    for extra, over in ((0.0, None), (-0.01, True)):
        shift = p.needed_margin - p.margin + extra
        q2 = [x.copy() for x in q]
        q2[0][0] += shift  # a1 is west of a2 on the x axis: toward a2
        tau = np.linalg.norm(_fd_torque(ctrl, q2, 0))
        if over is None:
            assert tau == pytest.approx(alarm, rel=1e-3)
        else:
            assert tau > alarm


def test_goal_pull_and_factor_names_on_the_paper_spec():
    from ltlabs.spec import load_mission

    mission = load_mission("specs/paper_cdc2017.yaml")
    k, preds = predict_plan_start(mission, plan_mission(mission))
    assert k == 0 and [p.agent for p in preds] == ["a1", "a2", "a3"]
    assert all(not p.over_alarm and p.needed_margin is None for p in preds)
    # a2 and a3 start 0.929 m inside their connectivity limit (README's conn column)
    # that far inside the connectivity factor 1 − (1 − u)^m is ≈ 1 (docs/control.md): the goal
    # pull drives every agent's start torque, and no margin is named
    assert [p.driver_kind for p in preds] == ["goal pull"] * 3
    assert all(p.margin is None for p in preds)


def test_check_and_plan_print_the_prediction(tmp_path, capsys):
    import yaml

    from ltlabs.cli import main

    spec = tmp_path / "near.yaml"
    spec.write_text(yaml.safe_dump(_pair_spec(NEAR)))
    assert main(["check", str(spec)]) == 0  # advisory: the exit code is the checks'
    out = capsys.readouterr().out
    assert "predicted start torques (round 0" in out
    assert "> alarm 10000; driven by connectivity a1–a2" in out
    assert "would bring it under the alarm" in out
    assert main(["plan", "--torques", str(spec)]) == 0
    assert "driven by connectivity a2–a1" in capsys.readouterr().out
    assert main(["plan", str(spec)]) == 0  # without --torques: no compiled controller loaded
    out = capsys.readouterr().out
    assert "driven by" not in out and "plan --torques" in out


@pytest.mark.slow
def test_run_records_the_prediction_and_it_matches_the_simulated_start(tmp_path):
    from ltlabs.report.summary import summary_dict
    from ltlabs.sim import execute

    spec = copy.deepcopy(_pair_spec(NEAR))
    spec["simulation"]["max_time_per_round"] = 2.0  # the start is what is checked
    mission = parse_mission(spec, source="near")
    plan = plan_mission(mission)
    trace = execute(mission, plan)
    summary = summary_dict(mission, plan, trace)
    first = summary["start_torques"][0]
    assert first["round"] == 0
    for a in first["agents"]:
        sampled = float(np.linalg.norm(trace.tau[a["agent"]][0]))  # compiled kernel at t0
        assert a["tau_norm"] == pytest.approx(sampled, rel=1e-9)
    kinds = [e["kind"] for e in summary["events"]]
    assert "start torque" in kinds
