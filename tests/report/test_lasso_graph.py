"""``lasso_of`` (scipy csgraph SCCs and a backward search) against networkx as the oracle: the
nodes on a path to a non-trivial strongly connected component with an accepting state, on random
automata and words, including words with no accepting run."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from ltlabs.report.automata import lasso_of


class RandomBuchi:
    """A random non-deterministic automaton over letters 0..L-1 (``delta`` as Buchi.delta)."""

    def __init__(self, rng, n_states: int, n_letters: int, density: float):
        self.init = 0
        self.accepting = rng.random(n_states) < 0.3
        self.table = rng.random((n_states, n_letters, n_states)) < density

    def delta(self, letters):
        return np.stack([self.table[:, a, :] for a in letters], axis=1)  # (Q, n, Q)


def oracle(buchi, letters, loop):
    n = len(letters)
    d = buchi.delta(letters)
    g = nx.DiGraph()
    stack = [(0, int(q)) for q in np.flatnonzero(d[buchi.init, 0])]
    g.add_nodes_from(stack)
    while stack:
        p, q = stack.pop()
        nxt = p + 1 if p + 1 < n else loop
        for q2 in np.flatnonzero(d[q, nxt]):
            v = (nxt, int(q2))
            if v not in g:
                stack.append(v)
            g.add_edge((p, q), v)
    good = set()
    for comp in nx.strongly_connected_components(g):
        some = next(iter(comp))
        if (len(comp) > 1 or g.has_edge(some, some)) and any(buchi.accepting[q] for _, q in comp):
            good |= comp
    keep = set(good)
    for v in good:
        keep |= nx.ancestors(g, v)
    return keep, {(a, b) for a, b in g.edges if a in keep and b in keep}


@pytest.mark.parametrize("seed", range(40))
def test_lasso_nodes_and_edges_match_networkx(seed):
    rng = np.random.default_rng(seed)
    buchi = RandomBuchi(rng, int(rng.integers(1, 7)), 3, float(rng.uniform(0.05, 0.5)))
    n = int(rng.integers(1, 6))
    letters = [int(x) for x in rng.integers(0, 3, n)]
    loop = int(rng.integers(0, n))
    nodes, edges = oracle(buchi, letters, loop)
    got = lasso_of(buchi, letters, loop)
    assert got.nodes == nodes
    assert got.edges == edges


def test_no_accepting_cycle_gives_an_empty_lasso():
    """A self-loop on a rejecting state and an accepting state with no cycle: nothing is kept."""
    rng = np.random.default_rng(0)
    buchi = RandomBuchi(rng, 2, 1, 0.0)
    buchi.accepting = np.array([False, True])
    buchi.table[0, 0, 0] = buchi.table[0, 0, 1] = True  # 1 accepting but a dead end
    got = lasso_of(buchi, [0], 0)
    assert got.nodes == set() and got.edges == set()
    buchi.table[1, 0, 1] = True  # now 1 loops: (0, 0) and (0, 1) are kept
    assert lasso_of(buchi, [0], 0).nodes == {(0, 0), (0, 1)}
