"""Optimal accepting lasso of a product automaton, vectorised with scipy's csgraph.

A lasso is a path from an initial product state to an accepting state s (the prefix) followed by
a cycle through s (the suffix), repeated forever. Its cost is prefix + w · suffix, so the optimum
is

    min over accepting s of  dist(init, s) + w · cycle(s),
    cycle(s) = min over edges s → t of  c(s, t) + dist(t, s).

dist(init, ·) is one multi-source Dijkstra. dist(·, s) for the candidate states s comes from
Dijkstra on the reversed graph, from a batch of sources per call. Only accepting states in a
non-trivial strongly connected component (or with a self-loop) are candidates; they are taken in
increasing dist(init, s), each batch with Dijkstra's ``limit`` set to what could still beat the best
lasso found so far, and the search stops once dist(init, s) alone reaches it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components, dijkstra

from ltlabs.logic.product import Product

_BATCH = 16
#: Added to every round's cost so that, among lassos of equal cost, one with fewer rounds wins
#: (no idle rounds); 1e-7 per round cannot reorder plans whose costs differ by more than that.
#: The one source of this tie-break for every search of :mod:`ltlabs.planning`.
ROUND_TIE = 1e-7


@dataclass(frozen=True)
class Lasso:
    """Product states of an optimal lasso: ``prefix`` from an initial state to the accepting
    state s (``prefix[-1]``), ``cycle`` the states after s around the cycle, ``cycle[-1] == s``."""

    prefix: tuple[int, ...]
    cycle: tuple[int, ...]
    prefix_cost: float
    suffix_cost: float


def _path(pred: np.ndarray, target: int) -> list[int]:
    out = [target]
    while pred[out[-1]] >= 0:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def optimal_lasso(prod: Product, suffix_weight: float) -> Lasso | None:
    """The lasso of least prefix + ``suffix_weight`` · suffix cost, or None if the product has no
    accepting run (its language is empty)."""
    n = prod.num_states
    if n == 0 or prod.initial.size == 0 or not prod.accepting.any():
        return None
    exact = prod.csr()
    g = exact.copy()
    g.data = g.data + ROUND_TIE
    d0, pred0, _ = dijkstra(g, indices=prod.initial, min_only=True, return_predecessors=True)
    acc = np.flatnonzero(prod.accepting & np.isfinite(d0))
    if acc.size == 0:
        return None
    _, comp = connected_components(g, directed=True, connection="strong")
    size = np.bincount(comp)
    loop = np.zeros(n, dtype=bool)
    loop[prod.src[prod.src == prod.dst]] = True
    acc = acc[(size[comp[acc]] > 1) | loop[acc]]
    if acc.size == 0:
        return None
    acc = acc[np.argsort(d0[acc], kind="stable")]
    rev = g.T.tocsr()
    indptr, indices, data = g.indptr, g.indices, g.data
    w = float(suffix_weight)
    # total, s, t, reverse predecessors, cycle
    best: tuple[float, int, int, np.ndarray | None, float] = (np.inf, -1, -1, None, np.inf)
    for lo in range(0, acc.size, _BATCH):
        batch = acc[lo : lo + _BATCH]
        batch = batch[d0[batch] < best[0]]
        if batch.size == 0:
            break
        if np.isfinite(best[0]) and w > 0:
            limit = float(np.max((best[0] - d0[batch]) / w)) * (1 + 1e-9) + 1e-9
        else:
            limit = np.inf
        dr, pr = dijkstra(rev, indices=batch, limit=limit, return_predecessors=True)
        for b, s in enumerate(batch):
            row = slice(indptr[s], indptr[s + 1])
            tot = data[row] + dr[b, indices[row]]
            if tot.size == 0:
                continue
            i = int(np.argmin(tot))
            cyc = float(tot[i])
            total = float(d0[s]) + w * cyc
            if total < best[0] - 1e-12:
                best = (total, int(s), int(indices[row][i]), pr[b].copy(), cyc)
    total, s, t, pr, cyc = best
    if s < 0:
        return None
    assert pr is not None  # set with s
    prefix = _path(pred0, s)
    cycle = [t]
    while cycle[-1] != s:
        cycle.append(int(pr[cycle[-1]]))
    pre_cost = sum(float(exact[a, b]) for a, b in itertools.pairwise(prefix))
    ring = [s, *cycle]
    suf_cost = sum(float(exact[a, b]) for a, b in itertools.pairwise(ring))
    return Lasso(tuple(prefix), tuple(cycle), pre_cost, suf_cost)
