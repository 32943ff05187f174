"""Product automata T ⊗ B on hand-built tiny cases, cross-checked against Spot."""

import itertools
import json

import networkx as nx
import numpy as np
import pytest
import spot
from spot import buddy

from ltlabs.abstraction import feasibility_matrix, transition_system
from ltlabs.logic import product, team_product, translate
from ltlabs.planning.lasso import optimal_lasso
from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

D = 1.0


def _line(labels=None, start=(0.0, 0.0), agents=1, d_con=8.0, connected=True):
    """Regions a, b, c at x = 0, 6, 12 (radius 2)."""
    labels = labels or {"a": {"a"}, "b": {"b"}, "c": {"c"}}
    regions = tuple(
        Region(n, (6.0 * i, 0.0), 2.0, frozenset(labels[n])) for i, n in enumerate("abc")
    )
    ags = tuple(
        AgentSpec(
            f"r{i}",
            RobotSpec(),
            start,
            (0.0,),
            d_con,
            (f"r{i + 1}",) if connected and i + 1 < agents else (),
        )
        for i in range(agents)
    )
    return Mission("line", Workspace(30.0, 2), regions, ags)


def test_product_F_c_exact_states_and_edges():
    ts = transition_system(_line(), "r0", d_bar=D)
    b = translate("F c")
    qi = b.init
    (qa,) = np.flatnonzero(b.accepting)
    p = product(ts, b)
    # B&K Def. 4.62: (s, q) → (s', q') iff q' ∈ δ(q, L(s')); initial (a, q) with q ∈ δ(q0, L(a))
    assert p.initial_states == {("a", qi)}
    assert p.states == {("a", qi), ("b", qi), ("c", qa), ("a", qa), ("b", qa)}
    assert p.accepting_states == {("c", qa), ("a", qa), ("b", qa)}
    waiting = [("a", qi), ("b", qi)]
    done = [("a", qa), ("b", qa), ("c", qa)]
    want = {(u, v) for u in waiting for v in [*waiting, ("c", qa)]} | {
        (u, v) for u in done for v in done
    }
    assert p.edge_set() == want
    costs = {(u, v): c for u, v, c in p.edge_set(costs=True)}
    assert costs[("a", qi), ("c", qa)] == 12.0
    assert costs[("b", qi), ("b", qi)] == 0.0
    assert costs[("c", qa), ("b", qa)] == 6.0


def test_product_G_not_b_removes_region_b():
    ts = transition_system(_line(), "r0", d_bar=D)
    p = product(ts, translate("G !b"))
    assert p.states == {("a", 0), ("c", 0)}
    assert p.edge_set() == {(u, v) for u in p.states for v in p.states}
    assert p.accepting_states == p.states


def test_initial_state_reads_start_label():
    # start in a; "b" must hold at position 0 → no initial product state, empty language
    ts = transition_system(_line(), "r0", d_bar=D)
    p = product(ts, translate("b & F c"))
    assert p.num_states == 0 and optimal_lasso(p, 10.0) is None


def _ts_automaton(ts, bdict, aps):
    """T_i as a Spot automaton, independently of ltlabs: a pre-initial state, an edge into every
    region labelled with that region's full valuation over ``aps``, all runs accepting."""
    aut = spot.make_twa_graph(bdict)
    for p in aps:
        aut.register_ap(p)
    n = len(ts.states)
    aut.new_states(n + 1)
    aut.set_init_state(n)
    aut.set_acceptance(0, spot.acc_code("t"))

    def val(region):
        v = buddy.bddtrue
        for p in aps:
            var = buddy.bdd_ithvar(aut.register_ap(p))
            v &= var if p in ts.label(region) else buddy.bdd_not(var)
        return v

    for r in ts.initial:
        aut.new_edge(n, ts.states.index(r), val(r))
    for i in range(n):
        for j, v in enumerate(ts.states):
            aut.new_edge(i, j, val(v))
    return aut


@pytest.mark.parametrize(
    "formula",
    ["F c", "GF a & GF c", "G(a -> X b) & F c", "!b U c", "FG dock", "G !dock & GF c", "a & X X b"],
)
def test_product_language_equals_spot_product(formula):
    labels = {"a": {"a"}, "b": {"b", "dock"}, "c": {"c", "dock"}}
    ts = transition_system(_line(labels), "r0", d_bar=D)
    b = translate(formula)
    mine = product(ts, b).to_spot()
    ref = spot.product(_ts_automaton(ts, b.aut.get_dict(), b.aps), b.aut)
    assert spot.are_equivalent(mine, ref)
    assert mine.is_empty() == (optimal_lasso(product(ts, b), 10.0) is None)


