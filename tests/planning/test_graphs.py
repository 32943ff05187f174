"""The planner's own Dijkstra and SCCs (:mod:`ltlabs.planning.graphs`) against scipy's csgraph and
networkx on random graphs: the same distances, predecessors that lie on shortest paths, the same
strongly connected components; and the scipy path above :data:`SMALL_EDGES`."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.sparse.csgraph import dijkstra as sp_dijkstra

from ltlabs.planning import graphs
from ltlabs.planning.graphs import NO_PRED, Graph, dijkstra, on_cycle, strong_components


def _random_graph(rng: np.random.Generator, n: int, density: float, zero_costs: bool):
    m = rng.binomial(n * n, density)
    src = rng.integers(0, n, m)
    dst = rng.integers(0, n, m)
    pairs = np.unique(np.stack([src, dst], 1), axis=0)  # a product has no parallel edges
    src, dst = pairs[:, 0], pairs[:, 1]
    cost = rng.choice([0.0, 1.0, 2.5], size=src.size) if zero_costs else rng.random(src.size)
    return src, dst, cost


def _cases():
    rng = np.random.default_rng(16)
    for i in range(60):
        n = int(rng.integers(1, 40))
        yield rng, n, float(rng.choice([0.02, 0.1, 0.3])), bool(i % 3 == 0)


def _nx(n, src, dst, cost):
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    for a, b, c in zip(src.tolist(), dst.tolist(), cost.tolist(), strict=True):
        g.add_edge(a, b, weight=c)
    return g


def _check_preds(dist, pred, g: Graph, sources):
    """Each reached non-source node's predecessor is an edge on a shortest path."""
    for v in np.flatnonzero(np.isfinite(dist)).tolist():
        if v in sources:
            assert dist[v] == 0.0
            continue
        u = int(pred[v])
        assert u >= 0, v
        lo, hi = g.indptr[u], g.indptr[u + 1]
        hit = np.flatnonzero(g.indices[lo:hi] == v)
        assert hit.size == 1
        assert math.isclose(dist[u] + g.data[lo + hit[0]], dist[v], rel_tol=1e-12, abs_tol=1e-12)
    assert (pred[~np.isfinite(dist)] == NO_PRED).all()


def test_dijkstra_and_scc_match_scipy_and_networkx():
    for rng, n, density, zero_costs in _cases():
        src, dst, cost = _random_graph(rng, n, density, zero_costs)
        g = Graph.from_edges(n, src, dst, cost)
        assert g.small(3)
        sp = csr_matrix((cost, (src, dst)), shape=(n, n))
        ref_g = _nx(n, src, dst, cost)
        srcs = rng.choice(n, size=min(n, 3), replace=False)
        # multi-source, nearest source
        d, p = dijkstra(g, srcs, min_only=True, return_predecessors=True)
        d_sp = sp_dijkstra(sp, indices=srcs, min_only=True)
        np.testing.assert_allclose(d, d_sp, rtol=1e-12, atol=0)
        ref = nx.multi_source_dijkstra_path_length(ref_g, set(srcs.tolist()))
        for v in range(n):
            assert math.isclose(d[v], ref.get(v, math.inf), rel_tol=1e-12)
        _check_preds(d, p, g, set(srcs.tolist()))
        # one row per source, with a limit
        limit = float(np.median(d_sp[np.isfinite(d_sp)])) if np.isfinite(d_sp).any() else 1.0
        d2, p2 = dijkstra(g, srcs, limit=limit, return_predecessors=True)
        d2_sp = sp_dijkstra(sp, indices=srcs, limit=limit)
        np.testing.assert_allclose(d2, d2_sp, rtol=1e-12, atol=0)
        for r, s in enumerate(srcs.tolist()):
            _check_preds(d2[r], p2[r], g, {s})
        # reversed graph = the transpose
        rd = dijkstra(g.reversed(), srcs, min_only=True)
        np.testing.assert_allclose(rd, sp_dijkstra(sp.T.tocsr(), indices=srcs, min_only=True))
        # strongly connected components: the same partition
        comp = strong_components(g)
        _, comp_sp = connected_components(sp, directed=True, connection="strong")
        pairs = {(int(a), int(b)) for a, b in zip(comp, comp_sp, strict=True)}
        assert len(pairs) == len(set(comp.tolist())) == len(set(comp_sp.tolist()))
        nx_sccs = {frozenset(c) for c in nx.strongly_connected_components(ref_g)}
        ours = {frozenset(np.flatnonzero(comp == c).tolist()) for c in set(comp.tolist())}
        assert ours == nx_sccs
        cyc = on_cycle(g, src, dst)
        for v in range(n):
            on = any(len(c) > 1 and v in c for c in nx_sccs) or ref_g.has_edge(v, v)
            assert bool(cyc[v]) == on


