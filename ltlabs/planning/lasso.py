"""Optimal accepting lasso of a product automaton (Dijkstra and SCCs of :mod:`.graphs`).

A lasso is a path from an initial product state to an accepting state s (the prefix) followed by
a cycle through s (the suffix), repeated forever. Its cost is prefix + w · suffix, so the optimum
is

    min over accepting s of  dist(init, s) + w · cycle(s),
    cycle(s) = min over edges s → t of  c(s, t) + dist(t, s).

dist(init, ·) is one multi-source Dijkstra. dist(·, s) for the candidate states s comes from
Dijkstra on the reversed graph, one source per call on a graph small enough to be searched
without scipy, a batch of 16 with it (:mod:`.graphs`). Only accepting states in a
non-trivial strongly connected component (or with a self-loop) are candidates; they are taken in
increasing dist(init, s), each call with Dijkstra's ``limit`` set to what could still beat the best
lasso found so far, and the search stops once dist(init, s) alone reaches it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ltlabs.logic.product import Product
from ltlabs.planning.graphs import Graph, dijkstra, on_cycle, product_graph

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


#: Target regions per block of the same-label relaxation of :func:`prefix_distances`.
_RELAX_BLOCK = 512


def prefix_distances(prod: Product, g: Graph | None = None) -> tuple[np.ndarray, np.ndarray]:
    """dist(init, ·) and the shortest-path predecessors over *prefixes* of lassos (each round
    with the tie-break :data:`ROUND_TIE`).

    On a product that leaves out the moves between distinct regions of one label set
    (``prune=True``, :mod:`ltlabs.logic.product`), a cycle never needs such a move and a prefix
    needs at most one, as its last round: the run of same-label regions that ends at the loop
    point s is replaced by its first region followed by one move into s (triangle inequality; the
    word is unchanged). Dropping that last move too, as the pruned product alone would, is wrong
    when the loop point matters (A, B labelled a, C labelled b on a line 12 m apart, start A,
    ``GF a & GF b``, w = 10: A→B then (C B)^ω costs 252; without the move 264). So after
    Dijkstra on the pruned product, every state (k, q) is relaxed once over the states (k', q')
    of its label class with an edge (k', q') → (k, q) of the full product: cost C[k', k]; the
    predecessor of a relaxed state is then (k', q'), joined by a move the product does not
    list."""
    cached: tuple[np.ndarray, np.ndarray] | None = getattr(prod, "_prefix_distances", None)
    if cached is not None:
        return cached
    out = _prefix_distances(prod, g if g is not None else product_graph(prod, ROUND_TIE))
    prod._prefix_distances = out  # type: ignore[attr-defined]  # the three searches share it
    return out


def _prefix_distances(prod: Product, g: Graph) -> tuple[np.ndarray, np.ndarray]:
    d0, pred = dijkstra(g, indices=prod.initial, min_only=True, return_predecessors=True)
    sysm = prod.system
    if not getattr(sysm, "prune_same_label", False) or prod.num_states == 0:
        return d0, pred
    d0 = d0.copy()
    pred = pred.copy()
    lab = sysm.valuation  # label class of each region
    k_sys = prod.state_sys
    C = sysm.C
    delta = prod.buchi.delta(sysm.valuations)  # (Q, Λ, Q)
    base = d0.copy()  # relax from the Dijkstra distances only: one extra move
    for v in np.unique(lab[k_sys]).tolist():
        states = np.flatnonzero(lab[k_sys] == v)
        for q1 in np.unique(prod.state_q[states]).tolist():
            src = states[(prod.state_q[states] == q1) & np.isfinite(base[states])]
            if src.size == 0:
                continue
            ks = k_sys[src]
            for q2 in np.flatnonzero(delta[q1, v]).tolist():
                dst = states[prod.state_q[states] == q2]
                for lo in range(0, dst.size, _RELAX_BLOCK):
                    blk = dst[lo : lo + _RELAX_BLOCK]
                    kd = k_sys[blk]
                    via = base[src][:, None] + C[ks][:, kd] + ROUND_TIE  # (src, blk)
                    via[ks[:, None] == kd[None, :]] = np.inf  # a distinct region
                    arg = via.argmin(axis=0)
                    val = via[arg, np.arange(blk.size)]
                    better = val < d0[blk] - 1e-12
                    d0[blk[better]] = val[better]
                    pred[blk[better]] = src[arg[better]]
    return d0, pred


def step_cost(prod: Product, a: int, b: int) -> float:
    """Cost of the round from product state a to b, also for the same-label move of a
    relaxed prefix (:func:`prefix_distances`), which the product does not list."""
    sysm = prod.system
    ta, tb = sysm.tuples[prod.state_sys[a]], sysm.tuples[prod.state_sys[b]]
    return float(sum(sysm.C[x, y] for x, y in zip(ta, tb, strict=True)))


def optimal_lasso(prod: Product, suffix_weight: float) -> Lasso | None:
    """The lasso of least prefix + ``suffix_weight`` · suffix cost, or None if the product has no
    accepting run (its language is empty)."""
    n = prod.num_states
    if n == 0 or prod.initial.size == 0 or not prod.accepting.any():
        return None
    exact = product_graph(prod)
    g = product_graph(prod, ROUND_TIE)
    d0, pred0 = prefix_distances(prod, g)
    acc = np.flatnonzero(prod.accepting & np.isfinite(d0))
    if acc.size == 0:
        return None
    acc = acc[on_cycle(g, prod.src, prod.dst)[acc]]
    if acc.size == 0:
        return None
    acc = acc[np.argsort(d0[acc], kind="stable")]
    rev = g.reversed()
    indptr, indices, data = g.indptr, g.indices, g.data
    w = float(suffix_weight)
    # one cycle search at a time without scipy (each with the limit the last one left), in
    # batches with it (:mod:`.graphs`)
    use_scipy = not g.small(acc.size)
    step = _BATCH if use_scipy else 1
    # total, s, t, reverse predecessors, cycle
    best: tuple[float, int, int, np.ndarray | None, float] = (np.inf, -1, -1, None, np.inf)
    for lo in range(0, acc.size, step):
        batch = acc[lo : lo + step]
        batch = batch[d0[batch] < best[0]]
        if batch.size == 0:
            break
        if np.isfinite(best[0]) and w > 0:
            limit = float(np.max((best[0] - d0[batch]) / w)) * (1 + 1e-9) + 1e-9
        else:
            limit = np.inf
        dr, pr = dijkstra(
            rev, indices=batch, limit=limit, return_predecessors=True, use_scipy=use_scipy
        )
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
    pre_cost = sum(exact.cost(a, b) or step_cost(prod, a, b) for a, b in itertools.pairwise(prefix))
    ring = [s, *cycle]
    suf_cost = sum(exact.cost(a, b) for a, b in itertools.pairwise(ring))
    return Lasso(tuple(prefix), tuple(cycle), pre_cost, suf_cost)


def distances_to_accepting_cycles(prod: Product) -> np.ndarray:
    """Per product state, the least cost (each round + :data:`ROUND_TIE`) of a path to an
    accepting state on a cycle (``inf`` if none): the anytime search's heuristic H_i."""
    out = np.full(prod.num_states, np.inf)
    if prod.num_states == 0:
        return out
    g = product_graph(prod, ROUND_TIE)
    good = np.flatnonzero(prod.accepting & on_cycle(g, prod.src, prod.dst))
    if good.size:
        out = dijkstra(g.reversed(), indices=good, min_only=True)
    return out
