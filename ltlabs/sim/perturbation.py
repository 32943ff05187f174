"""Perturbation models of a simulated run, all seeded by ``simulation.seed``.

- **Friction** (Assumption 1: ‖f_i(q_i, q̇_i)‖ ≤ c_i ‖q_i‖ ‖q̇_i‖), ``simulation.friction_model``:
  ``dissipative`` (default) f_i = c_i ‖q_i‖ R_i q̇_i with R_i a fixed rotation by 60° on coordinate
  pairs (q̇ᵀf ≥ 0: it always takes energy out); ``adversarial`` f_i = −c_i ‖q_i‖ q̇_i, the worst
  case the assumption allows: it pushes along the velocity and injects energy, which only the
  adaptive term ĉ_i ‖q_i‖ q̇_i of the control law can cancel. Both meet the bound with equality.
- **Initial velocities** ``simulation.initial_velocity``: q̇_i(t0) uniform in [−v, v] per
  coordinate (the paper's proof allows any q̇(t0)).
- **External disturbance** ``simulation.disturbance: {kind, bound, frequency}``: a generalised
  force d_i(t) added to the plant, M q̈ + N q̇ + g + f = τ + d, with ‖d_i(t)‖ ≤ ``bound`` at every
  t. ``sinusoidal``: bound · u_i sin(2π f t + φ_i), a fixed random unit direction u_i;
  ``random``: a band-limited random signal, Σ_m a_m u_im sin(2π f_m t + φ_m) with random
  frequencies f_m ≤ ``frequency``, unit directions and Σ a_m = bound. Both are smooth functions of
  t (the adaptive integrator needs that; a sample-and-hold signal would not be).
- **Sensing noise** ``simulation.sensing_noise``: agent i senses each neighbour j at
  q_j + n_j(t), n a band-limited random signal with |n_k(t)| ≤ the bound per coordinate
  (metres, radians); its own terms (own links and pairs, regions, workspace, stay, singularity,
  γ_i, its control and adaptation law, its side of pair and connectivity factors) use its true
  q_i (``TeamKernel.evaluate_raw(q, q̇, ĉ, q_sensed)``, one batched call in which every
  inter-agent pair is a factor in each agent's own view). One noise signal per coordinate: every
  agent that senses j sees the same q_j + n_j(t) (one measurement of j, shared). The plant, the
  monitors and the trace use the true q.

A new model is one entry of :data:`FRICTION_MODELS` or :data:`DISTURBANCES` here, its name in
the tuple of the same name in :mod:`ltlabs.spec.model` (what the loader accepts), a line in
docs/spec.md, and its test in tests/sim/test_perturbation.py.

The paper's Lyapunov argument (V non-increasing) holds for both friction models and any initial
velocity when σ > 0; it does not cover σ = 0 (no adaptation), a disturbance or sensing noise.
:func:`lyapunov_applies` says whether the run is within those assumptions; outside them the V
monitor records V without failing the run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.sim.dynamics import friction_mixing

if TYPE_CHECKING:
    from ltlabs.spec.model import SimulationOptions

RANDOM_COMPONENTS = 5  # sinusoids in a band-limited random signal


def adversarial_friction(n: int) -> np.ndarray:
    """−I: f_i = −c_i ‖q_i‖ q̇_i pushes along the velocity (the worst case Assumption 1 allows)."""
    return -np.eye(n)


#: Friction models (``simulation.friction_model``): name → the (n, n) matrix A_i of
#: f_i = c_i ‖q_i‖ A_i q̇_i for an agent of n coordinates, with ‖A_i‖ = 1.
FRICTION_MODELS: dict[str, Callable[[int], np.ndarray]] = {
    "dissipative": friction_mixing,  # R_i, a rotation by 60° on coordinate pairs
    "adversarial": adversarial_friction,
}


def friction_matrix(model: str, n: int) -> np.ndarray:
    """The matrix A_i of f_i = c_i ‖q_i‖ A_i q̇_i (:data:`FRICTION_MODELS`)."""
    if model not in FRICTION_MODELS:
        raise ValueError(f"friction model {model!r}: expected one of {', '.join(FRICTION_MODELS)}")
    return FRICTION_MODELS[model](n)


@dataclass(frozen=True)
class Signal:
    """s(t) = Σ_m amp[m] · dirs[m] sin(2π freq[m] t + phase[m]), a smooth bounded vector signal:
    ‖s(t)‖ ≤ Σ amp (``dirs`` unit rows) or |s_k(t)| ≤ Σ amp (``dirs`` with |entries| ≤ 1)."""

    amp: np.ndarray  # (M,)
    freq: np.ndarray  # (M,)
    phase: np.ndarray  # (M,)
    dirs: np.ndarray  # (M, n)

    def __call__(self, t: float) -> np.ndarray:
        w = self.amp * np.sin(2.0 * np.pi * self.freq * t + self.phase)
        s: np.ndarray = w @ self.dirs
        return s

    @property
    def bound(self) -> float:
        return float(np.sum(self.amp))


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=n)
    u: np.ndarray = v / max(float(np.linalg.norm(v)), 1e-12)
    return u


def sinusoidal_disturbance(
    bound: float, frequency: float, n: int, rng: np.random.Generator
) -> Signal:
    """bound · u sin(2π f t + φ), a fixed random unit direction u."""
    return Signal(
        np.array([bound]),
        np.array([frequency]),
        rng.uniform(0.0, 2 * np.pi, 1),
        _unit(rng, n)[None, :],
    )


def random_disturbance(bound: float, frequency: float, n: int, rng: np.random.Generator) -> Signal:
    """Σ_m a_m u_m sin(2π f_m t + φ_m), random f_m ≤ ``frequency``, unit u_m, Σ a_m = bound."""
    M = RANDOM_COMPONENTS
    a = rng.uniform(0.2, 1.0, M)
    return Signal(
        bound * a / a.sum(),
        rng.uniform(0.1 * frequency, frequency, M),
        rng.uniform(0.0, 2 * np.pi, M),
        np.array([_unit(rng, n) for _ in range(M)]),
    )


#: Disturbance kinds (``simulation.disturbance.kind``) but ``none``: name → the signal d_i(t)
#: of one agent, f(bound, frequency, n coordinates, rng) with ‖d_i(t)‖ ≤ bound at every t.
DISTURBANCES: dict[str, Callable[..., Signal]] = {
    "sinusoidal": sinusoidal_disturbance,
    "random": random_disturbance,
}


def disturbance_signal(
    kind: str, bound: float, frequency: float, n: int, rng: np.random.Generator
) -> Signal | None:
    """d_i(t) with ‖d_i(t)‖ ≤ ``bound`` (:data:`DISTURBANCES`), or None for ``none``/bound 0."""
    if kind == "none" or bound <= 0.0:
        return None
    if kind not in DISTURBANCES:
        known = ", ".join(["none", *DISTURBANCES])
        raise ValueError(f"disturbance kind {kind!r}: expected one of {known}")
    return DISTURBANCES[kind](bound, frequency, n, rng)


def noise_signal(
    bound: float, n: int, rng: np.random.Generator, frequency: float = 2.0
) -> Signal | None:
    """n(t) with |n_k(t)| ≤ ``bound`` per coordinate, band-limited to ``frequency`` Hz."""
    if bound <= 0.0:
        return None
    M = RANDOM_COMPONENTS
    a = rng.uniform(0.2, 1.0, M)
    return Signal(
        bound * a / a.sum(),
        rng.uniform(0.1 * frequency, frequency, M),
        rng.uniform(0.0, 2 * np.pi, M),
        rng.uniform(-1.0, 1.0, (M, n)),
    )


class Perturbation:
    """The seeded perturbations of one run, for the team's stacked coordinates.

    ``friction(y)`` is f of every agent; ``disturbance(t)`` d(t) (team vector, zeros when none);
    ``noise(t)`` the sensing noise on the stacked q (or None); ``initial_velocities()`` q̇(t0)
    per agent. ``rng`` streams: one per model, from ``simulation.seed``, so that turning one
    model on does not change the samples of another.
    """

    def __init__(
        self, sim: SimulationOptions, n_per_agent: Any, coord_agent: Any, c_true: Any
    ) -> None:
        self.sim = sim
        self.n = [int(x) for x in n_per_agent]
        self.off = np.concatenate([[0], np.cumsum(self.n)]).astype(int)
        self.nq = int(self.off[-1])
        self.coord_agent = np.asarray(coord_agent, int)
        self.N = len(self.n)
        self.c_true = np.asarray(c_true, float)
        self.c_coord = self.c_true[self.coord_agent]
        model = getattr(sim, "friction_model", "dissipative")
        self.friction_model = model
        self.A_all = np.zeros((self.nq, self.nq))  # block-diagonal A_i, one matvec for the team
        for i, ni in enumerate(self.n):
            sl = slice(self.off[i], self.off[i + 1])
            self.A_all[sl, sl] = friction_matrix(model, ni)
        seed = int(getattr(sim, "seed", 0))
        streams = np.random.SeedSequence(seed).spawn(3)
        kind = getattr(sim, "disturbance_kind", "none")
        bound = float(getattr(sim, "disturbance_bound", 0.0))
        freq = float(getattr(sim, "disturbance_frequency", 0.5))
        rng_d = np.random.default_rng(streams[0])
        self._dist = [disturbance_signal(kind, bound, freq, ni, rng_d) for ni in self.n]
        rng_n = np.random.default_rng(streams[1])
        nb = float(getattr(sim, "sensing_noise", 0.0))
        self._noise = noise_signal(nb, self.nq, rng_n)
        self._rng_v = np.random.default_rng(streams[2])

    @property
    def has_disturbance(self) -> bool:
        return any(d is not None for d in self._dist)

    def friction(self, y: np.ndarray) -> np.ndarray:
        """f_i = c_i ‖q_i‖ A_i q̇_i of every agent (team vector, Assumption 1 with equality), by
        the plant's own function (:func:`ltlabs.sim.plant.friction_into`)."""
        from ltlabs.sim.plant import friction_into

        blocks = [
            self.A_all[a:b, a:b].ravel() for a, b in zip(self.off[:-1], self.off[1:], strict=True)
        ]
        a_off = np.cumsum([0] + [n * n for n in self.n[:-1]]).astype(np.int64)
        f = np.zeros(self.nq)
        y = np.ascontiguousarray(y, dtype=float)
        friction_into(
            y, self.off.astype(np.int64), self.c_true, np.concatenate(blocks), a_off, 1.0, f
        )
        return f

    def disturbance(self, t: float) -> np.ndarray | None:
        if not self.has_disturbance:
            return None
        out = np.zeros(self.nq)
        for i, d in enumerate(self._dist):
            if d is not None:
                out[self.off[i] : self.off[i + 1]] = d(t)
        return out

    def noise(self, t: float) -> np.ndarray | None:
        return None if self._noise is None else self._noise(t)

    def initial_velocities(self) -> list[np.ndarray]:
        v = float(getattr(self.sim, "initial_velocity", 0.0))
        if v <= 0.0:
            return [np.zeros(ni) for ni in self.n]
        return [self._rng_v.uniform(-v, v, ni) for ni in self.n]


def lyapunov_applies(sim: SimulationOptions, sigma: float) -> tuple[bool, str]:
    """Whether the paper's V argument covers this run, and why not (empty when it does)."""
    why = []
    if sigma <= 0.0:
        why.append("σ = 0 (no adaptation)")
    if getattr(sim, "disturbance_kind", "none") != "none" and sim.disturbance_bound > 0.0:
        why.append(f"{sim.disturbance_kind} disturbance of bound {sim.disturbance_bound:g}")
    if getattr(sim, "sensing_noise", 0.0) > 0.0:
        why.append(f"sensing noise of bound {sim.sensing_noise:g}")
    return (not why), "; ".join(why)