def test_edge_cost_and_parallel_edges_summed_as_csr():
    g = Graph.from_edges(3, np.array([0, 0, 1]), np.array([1, 1, 2]), np.array([1.0, 2.0, 4.0]))
    sp = csr_matrix((np.array([1.0, 2.0, 4.0]), ([0, 0, 1], [1, 1, 2])), shape=(3, 3))
    assert g.cost(0, 1) == sp[0, 1] == 3.0
    assert g.cost(1, 2) == 4.0 and g.cost(2, 0) == 0.0
    assert g.num_edges == 2


def test_large_graphs_go_to_scipy(monkeypatch: pytest.MonkeyPatch):
    rng = np.random.default_rng(3)
    src, dst, cost = _random_graph(rng, 200, 0.1, False)
    small = Graph.from_edges(200, src, dst, cost)
    monkeypatch.setattr(graphs, "SMALL_EDGES", 10)
    large = Graph.from_edges(200, src, dst, cost)
    assert not large.small() and not small.small()  # decided per call, on the module's limit
    d_large, p_large = dijkstra(large, [0, 5], min_only=True, return_predecessors=True)
    monkeypatch.setattr(graphs, "SMALL_EDGES", 10**9)
    d_small, _ = dijkstra(small, [0, 5], min_only=True, return_predecessors=True)
    np.testing.assert_allclose(d_large, d_small, rtol=1e-12)
    _check_preds(d_large, p_large, large, {0, 5})
    sp = csr_matrix((cost, (src, dst)), shape=(200, 200))
    rd = dijkstra(large.reversed(), [7], min_only=True)  # transposed by scipy
    np.testing.assert_allclose(rd, sp_dijkstra(sp.T.tocsr(), indices=[7], min_only=True))
    monkeypatch.setattr(graphs, "SMALL_EDGES", 10)
    a = strong_components(large)
    monkeypatch.setattr(graphs, "SMALL_EDGES", 10**9)
    b = strong_components(large)
    assert len({(int(x), int(y)) for x, y in zip(a, b, strict=True)}) == len(set(a.tolist()))


@pytest.mark.parametrize(
    "task",
    [
        "GF r1 & GF r4",
        "F(r2 & F(r5 & F r3))",
        "GF r2 & G(r3 -> X r4)",
        "F r1 & F G r6",
        "(!r2 U r5) & GF r7",
    ],
)
def test_optimal_lasso_is_the_same_with_and_without_scipy(monkeypatch: pytest.MonkeyPatch, task):
    """The lasso search on one agent's product (8 regions on a ring), with every search done by
    scipy and with every one done here: the same cost and a path of that cost."""
    from ltlabs.abstraction import transition_system
    from ltlabs.logic import product, translate
    from ltlabs.planning.lasso import optimal_lasso, step_cost
    from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

    rad = 8.0 * 8 / (2 * math.pi)
    regs = tuple(
        Region(
            f"r{i + 1}",
            (rad * math.cos(2 * math.pi * i / 8), rad * math.sin(2 * math.pi * i / 8)),
            2.0,
            frozenset({f"r{i + 1}"}),
        )
        for i in range(8)
    )
    agent = AgentSpec("a1", RobotSpec(), regs[0].center, (0.0,), 100.0, (), task)
    m = Mission("t", Workspace(rad + 10, 2), regs, (agent,), planner=PlannerOptions())
    ts = transition_system(m, "a1", d_bar=1.0)
    out = []
    for limit in (0, 10**9):  # every search by scipy, then every one here
        monkeypatch.setattr(graphs, "SMALL_EDGES", limit)
        prod = product(ts, translate(task))
        lasso = optimal_lasso(prod, 10.0)
        assert lasso is not None
        ring = [*lasso.prefix, *lasso.cycle]
        walked = sum(step_cost(prod, a, b) for a, b in itertools.pairwise(ring))
        assert math.isclose(walked, lasso.prefix_cost + lasso.suffix_cost, abs_tol=1e-9)
        out.append(lasso.prefix_cost + 10.0 * lasso.suffix_cost)
    assert math.isclose(out[0], out[1], rel_tol=1e-12)
