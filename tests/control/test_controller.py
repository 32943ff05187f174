"""The decentralized controller: exact gradients, batched = per-agent, decentralization."""

import itertools

import numpy as np
import pytest
from reference_law import evaluate_reference, sensing
from reference_law import local_potential as reference_potential

from ltlabs.control import Gains, TeamController
from ltlabs.control.dbar import pair_log_factors
from ltlabs.geometry import pair_barrier
from ltlabs.robots.team import build_team
from ltlabs.spec.model import AgentSpec, LinkSpec, Mission, Region, RobotSpec, Workspace

ARM = RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.06),) * 3)
ARM3 = RobotSpec(
    model="spatial_arm",
    links=(LinkSpec(0.3, 1.0, 0.06), LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.4, 0.5, 0.04)),
)


def _mission(dim=2, robot=ARM, bases=((0, 0), (1.6, 0.4), (0.5, 1.7), (9.0, 0.0))):
    regions = (
        Region("r1", (0.0,) * dim, 4.0, frozenset({"r1"})),
        Region("r2", (-7.0, 0.0) + (0.0,) * (dim - 2), 3.0, frozenset({"r2"})),
        Region("r3", (1.0, -8.0) + (0.0,) * (dim - 2), 3.0, frozenset({"r3"})),
    )
    agents = tuple(
        AgentSpec(
            name=f"a{i}",
            robot=robot,
            start_base=tuple(float(v) for v in b),
            start_joints=(),
            sensing_radius=5.0,
            connected_to=c,
        )
        for i, (b, c) in enumerate(zip(bases, [("a1",), ("a0", "a2"), ("a1",), ()], strict=True))
    )
    return Mission("t", Workspace(14.0, dim), regions, agents)


def _team(mission, seed=0, joint_spread=1.2):
    team = build_team(mission)
    robots = team.robots
    ctrl = TeamController(team, Gains.from_mission(mission, E0=3.0, activation=0.6))
    rng = np.random.default_rng(seed)
    q = []
    for r, a in zip(robots, mission.agents, strict=True):
        joints = rng.uniform(-joint_spread, joint_spread, r.nq - 2)
        q.append(r.q_from(a.start_base[:2], joints))
    goals = {
        a.name: qi + rng.normal(scale=0.5, size=qi.size)
        for a, qi in zip(mission.agents, q, strict=True)
    }
    src = {a.name: "r1" for a in mission.agents}
    tgt = {a.name: "r2" for a in mission.agents}
    ctrl.start_round(ctrl.round_setup(goals, src, tgt))
    return robots, ctrl, q


def _active_team(mission, seed):
    """The first seeded team (from ``seed`` on) that is collision-free (every β_i > 0) and in
    which some link pair terms are active."""
    for s in range(seed, seed + 200):
        robots, ctrl, q = _team(mission, s)
        zero = [np.zeros(x.size) for x in q]
        ok = np.all(ctrl.evaluate(q, zero, np.zeros(ctrl.N)).beta > 0)
        if ok and _active_pairs(ctrl, q) > 0:
            return robots, ctrl, q
    raise AssertionError("no seed gives active pairs")


def _active_pairs(ctrl, q):
    """Number of link pairs whose factor is < 1 (so the test exercises the pair terms)."""
    kin = [r.kinematics(x) for r, x in zip(ctrl.robots, q, strict=True)]
    c = np.concatenate([k.centers for k in kin])
    R = np.concatenate([k.rotations for k in kin])
    a, b = ctrl.inter_a, ctrl.inter_b
    v = pair_barrier(c[a], R[a], ctrl.semi[a], c[b], R[b], ctrl.semi[b]).value
    gap = np.linalg.norm(c[a] - c[b], axis=1) - ctrl.inter_rho
    return int(np.sum((v < ctrl.inter_bar) & (gap < 2.0 * ctrl.inter_act)))


