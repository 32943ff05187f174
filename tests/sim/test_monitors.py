"""The monitors catch what they claim to, on hand-made configurations of the paper's team."""

import numpy as np
import pytest

from ltlabs.control import TeamController
from ltlabs.sim import build_team
from ltlabs.sim.monitors import GUARANTEES, Monitor

SRC = {"a1": "pi1", "a2": "pi2", "a3": "pi1"}
TGT = {"a1": "pi2", "a2": "pi1", "a3": "pi3"}


def _check(mission, bases, joints=(0.0, 0.0, 0.0), V=(1.0, 1.0)):
    ctrl = TeamController(build_team(mission))
    robots = ctrl.robots
    ctrl.start_round(ctrl.round_setup(None, SRC, TGT))
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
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
    ctrl.start_round(ctrl.round_setup(None, SRC, TGT))
    ctrl.inter_act = ctrl.inter_act * 100.0
    ctrl.inter_bar = ctrl.inter_bar * 1e30
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    q = [r.q_from(b, (j,)) for r, b, j in zip(robots, bases, (0.785, 0.0, -2.356), strict=True)]
    ev = ctrl.evaluate(q, [np.zeros(3)] * 3, np.zeros(3))
    res = mon.check(0.0, ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability, 1.0)
    assert res.violation is not None and res.violation.guarantee == "decentralization"
    # with the activation distances the controller computed, nothing is reported
    ctrl = TeamController(build_team(paper_mission))
    ctrl.start_round(ctrl.round_setup(None, SRC, TGT))
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    ev = ctrl.evaluate(q, [np.zeros(3)] * 3, np.zeros(3))
    res = mon.check(0.0, ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability, 1.0)
    assert res.violation is None


def _samples(mission, bases_from, bases_to, joints, T):
    """T samples of the paper team moving on straight lines from ``bases_from`` to
    ``bases_to`` (joints fixed): the controller's link poses, bases, β, det J Jᵀ per sample."""
    ctrl = TeamController(build_team(mission))
    ctrl.start_round(ctrl.round_setup(None, SRC, TGT))
    zero = [np.zeros(3)] * 3
    rows = []
    for s in np.linspace(0.0, 1.0, T):
        bases = [
            (1 - s) * np.array(a) + s * np.array(b)
            for a, b in zip(bases_from, bases_to, strict=True)
        ]
        q = [r.q_from(b, (j,)) for r, b, j in zip(ctrl.robots, bases, joints, strict=True)]
        ev = ctrl.evaluate(q, zero, np.zeros(3))
        rows.append((ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability))
    return ctrl, [np.array(x) for x in zip(*rows, strict=True)]


def _loop(ctrl, ts, arrays, V, prev_V=None):
    """The sample-by-sample reference: Monitor.check on each sample until the first violation."""
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    mon.prev_V = prev_V
    best, margin = np.inf, np.inf
    for k, t in enumerate(ts):
        chk = mon.check(t, *(a[k] for a in arrays), V[k])
        best, margin = min(best, chk.min_clearance), min(margin, chk.min_connectivity_margin)
        if chk.violation is not None:
            return best, margin, chk.violation, k
    return best, margin, None, len(ts) - 1


def _coal_min_clearance(ctrl, mon, centers, rotations):
    """Brute force: coal's clearance of every monitored link pair at every sample."""
    from ltlabs.geometry import Ellipsoid, clearance

    return min(
        clearance(
            Ellipsoid(ctrl.semi[a], rotations[t, a], centers[t, a]),
            Ellipsoid(ctrl.semi[b], rotations[t, b], centers[t, b]),
        )
        for t in range(len(centers))
        for a, b in zip(mon.pa, mon.pb, strict=True)
    )


