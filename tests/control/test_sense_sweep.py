"""The kernel's sensing step (``ltlabs.control.kernel.sense``: all pairs for small teams, sort
and sweep above ``SWEEP_AGENTS``) against brute force: every pair's distance in numpy."""

import numpy as np
import pytest

from ltlabs.control.kernel import SWEEP_AGENTS, sense


@pytest.mark.parametrize("N", [0, 1, 2, 7, SWEEP_AGENTS, SWEEP_AGENTS + 1, 60, 150])
@pytest.mark.parametrize("dim", [2, 3])
def test_sensed_pairs_are_all_pairs_within_d_con(N, dim):
    rng = np.random.default_rng(N + 10 * dim)
    ai, aj = np.triu_indices(N, 1)
    for trial in range(20):
        # clustered or spread teams, x or y the long axis, ties on the sweep axis
        spread = rng.choice([5.0, 40.0, 200.0], size=dim)
        base = rng.uniform(-1.0, 1.0, (N, dim)) * spread
        if N > 3:
            base[2, :2] = base[3, :2]  # same place
            base[0] = np.round(base[0])  # integers: the distance 5 below is exact
            base[1] = base[0]
            base[1, trial % 2] += 5.0  # exactly d_con = 5 apart along x or y: sensed (≤)
        d_con = rng.uniform(2.0, 12.0, N)
        dcon2 = np.minimum(d_con[ai], d_con[aj]) ** 2
        if N > 3:
            dcon2[0] = 25.0
        out = np.empty(max(len(ai), 1), np.int64)
        S = sense(base, ai.astype(np.int64), aj.astype(np.int64), dcon2, out)
        want = np.flatnonzero(np.sum((base[ai] - base[aj]) ** 2, axis=1) <= dcon2)
        assert np.array_equal(out[:S], want)
        if N > 3:
            assert 0 in want  # the boundary case is part of what is checked