def _assert_same_potential(got, want):
    """Agent i's potential by the compiled law (``got``) is the numpy oracle's (``want``)."""
    assert np.isclose(got.beta, want.beta, rtol=1e-10, atol=1e-300)
    assert np.isclose(got.gamma, want.gamma, rtol=1e-12)
    assert np.isclose(got.phi, want.phi, rtol=1e-10)
    scale = 1.0 + np.abs(want.grad_self).max()
    assert np.allclose(got.grad_self, want.grad_self, rtol=1e-9, atol=1e-9 * scale)
    assert sorted(got.grad_neighbours) == sorted(want.grad_neighbours)
    for j, g in want.grad_neighbours.items():
        assert np.allclose(got.grad_neighbours[j], g, rtol=1e-9, atol=1e-9 * scale)


def _local_team(ctrl, q, dq, c_hat):
    """Every agent computes its potential from what it senses, then τ_i from the messages (the
    compiled law for one agent, checked against the numpy oracle's)."""
    local = [
        ctrl.local_potential(i, q[i], {j: q[j] for j in range(ctrl.N) if j != i})
        for i in range(ctrl.N)
    ]
    for i in range(ctrl.N):
        want = reference_potential(ctrl, i, q[i], {j: q[j] for j in range(ctrl.N) if j != i})
        _assert_same_potential(local[i], want)
    taus = []
    for i in range(ctrl.N):
        msgs = {
            j: local[j].grad_neighbours[i] for j in range(ctrl.N) if i in local[j].grad_neighbours
        }
        taus.append(ctrl.agent_torque(i, q[i], dq[i], c_hat[i], local[i], msgs))
    return local, taus


