"""The compiled team evaluation (ltlabs.control.kernel, what ``TeamController.evaluate`` runs)
equals the numpy reference (``TeamController.evaluate_reference``): τ, ĉ̇, β, γ, φ and the
potential gradient to ~1e-9 relative, on seeded random configurations of every robot kind,
including pairs near contact, agents at the sensing radius and configurations outside D_i."""

import importlib.metadata

import numpy as np
import pytest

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
    ctrl.set_round(goals, src, tgt)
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
    ref = ctrl.evaluate_reference(q, dq, c_hat)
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
        ref = ctrl.evaluate_reference(q, dq, c_hat)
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
    assert ctrl.use_tree
    rng = np.random.default_rng(8)
    for _ in range(3):
        q, dq, c_hat = _state(ctrl, bases + rng.normal(scale=0.1, size=bases.shape), rng, 3.0)
        _assert_equal_to_reference(ctrl, q, dq, c_hat)