def test_hoa_dot_json_exports():
    ts = transition_system(_line(), "r0", d_bar=D)
    p = product(ts, translate("GF a & GF c"))
    hoa = p.to_hoa()
    back = spot.automaton(hoa)
    assert back.num_states() == p.num_states + 1
    assert spot.are_equivalent(back, p.to_spot())
    assert f'"{p.state_name(int(p.initial[0]))}"' in hoa  # state names are in the HOA
    data = json.loads(p.to_json())
    assert len(data["states"]) == p.num_states and len(data["edges"]) == p.num_edges
    assert data["accepting"] == np.flatnonzero(p.accepting).tolist()
    dot = p.to_dot()
    assert dot.count("doublecircle") == int(p.accepting.sum())
    assert dot.count(" -> ") == p.num_edges + len(p.initial)


def _two_far_regions():
    """p and q 20 m apart: two connected agents can be in the same region, not in different ones."""
    regions = (
        Region("p", (0.0, 0.0), 3.0, frozenset({"p"})),
        Region("q", (20.0, 0.0), 3.0, frozenset({"q"})),
    )
    ags = (
        AgentSpec("a1", RobotSpec(), (0.0, 0.0), (0.0,), 8.0, ("a2",), "GF p"),
        AgentSpec("a2", RobotSpec(), (0.5, 0.5), (0.0,), 8.0, (), "GF q"),
    )
    return Mission("far", Workspace(40.0, 2), regions, ags)


def test_team_product_exact_states_on_feasible_rounds():
    m = _two_far_regions()
    tss = [transition_system(m, a, d_bar=D) for a in ("a1", "a2")]
    feas = {("a1", "a2"): feasibility_matrix(m, {"a1": D, "a2": D}, "a1", "a2")}
    assert feas["a1", "a2"].tolist() == [[True, False], [False, True]]
    b = translate("G a1.p")
    p = team_product(tss, b, feas)
    # G a1.p: only (p, p) is allowed and feasible
    assert p.states == {(("p", "p"), 0)}
    assert p.edge_set(costs=True) == {((("p", "p"), 0), (("p", "p"), 0), 0.0)}


def test_generalized_acceptance_where_naive_fails():
    """a1: GF p, a2: GF q, and they may never be apart: they must alternate (p, p), (q, q).
    The naive product of the two Büchi automata, accepting when both are accepting in the same
    state, has no accepting cycle; the planner's automaton (Spot's degeneralization) has one."""
    m = _two_far_regions()
    d = {"a1": D, "a2": D}
    tss = [transition_system(m, a, d_bar=D) for a in ("a1", "a2")]
    feas = {("a1", "a2"): feasibility_matrix(m, d, "a1", "a2")}
    joint = [("p", "p"), ("q", "q")]
    # naive, independent of ltlabs: states (joint, q1, q2), accepting iff q1 ∈ F1 and q2 ∈ F2
    b1, b2 = (
        spot.translate("GF a1.p", "Buchi", "sbacc"),
        spot.translate("GF a2.q", "Buchi", "sbacc"),
    )

    def succ(aut, q, letter):
        d = aut.get_dict()
        v = buddy.bddtrue
        for ap in aut.ap():
            var = buddy.bdd_ithvar(d.varnum(ap))
            v &= var if str(ap) in letter else buddy.bdd_not(var)
        return [e.dst for e in aut.out(q) if (e.cond & v) != buddy.bddfalse]

    g = nx.DiGraph()
    letter = lambda t: {f"a1.{t[0]}", f"a2.{t[1]}"}  # noqa: E731
    init = [
        (("p", "p"), x, y)
        for x in succ(b1, b1.get_init_state_number(), letter(("p", "p")))
        for y in succ(b2, b2.get_init_state_number(), letter(("p", "p")))
    ]
    stack, seen = list(init), set(init)
    while stack:
        t, x, y = stack.pop()
        for t2 in joint:
            for x2, y2 in itertools.product(succ(b1, x, letter(t2)), succ(b2, y, letter(t2))):
                g.add_edge((t, x, y), (t2, x2, y2))
                if (t2, x2, y2) not in seen:
                    seen.add((t2, x2, y2))
                    stack.append((t2, x2, y2))
    acc = {s for s in g if b1.state_is_accepting(s[1]) and b2.state_is_accepting(s[2])}
    cyclic = {
        n
        for c in nx.strongly_connected_components(g)
        if len(c) > 1 or any(g.has_edge(x, x) for x in c)
        for n in c
    }
    assert not acc & cyclic  # the naive product finds no plan
    # the planner's team product
    b = translate("GF a1.p & GF a2.q")
    p = team_product(tss, b, feas)
    lasso = optimal_lasso(p, 10.0)
    assert lasso is not None
    cyc = [p.regions(s) for s in lasso.cycle]
    assert ("p", "p") in cyc and ("q", "q") in cyc
    assert not p.to_spot().is_empty()


