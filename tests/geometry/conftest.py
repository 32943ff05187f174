"""Session data for the geometry tests: ≥ 10,000 random pairs per dimension with coal distances."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracles import coal_distance, random_pairs


@pytest.fixture(scope="session")
def pair_sets():
    """{d: (ca, Ra, sa, cb, Rb, sb, coal distance)} over ≥ 10,000 pairs per dimension."""
    rng = np.random.default_rng(20261214)
    sizes = {"uniform": 4000, "elongated": 3000, "round": 2000, "nested": 1000, "near": 600}
    out = {}
    for d in (2, 3):
        parts = [random_pairs(rng, n, d, fam) for fam, n in sizes.items()]
        arrays = [np.concatenate([p[k] for p in parts]) for k in range(6)]
        dist = np.array([coal_distance(*(a[i] for a in arrays)) for i in range(len(arrays[0]))])
        out[d] = (*arrays, dist)
    return out
