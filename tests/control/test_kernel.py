"""The compiled team evaluation (ltlabs.control.kernel, what ``TeamController.evaluate`` runs)
equals the numpy reference (``tests/control/reference_law.py``): τ, ĉ̇, β, γ, φ and the
potential gradient to ~1e-9 relative, on seeded random configurations of every robot kind,
including pairs near contact, agents at the sensing radius and configurations outside D_i."""

import importlib.metadata

import numpy as np
import pytest
from reference_law import KD_TREE_AGENTS, evaluate_reference
from reference_law import beta_factors as reference_factors

from ltlabs.control import Gains, TeamController
from ltlabs.robots.team import build_team
from ltlabs.spec.model import AgentSpec, LinkSpec, Mission, Region, RobotSpec, Workspace


def _tiago_urdf(name) -> str:
    dist = importlib.metadata.distribution("example-robot-data")
    files = [f for f in dist.files if str(f).endswith(f"tiago_description/robots/{name}")]
    assert files, f"example-robot-data does not ship {name}"
    return str(dist.locate_file(files[0]))


PLANAR2 = RobotSpec(model="planar_arm", links=(LinkSpec(0.6, 1.0, 0.06), LinkSpec(0.5, 0.5, 0.05)))
PLANAR3 = RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.06),) * 3)
SPATIAL = RobotSpec(
    model="spatial_arm",
    links=(LinkSpec(0.3, 1.0, 0.06), LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.4, 0.5, 0.04)),
    base_height=0.3,
)
# kind: (robot, dim, sensing radius, base spacing of the 4-agent cluster)
KINDS = {
    "paper": (RobotSpec(), 2, 5.0, 1.6),
    "planar2": (PLANAR2, 2, 5.0, 1.5),
    "planar3": (PLANAR3, 2, 5.0, 1.5),
    "spatial": (SPATIAL, 3, 5.0, 1.5),
    "tiago": (RobotSpec(model="urdf", urdf=_tiago_urdf("tiago_no_hand.urdf")), 3, 6.0, 1.3),
}
# below this β_i the barrier value is within rounding of contact (β ∝ Δ near contact)
BETA_CONDITIONED = 1e-12
FIELDS = ("tau_all", "c_hat_dot", "beta", "gamma", "phi", "grad_all")


def _mission(kind, bases):
    robot, dim, d_con, _ = KINDS[kind]
    z = (0.0,) * (dim - 2)
    regions = (
        Region("r1", (0.0, 0.0, *z), 4.0, frozenset({"r1"})),
        Region("r2", (-7.0, 0.0, *z), 3.0, frozenset({"r2"})),
        Region("r3", (1.0, -8.0, *z), 3.0, frozenset({"r3"})),
    )
    names = [f"a{i}" for i in range(len(bases))]
    agents = tuple(
        AgentSpec(
            name=n,
            robot=robot,
            start_base=tuple(float(v) for v in b),
            start_joints=(),
            sensing_radius=d_con,
            connected_to=(names[i + 1],) if i + 1 < len(bases) and i < 2 else (),
        )
        for i, (n, b) in enumerate(zip(names, bases, strict=True))
    )
    return Mission(f"kernel_{kind}", Workspace(14.0, dim), regions, agents)


def _controller(mission, seed):
    team = build_team(mission)
    ctrl = TeamController(team, Gains.from_mission(mission, E0=3.0, activation=0.6))
    rng = np.random.default_rng(seed)
    goals = {
        a.name: rng.normal(scale=2.0, size=r.nq)
        for a, r in zip(mission.agents, team.robots, strict=True)
    }
    src = {a.name: "r1" for a in mission.agents}
    tgt = {a.name: "r2" for a in mission.agents}
    ctrl.start_round(ctrl.round_setup(goals, src, tgt))
    return ctrl


def _state(ctrl, bases, rng, spread):
    q = []
    for r, b in zip(ctrl.robots, bases, strict=True):
        qi = rng.uniform(-spread, spread, r.nq)
        qi[:2] = b
        q.append(qi)
    dq = [rng.normal(size=x.size) for x in q]
    return q, dq, rng.uniform(0.0, 1.0, ctrl.N)


