"""The saturated pair factors β_{i_m,j_l}, their saturation constants Δ̄ and the sound skip rule.

Paper Section IV: β_{i_m,j_l} = φ_a(Δ_{i_m,j_l}) saturates at Δ̄_{i_m,j_l} ≤ Δ̃_{i_m,j_l}, the
greatest lower bound of Δ with the link of j on the boundary of i's sensing disc, so that every
term of an agent beyond the sensing radius is constant (β_i decentralized, continuous when
neighbours enter or leave). Δ̃ has no closed form for a discriminant barrier, and a sampled
estimate of it is not a bound: the minimum over orientations at a given gap is overestimated by
random sampling (2.9× for the paper's links on a 721² grid, 4–11.5× for spatial-arm links), so
a pair skipped as "saturated" could have been unsaturated and β_i, φ_i jumped (issue 7 item 4).

What is implemented instead makes saturation hold **by construction**, without any bound on Δ:

    F_ab = 1 − (1 − φ_a(Δ_ab / Δ̄_ab)) · w((g_ab − a_ab) / a_ab)

with g_ab = ‖c_a − c_b‖ − ρ_a − ρ_b the gap of the two bounding spheres (ρ the largest
semi-axis), a_ab > 0 the pair's activation distance and w(u) = 1 − S(u) the C² quintic cutoff
(S = ``phi_c``: w = 1 for u ≤ 0, w = 0 for u ≥ 1, w' = w'' = 0 at both ends). Claims:

* F_ab = 1 exactly when g_ab ≥ 2 a_ab, whatever Δ and whatever the orientations: the controller
  skips exactly those pairs, and skipping is exact (no estimate involved);
* F_ab = φ_a(Δ/Δ̄), the paper's factor, while g_ab ≤ a_ab (in particular wherever the ellipsoids
  can touch, g ≤ 0): the cutoff only replaces the tail that a sampled Δ̄ claimed, unsoundly, to
  be saturated;
* F_ab ≥ φ_a(Δ/Δ̄) > 0 on separated pairs, and F_ab = 0 iff Δ = 0 (contact needs g ≤ 0, where
  w = 1): β_i still vanishes exactly at contact;
* F_ab is C² (φ_a is C² at its saturation, w at 0 and 1) and takes values in (0, 1];
* beyond the sensing radius every inter-agent factor is 1: with R_i = d̄_Bi − s_min + ρ (a sound
  bound of how far a link's bounding sphere reaches from the base: the ellipsoid contains the
  ball of radius s_min around its centre, and d̄_B bounds every point of the agent),
  ‖p_Bi − p_Bj‖ ≥ d_con implies g ≥ d_con − R_i − R_j ≥ 2 a_ab, because a_ab is capped there
  (:func:`inter_activation`). The paper's Δ̃ is therefore not needed at all.

Δ̄ is then only a scale (the paper allows any 0 < Δ̄): the smallest barrier value found over
orientations at gap a_ab, so that F starts to act at about the activation distance. How it is
found no longer matters for soundness.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

from ltlabs.control.saturation import phi_a, phi_c
from ltlabs.geometry import Barrier, pair_barrier

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

F64 = npt.NDArray[np.float64]
#: Δ̄'s key: semi-axes of link a, of link b (None: a region sphere), region radius, activation
BarKey = tuple[tuple[float, ...], tuple[float, ...] | None, float, float]

N_SAMPLES = 256


class PairFactors(NamedTuple):
    """ln F over P pairs and its pose gradients (the same layout as ``geometry.Barrier``)."""

    ln: np.ndarray  # (P,) ln F, −inf on pairs in contact
    d_ca: np.ndarray  # (P,d)
    d_wa: np.ndarray  # (P,w)
    d_cb: np.ndarray  # (P,d)
    d_wb: np.ndarray  # (P,w)


def cutoff(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """w(u) = 1 − S(u) (1 for u ≤ 0, 0 for u ≥ 1, C²) and w'(u).

    >>> w, dw = cutoff(np.array([-1.0, 0.0, 0.5, 1.0, 2.0]))
    >>> w.tolist(), dw.tolist()
    ([1.0, 1.0, 0.5, 0.0, 0.0], [-0.0, -0.0, -1.875, -0.0, -0.0])
    """
    s, ds = phi_c(u)
    return 1.0 - s, -ds


def pair_log_factors(
    B: Barrier, bar: F64, ca: F64, cb: F64, rho_sum: F64, act: F64 | float
) -> PairFactors:
    """ln F_ab and its gradients from the barrier ``B`` (values and pose gradients of Δ) of
    P pairs with centres ``ca``, ``cb`` (P,d), bounding-radius sums ``rho_sum`` (P,),
    saturation constants ``bar`` and activation distances ``act`` (P,).
    """
    dc = ca - cb
    dist = np.sqrt(np.sum(dc * dc, axis=1))
    # exactly 1 (w = 0) from twice the activation distance on, also under round-off
    u_gap = np.where(dist >= rho_sum + 2.0 * act, 1.0, (dist - rho_sum - act) / act)
    w, dw = cutoff(u_gap)
    f, fp = phi_a(B.value / bar)
    F = 1.0 - (1.0 - f) * w
    ok = F > 0.0
    Fs = np.where(ok, F, 1.0)
    with np.errstate(divide="ignore"):
        ln = np.where(ok, np.log(Fs), -np.inf)
    # ∂ ln F/∂Δ and ∂ ln F/∂g; dg/dc_a = (c_a − c_b)/‖·‖ = −dg/dc_b
    k_delta = np.where(ok, w * fp / (bar * Fs), 0.0)[:, None]
    k_gap = np.where(ok, -(1.0 - f) * dw / (act * Fs), 0.0)
    unit = dc / np.where(dist > 0.0, dist, 1.0)[:, None]
    g_c = k_gap[:, None] * unit
    return PairFactors(
        ln,
        k_delta * B.d_ca + g_c,
        k_delta * B.d_wa,
        k_delta * B.d_cb - g_c,
        k_delta * B.d_wb,
    )


def reach(robot: Robot) -> F64:
    """R_m for every link m of ``robot``: a sound bound of ‖c_m − p_B‖ + ρ_m over all q
    (d̄_B − s_min,m + ρ_m; the base ellipsoid is centred at p_B: R = ρ_base)."""
    semi = np.asarray(robot.link_semi_axes, float)
    R: F64 = robot.d_B_bar - semi.min(axis=1) + semi.max(axis=1)
    R[0] = semi[0].max()
    return R


def inter_activation(activation: float, d_con: float, reach_a: float, reach_b: float) -> float:
    """a_ab of a pair of links of two agents: ``activation``, capped at (d_con − R_a − R_b) / 2
    so that every factor is exactly 1 while the agents are beyond the sensing radius.

    Raises ValueError when the sensing radius is too small for the two robots' reach.
    """
    room = d_con - reach_a - reach_b
    if room <= 0.0:
        raise ValueError(
            f"sensing radius {d_con:g} m is too small: two links can reach "
            f"{reach_a + reach_b:.3f} m from their bases, so links could touch with the agents "
            "beyond sensing range"
        )
    return float(min(activation, 0.5 * room))


def self_activation(activation: float, reference_gap: float) -> float:
    """a_ab of a pair of links of one agent: ``activation``, capped at a quarter of the pair's
    bounding-sphere gap in the robot's reference pose (q = 0; the factor is then 1 from half that
    gap on), so that a robot's own shape does not keep the factor acting in its ordinary poses
    (a planar arm's base and second link are at most 0.2 m apart, far below the 0.5 m default:
    with the full distance the factor stayed ≈ 8·10⁻⁴ for good and β_i ≈ 10⁻⁴). Pairs whose
    bounding spheres overlap at q = 0 keep ``activation`` (their Δ̄ is capped: :func:`self_bar`).
    """
    if reference_gap <= 0.0:
        return float(activation)
    return float(min(activation, 0.25 * reference_gap))


def self_bar(bar: float, reference_value: float) -> float:
    """Δ̄ of a pair of links of one agent: at most half the pair's barrier value in the reference
    pose, so that the factor is saturated there even when the bounding spheres overlap at rest
    (TIAGo: 15 of its 62 monitored pairs; with the plain Δ̄ they kept β_i ≈ 10⁻³ for good)."""
    if reference_value > 0.0:
        return float(min(bar, 0.5 * reference_value))
    return float(bar)


def _random_rotations(rng: np.random.Generator, n: int, dim: int) -> F64:
    if dim == 2:
        th = rng.uniform(-np.pi, np.pi, n)
        c, s = np.cos(th), np.sin(th)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    A = rng.normal(size=(n, 3, 3))
    Q, R = np.linalg.qr(A)
    Q = Q * np.sign(np.diagonal(R, axis1=1, axis2=2))[:, None, :]
    det = np.linalg.det(Q)
    Q[det < 0, :, 0] *= -1.0
    out: F64 = Q
    return out


def _random_directions(rng: np.random.Generator, n: int, dim: int) -> F64:
    v = rng.normal(size=(n, dim))
    out: F64 = v / np.linalg.norm(v, axis=1, keepdims=True)
    return out


# Δ̄ of every (sa, sb, rb, activation) computed so far (activation_bars fills it in batches)
_BARS: dict[BarKey, float] = {}
# pairs per batched pair_barrier call (× N_SAMPLES rows)
_BATCH = 64


def activation_bars(
    keys: Iterable[tuple[npt.ArrayLike, npt.ArrayLike | None, float, float]],
) -> list[float]:
    """:func:`activation_bar` of every key ``(sa, sb, rb, activation)``, the uncomputed ones in
    batched ``pair_barrier`` calls (TIAGo with its hand: 1117 distinct link-shape pairs, 15 s
    one by one). Every key draws the same seeded orientations, so the values equal
    :func:`activation_bar`'s."""
    keyed: list[BarKey] = [
        (_floats(sa), None if sb is None else _floats(sb), float(rb), float(a))
        for sa, sb, rb, a in keys
    ]
    todo = list(dict.fromkeys(k for k in keyed if k not in _BARS))
    groups: dict[tuple[int, bool], list[BarKey]] = {}
    for k in todo:
        groups.setdefault((len(k[0]), k[1] is None), []).append(k)
    n = N_SAMPLES
    for (dim, region), ks in groups.items():
        rng = np.random.default_rng(12345)
        Ra = _random_rotations(rng, n, dim)
        Rb = (
            np.broadcast_to(np.eye(dim), (n, dim, dim))
            if region
            else _random_rotations(rng, n, dim)
        )
        dirs = _random_directions(rng, n, dim)
        for s in range(0, len(ks), _BATCH):
            chunk = ks[s : s + _BATCH]
            m = len(chunk)
            sa_ = np.repeat(np.array([k[0] for k in chunk], float), n, axis=0)
            if region:
                sb_ = np.repeat(np.array([[k[2]] * dim for k in chunk], float), n, axis=0)
                dist = np.array([max(k[0]) + k[2] + k[3] for k in chunk])
            else:
                sb_ = np.repeat(np.array([_other(k) for k in chunk], float), n, axis=0)
                dist = np.array([max(k[0]) + max(_other(k)) + k[3] for k in chunk])
            cb = (dirs[None, :, :] * dist[:, None, None]).reshape(m * n, dim)
            v = pair_barrier(
                np.zeros((m * n, dim)),
                np.tile(Ra, (m, 1, 1)),
                sa_,
                cb,
                np.tile(Rb, (m, 1, 1)),
                sb_,
            ).value.reshape(m, n)
            for k, x in zip(chunk, v.min(axis=1), strict=True):
                _BARS[k] = float(x)
    return [_BARS[k] for k in keyed]


