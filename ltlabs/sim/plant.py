"""The plant side of one right-hand side evaluation as one compiled (numba) call: the
commanded τ made finite, its per-agent norms (peak torque), the actuator limits and the
dissipative friction f_i = c_i ‖q_i‖ R_i q̇_i of :mod:`ltlabs.sim.dynamics` (the same formulas;
``tests/sim`` compares the run with and without it through the monitors' figures). Imported by
``TeamODE`` at construction only (numba stays out of ``ltlabs check`` and ``plan``).
"""

from __future__ import annotations

import numpy as np

from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)


@njit(cache=True)
def plant_torque(
    y: np.ndarray,
    tau: np.ndarray,
    q_off: np.ndarray,
    c_true: np.ndarray,
    rot_cs: np.ndarray,
    limit: np.ndarray,
    friction: bool,
    tau_norm: np.ndarray,
    saturated: np.ndarray,
) -> None:
    """τ − f at state ``y`` (team vectors) into ``tau`` (overwritten); ‖τ_i‖ of the commanded
    (finite) τ into ``tau_norm``, and whether the limit clipped agent i into ``saturated``.

    ``limit``: (Σ n_i,) per-coordinate limits (inf where none); ``friction``: whether to apply
    the dissipative friction (False: the caller applies another model)."""
    nq = len(tau)
    c, s = rot_cs[0], rot_cs[1]
    for i in range(len(q_off) - 1):
        a, b = q_off[i], q_off[i + 1]
        nrm = 0.0
        sat = False
        qq = 0.0
        for k in range(a, b):
            x = tau[k]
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
            qq += y[k] * y[k]
        tau_norm[i] = np.sqrt(nrm)
        saturated[i] = sat
        if friction:
            # f_i = c_i ‖q_i‖ R_i q̇_i, R_i rotating the coordinate pairs (a, a+1), (a+2, a+3)…
            k_f = c_true[i] * np.sqrt(qq)
            k = a
            while k + 1 < b:
                va, vb = y[nq + k], y[nq + k + 1]
                tau[k] -= k_f * (c * va - s * vb)
                tau[k + 1] -= k_f * (s * va + c * vb)
                k += 2
            if k < b:
                tau[k] -= k_f * y[nq + k]
