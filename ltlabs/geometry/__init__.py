"""Ellipsoids, exact separation, clearance and collision barriers with analytic gradients.

Pure numpy except :func:`clearance`, which calls coal. See ``docs/geometry.md``.
"""

from ltlabs.geometry.barriers import (
    KINDS,
    Barrier,
    barrier,
    pair_barrier,
    pair_separated,
    pencil_separated,
    region_barrier,
    separated,
)
from ltlabs.geometry.distance import clearance
from ltlabs.geometry.ellipsoid import (
    PLANES,
    Ellipsoid,
    characteristic_cubic,
    delta,
    discriminant,
    dual_matrix,
    normalize_conic,
    shadow,
    shadow_discriminant,
    sphere,
)

__all__ = [
    "KINDS",
    "PLANES",
    "Barrier",
    "Ellipsoid",
    "barrier",
    "characteristic_cubic",
    "clearance",
    "delta",
    "discriminant",
    "dual_matrix",
    "normalize_conic",
    "pair_barrier",
    "pair_separated",
    "pencil_separated",
    "region_barrier",
    "separated",
    "shadow",
    "shadow_discriminant",
    "sphere",
]