def _floats(x: npt.ArrayLike) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, float).ravel())


def _other(key: BarKey) -> tuple[float, ...]:
    """The semi-axes of link b of a link-pair key."""
    assert key[1] is not None
    return key[1]


@lru_cache(maxsize=4096)
def activation_bar(
    sa: tuple[float, ...], sb: tuple[float, ...] | None, rb: float, activation: float
) -> float:
    """Δ̄ (a scale, see the module docstring) for a link with semi-axes ``sa`` against a link
    ``sb`` or (``sb`` None) a region sphere of radius ``rb``: the smallest barrier value found
    over seeded random orientations and directions at bounding-sphere gap ``activation``."""
    dim = len(sa)
    rng = np.random.default_rng(12345)
    n = N_SAMPLES
    sa_ = np.broadcast_to(np.asarray(sa, float), (n, dim))
    Ra = _random_rotations(rng, n, dim)
    if sb is None:
        sb_ = np.full((n, dim), float(rb))
        Rb = np.broadcast_to(np.eye(dim), (n, dim, dim))
        dist = max(sa) + rb + activation
    else:
        sb_ = np.broadcast_to(np.asarray(sb, float), (n, dim))
        Rb = _random_rotations(rng, n, dim)
        dist = max(sa) + max(sb) + activation
    ca = np.zeros((n, dim))
    cb = _random_directions(rng, n, dim) * dist
    return float(np.min(pair_barrier(ca, Ra, sa_, cb, Rb, sb_).value))