def _assert_equal_to_reference(ctrl, q, dq, c_hat, rtol=1e-9):
    ev = ctrl.evaluate(q, dq, c_hat)
    ref = evaluate_reference(ctrl, q, dq, c_hat)
    for f in FIELDS:
        a, b = getattr(ev, f), getattr(ref, f)
        fin = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), fin), f
        scale = max(1.0, float(np.max(np.abs(b[fin]), initial=0.0)))
        assert np.allclose(a[fin], b[fin], rtol=rtol, atol=rtol * scale), f
    assert np.array_equal(ev.sensed_pairs, ref.sensed_pairs)
    assert np.allclose(ev.centers, ref.centers, rtol=0, atol=1e-12)
    assert np.allclose(ev.manipulability, ref.manipulability, rtol=1e-12, atol=0)
    return ev, ref


def _cluster(spacing):
    return np.array([(0.0, 0.0), (spacing, 0.4), (0.5, spacing), (9.0, 0.0)])


@pytest.mark.parametrize("kind", list(KINDS))
def test_kernel_equals_reference_on_random_configurations(kind):
    spacing = KINDS[kind][3]
    bases = _cluster(spacing)
    ctrl = _controller(_mission(kind, bases), 1)
    rng = np.random.default_rng(2)
    acting = 0
    for _ in range(8):
        b = bases + rng.normal(scale=0.15, size=bases.shape)
        q, dq, c_hat = _state(ctrl, b, rng, 2.5)
        ev, _ = _assert_equal_to_reference(ctrl, q, dq, c_hat)
        acting += int(np.sum(ev.beta < 0.999))
    assert acting > 0  # the pair factors were exercised


@pytest.mark.parametrize("kind", list(KINDS))
def test_kernel_equals_reference_near_contact_and_outside_D(kind):
    """Bases brought together until links collide: the last configurations before contact
    (steep pair factors) and the ones past it (β_i = 0, φ_i = inf) agree."""
    spacing = KINDS[kind][3]
    ctrl = _controller(_mission(kind, _cluster(spacing)), 3)
    rng = np.random.default_rng(4)
    q, dq, c_hat = _state(ctrl, _cluster(spacing), rng, 1.0)
    outside = steep = False
    for s in np.linspace(1.0, 0.0, 81):
        q[1][:2] = q[0][:2] + s * (_cluster(spacing)[1] - q[0][:2])
        ref = evaluate_reference(ctrl, q, dq, c_hat)
        if np.min(ref.beta) > BETA_CONDITIONED:
            # ln F amplifies the two barrier codes' different rounding of Δ by 1/Δ
            rtol = 1e-9 if np.min(ref.beta) > 1e-6 else 1e-6
            ev, _ = _assert_equal_to_reference(ctrl, q, dq, c_hat, rtol)
            steep |= bool(np.min(ev.beta) < 1e-2)
            continue
        # Δ within rounding of 0: compare β absolutely
        ev = ctrl.evaluate(q, dq, c_hat)
        assert np.allclose(ev.beta, ref.beta, rtol=1e-6, atol=BETA_CONDITIONED)
        if ref.beta[0] == 0.0:
            assert ev.beta[0] == 0.0 and not np.isfinite(ev.phi[0])
            outside = True
    assert steep and outside  # steep factors and contact were both reached


def test_kernel_equals_reference_at_the_sensing_radius():
    """Two agents just inside and just outside d_con (= 5): sensed pairs and values agree."""
    ctrl = _controller(_mission("paper", _cluster(1.6)), 5)
    rng = np.random.default_rng(6)
    q, dq, c_hat = _state(ctrl, _cluster(1.6), rng, 1.0)
    for eps in (-1e-9, 0.0, 1e-9, 1e-3):
        q[3][:2] = q[2][:2] + np.array([5.0 + eps, 0.0])
        ev, _ = _assert_equal_to_reference(ctrl, q, dq, c_hat)
        assert ((2, 3) in map(tuple, ev.sensed_pairs)) == (eps <= 0.0)