@pytest.mark.parametrize(
    ("to", "joints", "V_step", "guarantee"),
    [
        # every agent stays clean: the minima of every sample
        (((-2.0, -3.0), (2.0, -3.5), (-5.0, -5.5)), (0.785398, 0.0, -2.356194), -1.0, None),
        # a3 drives its link into a1's base half-way
        (
            ((-3.0, -4.0), (3.0, -4.0), (-3.9, -4.0)),
            (1.57, 0.0, 0.0),
            -1.0,
            "inter-agent collision",
        ),
        # a2 drives away from a1 beyond d_con
        (((-3.0, -4.0), (6.0, -4.0), (-4.0, -5.0)), (0.78, 0.0, -2.36), -1.0, "connectivity"),
        # V rises from the first sample on
        (((-2.0, -3.0), (2.0, -3.5), (-5.0, -5.5)), (0.785398, 0.0, -2.356194), 1.0, "lyapunov"),
        # the team drives down to the workspace's edge (‖p_B‖ + d̄_B ≥ r0 = 12)
        (
            ((-3.0, -11.0), (3.0, -11.0), (-4.0, -12.0)),
            (0.785398, 0.0, -2.356194),
            -1.0,
            "workspace boundary",
        ),
        # the team drives up until a1's link reaches into pi3 (neither its source nor its target)
        (((-3.0, 3.0), (3.0, 1.0), (-4.0, -1.0)), (1.57, 0.0, -2.36), -1.0, "region intrusion"),
    ],
)
@pytest.mark.parametrize("chunk", [32, 4])
@pytest.mark.parametrize("trust_beta", [True, False])
def test_batch_check_agrees_with_the_sample_loop(
    paper_mission, to, joints, V_step, guarantee, chunk, trust_beta, monkeypatch
):
    """Monitor.check_samples ends at the sample where Monitor.check first reports a violation,
    with the same violation, and its minima are those of the samples up to there: the
    clearance equal to coal's over every pair and sample (brute force). With chunks of 4 of the
    25 samples the violation lies in a later chunk than the first. With the controller's β
    replaced by 1 (a controller whose barrier misses the breach) the monitors' own screens must
    still find it: β ≤ 0 is not what catches the collision, workspace or region breach."""
    from ltlabs.sim import monitors

    monkeypatch.setattr(monitors, "SCREEN_CHUNK", chunk)
    ctrl, arrays = _samples(paper_mission, START, to, joints, 25)
    if not trust_beta:
        arrays[3] = np.ones_like(arrays[3])
    ts = np.linspace(0.0, 2.4, 25)
    V = 100.0 + V_step * np.arange(25)
    best, margin, viol, end = _loop(ctrl, ts, arrays, V)
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    got = mon.check_samples(ts, *arrays, V)
    assert got.end == end
    assert (got.violation is None) == (guarantee is None) == (viol is None)
    if guarantee is not None:
        assert got.violation == viol and viol.guarantee == guarantee
        assert 0 < end < 24 or guarantee == "lyapunov"
    assert got.min_connectivity_margin == pytest.approx(margin, abs=1e-12)
    assert got.min_clearance == pytest.approx(best, abs=1e-12)
    coal_min = _coal_min_clearance(ctrl, mon, arrays[0][: end + 1], arrays[1][: end + 1])
    assert got.min_clearance == pytest.approx(coal_min, abs=1e-9)
    assert mon.prev_V == V[end]


def test_batch_check_compares_V_with_the_previous_batch(paper_mission):
    """V of a batch's first sample is checked against the last sample of the batch before."""
    ctrl, arrays = _samples(paper_mission, START, START, (0.785398, 0.0, -2.356194), 3)
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    assert mon.check_samples(np.zeros(3), *arrays, np.array([5.0, 4.0, 3.0])).violation is None
    got = mon.check_samples(np.ones(3), *arrays, np.array([3.5, 3.0, 2.0]))
    assert got.end == 0 and got.violation.guarantee == "lyapunov"


