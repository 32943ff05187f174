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
import time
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


class _LapSearch:
    """The arrays and memo tables of one exact search (module docstring)."""

    def __init__(self, prod: Product, w: float, bound: float) -> None:
        sysn = prod.system
        q_n = prod.buchi.num_states
        m = len(sysn.tuples)
        self.prod, self.w = prod, w
        d0, self.pred = prefix_distances(prod)
        self.dq = np.full((m, q_n), np.inf)
        self.dq[prod.state_sys, prod.state_q] = d0
        self.sid = np.full((m, q_n), -1, dtype=np.int64)
        self.sid[prod.state_sys, prod.state_q] = np.arange(prod.num_states)
        self.dmin = self.dq.min(axis=1)
        # (Λ, Q, Q)
        self.delta = prod.buchi.delta(sysn.valuations).transpose(1, 0, 2).astype(np.uint8)
        self.acc = prod.buchi.accepting
        self.lab = sysn.valuation
        self.tgt = np.flatnonzero(sysn.targets)
        self.labs_t = self.lab[self.tgt]
        self.uniq_l = np.unique(self.labs_t)
        self.delta_u = self.delta[self.uniq_l]
        self.tup = sysn.tuples
        self.C = sysn.C
        cz = self.C.copy()
        np.fill_diagonal(cz, 0.0)  # h: a path back to s0 costs at least the direct way
        # per agent k: C[region, target's region k] and Cz[target's region k, region], so a
        # node's rows are a few row lookups
        self.c_to = [self.C[:, self.tup[self.tgt, k]] for k in range(self.tup.shape[1])]
        self.h_to = [cz[self.tup[self.tgt, k], :].T.copy() for k in range(self.tup.shape[1])]
        self.slack = 1e-9 * max(1.0, abs(bound)) if np.isfinite(bound) else 0.0
        self.pruned = bool(getattr(sysn, "prune_same_label", False))
        self.memo: dict[tuple[bytes, bytes], dict[int, _Lap]] = {}  # (R, A) -> {label: lap}
        self.goods: dict[tuple[bytes, bytes], npt.NDArray[np.bool_]] = {}  # (R, A) -> mask

    def rows(self, s0: int, s: int) -> tuple[np.ndarray, np.ndarray]:
        """Round costs s → every target, and the direct way back from each target to s0."""
        ts, t0 = self.tup[s], self.tup[s0]
        if len(self.c_to) == 1:
            return self.c_to[0][ts[0]], self.h_to[0][t0[0]]
        c_row = sum(ct[ts[k]] for k, ct in enumerate(self.c_to))
        h_row = sum(ht[t0[k]] for k, ht in enumerate(self.h_to))
        return np.asarray(c_row), np.asarray(h_row)

    def laps(self, key: tuple[bytes, bytes], r: np.ndarray, a: np.ndarray) -> dict[int, _Lap]:
        """The lap relations after one more letter, per label (shared by every node with the
        same (R, A))."""
        per_lab = self.memo.get(key)
        if per_lab is None:
            d = self.delta_u  # (labels, Q, Q) of the targets' labels
            r2s = np.matmul(r.astype(np.uint8), d) > 0
            a2s = (np.matmul(a.astype(np.uint8), d) > 0) | (r2s & self.acc[None, None, :])
            live = r2s.any(axis=(1, 2))
            per_lab = {
                li: (r2s[n], a2s[n], r2s[n].tobytes(), a2s[n].tobytes())
                for n, li in enumerate(self.uniq_l.tolist())
                if live[n]
            }
            self.memo[key] = per_lab
        return per_lab

    def closing(self, s0: int, k2: _Key, r2: np.ndarray, a2: np.ndarray) -> tuple[float, int]:
        """Back at s0: the cheapest prefix to a Büchi state from which the lap is accepted
        (its cost, the state), or (∞, −1)."""
        good = self.goods.get(k2[2:])
        if good is None:
            good = self.goods[k2[2:]] = _good(r2, a2)
        good = good & np.isfinite(self.dq[s0])
        if not good.any():
            return np.inf, -1
        q = int(np.argmin(np.where(good, self.dq[s0], np.inf)))
        return float(self.dq[s0, q]), q

    def expand(self, fr: _Frontier, key: _Key, entry: _Entry, cost: float) -> int:
        """The successors of node ``key`` (reached at ``cost``) within the cost limit of the
        best closed lasso: kept when cheaper than their node's best entry, closing a lap when
        back at s0, pushed. Returns how many successors were examined."""
        s0, s, w = key[0], key[1], self.w
        c_row, h_row = self.rows(s0, s)
        per_lab = self.laps((key[2], key[3]), entry[3], entry[4])
        lim = (fr.top[0] - self.dmin[s0]) / w if w > 0 else np.inf
        new = cost + c_row + ROUND_TIE
        within = new + h_row < lim if w > 0 else np.ones(self.tgt.size, dtype=bool)
        if self.pruned:  # a cycle never needs a move within one label class (prefix_distances)
            within &= (self.labs_t != self.lab[s]) | (self.tgt == s)
        ok = np.flatnonzero(within)
        for i in ok.tolist():
            pl = per_lab.get(int(self.labs_t[i]))
            if pl is None:
                continue
            s2 = int(self.tgt[i])
            c2 = float(new[i])
            k2 = (s0, s2, pl[2], pl[3])
            old = fr.best.get(k2)
            if old is not None and old[0] <= c2:
                continue
            fr.best[k2] = (c2, key, s2, pl[0], pl[1])
            if s2 == s0:
                pre, q = self.closing(s0, k2, pl[0], pl[1])
                if pre + w * c2 < fr.top[0]:
                    fr.top = (pre + w * c2, k2, q)
            fr.push(float(self.dmin[s0]) + w * (c2 + h_row[i]), c2, k2)
        return int(ok.size)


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

    ``bound``: the cost of a plan already known (the fast lasso); only cheaper lassos are
    searched. ``max_expanded``, ``max_scanned``: budget of expanded nodes and of successors
    examined (default :data:`MAX_EXPANDED`, :data:`MAX_SCANNED`); when either runs out, or
    ``deadline`` (a ``time.perf_counter()`` value) passes, the result has ``complete=False``.
    """
    max_expanded = MAX_EXPANDED if max_expanded is None else max_expanded
    max_scanned = MAX_SCANNED if max_scanned is None else max_scanned
    w = float(suffix_weight)
    if prod.num_states == 0 or prod.initial.size == 0:
        return ExactResult(True, 0, lower_bound=bound)
    st = _LapSearch(prod, w, bound)
    fr = _start_nodes(st, bound)
    expanded = scanned = 0
    while fr.heap:
        lb, cost, _, key = heapq.heappop(fr.heap)
        if lb >= fr.top[0]:
            break
        entry = fr.best[key]
        if entry[0] < cost:
            continue
        if (
            expanded >= max_expanded
            or scanned >= max_scanned
            or (expanded % 256 == 0 and time.perf_counter() > deadline)
        ):
            return ExactResult(False, expanded, scanned, lower_bound=min(lb, fr.top[0]))
        expanded += 1
        scanned += st.expand(fr, key, entry, cost)
    return _result(st, fr.best, fr.top, expanded, scanned, bound)


@dataclass
class _Frontier:
    """The open nodes (a heap by A* key, then cost, then insertion), the best entry per node,
    and the best closed lasso so far: (total, node key, q)."""

    heap: list[tuple[float, float, int, _Key]]
    best: dict[_Key, _Entry]
    top: tuple[float, _Key | None, int]
    counter: int = 0

    def push(self, lb: float, cost: float, key: _Key) -> None:
        heapq.heappush(self.heap, (lb, cost, self.counter, key))
        self.counter += 1


def _start_nodes(st: _LapSearch, bound: float) -> _Frontier:
    """One start node (s0, s0, Id, ∅) per base state s0 whose cheapest prefix is below the
    bound."""
    q_n = st.prod.buchi.num_states
    heap: list[tuple[float, float, int, _Key]] = []
    best: dict[_Key, _Entry] = {}
    for s0 in np.flatnonzero(np.isfinite(st.dmin) & (st.dmin < bound - st.slack)).tolist():
        r0 = np.diag(np.isfinite(st.dq[s0]))
        a0 = np.zeros((q_n, q_n), dtype=bool)
        key: _Key = (s0, s0, r0.tobytes(), a0.tobytes())
        best[key] = (0.0, None, s0, r0, a0)
        heap.append((float(st.dmin[s0]), 0.0, len(heap), key))
    heapq.heapify(heap)
    return _Frontier(heap, best, (bound - st.slack, None, -1), len(heap))


def _result(
    st: _LapSearch,
    best: dict[_Key, _Entry],
    top: tuple[float, _Key | None, int],
    expanded: int,
    scanned: int,
    bound: float,
) -> ExactResult:
    """The finished search's lasso, backtracked: the cycle through the search tree, the prefix
    through the product's shortest-path tree."""
    total, node, q = top
    if node is None:
        return ExactResult(True, expanded, scanned, lower_bound=bound)
    cycle: list[int] = []
    while (parent := best[node][1]) is not None:  # back to the start node (s0, s0, Id, ∅)
        cycle.append(best[node][2])
        node = parent
    cycle = cycle[::-1]
    path = [int(st.sid[cycle[-1], q])]
    while st.pred[path[-1]] >= 0:
        path.append(int(st.pred[path[-1]]))
    return ExactResult(
        True, expanded, scanned, total, tuple(path[::-1]), tuple(cycle), lower_bound=total
    )