def test_kernel_equals_reference_on_a_large_team():
    """40 paper agents (the reference senses with a k-d tree above 32 agents, the kernel tests
    all pairs): the same sensed pairs and values."""
    g = np.arange(40)
    bases = np.stack([(g % 8) * 1.6 - 5.6, (g // 8) * 1.7 - 3.4], axis=1)
    ctrl = _controller(_mission("paper", bases), 7)
    assert ctrl.N > KD_TREE_AGENTS
    rng = np.random.default_rng(8)
    for _ in range(3):
        q, dq, c_hat = _state(ctrl, bases + rng.normal(scale=0.1, size=bases.shape), rng, 3.0)
        _assert_equal_to_reference(ctrl, q, dq, c_hat)


# ---------------------------------------------------------------------------- the stay factor
def _stay_round(kind, seed):
    """a0 and a1 stay in r1 (source = target: the stay factor), a2 and a3 go r1 → r2."""
    bases = _cluster(KINDS[kind][3])
    ctrl = _controller(_mission(kind, bases), seed)
    rng = np.random.default_rng(seed)
    goals = {f"a{i}": rng.normal(scale=1.0, size=r.nq) for i, r in enumerate(ctrl.robots)}
    src = {f"a{i}": "r1" for i in range(4)}
    tgt = {"a0": "r1", "a1": "r1", "a2": "r2", "a3": "r2"}
    ctrl.start_round(ctrl.round_setup(goals, src, tgt))
    assert list(ctrl.round.stay_agent) == [0, 1]
    return ctrl, bases


def _stay_state(ctrl, bases, rng, radius):
    """A state with a0's base ``radius`` from r1's centre (away from a1, a2) and no link pair
    within rounding of contact (every β_i > 1e-6 but a0's, which its stay factor may zero)."""
    for _ in range(100):
        b = bases + rng.normal(scale=0.1, size=bases.shape)
        th = rng.uniform(np.pi, 1.5 * np.pi)
        b[0] = radius * np.array([np.cos(th), np.sin(th)])
        q, dq, c_hat = _state(ctrl, b, rng, 1.0)
        beta = evaluate_reference(ctrl, q, dq, c_hat).beta
        if np.all(beta[1:] > 1e-6) and (beta[0] > 1e-6 or radius >= _stay_radius(ctrl, 0)):
            return q, dq, c_hat
    raise AssertionError("no well-conditioned state in 100 draws")


def _stay_radius(ctrl, i):
    """r1's Definition-1 radius r − d̄_B of agent i, in the base's plane (3-D: the base height
    is off the region's centre plane)."""
    R = 4.0 - ctrl.d_B[i]
    return float(np.sqrt(R * R - ctrl.base0[i, 2] ** 2)) if ctrl.dim == 3 else R


@pytest.mark.parametrize("kind", list(KINDS))
def test_kernel_equals_reference_with_a_staying_agent(kind):
    """Random states with a0 from r1's centre to beyond its Definition-1 disc (β_a0 = 0
    there): the kernel's τ, β, φ, gradient equal the numpy reference's."""
    ctrl, bases = _stay_round(kind, 11)
    R = _stay_radius(ctrl, 0)
    rng = np.random.default_rng(12)
    outside = 0
    for radius in np.linspace(0.0, 1.05 * R, 9):
        q, dq, c_hat = _stay_state(ctrl, bases, rng, radius)
        _ev, ref = _assert_equal_to_reference(ctrl, q, dq, c_hat)
        outside += int(ref.beta[0] == 0.0)
    assert outside >= 1  # a0 beyond the disc: β_a0 = 0 in both


@pytest.mark.parametrize("kind", ["paper", "spatial"])
def test_stay_factor_is_the_definition_1_disc(kind):
    """β_a0 with the stay factor over β_a0 without it is 1 − ‖p_B − p_r1‖² / (r1 − d̄_B)²,
    p_B from Pinocchio's forward kinematics of the base frame (not the controller's base)."""
    ctrl, bases = _stay_round(kind, 13)
    rng = np.random.default_rng(14)
    R = 4.0 - ctrl.d_B[0]
    robot = ctrl.robots[0]
    for radius in (0.0, 1.0, 2.0, 0.9 * _stay_radius(ctrl, 0)):
        q, dq, c_hat = _stay_state(ctrl, bases, rng, radius)
        with_stay = ctrl.evaluate(q, dq, c_hat).beta
        keep = ctrl.round
        ctrl.start_round(keep.only_stays(slice(1, None)))
        without = ctrl.evaluate(q, dq, c_hat).beta
        ctrl.start_round(keep)
        import pinocchio as pin

        pin.framesForwardKinematics(robot.model, robot.data, q[0])
        p = robot.data.oMf[robot.model.getFrameId("base")].translation[: ctrl.dim]
        expected = 1.0 - float(p @ p) / R**2  # r1 is centred at the origin
        assert with_stay[0] / without[0] == pytest.approx(expected, rel=1e-10)
        np.testing.assert_allclose(with_stay[1:], without[1:], rtol=1e-12)


@pytest.mark.parametrize("kind", ["paper", "planar3", "spatial"])
def test_stay_factor_gradient_matches_finite_differences(kind):
    """The kernel's ∇_{q_i} Σ_j φ_j (what τ_i descends) equals central differences of Σ_j φ_j
    at states where the staying agents are near the edge of their disc (steep stay factor)."""
    ctrl, bases = _stay_round(kind, 15)
    rng = np.random.default_rng(16)
    R = _stay_radius(ctrl, 0)
    h = 1e-6
    checked = 0
    for radius in (0.8 * R, 0.97 * R):
        q, _dq, _c_hat = _stay_state(ctrl, bases, rng, radius)
        zero = [np.zeros(x.size) for x in q]
        c0 = np.zeros(ctrl.N)
        ev = ctrl.evaluate(q, zero, c0)
        if not np.all(ev.beta > 1e-8):
            continue
        for i in (0, 1):
            fd = []
            for e in np.eye(q[i].size):
                qp, qm = list(q), list(q)
                qp[i], qm[i] = q[i] + h * e, q[i] - h * e
                fp = ctrl.evaluate(qp, zero, c0).phi.sum()
                fm = ctrl.evaluate(qm, zero, c0).phi.sum()
                fd.append((fp - fm) / (2 * h))
            fd = np.array(fd)
            np.testing.assert_allclose(
                ev.grad[i], fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max())
            )
            checked += 1
    assert checked >= 2


# ---------------------------------------------------------------------------- sensing noise
def _views(ctrl, q, dq, c_hat, q_sensed):
    """The kernel's evaluation with sensing noise (τ, ĉ̇, β, γ, φ, gradient as team arrays)."""
    out, _S, _man, _call = ctrl.kernel.evaluate_raw(
        np.concatenate(q), np.concatenate(dq), c_hat, q_sensed=np.concatenate(q_sensed)
    )
    tau, c_dot, beta, gamma, phi, grad = out[:6]
    return dict(
        tau_all=tau.copy(),
        c_hat_dot=c_dot.copy(),
        beta=beta.copy(),
        gamma=gamma.copy(),
        phi=phi.copy(),
        grad_all=grad.copy(),
    )


@pytest.mark.parametrize("kind", list(KINDS))
def test_kernel_with_sensing_noise_equals_the_decentralized_law(kind):
    """Neighbours sensed with noise, own state true: the kernel's views (one batched call)
    equal every agent's own computation (``local_potential`` from its true q_i and the others'
    sensed q̃_j, τ_i from the messages computed in each sender's view); with a staying agent."""
    ctrl, bases = _stay_round(kind, 17)
    rng = np.random.default_rng(18)
    acting = 0
    for radius in (0.5, 1.5, 0.95 * _stay_radius(ctrl, 0)):
        q, dq, c_hat = _stay_state(ctrl, bases, rng, radius)
        q_s = [x + rng.uniform(-0.05, 0.05, x.size) for x in q]
        ev = _views(ctrl, q, dq, c_hat, q_s)
        ref = evaluate_reference(ctrl, q, dq, c_hat, q_sensed=q_s)
        if np.min(ref.beta) < 1e-6:
            continue
        for f in FIELDS:
            a, b = ev[f], getattr(ref, f)
            scale = max(1.0, float(np.max(np.abs(b))))
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * scale, err_msg=f)
        # some factor other than (det J Jᵀ)² acts (that one can exceed 1)
        acting += int(np.sum(ref.beta < 0.999 * ref.manipulability**2))
    assert acting > 0
    # no noise: the views are the one team evaluation
    q, dq, c_hat = _stay_state(ctrl, bases, rng, 1.0)
    ev = _views(ctrl, q, dq, c_hat, q)
    one = ctrl.evaluate(q, dq, c_hat)
    for f in FIELDS:
        np.testing.assert_allclose(ev[f], getattr(one, f), rtol=1e-12, atol=1e-12, err_msg=f)


@pytest.mark.parametrize("kind", ["paper", "planar3", "spatial"])
def test_beta_factors_equal_the_reference_factor_by_factor(kind):
    """``TeamController.beta_factors`` (each factor from the kernel's own function of its kind)
    equals the numpy oracle's factors one by one, with a staying agent and a must-stay pair; the
    factors of an agent sum to its ln β_i of the team evaluation."""
    ctrl, bases = _stay_round(kind, 21)
    rng = np.random.default_rng(22)
    acting = 0
    for radius in np.linspace(0.0, 0.9 * _stay_radius(ctrl, 0), 4):
        q, dq, c_hat = _stay_state(ctrl, bases, rng, radius)
        got, want = ctrl.beta_factors(q), reference_factors(ctrl, q)
        for f in ("a", "b", "region"):
            assert np.array_equal(getattr(got.near, f), getattr(want.near, f)), f
        assert got.near.n_inter == want.near.n_inter
        for f in ("pair_ln", "workspace_ln", "connectivity_ln", "stay_ln", "manipulability_ln"):
            a, b = getattr(got, f), getattr(want, f)
            assert np.array_equal(np.isfinite(a), np.isfinite(b)), f
            ok = np.isfinite(b)
            assert np.allclose(a[ok], b[ok], rtol=1e-9, atol=1e-12), f
        assert np.allclose(got.dphi_dgamma, want.dphi_dgamma, rtol=1e-10)
        ln = got.workspace_ln + got.manipulability_ln
        np.add.at(ln, ctrl.conn_i, got.connectivity_ln)
        np.add.at(ln, ctrl.round.stay_agent, got.stay_ln)
        np.add.at(ln, ctrl.link_agent[got.near.a], got.pair_ln)
        inter = slice(0, got.near.n_inter)
        np.add.at(ln, ctrl.link_agent[got.near.b[inter]], got.pair_ln[inter])
        beta = ctrl.evaluate(q, dq, c_hat).beta
        assert np.allclose(np.exp(ln), beta, rtol=1e-12, atol=0)
        acting += int(np.sum(got.pair_ln < 0.0))
    assert acting > 0  # some pair factors act (< 1)


def test_team_tables_are_what_the_kernel_reads():
    """``TeamController.tables`` is frozen, its arrays have the dtypes its fields name, and a
    ``TeamKernel`` that reads only it (and the round) evaluates exactly as the controller's."""
    import dataclasses
    import types

    from ltlabs.control.tables import TeamTables
    from ltlabs.control.team_kernel import TeamKernel

    bases = _cluster(KINDS["planar3"][3])
    ctrl = _controller(_mission("planar3", bases), 31)
    t = ctrl.tables
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.N = 0
    for f in dataclasses.fields(TeamTables):
        v = getattr(t, f.name)
        if f.type == "F64":
            assert v.dtype == np.float64, f.name
        elif f.type == "I64":
            assert v.dtype == np.int64, f.name
    view = types.SimpleNamespace(
        **{f.name: getattr(t, f.name) for f in dataclasses.fields(TeamTables)},
        split=t.split,
        round=ctrl.round,
    )
    kern = TeamKernel(view)
    rng = np.random.default_rng(32)
    q, dq, c_hat = _state(ctrl, bases, rng, 1.0)
    q_all, v_all = np.concatenate(q), np.concatenate(dq)
    a, b = kern.evaluate(q_all, v_all, c_hat), ctrl.evaluate(q, dq, c_hat)
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
