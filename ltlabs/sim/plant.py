"""The closed loop's right-hand side in one compiled (numba) call, and the plant side of it.

:func:`closed_loop_rhs` is one evaluation of paper eq. (dynamics) under eq. (control law) and
eq. (adaptation law) but the forward dynamics: the controller's kernel
(``ltlabs.control.kernel.evaluate_team``), its Pinocchio terms (``add_dynamics_terms``), then
:func:`plant_into` (the commanded τ made finite, its per-agent norms for the peak torque, the
actuator limits, the friction and the disturbance) and the state derivative but q̈, which
Pinocchio's ABA gives (``TeamODE.__call__``, :mod:`ltlabs.sim.dynamics`). One call instead of a
Python layer per step: the right-hand side of the paper spec cost 25 µs, about half of it Python
around the kernel.

Friction (Assumption 1) is written here once, :func:`friction_into`: f_i = c_i ‖q_i‖ A_i q̇_i with
A_i the friction model's matrix (``simulation.friction_model``: R_i of
:func:`ltlabs.sim.dynamics.friction_mixing` for the default dissipative model, the adversarial
one of :mod:`ltlabs.sim.perturbation`). The plant, ``TeamODE.friction`` and
``Perturbation.friction`` all call it. Imported by ``TeamODE`` at construction only (numba stays
out of ``ltlabs check`` and ``plan``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import types
from numba.core.extending import overload
from numba.experimental import structref

from ltlabs.control.kernel import evaluate_team
from ltlabs.control.team_kernel import add_dynamics_terms
from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)

__all__ = [
    "ClosedLoopTables",
    "closed_loop_rhs",
    "closed_loop_tables",
    "friction_into",
    "plant_into",
]

#: a tuple of typed tables (``TeamKernel.rhs``, the plant's ``P``)
Tables = tuple[Any, ...]


@structref.register
class ClosedLoopType(types.StructRef):
    """numba type of :class:`ClosedLoopTables` (fields ``kernel``, ``plant``)."""

    def preprocess_fields(self, fields: Any) -> tuple[Any, ...]:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class ClosedLoopTables(structref.StructRefProxy):
    """The tables of :func:`closed_loop_rhs` (``TeamKernel.rhs`` and the plant's), held on the
    compiled side: a call passes one reference instead of ≈ 130 arrays, whose unboxing was
    10 µs of a 23 µs right-hand side (paper spec). Made by :func:`closed_loop_tables`."""


structref.define_boxing(ClosedLoopType, ClosedLoopTables)


def _new_tables(kernel: Tables, plant: Tables) -> Any:
    """Typed by :func:`_new_tables_impl` (numba only)."""
    raise NotImplementedError("compiled only (closed_loop_tables)")


@overload(_new_tables)
def _new_tables_impl(kernel: Any, plant: Any) -> Any:
    tables_type = ClosedLoopType([("kernel", kernel), ("plant", plant)])

    def impl(kernel: Any, plant: Any) -> Any:  # numba: the same annotations as the typing
        t = structref.new(tables_type)
        t.kernel = kernel
        t.plant = plant
        return t

    return impl


@njit(cache=True)
def closed_loop_tables(kernel: Tables, plant: Tables) -> ClosedLoopTables:
    """The :class:`ClosedLoopTables` of ``TeamKernel.rhs`` and the plant's tables (they keep
    referring to the same arrays: what Python writes into them, the compiled side reads)."""
    tables: ClosedLoopTables = _new_tables(kernel, plant)
    return tables


@njit(cache=True)
def friction_into(
    y: np.ndarray,
    q_off: np.ndarray,
    c_true: np.ndarray,
    A: np.ndarray,
    a_off: np.ndarray,
    sign: float,
    out: np.ndarray,
) -> None:
    """``out`` += sign · f at state ``y`` = (q, q̇, …) (team vectors): f_i = c_i ‖q_i‖ A_i q̇_i,
    A_i the (n_i × n_i) block of agent i stored row-major in ``A`` from ``a_off[i]``."""
    nq = q_off[-1]
    for i in range(len(q_off) - 1):
        a, b = q_off[i], q_off[i + 1]
        n = b - a
        qq = 0.0
        for k in range(a, b):
            qq += y[k] * y[k]
        k_f = c_true[i] * np.sqrt(qq)
        o = a_off[i]
        for r in range(n):
            s = 0.0
            for c in range(n):
                s += A[o + r * n + c] * y[nq + a + c]
            out[a + r] += sign * (k_f * s)


@njit(cache=True)
def plant_into(
    y: np.ndarray,
    tau_cmd: np.ndarray,
    P: Tables,
    tau: np.ndarray,
    tau_norm: np.ndarray,
    saturated: np.ndarray,
) -> None:
    """The torque the plant feels, τ − f + d, into ``tau`` from the commanded ``tau_cmd``;
    ‖τ_i‖ of the commanded (finite) τ into ``tau_norm``, whether the limit clipped agent i into
    ``saturated``. ``P`` = (q_off, c_i, friction blocks A, their offsets, per-coordinate
    limits (inf where none), disturbance d (team vector), whether to add d)."""
    q_off, c_true, A, a_off, limit, dist, with_d = P
    for i in range(len(q_off) - 1):
        nrm = 0.0
        sat = False
        for k in range(q_off[i], q_off[i + 1]):
            x = tau_cmd[k]
            if not np.isfinite(x):
                x = 0.0  # outside D_i: the guarantee event stops the integration
            nrm += x * x
            if x > limit[k]:
                x = limit[k]
                sat = True
            elif x < -limit[k]:
                x = -limit[k]
                sat = True
            tau[k] = x
        tau_norm[i] = np.sqrt(nrm)
        saturated[i] = sat
    friction_into(y, q_off, c_true, A, a_off, -1.0, tau)
    if with_d:  # the external disturbance acts on the plant, not through the motors
        for k in range(len(tau)):
            tau[k] += dist[k]


@njit(cache=True)
def closed_loop_rhs(
    y: np.ndarray,
    nq: int,
    tables: ClosedLoopTables,
    tau: np.ndarray,
    tau_norm: np.ndarray,
    saturated: np.ndarray,
    ydot: np.ndarray,
) -> int:
    """ẏ at ``y`` = (q, q̇, ĉ) but q̈ (``ydot[nq:2nq]`` is left to the forward dynamics), the
    plant's τ into ``tau`` (:func:`plant_into`); ``tables``: :func:`closed_loop_tables` of
    ``TeamKernel.rhs`` (tables, work and output arrays: the controller's τ, ĉ̇, β, … of this
    state are left in its outputs) and the plant's. Returns the number of sensed agent pairs
    (``TeamKernel.make_eval``)."""
    K, R, C, work, man, out, X = tables.kernel
    N = len(out[1])
    q = y[:nq]
    v = y[nq : 2 * nq]
    S: int = evaluate_team(q, v, y[2 * nq : 2 * nq + N], K, R, C, work, man, out)
    add_dynamics_terms(v, C[0][0], X, out[0])
    plant_into(y, out[0], tables.plant, tau, tau_norm, saturated)
    for k in range(nq):
        ydot[k] = v[k]
    for i in range(N):
        ydot[2 * nq + i] = out[1][i]
    return S