@pytest.mark.parametrize(("kind", "dim"), [("planar_arm", 2), ("spatial_arm", 3), ("paper", 2)])
def test_model_manipulability_and_kinetic_energy_are_pinocchios(kind, dim):
    """det J Jᵀ on the task rows against Pinocchio's computeFrameJacobian, ½ q̇ᵀ M q̇ against
    Pinocchio's computeKineticEnergy, at random configurations."""
    import pinocchio as pin

    from ltlabs.robots import build_robot
    from ltlabs.sim.monitors import kinetic_energies, model_manipulability
    from ltlabs.spec.model import RobotSpec

    robot = build_robot(RobotSpec(model=kind), dim)
    rng = np.random.default_rng(7)
    Q = rng.uniform(-2.0, 2.0, (6, robot.nq))
    dQ = rng.normal(size=(6, robot.nq))
    rows = list(robot.task_rows)
    want_det, want_kin = [], []
    for q, v in zip(Q, dQ, strict=True):
        data = robot.model.createData()
        J = pin.computeFrameJacobian(
            robot.model, data, q, robot.ee_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[rows]
        want_det.append(np.linalg.det(J @ J.T))
        want_kin.append(pin.computeKineticEnergy(robot.model, robot.model.createData(), q, v))
    np.testing.assert_allclose(model_manipulability(robot, Q), want_det, rtol=1e-10, atol=1e-12)
    # the robot's own definition of the value (Robot.manipulability, with its gradient)
    own = [robot.manipulability(q)[0] for q in Q]
    np.testing.assert_allclose(model_manipulability(robot, Q), own, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(kinetic_energies(robot, Q, dQ), want_kin, rtol=1e-12)


def test_batch_check_sees_a_staying_agent_leave_its_region(paper_mission):
    """a2 should stay in pi2 (the monitors' round: source = target) and drifts out of its
    Definition-1 disc (‖p_B − c‖ ≤ r − d̄_B = 3 m): the batch ends where the sample loop first
    reports "stay in region". The controller's round moves a2 (no stay factor in β), so β stays
    positive and only the stay condition can end the batch."""
    stay_src = {"a1": "pi1", "a2": "pi2", "a3": "pi1"}
    stay_tgt = {"a1": "pi2", "a2": "pi2", "a3": "pi3"}
    ctrl = TeamController(build_team(paper_mission))
    ctrl.start_round(ctrl.round_setup(None, SRC, TGT))
    joints = (0.785398, 0.0, -2.356194)
    rows = []
    for x in np.linspace(3.5, 2.5, 20):  # a2 from 2.5 m to 3.5 m left of pi2's centre (6, -4)
        bases = (START[0], (x, -4.0), START[2])
        q = [r.q_from(b, (j,)) for r, b, j in zip(ctrl.robots, bases, joints, strict=True)]
        ev = ctrl.evaluate(q, [np.zeros(3)] * 3, np.zeros(3))
        rows.append((ev.centers, ev.rotations, ev.base, ev.beta, ev.manipulability))
    arrays = [np.array(x) for x in zip(*rows, strict=True)]
    assert np.all(arrays[3] > 0.0)
    ts, V = np.linspace(0.0, 1.0, 20), np.full(20, 10.0)
    monitors = []
    for _ in range(2):
        mon = Monitor(ctrl)
        mon.start_round(ctrl.round)
        mon.stays = ctrl.round_setup(None, stay_src, stay_tgt).stays
        monitors.append(mon)
    loop, batch = monitors
    for k in range(20):
        want = loop.check(ts[k], *(a[k] for a in arrays), V[k]).violation
        if want is not None:
            break
    assert want is not None and want.guarantee == "stay in region" and want.agent == "a2"
    got = batch.check_samples(ts, *arrays, V)
    assert got.end == k > 0 and got.violation == want


def _agree(ctrl, ts, arrays, V):
    """Monitor.check sample by sample and Monitor.check_samples on the same trace: the same end
    sample, violation and minima (returned)."""
    best, margin, viol, end = _loop(ctrl, ts, arrays, V)
    mon = Monitor(ctrl)
    mon.start_round(ctrl.round)
    got = mon.check_samples(ts, *arrays, V)
    assert (got.end, got.violation) == (end, viol)
    assert got.min_clearance == pytest.approx(best, abs=1e-12)
    assert got.min_connectivity_margin == pytest.approx(margin, abs=1e-12)
    return got


@pytest.mark.parametrize(
    ("column", "agent", "value", "guarantee"),
    [(4, 1, 1e-12, "singularity"), (3, 2, 0.0, "beta positive"), (3, 0, -1.0, "beta positive")],
)
def test_both_paths_report_singularity_and_beta(paper_mission, column, agent, value, guarantee):
    """det J Jᵀ ≤ SINGULAR or β_i ≤ 0 from sample 10 of a clean trace on: both paths end at
    sample 10 with that guarantee and agent."""
    ctrl, arrays = _samples(paper_mission, START, START, (0.785398, 0.0, -2.356194), 16)
    arrays[column][10:, agent] = value
    ts, V = np.linspace(0.0, 1.5, 16), 100.0 - np.arange(16.0)
    got = _agree(ctrl, ts, arrays, V)
    assert got.end == 10 and got.violation.guarantee == guarantee
    assert got.violation.agent == ctrl.team.names[agent]


@pytest.mark.parametrize("spec", ["planar_arms", "spatial_arms_3d"])
def test_both_paths_report_a_self_collision(spec):
    """From sample 6 of a trace standing at the start, the second link of the first monitored
    self-collision pair is moved onto the first one (a fold the arm cannot do, so only the
    geometry decides): both paths report "self collision" of that agent at sample 6."""
    from pathlib import Path

    from ltlabs import rules
    from ltlabs.spec import load_mission

    mission = load_mission(Path(__file__).parents[2] / "specs" / f"{spec}.yaml")
    ctrl = TeamController(build_team(mission))
    team = ctrl.team
    q = team.start_configurations()
    home = {  # every agent stays in the region it starts in (Definition 1)
        a: next(
            r.name
            for r in mission.regions
            if rules.in_region(team.robots[i].base_position(q[i]), r.center, r.radius, team.d_B[i])
        )
        for i, a in enumerate(team.names)
    }
    ctrl.start_round(ctrl.round_setup(None, home, home, dict(zip(team.names, q, strict=True))))
    ev = ctrl.evaluate(q, [np.zeros_like(x) for x in q], np.zeros(team.N))
    man = [r.manipulability(x)[0] for r, x in zip(team.robots, q, strict=True)]
    one = (ev.centers, ev.rotations, ev.base, ev.beta, man)
    arrays = [np.repeat(np.asarray(x, float)[None], 10, 0) for x in one]
    a, b = int(team.self_a[0]), int(team.self_b[0])
    arrays[0][6:, b] = arrays[0][6:, a]
    ts, V = np.arange(10) / 10.0, 100.0 - np.arange(10.0)
    got = _agree(ctrl, ts, arrays, V)
    assert got.end == 6 and got.violation.guarantee == "self collision"
    assert got.violation.agent == team.names[int(team.link_agent[a])]


#: where each guarantee of monitors.GUARANTEES is broken on purpose and both paths compared
BROKEN_BY = {
    "inter-agent collision": "test_batch_check_agrees_with_the_sample_loop",
    "connectivity": "test_batch_check_agrees_with_the_sample_loop",
    "lyapunov": "test_batch_check_agrees_with_the_sample_loop",
    "workspace boundary": "test_batch_check_agrees_with_the_sample_loop",
    "region intrusion": "test_batch_check_agrees_with_the_sample_loop",
    "singularity": "test_both_paths_report_singularity_and_beta",
    "beta positive": "test_both_paths_report_singularity_and_beta",
    "stay in region": "test_batch_check_sees_a_staying_agent_leave_its_region",
    "decentralization": "test_unsaturated_skipped_pair_is_reported",
    "self collision": "test_both_paths_report_a_self_collision",
}


def test_every_guarantee_has_a_trace_that_breaks_it():
    """A guarantee added to the registry without a trace that breaks it fails here."""
    from ltlabs.sim import monitors

    names = {n for g in monitors.GUARANTEES for n in g.names}
    assert names <= set(BROKEN_BY), sorted(names - set(BROKEN_BY))


@pytest.mark.parametrize("entry", range(len(GUARANTEES)))
def test_each_guarantee_is_evaluated_by_both_paths(paper_mission, entry, monkeypatch):
    """Entry ``entry`` of the registry replaced by a check that breaks at sample 5 (and only
    there) of a clean trace: the sample-by-sample check and the batch both report it, the batch
    from a later window than the first (windows of 4). A guarantee that only one of the two
    paths evaluated would be missing from the other."""
    from ltlabs.sim import monitors
    from ltlabs.sim.trace import Violation

    def breaks_at_5(w, n):
        k = 5 - round(float(w.s.t[0]) * 10)  # sample 5 of the trace, in this window's indices
        return (k, Violation("a2", w.time(k), "planted", "")) if 0 <= k < n else None

    planted = monitors.Guarantee(("planted",), breaks_at_5)
    reg = list(monitors.GUARANTEES)
    reg[entry] = planted
    monkeypatch.setattr(monitors, "GUARANTEES", tuple(reg))
    monkeypatch.setattr(monitors, "SCREEN_CHUNK", 4)
    ctrl, arrays = _samples(paper_mission, START, START, (0.785398, 0.0, -2.356194), 9)
    ts, V = np.arange(9) / 10.0, 100.0 - np.arange(9.0)
    got = _agree(ctrl, ts, arrays, V)
    assert got.end == 5 and got.violation.guarantee == "planted"
