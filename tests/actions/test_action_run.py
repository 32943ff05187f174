"""Executing actions: ``ltlabs run`` on the shipped pick-and-place specs (short CI variants),
checked independently of the run's own monitors: Pinocchio forward kinematics of the stored q
(the trace), the hold's length, Spot's verdict flipping when the actions are taken out of the
trace, and the guarantee ``end effector held`` coming out false when it should."""

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ltlabs.cli import main
from ltlabs.robots import build_robot
from ltlabs.sim.trace import Trace
from ltlabs.spec import load_mission
from ltlabs.verification.check import verify_trace

ROOT = Path(__file__).resolve().parents[2]


def variant(tmp_path, name, **changes):
    """The shipped spec ``name`` with ``changes`` (``actions.pick.duration`` → value)."""
    data = yaml.safe_load((ROOT / "specs" / name).read_text())
    for key, value in changes.items():
        node = data
        *path, last = key.split(".")
        for k in path:
            node = node.setdefault(k, {})
        node[last] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def run(spec, out, capsys):
    code = main(["run", str(spec), "--out", str(out), "--no-animation", "--no-view", "--quiet"])
    capsys.readouterr()
    return code, json.loads((out / "summary.json").read_text())


def fk_errors(mission, trace, rec):
    """‖p_ee − target‖ over the hold, from Pinocchio directly on a freshly built model."""
    agent = mission.agent(rec["agent"])
    robot = build_robot(agent.robot, mission.workspace.dim)
    spec = next(a for a in mission.actions if a.name == rec["action"])
    model = robot.model
    frame = model.getFrameId(spec.end_effector) if spec.end_effector else robot.ee_frame
    data = model.createData()
    t = np.asarray(trace.t)
    sel = np.flatnonzero((t >= rec["t_reach"] - 1e-6) & (t <= rec["t_end"] + 1e-6))
    errs = []
    for q in trace.q[rec["agent"]][sel]:
        pin.framesForwardKinematics(model, data, q)
        p = data.oMf[frame].translation[: mission.workspace.dim]
        errs.append(np.linalg.norm(p - np.asarray(rec["target"])))
    return t[sel], np.array(errs)


def check_holds(mission, trace, summary):
    """Every action of the plan was performed, held for its duration within its tolerance."""
    done = {(r["agent"], r["action"]) for r in summary["actions"]}
    planned = {
        (a, s.partition("@")[2])
        for a, p in summary["plan"]["agents"].items()
        for s in p["prefix"] + p["suffix"]
        if "@" in s
    }
    assert planned <= done
    dt = mission.simulation.sample_dt
    for rec in summary["actions"]:
        target = np.asarray(mission.region(rec["region"]).center) + np.asarray(
            next(a for a in mission.actions if a.name == rec["action"]).reach
        )
        assert np.allclose(rec["target"], target)
        ts, errs = fk_errors(mission, trace, rec)
        assert ts[-1] - ts[0] >= rec["duration"] - 1e-6  # held for the whole duration
        assert np.max(np.diff(ts)) <= dt + 1e-9  # sampled all along
        assert errs.max() <= rec["tolerance"]
        assert errs.max() == pytest.approx(rec["max_error"], abs=2e-6)


@pytest.mark.slow
def test_planar_pick_place_runs_ok_verified_and_held(tmp_path, capsys):
    spec = variant(
        tmp_path,
        "planar_pick_place.yaml",
        **{"actions.pick.duration": 0.5, "actions.place.duration": 0.5},
    )
    code, summary = run(spec, tmp_path / "out", capsys)
    assert code == 0
    assert summary["status"] == "ok"
    assert summary["verification"]["status"] == "satisfied"
    assert summary["actions_held"] is True
    assert "ee_error.png" in summary["files"]
    mission = load_mission(spec)
    trace = Trace.load(tmp_path / "out" / "trace.npz")
    check_holds(mission, trace, summary)
    # Spot's verdict comes from the trace's actions: without them "F (shelf & pick)" fails
    from ltlabs.planning import plan_mission

    plan = plan_mission(mission)
    trace.actions = summary["actions"]
    assert verify_trace(mission, plan, trace)["satisfied"] is True
    trace.actions = []
    assert verify_trace(mission, plan, trace)["satisfied"] is False


def test_end_effector_held_comes_out_false_beyond_the_tolerance():
    """The monitor of the hold: the first sample beyond the tolerance is the violation, and a
    hold cut short is not "held" even within the tolerance."""
    from types import SimpleNamespace as NS

    from ltlabs.sim.actions import ActionRecord, _monitor_holds

    spec = NS(name="pick", tolerance=0.05, duration=1.0)
    actor = NS(agent="arm", region="shelf", frame_name="ee", spec=spec, error=lambda y: y)
    ts = np.arange(0.0, 1.0001, 0.1) + 5.0

    def hold(errors, t_until=ts):
        run = NS(violation=None)
        rec = ActionRecord("arm", "pick", "shelf", 0, 0.0, 5.0, 5.0, 1.0, [0.0, 0.0], 0.05, "ee")
        _monitor_holds(run, [actor], [rec], np.asarray(t_until), list(errors), 5.0)
        return run.violation, rec

    ok = np.full(ts.size, 0.049)
    v, rec = hold(ok)
    assert v is None and rec.held and rec.max_error == pytest.approx(0.049)
    bad = ok.copy()
    bad[4] = bad[7] = 0.051
    v, rec = hold(bad)
    assert not rec.held and v.guarantee == "end effector held"
    assert v.time == pytest.approx(5.4) and v.agent == "arm"
    assert "0.0510 m from the target (> tolerance 0.05 m) 0.400 s into the hold" in v.message
    v, rec = hold(ok[:6], ts[:6])  # stopped after 0.5 s of a 1 s hold
    assert v is None and not rec.held


@pytest.mark.slow
def test_tiago_pick_short_variant(tmp_path, capsys):
    # the CI variant of specs/tiago_pick_place.yaml: TIAGo alone, one short pick near its arm's
    # rest pose (wrist_ft_tool_link at (0.108, -0.801, 0.707) from the base at q = 0)
    data = {
        "name": "tiago-pick-ci",
        "workspace": {"radius": 8.0, "dim": 3},
        "regions": {"shelf": {"center": [0.0, 0.0, 0.0], "radius": 3.0}},
        "actions": {
            "pick": {"regions": ["shelf"], "reach": [0.15, -0.7, 0.8], "duration": 0.5},
        },
        "agents": {
            "t": {
                "robot": {"example": "tiago_no_hand"},
                "start": {"base": [0.0, 0.0, 0.0], "joints": [0.0] * 9},
                "sensing_radius": 6.0,
                "task": "F pick",
            }
        },
        "simulation": {"friction": {"t": 0.3}, "max_time_per_round": 60},
    }
    spec = tmp_path / "tiago_pick.yaml"
    spec.write_text(yaml.safe_dump(data))
    code, summary = run(spec, tmp_path / "out", capsys)
    assert code == 0, summary.get("violation")
    assert summary["status"] == "ok"
    assert summary["verification"]["status"] == "satisfied"
    (rec,) = summary["actions"]
    assert rec["frame"] == "wrist_ft_tool_link" and rec["held"]
    check_holds(load_mission(spec), Trace.load(tmp_path / "out" / "trace.npz"), summary)
