"""Ellipsoids, exact separation, clearance and collision barriers with analytic gradients.

Pure numpy except :func:`clearance`, which calls coal. See ``docs/geometry.md``. The building
blocks of the tests (``characteristic_cubic``, ``discriminant``, ``shadow``, ``delta``,
``normalize_conic``, ``dual_matrix``) are imported from :mod:`ltlabs.geometry.ellipsoid`.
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
from ltlabs.geometry.ellipsoid import Ellipsoid, sphere

__all__ = [
    "KINDS",
    "Barrier",
    "Ellipsoid",
    "barrier",
    "clearance",
    "pair_barrier",
    "pair_separated",
    "pencil_separated",
    "region_barrier",
    "separated",
    "sphere",
]
