"""Shortest paths and strongly connected components of product graphs, without scipy when small.

Importing ``scipy.sparse.csgraph`` costs ≈ 0.2 s of CPU (``scipy.sparse`` and its array-API layer,
then ``scipy.sparse.linalg`` and ``scipy.linalg`` through csgraph's Laplacian module) while the
products of the shipped specs have 3 to ≈ 2,000 edges and are searched in a millisecond. So
graphs of at most :data:`SMALL_EDGES` edges are searched here with ``heapq`` (Dijkstra)
and an iterative Tarjan (SCCs), larger ones with :mod:`scipy.sparse.csgraph`, imported then. Both
give the same distances (tests/planning/test_graphs.py checks them against scipy and networkx on
random graphs); among paths of equal cost the predecessors may differ.

:class:`Graph` is a compressed sparse row adjacency (the layout of ``scipy.sparse.csr_matrix``):
row u's edges are ``indices[indptr[u]:indptr[u + 1]]`` with costs ``data[...]``. Parallel edges
are summed as ``csr_matrix`` sums them; a product has none. Graphs beyond :data:`SMALL_EDGES` edges
are built and transposed by scipy (faster than numpy's lexsort there).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix

    from ltlabs.logic.product import Product

#: Largest graph searched without scipy, and the most edges × sources of one search here.
#: Measured (load 7.5): here ≈ 1 µs an edge (Dijkstra 17–24 ms, SCCs 12 ms on 20,000 edges),
#: csgraph ≈ 0.02 µs; importing csgraph costs ≈ 0.1–0.2 s of CPU. The products of the shipped
#: specs have ≤ 2,121 edges; the peer benchmark's (K = 200 patrol-5, K = 100 visit-8, pruned)
#: 10,050 and 12,324, searched in a warm process, where scipy is the faster. The choice depends
#: on the graph and the sources only, so one product is always searched the same way.
SMALL_EDGES = 5_000
SMALL_WORK = 40_000
#: scipy's "no predecessor".
NO_PRED = -9999


@dataclass(eq=False)
class Graph:
    """A directed graph with float edge costs in CSR layout (module docstring)."""

    num_nodes: int
    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    _lists: tuple[list[int], list[int], list[float]] | None = field(default=None, repr=False)
    _scipy: Any = field(default=None, repr=False)

    @classmethod
    def from_edges(
        cls, num_nodes: int, src: np.ndarray, dst: np.ndarray, cost: np.ndarray
    ) -> Graph:
        src = np.asarray(src, dtype=np.int64)
        dst = np.asarray(dst, dtype=np.int64)
        cost = np.asarray(cost, dtype=float)
        if src.size > SMALL_EDGES:  # searched by scipy anyway: its C++ conversion (a lexsort
            from scipy.sparse import csr_matrix  # of 200,000 edges takes 57 ms)

            sp = csr_matrix((cost, (src, dst)), shape=(num_nodes, num_nodes))
            return cls(num_nodes, sp.indptr, sp.indices, sp.data, _scipy=sp)
        order = np.lexsort((dst, src))
        s, d, c = src[order], dst[order], cost[order]
        if s.size > 1:
            first = np.ones(s.size, dtype=bool)
            first[1:] = (s[1:] != s[:-1]) | (d[1:] != d[:-1])
            if not first.all():  # parallel edges: summed, as csr_matrix does
                c = np.add.reduceat(c, np.flatnonzero(first))
                s, d = s[first], d[first]
        indptr = np.zeros(num_nodes + 1, dtype=np.int64)
        np.cumsum(np.bincount(s, minlength=num_nodes), out=indptr[1:])
        return cls(num_nodes, indptr, d, c)

    @property
    def num_edges(self) -> int:
        return int(self.indices.size)

    def small(self, sources: int = 1) -> bool:
        """Whether searches from ``sources`` sources (one at a time) are done without scipy."""
        e = self.num_edges
        return e <= SMALL_EDGES and e * max(1, sources) <= SMALL_WORK

    def with_added(self, delta: float) -> Graph:
        """The same graph with ``delta`` added to every edge cost."""
        return Graph(self.num_nodes, self.indptr, self.indices, self.data + delta)

    def reversed(self) -> Graph:
        if self.num_edges > SMALL_EDGES:  # as from_edges
            sp = self.to_scipy().T.tocsr()
            return Graph(self.num_nodes, sp.indptr, sp.indices, sp.data, _scipy=sp)
        src = np.repeat(np.arange(self.num_nodes), np.diff(self.indptr))
        return Graph.from_edges(self.num_nodes, self.indices, src, self.data)

    def cost(self, u: int, v: int) -> float:
        """Cost of the edge u → v, 0 if there is none (as ``csr_matrix[u, v]``)."""
        lo, hi = int(self.indptr[u]), int(self.indptr[u + 1])
        hit = np.flatnonzero(self.indices[lo:hi] == v)
        return float(self.data[lo + hit[0]]) if hit.size else 0.0

    def lists(self) -> tuple[list[int], list[int], list[float]]:
        if self._lists is None:
            self._lists = (self.indptr.tolist(), self.indices.tolist(), self.data.tolist())
        return self._lists

    def to_scipy(self) -> csr_matrix:
        if self._scipy is None:
            from scipy.sparse import csr_matrix

            n = self.num_nodes
            self._scipy = csr_matrix((self.data, self.indices, self.indptr), shape=(n, n))
        return self._scipy


def _dijkstra_one(
    g: Graph, sources: list[int], limit: float, dist: np.ndarray, pred: np.ndarray | None
) -> None:
    """Dijkstra from the set ``sources`` (distance 0 each) into the rows ``dist`` / ``pred``."""
    indptr, indices, data = g.lists()
    d: dict[int, float] = {}
    p: dict[int, int] = {}
    heap = [(0.0, s) for s in dict.fromkeys(sources)]
    best = {s: 0.0 for _, s in heap}
    heapq.heapify(heap)
    while heap:
        du, u = heapq.heappop(heap)
        if u in d:
            continue
        d[u] = du
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            if v in d:
                continue
            dv = du + data[e]
            if dv <= limit and dv < best.get(v, math.inf):
                best[v] = dv
                p[v] = u
                heapq.heappush(heap, (dv, v))
    if d:
        keys = np.fromiter(d.keys(), dtype=np.int64, count=len(d))
        dist[keys] = np.fromiter(d.values(), dtype=float, count=len(d))
    if pred is not None and p:
        keys = np.fromiter(p.keys(), dtype=np.int64, count=len(p))
        pred[keys] = np.fromiter(p.values(), dtype=np.int64, count=len(p))


def dijkstra(
    g: Graph,
    indices: np.ndarray | list[int],
    *,
    min_only: bool = False,
    limit: float = math.inf,
    return_predecessors: bool = False,
    use_scipy: bool | None = None,
) -> Any:
    """``scipy.sparse.csgraph.dijkstra`` on ``g`` (same arguments and results, ``indices`` a
    1-D array): with ``min_only`` the distance from the nearest source, (n,); otherwise one row
    per source, (len(indices), n). Nodes farther than ``limit`` get ``inf``; predecessors are
    :data:`NO_PRED` where there is none. With ``min_only`` and ``return_predecessors`` it
    returns (dist, pred) (scipy also returns the sources). ``use_scipy`` overrides the choice
    by size (:meth:`Graph.small`), for a caller that searches one graph many times."""
    idx = np.atleast_1d(np.asarray(indices, dtype=np.int64))
    if use_scipy is None:
        use_scipy = not g.small(1 if min_only else idx.size)
    if use_scipy:
        from scipy.sparse.csgraph import dijkstra as sp_dijkstra

        out = sp_dijkstra(
            g.to_scipy(),
            indices=idx,
            min_only=min_only,
            limit=limit,
            return_predecessors=return_predecessors,
        )
        if min_only and return_predecessors:
            return out[0], out[1]
        return out
    n = g.num_nodes
    rows = 1 if min_only else idx.size
    dist = np.full((rows, n), np.inf)
    pred = np.full((rows, n), NO_PRED, dtype=np.int32) if return_predecessors else None
    if min_only:
        _dijkstra_one(g, idx.tolist(), limit, dist[0], None if pred is None else pred[0])
    else:
        for r, s in enumerate(idx.tolist()):
            _dijkstra_one(g, [s], limit, dist[r], None if pred is None else pred[r])
    if min_only:
        dist = dist[0]
        pred = None if pred is None else pred[0]
    return (dist, pred) if return_predecessors else dist


def strong_components(g: Graph) -> np.ndarray:
    """A label per node, equal for nodes of one strongly connected component (as
    ``connected_components(directed=True, connection="strong")``, up to renaming)."""
    if not g.small():
        from scipy.sparse.csgraph import connected_components

        return np.asarray(connected_components(g.to_scipy(), directed=True, connection="strong")[1])
    indptr, indices, _ = g.lists()
    n = g.num_nodes
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work = [(root, indptr[root])]  # (node, next edge to look at)
        while work:
            u, e = work[-1]
            if e < indptr[u + 1]:
                work[-1] = (u, e + 1)
                v = indices[e]
                if index[v] < 0:
                    index[v] = low[v] = counter
                    counter += 1
                    stack.append(v)
                    on_stack[v] = True
                    work.append((v, indptr[v]))
                elif on_stack[v] and index[v] < low[u]:
                    low[u] = index[v]
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                if low[u] < low[parent]:
                    low[parent] = low[u]
            if low[u] == index[u]:
                while True:
                    v = stack.pop()
                    on_stack[v] = False
                    comp[v] = n_comp
                    if v == u:
                        break
                n_comp += 1
    return np.asarray(comp, dtype=np.int64)


def on_cycle(g: Graph, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Per node: whether some cycle goes through it (a strongly connected component of more
    than one node, or a self-loop); ``src`` / ``dst`` are the edge arrays ``g`` was built from."""
    comp = strong_components(g)
    size = np.bincount(comp, minlength=1)
    loop = np.zeros(g.num_nodes, dtype=bool)
    loop[src[src == dst]] = True
    out: np.ndarray = (size[comp] > 1) | loop
    return out


def product_graph(prod: Product, tie: float = 0.0) -> Graph:
    """The product's edges as a :class:`Graph`, each cost + ``tie`` (cached on the product: the
    searches of one plan share it)."""
    cache: dict[float, Graph] | None = getattr(prod, "_graphs", None)
    if cache is None:
        cache = {}
        prod._graphs = cache  # type: ignore[attr-defined]
    g = cache.get(tie)
    if g is None:
        if 0.0 not in cache:
            cache[0.0] = Graph.from_edges(prod.num_states, prod.src, prod.dst, prod.cost)
        g = cache[0.0].with_added(tie) if tie else cache[0.0]
        cache[tie] = g
    return g
