"""Exact optimum over region lassos, by Dijkstra over lap relations (certification pass).

The lasso search of :mod:`ltlabs.planning.lasso` is optimal among lassos whose cycle closes in the
product; a region cycle v whose run closes only after b > 1 laps is charged b · c(v) there. This
pass searches region cycles directly. A node is (s0, s, R, A): s0 the cycle's base system state,
s the current one, R ⊆ Q × Q the pairs (q, q') such that the Büchi automaton can go from q to q'
reading the path so far, A ⊆ R the pairs whose run enters an accepting state on the way
(the last state included). An edge s → s' maps R to R ∘ δ_s' and A to (A ∘ δ_s') ∪ (R ∘ δ_s'
into F). A cycle v (back at s0 after ≥ 1 step) is accepted from q iff from q the lap graph R
reaches a cycle of R that uses an A edge; its cost is w · c(v) + min over such q of
dist(init, (s0, q)). Nodes are deduplicated exactly, keeping the least cost, so this is plain
Dijkstra and exact over region lassos (any number of laps, nondeterministic automata). Nodes are
ordered by the lower bound dist_min(s0) + w · (c(path) + h), h = Σ_i ‖p_k0i − p_ki‖ the direct
way back to s0 (round costs are centre distances, so h is consistent and A* stays exact), and
pruned against the best plan known, so the search stops early. A budget (:data:`MAX_EXPANDED`,
:data:`MAX_SCANNED`) bounds its time.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ltlabs.logic.product import Product
from ltlabs.planning.lasso import ROUND_TIE, prefix_distances

#: Budget per group: expanded search nodes, and successors examined from them (those within the
#: cost limit), which is what the time follows (≈ 1 µs each); beyond either the fast plan is kept,
#: uncertified.
MAX_EXPANDED = 200_000
MAX_SCANNED = 300_000

#: A search node: (start system state s0, system state s, lap relations R and A as bytes).
_Key = tuple[int, int, bytes, bytes]
#: best[key]: (cost, parent key, system state, R, A).
_Entry = tuple[float, "_Key | None", int, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]
#: Lap relations after one more letter: (R', A', R' bytes, A' bytes).
_Lap = tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_], bytes, bytes]


@dataclass(frozen=True)
class ExactResult:
    """``complete``: the search finished within the budget, so the best region lasso costs
    ``total`` or more than the bound given; ``prefix``/``cycle`` (product state ids / system
    states) are set when a lasso cheaper than the bound was found."""

    complete: bool
    expanded: int
    scanned: int = 0
    total: float = np.inf
    prefix: tuple[int, ...] = ()
    cycle: tuple[int, ...] = ()
    #: No region lasso costs less than min(this, the bound given): the least A* key left when the
    #: search stopped early (admissible: the heuristic is consistent), the bound when complete.
    lower_bound: float = 0.0


def _closure(r: np.ndarray) -> np.ndarray:
    """Reflexive-transitive closure of a bool (Q, Q) relation (repeated squaring)."""
    c: np.ndarray = r | np.eye(r.shape[0], dtype=bool)
    while True:
        n: np.ndarray = (c.astype(np.uint8) @ c.astype(np.uint8)) > 0
        if (n == c).all():
            return c
        c = n


def _good(r: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Büchi states q from which L(v)^ω is accepted, v the lap with relations (r, a)."""
    star = _closure(r)
    on_acc_cycle = (a & star.T).any(axis=1)  # x with (x, y) ∈ A and y →* x
    good: npt.NDArray[np.bool_] = (star.astype(np.uint8) @ on_acc_cycle.astype(np.uint8)) > 0
    return good


