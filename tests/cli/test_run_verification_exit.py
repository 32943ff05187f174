"""``ltlabs run`` exits 3 with status ``verification failed`` when every monitored guarantee held
but Spot does not accept the executed run (issue 15: it used to print "execution: ok" and exit 0).

The case of the issue: a1 starts exactly on its Definition-1 edge of ``home`` (‖p_B‖ = r − d̄_B,
so the controller can give it no stay factor: event "stay unguaranteed") with task ``G home`` and
q̇(0) = 1 m/s pointing out of the region, while a2 moves. A spec can only bound random initial
velocities (``simulation.initial_velocity``), so the test sets this one velocity on the
perturbation (the only thing replaced; planning, simulation and Spot are the real ones).
Independent check of the premise: a1's base leaves the disc in the saved trace (Pinocchio FK of
the trace's q), and Spot's verdict in summary.json names a1.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
import yaml

from ltlabs.cli import main
from ltlabs.sim.perturbation import Perturbation

HOME_R = 3.0  # Definition 1 for the paper agent (d̄_B = 1 m): ‖p_B‖ ≤ 2 m


def _spec(a1_base):
    return {
        "name": "edge",
        "workspace": {"radius": 12.0, "dim": 2},
        "regions": {
            "home": {"center": [0.0, 0.0], "radius": HOME_R},
            "west": {"center": [-7.0, 0.0], "radius": 3.0},
            "north": {"center": [0.0, 7.5], "radius": 3.0},
        },
        "agents": {
            "a1": {
                "start": {"base": list(a1_base), "joints": [0.0]},
                "sensing_radius": 8.0,
                "task": "G home",
            },
            "a2": {
                "start": {"base": [-7.0, 0.0], "joints": [0.0]},
                "sensing_radius": 8.0,
                "task": "F north",
            },
        },
    }


def _outward(monkeypatch, speed):
    def initial_velocities(self):
        out = [np.zeros(n) for n in self.n]
        out[0][0] = speed  # a1's base x: out of `home` from (2, 0)
        return out

    monkeypatch.setattr(Perturbation, "initial_velocities", initial_velocities)


def _run(tmp_path, spec, capsys, *extra):
    path = tmp_path / "edge.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "out"
    rc = main(["run", str(path), "--out", str(out), "--no-animation", "--quiet", *extra])
    return rc, capsys.readouterr(), out


def _left_home(out):
    """Largest ‖p_B,a1‖ − (r − d̄_B) over the saved samples, from Pinocchio's FK of q."""
    from ltlabs.robots.builtin import build_builtin
    from ltlabs.spec.model import RobotSpec

    robot = build_builtin(RobotSpec(), 2)
    data = np.load(out / "trace.npz", allow_pickle=False)
    fid = robot.model.getFrameId("base")
    dist = []
    for q in data["q__a1"]:
        pin.framesForwardKinematics(robot.model, robot.data, q)
        dist.append(np.linalg.norm(robot.data.oMf[fid].translation[:2]))
    return max(dist) - (HOME_R - robot.d_B_bar)


@pytest.mark.slow
def test_run_whose_verification_fails_exits_3(tmp_path, capsys, monkeypatch):
    _outward(monkeypatch, 1.0)
    rc, cap, out = _run(tmp_path, _spec((2.0, 0.0)), capsys)
    summary = json.loads((out / "summary.json").read_text())
    # premise: no monitored guarantee broke, and a1 really left home (independently of Spot)
    assert summary["violation"] is None
    assert all(r["status"] == "ok" for r in summary["rounds"])
    assert _left_home(out) > 0.01
    # the verdict: Spot rejects a1's task, and the run says so everywhere
    assert summary["verification"]["agents"]["a1"]["status"] == "violated"
    assert summary["status"] == "verification failed"
    assert rc == 3
    assert "execution: verification failed" in cap.out
    assert "execution: ok" not in cap.out
    assert "verification (Spot): a1 violated" in cap.out
    assert "ltlabs: verification failed" in cap.err
    log = (out / "run.log").read_text()
    assert "execution: verification failed" in log and "exit code 3" in log


@pytest.mark.slow
def test_run_json_reports_verification_failed(tmp_path, capsys, monkeypatch):
    _outward(monkeypatch, 1.0)
    rc, cap, _out = _run(tmp_path, _spec((2.0, 0.0)), capsys, "--json")
    assert rc == 3
    assert json.loads(cap.out)["status"] == "verification failed"


@pytest.mark.slow
def test_good_run_still_exits_0(tmp_path, capsys):
    """The same mission started at rest 0.5 m inside: stays, verified, exit 0."""
    rc, cap, out = _run(tmp_path, _spec((1.5, 0.0)), capsys)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verification"]["status"] == "satisfied"
    assert summary["status"] == "ok" and rc == 0
    assert "execution: ok" in cap.out


def test_run_status_needs_spot_to_accept():
    """run_status: ``ok`` only when Spot accepted; a monitored failure keeps its own status."""
    from types import SimpleNamespace

    from ltlabs.report.summary import run_status

    ok_round = SimpleNamespace(status="ok")
    trace = SimpleNamespace(violation=None, rounds=[ok_round], partial=False)
    assert run_status(trace, {"status": "satisfied"}) == "ok"
    assert run_status(trace, {"status": "violated"}) == "verification failed"
    assert run_status(trace, {"status": "incomplete"}) == "verification failed"
    trace.rounds = [SimpleNamespace(status="timeout")]
    assert run_status(trace, {"status": "incomplete"}) == "timeout"
