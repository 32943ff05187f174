"""The domain rules every stage applies the same way: Definition 1 (an agent is in a region),
the goal disc of a round and the pair sensing radius d_con, with one rounding tolerance.

Definition 1 of the paper: agent i is in region π_k when its base position p_Bi satisfies
‖p_Bi − p_k‖ ≤ r_k − d̄_Bi (its whole body, within d̄_Bi of the base, is then inside π_k).
The goal condition under paper eq. (gamma_i) asks the goal base to lie ε further in:
‖p_B − p_k‖ ≤ r_k − d̄_B − ε. The neighbour relation is symmetric with
d_con_ij = min(d_con_i, d_con_j) (the Lyapunov argument needs j ∈ N_i ⇔ i ∈ N_j).

Every comparison with these radii allows :data:`TOL` of rounding, so that a base exactly on the
limit (the paper's agent 2 starts there with d̄_B = 1) is in, and a base placed at the limit by
one stage is in for every later stage. The one rule that is not a membership test is
:func:`strictly_inside` (the stay factor 1 − ‖e‖²/R² of the controller must be positive, so
there it is the open disc, no tolerance).

This module imports only numpy: the spec, abstraction, control, sim, verification and sweep
stages all read it.

>>> in_region([2.75, 0.0], [0.0, 0.0], 4.0, 1.25)     # on the Definition-1 limit
True
>>> in_region([2.75 + 2e-9, 0.0], [0.0, 0.0], 4.0, 1.25)
False
>>> strictly_inside([2.75, 0.0], [0.0, 0.0], 4.0, 1.25)
False
>>> float(goal_disc_radius(4.0, 1.0, 0.25))
2.75
>>> pair_d_con(8.0, 6.0)
6.0
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "TOL",
    "definition1_radius",
    "depth",
    "goal_disc_radius",
    "in_region",
    "pair_d_con",
    "strictly_inside",
]

#: m: the rounding every Definition-1 and goal-disc comparison allows (a base that one stage
#: put on a limit is on the right side of it for every later stage).
TOL = 1e-9

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]


def definition1_radius(region_radius: Any, d_bar: Any) -> Any:
    """r_k − d̄_B: the radius of the disc of base positions that are in π_k (Definition 1);
    scalars or arrays (broadcast). Negative when the agent does not fit in the region."""
    return region_radius - d_bar


def depth(base: ArrayLike, center: ArrayLike, region_radius: Any, d_bar: Any) -> Any:
    """(r_k − d̄_B) − ‖p_B − p_k‖: how far inside the Definition-1 disc the base lies (< 0:
    outside). ``base`` (..., d) and ``center`` (..., d) broadcast over the leading axes."""
    e = np.asarray(base, float) - np.asarray(center, float)
    dist = np.linalg.norm(e) if e.ndim == 1 else np.linalg.norm(e, axis=-1)
    out = definition1_radius(region_radius, d_bar) - dist
    return float(out) if np.ndim(out) == 0 else out


def in_region(
    base: ArrayLike, center: ArrayLike, region_radius: Any, d_bar: Any, *, inside: float = 0.0
) -> Any:
    """Definition 1: ‖p_B − p_k‖ ≤ r_k − d̄_B − ``inside`` (to :data:`TOL`); ``inside`` > 0 asks
    for that much depth (an agent that stays next arrives deeper, ``ltlabs.sim.execute``)."""
    ok = depth(base, center, region_radius, d_bar) >= inside - TOL
    return bool(ok) if np.ndim(ok) == 0 else ok


def strictly_inside(base: ArrayLike, center: ArrayLike, region_radius: Any, d_bar: Any) -> bool:
    """‖p_B − p_k‖ < r_k − d̄_B with r_k − d̄_B > 0: the open disc where the stay factor
    β_i,stay = 1 − ‖p_B − p_k‖²/(r_k − d̄_B)² is positive (no tolerance: it is a sign)."""
    R = definition1_radius(region_radius, d_bar)
    return bool(R > 0.0 and depth(base, center, region_radius, d_bar) > 0.0)


def goal_disc_radius(
    region_radius: Any,
    d_bar: Any,
    epsilon: float,
    *,
    height_offset: Any = None,
) -> Any:
    """Radius of the disc where a goal base may lie: r_k − d̄_B − ε (the goal condition under
    paper eq. (gamma_i)). In 3-D the base keeps to its plane, ``height_offset`` = |z_k − z_B|
    away from the region's centre: the disc is that plane's cut of the ball, radius −1 when the
    plane misses it. Scalars or arrays (broadcast)."""
    rho = np.asarray(definition1_radius(region_radius, d_bar), float) - epsilon
    if height_offset is not None:
        dz = np.abs(np.asarray(height_offset, float))
        rho = np.where(rho >= dz, np.sqrt(np.maximum(rho * rho - dz * dz, 0.0)), -1.0)
    return float(rho) if rho.ndim == 0 else rho


def pair_d_con(d_con_i: Any, d_con_j: Any) -> Any:
    """d_con of a pair: min(d_con_i, d_con_j) (symmetric neighbourhoods); scalars or arrays."""
    if isinstance(d_con_i, np.ndarray) or isinstance(d_con_j, np.ndarray):
        return np.minimum(d_con_i, d_con_j)
    return min(float(d_con_i), float(d_con_j))