def _team_ts_automaton(names, start, joint, bdict, aps):
    """The synchronous team system restricted to ``joint`` as a Spot automaton, independently of
    ltlabs (letters over ``agent.label``)."""
    labels = {"a": {"a"}, "b": {"b"}, "c": {"c"}}
    aut = spot.make_twa_graph(bdict)
    for p in aps:
        aut.register_ap(p)
    states = [start, *[t for t in joint if t != start]]
    aut.new_states(len(states) + 1)
    aut.set_init_state(len(states))
    aut.set_acceptance(0, spot.acc_code("t"))

    def val(t):
        true = {f"{n}.{lab}" for n, r in zip(names, t, strict=True) for lab in labels[r]}
        v = buddy.bddtrue
        for p in aps:
            var = buddy.bdd_ithvar(aut.register_ap(p))
            v &= var if p in true else buddy.bdd_not(var)
        return v

    aut.new_edge(len(states), 0, val(start))
    for i in range(len(states)):
        for t in joint:
            aut.new_edge(i, states.index(t), val(t))
    return aut


@pytest.mark.parametrize(
    "formula", ["GF r0.a & GF r1.c", "F r0.c", "G !r1.b", "GF r0.b & FG r1.c", "r0.a & X r1.c"]
)
def test_team_product_language_equals_spot_product(formula):
    m = _line(agents=2)  # both start in a; ρ = 2 − 1 − 0.25 = 0.75
    d = {"r0": D, "r1": D}
    feas = feasibility_matrix(m, d, "r0", "r1")
    # by hand: a–b 6 − 1.5 ≤ 7.9, b–c likewise, a–c 12 − 1.5 > 7.9, and no region fits two
    # agents 2 d̄ = 2 apart (2ρ = 1.5)
    joint = [("a", "b"), ("b", "a"), ("b", "c"), ("c", "b")]
    names = m.region_names
    pairs = {(names[i], names[j]) for i, j in zip(*np.nonzero(feas), strict=True)}
    assert pairs == set(joint)
    tss = [transition_system(m, a, d_bar=D) for a in ("r0", "r1")]
    b = translate(formula)
    p = team_product(tss, b, {("r0", "r1"): feas})
    assert {s[0] for s in p.initial_states} == {("a", "a")}
    assert all(s[0] in joint for s in p.states - p.initial_states)
    ref = spot.product(
        _team_ts_automaton(("r0", "r1"), ("a", "a"), joint, b.aut.get_dict(), b.aps), b.aut
    )
    assert spot.are_equivalent(p.to_spot(), ref)


def test_oversized_product_is_refused_with_a_message(monkeypatch):
    import importlib

    from ltlabs.errors import LtlabsError

    lp = importlib.import_module("ltlabs.logic.product")  # the module, not the function

    ts = transition_system(_line(), "r0", d_bar=D)
    b = translate("GF a & GF c")
    n = product(ts, b).num_edges
    monkeypatch.setattr(lp, "MAX_EDGES", n)
    assert product(ts, b).num_edges == n  # the estimate is exact: at the limit it still builds
    monkeypatch.setattr(lp, "MAX_EDGES", n - 1)
    with pytest.raises(LtlabsError, match=f"would have {n:,} edges"):
        product(ts, b)


def test_too_many_joint_regions_are_refused_before_enumeration(monkeypatch):
    import importlib

    from ltlabs.errors import LtlabsError

    lp = importlib.import_module("ltlabs.logic.product")
    m = _line(agents=3, connected=False)
    tss = [transition_system(m, a, d_bar=D) for a in ("r0", "r1", "r2")]
    b = translate("GF r0.a")
    assert team_product(tss, b).system.tuples.shape == (27, 3)  # 3 regions, free: 3³ by hand
    monkeypatch.setattr(lp, "MAX_TUPLES", 8)
    with pytest.raises(LtlabsError) as exc:
        team_product(tss, b)
    assert str(exc.value) == (
        "a coupled group of 3 agents on 3 regions has 9 joint regions of its first 2 agents to "
        "enumerate, more than 8: split the group (fewer connected_to links or a smaller team "
        "task) or use fewer regions"
    )