def _assert_batched_is_per_agent(ctrl, ev, q, dq, c_hat):
    """The batched evaluation ``ev`` has every agent's β_i, φ_i and τ_i of the decentralized law."""
    local, taus = _local_team(ctrl, q, dq, c_hat)
    for i in range(ctrl.N):
        assert np.isclose(ev.beta[i], local[i].beta, rtol=1e-10)
        assert np.isclose(ev.phi[i], local[i].phi, rtol=1e-10)
        assert np.allclose(ev.tau[i], taus[i], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_equals_per_agent(seed):
    _robots, ctrl, q = _active_team(_mission(), seed)
    rng = np.random.default_rng(seed + 10)
    dq = [rng.normal(size=x.size) for x in q]
    c_hat = rng.uniform(0, 1, ctrl.N)
    ev = ctrl.evaluate(q, dq, c_hat)
    _assert_batched_is_per_agent(ctrl, ev, q, dq, c_hat)
    for i in range(ctrl.N):
        assert np.isclose(ev.c_hat_dot[i], ctrl.adaptation(q[i], dq[i]))


@pytest.mark.parametrize(("dim", "robot"), [(2, ARM), (3, ARM3)])
def test_gradients_match_finite_differences(dim, robot):
    mission = _mission(dim, robot)
    _robots, ctrl, q = _active_team(mission, 3)
    h = 1e-6
    for i in range(ctrl.N):
        others = {j: q[j] for j in range(ctrl.N) if j != i}
        lp = ctrl.local_potential(i, q[i], others)

        def phi_i(qi, qo, _i=i):
            return ctrl.local_potential(_i, qi, qo).phi

        fd = np.array(
            [
                (phi_i(q[i] + h * e, others) - phi_i(q[i] - h * e, others)) / (2 * h)
                for e in np.eye(q[i].size)
            ]
        )
        assert np.allclose(lp.grad_self, fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))
        for j, g in lp.grad_neighbours.items():
            fdj = []
            for e in np.eye(q[j].size):
                op, om = dict(others), dict(others)
                op[j], om[j] = q[j] + h * e, q[j] - h * e
                fdj.append((phi_i(q[i], op) - phi_i(q[i], om)) / (2 * h))
            assert np.allclose(g, fdj, rtol=1e-5, atol=1e-6 * (1 + np.abs(fdj).max()))
    # the batched total ∇_{q_i} Σ_j φ_j equals finite differences of Σ_j φ_j
    zero = [np.zeros(x.size) for x in q]
    ev = ctrl.evaluate(q, zero, np.zeros(ctrl.N))
    for i in range(ctrl.N):
        fd = []
        for e in np.eye(q[i].size):
            qp, qm = list(q), list(q)
            qp[i], qm[i] = q[i] + h * e, q[i] - h * e
            fd.append(
                (
                    ctrl.evaluate(qp, zero, np.zeros(ctrl.N)).phi.sum()
                    - ctrl.evaluate(qm, zero, np.zeros(ctrl.N)).phi.sum()
                )
                / (2 * h)
            )
        assert np.allclose(ev.grad[i], fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("seed", [0, 1])
def test_batched_equals_per_agent_with_staying_agents(seed):
    """a1 and a2 stay in r1 (source = target: the stay factor β_i,stay); the per-agent law
    (decentralized, ``local_potential``) and the batched one agree, and the staying agents' φ
    differs from the round where they move (the factor acts)."""
    _robots, ctrl, q = _active_team(_mission(), seed)
    rng = np.random.default_rng(seed + 20)
    dq = [rng.normal(size=x.size) for x in q]
    c_hat = rng.uniform(0, 1, ctrl.N)
    moving = ctrl.evaluate(q, dq, c_hat)
    src = {a: "r1" for a in ctrl.names}
    tgt = {"a0": "r2", "a1": "r1", "a2": "r1", "a3": "r2"}
    ctrl.start_round(ctrl.round_setup(None, src, tgt))
    assert list(ctrl.round.stay_agent) == [1, 2]
    ev = ctrl.evaluate(q, dq, c_hat)
    _assert_batched_is_per_agent(ctrl, ev, q, dq, c_hat)
    assert ev.beta[1] < moving.beta[1] and ev.beta[2] < moving.beta[2]


def test_agent_beyond_sensing_does_not_change_tau():
    # a3 at (9, 0) is beyond every other agent's 5 m sensing radius; moving it (still beyond)
    # changes nothing for a0, a1, a2, neither in the per-agent law nor in the batched one.
    _robots, ctrl, q = _team(_mission(), 4)
    dq = [np.full(x.size, 0.1) for x in q]
    c_hat = np.full(ctrl.N, 0.2)
    ev = ctrl.evaluate(q, dq, c_hat)
    _local, taus = _local_team(ctrl, q, dq, c_hat)
    q2 = list(q)
    q2[3] = q[3] + np.concatenate([[2.0, 3.0], np.full(q[3].size - 2, 0.7)])
    ev2 = ctrl.evaluate(q2, dq, c_hat)
    _local2, taus2 = _local_team(ctrl, q2, dq, c_hat)
    for i in range(3):
        assert not ev.sensed[i, 3] and not ev2.sensed[i, 3]
        assert np.array_equal(taus[i], taus2[i])
        assert np.allclose(ev.tau[i], ev2.tau[i], rtol=1e-12, atol=1e-12)
    # and agent i's own computation ignores states it is given of agents it cannot sense
    lp_all = ctrl.local_potential(0, q[0], {1: q[1], 2: q[2], 3: q[3]})
    lp_sensed = ctrl.local_potential(0, q[0], {j: q[j] for j in (1, 2)})
    assert lp_all.phi == lp_sensed.phi and np.array_equal(lp_all.grad_self, lp_sensed.grad_self)


def test_pairs_beyond_sensing_or_activation_are_saturated():
    """On random configurations every link pair of agents whose bases are beyond d_con, and every
    pair whose bounding spheres are at least its activation distance apart, has factor exactly 1
    (ln F = 0), which is what lets the controller skip them; the pairs it evaluates are the
    others."""
    mission = _mission()
    robots, ctrl, _ = _team(mission, 0)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(40):
        q = [r.q_from(rng.uniform(-8, 8, 2), rng.uniform(-np.pi, np.pi, r.nq - 2)) for r in robots]
        kin = [r.kinematics(x) for r, x in zip(robots, q, strict=True)]
        c = np.concatenate([k.centers for k in kin])
        R = np.concatenate([k.rotations for k in kin])
        base = np.stack([k.base for k in kin])
        a, b = ctrl.inter_a, ctrl.inter_b
        far = np.linalg.norm(base[ctrl.inter_ag_a] - base[ctrl.inter_ag_b], axis=1) > 5.0
        gap = np.linalg.norm(c[a] - c[b], axis=1) - ctrl.rho[a] - ctrl.rho[b]
        skip = far | (gap >= 2.0 * ctrl.inter_act)
        B = pair_barrier(c[a], R[a], ctrl.semi[a], c[b], R[b], ctrl.semi[b])
        lnF = pair_log_factors(B, ctrl.inter_bar, c[a], c[b], ctrl.inter_rho, ctrl.inter_act).ln
        assert np.all(lnF[skip] == 0.0)
        checked += int(skip.sum())
    assert checked > 1000
    # just beyond the sensing radius, arms stretched towards each other: still exactly 1
    closest = np.inf
    for _ in range(200):
        u = rng.normal(size=2)
        u /= np.linalg.norm(u)
        p0 = rng.uniform(-3, 3, 2)
        th = np.arctan2(u[1], u[0])
        q = [
            robots[0].q_from(p0, [rng.normal(th, 0.3), 0.0, 0.0]),
            robots[1].q_from(p0 + 5.0001 * u, [rng.normal(th + np.pi, 0.3), 0.0, 0.0]),
        ] + [r.q_from((20.0 + 5 * i, 0.0), np.zeros(r.nq - 2)) for i, r in enumerate(robots[2:])]
        kin = [r.kinematics(x) for r, x in zip(robots, q, strict=True)]
        c = np.concatenate([k.centers for k in kin])
        R = np.concatenate([k.rotations for k in kin])
        a, b = ctrl.inter_a, ctrl.inter_b
        B = pair_barrier(c[a], R[a], ctrl.semi[a], c[b], R[b], ctrl.semi[b])
        lnF = pair_log_factors(B, ctrl.inter_bar, c[a], c[b], ctrl.inter_rho, ctrl.inter_act).ln
        assert np.all(lnF == 0.0)
        gap = np.linalg.norm(c[a] - c[b], axis=1) - ctrl.inter_rho
        closest = min(closest, float(np.min(gap)))
    assert closest < 2.2  # the arms came within 2.2 m (bounding spheres) of each other


def _taus_with_a3(ctrl, q, dq, c_hat, base3, joints3):
    q2 = list(q)
    q2[3] = ctrl.robots[3].q_from(base3, joints3)
    ev = ctrl.evaluate(q2, dq, c_hat)
    local, taus = _local_team(ctrl, q2, dq, c_hat)
    return q2, ev, local, taus


def test_agent_just_beyond_sensing_moves_without_changing_tau():
    """a3 sits 5.05 m from a1 (d_con = 5 m) and moves along the sensing boundary, its joints
    turning by up to 1.5 rad: τ_0, τ_1, τ_2 stay bit-identical (per-agent law) and a3 is in
    nobody's messages. Control: the same agent brought within a1's sensing radius, near its
    links, does change τ_1, so the test can see a3 when the law lets it matter."""
    _robots, ctrl, q = _team(_mission(), 4)
    rng = np.random.default_rng(11)
    dq = [rng.normal(scale=0.3, size=x.size) for x in q]
    c_hat = np.full(ctrl.N, 0.2)
    p1 = q[1][:2]
    n3 = ctrl.n[3] - 2

    def beyond(angle):
        return p1 + 5.05 * np.array([np.cos(angle), np.sin(angle)])

    _, ev_ref, local_ref, taus_ref = _taus_with_a3(ctrl, q, dq, c_hat, beyond(0.0), [0.0] * n3)
    for angle, joints in ((-1.0, [1.5] * n3), (-0.6, [-0.7, 1.1, 0.3][:n3])):
        q2, ev, local, taus = _taus_with_a3(ctrl, q, dq, c_hat, beyond(angle), joints)
        dist = [np.linalg.norm(q2[3][:2] - q2[i][:2]) for i in range(3)]
        assert min(dist) > 5.0 and dist[1] < 5.1  # outside every radius, on a1's boundary
        for i in range(3):
            assert np.array_equal(taus[i], taus_ref[i])
            assert local[i].phi == local_ref[i].phi and local[i].beta == local_ref[i].beta
            assert 3 not in local[i].grad_neighbours
            assert np.allclose(ev.tau[i], ev_ref.tau[i], rtol=1e-12, atol=1e-12)
    # control: inside a1's radius and near its links, a3 changes τ_1
    changed = False
    for r, angle in itertools.product((1.6, 2.0, 2.4), np.linspace(-np.pi, np.pi, 12)):
        base3 = p1 + r * np.array([np.cos(angle), np.sin(angle)])
        _, ev, local, taus = _taus_with_a3(ctrl, q, dq, c_hat, base3, [0.0] * n3)
        if not np.all(ev.beta > 0):
            continue
        assert 3 in local[1].grad_neighbours
        if np.max(np.abs(taus[1] - taus_ref[1])) > 1e-6:
            changed = True
            break
    assert changed


def test_near_goal_stiffness_does_not_fade_on_long_transits():
    """Beyond ``Gains.stiff_length`` the energy scale grows with L_i², so the force at the same
    small offset from the goal is the same for a 60 m and a 150 m transit (with a fixed E0 it
    would fall like 1/L_i²); below it nothing changes."""
    mission = _mission(bases=((0, 0), (3.0, 0.0), (3.0, 3.0), (9.0, 0.0)))
    team = build_team(mission)
    robots = team.robots
    ctrl = TeamController(team, Gains.from_mission(mission))
    q = [r.q_from(a.start_base[:2], ()) for r, a in zip(robots, mission.agents, strict=True)]
    src = {a.name: "r1" for a in mission.agents}

    def force_on_a0(transit):
        # a0's round starts `transit` m from its goal, which lies 0.3 m from where a0 is now
        goals = {a.name: qi.copy() for a, qi in zip(mission.agents, q, strict=True)}
        goals["a0"] = q[0] + np.r_[0.3, 0.0, np.zeros(q[0].size - 2)]
        start = {a.name: qi.copy() for a, qi in zip(mission.agents, q, strict=True)}
        start["a0"] = goals["a0"] + np.r_[transit, 0.0, np.zeros(q[0].size - 2)]
        ctrl.start_round(ctrl.round_setup(goals, src, src, q_start=start))
        zero = [np.zeros(x.size) for x in q]
        return ctrl.evaluate(q, zero, np.zeros(ctrl.N)).grad[0][:2], ctrl.round.lengths[0]

    f_60, L_60 = force_on_a0(20.0)
    f_150, L_150 = force_on_a0(50.0)
    f_short, L_short = force_on_a0(5.0)
    assert L_60 > ctrl.gains.stiff_length and L_150 > L_60 and L_short < ctrl.gains.stiff_length
    assert np.linalg.norm(f_60) > 0
    np.testing.assert_allclose(f_150, f_60, rtol=1e-3)
    # below stiff_length E0 is the plain one: the force grows as L_i shrinks, like 1/L_i²
    ratio = np.linalg.norm(f_short) / np.linalg.norm(f_60)
    assert ratio == pytest.approx((ctrl.gains.stiff_length / L_short) ** 2, rel=1e-2)


def test_kd_tree_sensing_equals_all_pairs():
    """Large teams find sensed agent pairs with a k-d tree; on the same team (tree forced by
    use_tree) it gives exactly the all-pairs result, and the whole evaluation is unchanged."""
    _robots, ctrl, q = _active_team(_mission(), 0)
    rng = np.random.default_rng(3)
    dq = [rng.normal(size=x.size) for x in q]
    c_hat = rng.uniform(0, 1, ctrl.N)
    dense = evaluate_reference(ctrl, q, dq, c_hat)
    ctrl.use_tree = True
    tree = evaluate_reference(ctrl, q, dq, c_hat)
    assert np.array_equal(dense.sensed_pairs, tree.sensed_pairs)
    assert np.array_equal(dense.tau_all, tree.tau_all)
    # brute force over random base clouds, agents at the sensing boundary included
    for _ in range(20):
        base = rng.uniform(-8, 8, (ctrl.N, 2))
        base[1] = base[0] + [5.0, 0.0]  # exactly d_con apart: sensed (≤)
        d = np.linalg.norm(base[:, None] - base[None], axis=-1)
        want = [(i, j) for i in range(ctrl.N) for j in range(i + 1, ctrl.N) if d[i, j] <= 5.0]
        got = sensing(ctrl, base)
        assert [(ctrl.ap_i[p], ctrl.ap_j[p]) for p in got] == want