def exact_lasso(
    prod: Product,
    suffix_weight: float,
    bound: float,
    *,
    max_expanded: int | None = None,
    max_scanned: int | None = None,
    deadline: float = np.inf,
) -> ExactResult:
    """The cheapest region lasso of cost below ``bound`` (module docstring), if any.

    Parameters
    ----------
    prod : Product
    suffix_weight : float
    bound : float
        The cost of a plan already known (the fast lasso); only cheaper lassos are searched.
    max_expanded, max_scanned : int
        Budget of expanded nodes and of successors examined (default :data:`MAX_EXPANDED`,
        :data:`MAX_SCANNED`); when either runs out the result has ``complete=False``.
    deadline : float
        ``time.perf_counter()`` value past which the search stops (``complete=False``).
    """
    import time

    max_expanded = MAX_EXPANDED if max_expanded is None else max_expanded
    max_scanned = MAX_SCANNED if max_scanned is None else max_scanned
    w = float(suffix_weight)
    sysn = prod.system
    q_n = prod.buchi.num_states
    m = len(sysn.tuples)
    if prod.num_states == 0 or prod.initial.size == 0:
        return ExactResult(True, 0, lower_bound=bound)
    g = prod.csr().copy()
    g.data = g.data + ROUND_TIE
    d0, pred = prefix_distances(prod, g)
    dq = np.full((m, q_n), np.inf)
    dq[prod.state_sys, prod.state_q] = d0
    sid = np.full((m, q_n), -1, dtype=np.int64)
    sid[prod.state_sys, prod.state_q] = np.arange(prod.num_states)
    dmin = dq.min(axis=1)
    delta = prod.buchi.delta(sysn.valuations).transpose(1, 0, 2).astype(np.uint8)  # (Λ, Q, Q)
    acc = prod.buchi.accepting
    lab = sysn.valuation
    tgt = np.flatnonzero(sysn.targets)
    labs_t = lab[tgt]
    uniq_l = np.unique(labs_t)
    tup = sysn.tuples
    C = sysn.C
    Cz = C.copy()
    np.fill_diagonal(Cz, 0.0)  # h: a path back to s0 costs at least the direct distances
    slack = 1e-9 * max(1.0, abs(bound)) if np.isfinite(bound) else 0.0
    pruned = bool(getattr(sysn, "prune_same_label", False))

    heap: list[tuple[float, float, int, _Key]] = []
    best: dict[_Key, _Entry] = {}  # key -> (cost, parent key, system state, R, A)
    memo: dict[tuple[bytes, bytes], dict[int, _Lap]] = {}  # (R, A) bytes -> {label: lap}
    goods: dict[tuple[bytes, bytes], npt.NDArray[np.bool_]] = {}  # (R, A) bytes -> mask
    counter = 0
    for s0 in np.flatnonzero(np.isfinite(dmin) & (dmin < bound - slack)).tolist():
        r0 = np.diag(np.isfinite(dq[s0]))
        a0 = np.zeros((q_n, q_n), dtype=bool)
        key: _Key = (s0, s0, r0.tobytes(), a0.tobytes())
        best[key] = (0.0, None, s0, r0, a0)
        heap.append((float(dmin[s0]), 0.0, counter, key))
        counter += 1
    heapq.heapify(heap)
    top: tuple[float, _Key | None, int] = (bound - slack, None, -1)  # total, node key, q
    expanded = scanned = 0
    while heap:
        lb, cost, _, key = heapq.heappop(heap)
        if lb >= top[0]:
            break
        entry = best[key]
        if entry[0] < cost:
            continue
        s0, s = key[0], key[1]
        _, _, _, r, a = entry
        if (
            expanded >= max_expanded
            or scanned >= max_scanned
            or (expanded % 256 == 0 and time.perf_counter() > deadline)
        ):
            return ExactResult(False, expanded, scanned, lower_bound=min(lb, top[0]))
        expanded += 1
        c_row = np.zeros(tgt.size)
        h_row = np.zeros(tgt.size)
        for k in range(tup.shape[1]):
            c_row += C[tup[s, k], tup[tgt, k]]
            h_row += Cz[tup[tgt, k], tup[s0, k]]
        per_lab = memo.get(key[2:])
        if per_lab is None:  # lap relations depend only on (R, A): shared by many nodes
            ru, au = r.astype(np.uint8), a.astype(np.uint8)
            per_lab = {}
            for li in uniq_l.tolist():
                r2 = (ru @ delta[li]) > 0
                if not r2.any():
                    continue
                a2 = ((au @ delta[li]) > 0) | (r2 & acc[None, :])
                per_lab[li] = (r2, a2, r2.tobytes(), a2.tobytes())
            memo[key[2:]] = per_lab
        lim = (top[0] - dmin[s0]) / w if w > 0 else np.inf
        new = cost + c_row + ROUND_TIE
        within = new + h_row < lim if w > 0 else np.ones(tgt.size, dtype=bool)
        if pruned:  # a cycle never needs a move within one label class (lasso.prefix_distances)
            within &= (labs_t != lab[s]) | (tgt == s)
        ok = np.flatnonzero(within)
        scanned += ok.size
        for i in ok.tolist():
            pl = per_lab.get(int(labs_t[i]))
            if pl is None:
                continue
            s2 = int(tgt[i])
            c2 = float(new[i])
            k2 = (s0, s2, pl[2], pl[3])
            old = best.get(k2)
            if old is not None and old[0] <= c2:
                continue
            best[k2] = (c2, key, s2, pl[0], pl[1])
            if s2 == s0:
                good = goods.get(k2[2:])
                if good is None:
                    good = goods[k2[2:]] = _good(pl[0], pl[1])
                good = good & np.isfinite(dq[s0])
                if good.any():
                    q = int(np.argmin(np.where(good, dq[s0], np.inf)))
                    total = float(dq[s0, q]) + w * c2
                    if total < top[0]:
                        top = (total, k2, q)
            heapq.heappush(heap, (float(dmin[s0]) + w * (c2 + h_row[i]), c2, counter, k2))
            counter += 1
    total, node, q = top
    if node is None:
        return ExactResult(True, expanded, scanned, lower_bound=bound)
    cycle: list[int] = []
    while (parent := best[node][1]) is not None:  # back to the start node (s0, s0, Id, ∅)
        cycle.append(best[node][2])
        node = parent
    cycle = cycle[::-1]
    path = [int(sid[cycle[-1], q])]
    while pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return ExactResult(
        True, expanded, scanned, total, tuple(path[::-1]), tuple(cycle), lower_bound=total
    )
