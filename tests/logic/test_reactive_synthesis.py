"""The parity game of :mod:`ltlabs.logic.synthesis` against Spot's own synthesis.

A game whose states are the valuations of some output propositions (every state a successor of
every state) is ltlsynt's setting with one shift: our agents choose the *next* state after reading
the inputs, so Spot's Mealy formula φ over inputs I and outputs O is our φ with every output atom
o replaced by X o. The realizability verdicts must agree with ``spot.solve_game(ltl_to_game(φ,
O))``; every strategy must win against every input lasso up to a bound (Spot decides each
resulting word); every counter-strategy must beat sampled agent move sequences (Spot again).
"""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest
import spot

from ltlabs.logic.synthesis import GameSystem, solve_game, valuations

FORMULAS = [
    ("G(r -> F g)", ["r"], ["g"]),
    ("G(g <-> X r)", ["r"], ["g"]),  # needs to predict the input: unrealizable
    ("G(r <-> g)", ["r"], ["g"]),
    ("G(r -> X g) & G(!r -> X !g)", ["r"], ["g"]),
    ("GF r -> GF g", ["r"], ["g"]),
    ("GF g & G(r -> !g)", ["r"], ["g"]),  # the environment may always request: unrealizable
    ("FG r -> GF g & G(g -> X !g)", ["r"], ["g"]),
    ("G(r1 -> F g1) & G(r2 -> F g2) & G!(g1 & g2)", ["r1", "r2"], ["g1", "g2"]),
    ("G(r1 -> F(g1 & g2)) & G!(g1 & g2)", ["r1"], ["g1", "g2"]),
    ("G(r1 -> X(g1 U r2))", ["r1", "r2"], ["g1"]),
    ("GF r1 & GF r2 -> G F (g1 & X g2)", ["r1", "r2"], ["g1", "g2"]),
    ("G(r1 & X r1 -> X X g1) & G(g1 -> r1)", ["r1"], ["g1"]),
    ("F G g1 <-> G F r1", ["r1"], ["g1"]),  # the agents cannot know if GF r1 holds: unrealizable
    ("G (r1 -> g1 | X g1) & G F !g1", ["r1"], ["g1"]),
]


def _system(outputs):
    vals = valuations(outputs)
    k = len(vals)
    names = tuple("{" + ",".join(sorted(v)) + "}" for v in vals)
    cost = np.array([[float(len(a ^ b)) for b in vals] for a in vals])
    return GameSystem(names, tuple(vals), 0, np.arange(k), lambda s: cost[s])


def _shift(f, outputs):
    def ren(g):
        if g.kind() == spot.op_ap and g.ap_name() in outputs:
            return spot.formula.X(g)
        return g.map(ren)

    return ren(spot.formula(f))


def _spot_realizable(f, outputs):
    si = spot.synthesis_info()
    return bool(spot.solve_game(spot.ltl_to_game(spot.formula(f), outputs, si), si))


def _accepts(formula, prefix, cycle):
    """Spot: does the ω-word prefix·cycle^ω (sets of true propositions) satisfy the formula?"""
    aut = spot.translate(formula)
    d = aut.get_dict()
    aps = sorted({p.ap_name() for p in spot.atomic_prop_collect(formula)})

    def val(true):
        v = spot.buddy.bddtrue
        for p in aps:
            var = d.varnum(spot.formula.ap(p))
            v &= spot.buddy.bdd_ithvar(var) if p in true else spot.buddy.bdd_nithvar(var)
        return v

    w = spot.twa_word(d)
    for x in prefix:
        w.prefix.append(val(x))
    for x in cycle:
        w.cycle.append(val(x))
    return bool(aut.intersects(w.as_automaton()))


def _lasso_play(step, start, letters_of, n_pre, word):
    """Play a deterministic ``step((state, pos)) -> next`` from ``start`` until a (state,
    position-in-input-lasso) repeats; the word of the play as (prefix, cycle)."""
    seen = {}
    seq = []
    node = start
    while node not in seen:
        seen[node] = len(seq)
        seq.append(node)
        node = step(node)
    loop = seen[node]
    letters = [letters_of(x) for x in seq]
    return letters[:loop], letters[loop:]


def _input_lassos(inputs, bound):
    letters = valuations(inputs)
    for n in range(1, bound + 1):
        for word in itertools.product(letters, repeat=n):
            for loop in range(n):
                yield list(word), loop


@pytest.mark.parametrize(("f", "ins", "outs"), FORMULAS, ids=[f for f, _, _ in FORMULAS])
def test_verdict_agrees_with_spot_synthesis(f, ins, outs):
    res = solve_game(_shift(f, outs), ins, _system(outs), optimise=False, counter=False)
    assert res.realizable == _spot_realizable(f, outs)


REALIZABLE = [x for x in FORMULAS if _spot_realizable(x[0], x[2])]
UNREALIZABLE = [x for x in FORMULAS if not _spot_realizable(x[0], x[2])]


def test_the_formula_set_has_both_verdicts():
    assert len(REALIZABLE) >= 8 and len(UNREALIZABLE) >= 3


@pytest.mark.parametrize(("f", "ins", "outs"), REALIZABLE, ids=[f for f, _, _ in REALIZABLE])
def test_strategy_wins_against_every_input_lasso(f, ins, outs):
    """Every input lasso u·v^ω with |u| + |v| ≤ 3: the play of the (cost-optimised) strategy is
    a lasso; Spot accepts its word for the shifted formula."""
    system = _system(outs)
    phi = _shift(f, outs)
    res = solve_game(phi, ins, system)
    assert res.realizable and res.optimised == "greedy"
    n_words = 0
    for word, loop in _input_lassos(ins, 3):
        n = len(word)

        def step(node, word=word, loop=loop, n=n):
            s, q, pos = node
            s2, q2 = res.step(s, q, word[pos])
            return (s2, q2, pos + 1 if pos + 1 < n else loop)

        def letter(node, word=word):
            s, _, pos = node
            return set(word[pos]) | set(system.labels[s])

        pre, cyc = _lasso_play(step, (0, res.init_memory, 0), letter, loop, word)
        assert _accepts(phi, pre, cyc), (word, loop, pre, cyc)
        n_words += 1
    assert n_words == sum(len(valuations(ins)) ** n * n for n in range(1, 4))


@pytest.mark.parametrize(("f", "ins", "outs"), UNREALIZABLE, ids=[f for f, _, _ in UNREALIZABLE])
def test_counter_strategy_beats_sampled_agent_moves(f, ins, outs):
    """The environment's strategy against 30 random finite-memory agent strategies (a random
    move for every (state, automaton state, step mod 3)): Spot rejects every resulting word. And
    an open-loop counter lasso, when one is reported, beats 30 more."""
    system = _system(outs)
    phi = _shift(f, outs)
    res = solve_game(phi, ins, system)
    assert not res.realizable and res.counter is not None
    c = res.counter
    rng = random.Random(0)
    k = len(system.names)
    for _ in range(30):
        table = {}

        def move(s, q, m, table=table):
            return table.setdefault((s, q, m), rng.randrange(k))

        def step(node, move=move):
            s, q, m = node
            q2 = res.next_memory(s, q, c.choose(s, q))
            return (move(s, q2, m), q2, (m + 1) % 3)

        def letter(node):
            s, q, _ = node
            return set(c.choose(s, q)) | set(system.labels[s])

        pre, cyc = _lasso_play(step, (0, res.init_memory, 0), letter, 0, None)
        assert not _accepts(phi, pre, cyc)
    if c.lasso is not None:
        word = [*c.lasso[0], *c.lasso[1]]
        loop, n = len(c.lasso[0]), len(word)
        for _ in range(30):
            table = {}

            def step2(node, table=table, word=word, loop=loop, n=n):
                s, q, pos, m = node
                q2 = res.next_memory(s, q, word[pos])
                nxt = table.setdefault((s, q2, pos, m), rng.randrange(k))
                return (nxt, q2, pos + 1 if pos + 1 < n else loop, (m + 1) % 2)

            def letter2(node, word=word):
                s, _, pos, _ = node
                return set(word[pos]) | set(system.labels[s])

            pre, cyc = _lasso_play(step2, (0, res.init_memory, 0, 0), letter2, loop, word)
            assert not _accepts(phi, pre, cyc)


def test_reactive_only_counter_has_no_open_loop_lasso():
    """G(g <-> X r): against any fixed input word a clairvoyant agent wins, so no input lasso
    beats every move sequence; the result says so and still gives the reactive strategy."""
    res = solve_game(_shift("G(g <-> X r)", ["g"]), ["r"], _system(["g"]))
    assert not res.realizable and res.counter.lasso is None and res.counter.lasso_searched > 0
    assert res.counter.table


def test_open_loop_counter_lasso_is_the_obvious_one():
    res = solve_game(_shift("GF g & G(r -> !g)", ["g"]), ["r"], _system(["g"]))
    assert res.counter.lasso == ((), (frozenset({"r"}),))


def test_mealy_export_is_a_spot_mealy_machine():
    res = solve_game(
        _shift("G(r1 -> F g1) & G(r2 -> F g2) & G!(g1 & g2)", ["g1", "g2"]),
        ["r1", "r2"],
        _system(["g1", "g2"]),
    )
    m = res.mealy()
    assert spot.is_mealy(m) and spot.is_input_deterministic_mealy(m)
    again = spot.automaton(m.to_str("hoa"))
    assert again.num_states() == m.num_states() == len(res.machine()[0])


def test_greedy_prefers_cheap_moves():
    """G(r -> F g): with no request the cheapest winning move is to stay (cost 0); with one, it
    is to grant it: the strategy is positional in (state, automaton state), and staying with a
    request pending would stay forever against an environment that keeps requesting."""
    system = _system(["g"])
    res = solve_game(_shift("G(r -> F g)", ["g"]), ["r"], system)
    s0, q0 = 0, res.init_memory  # state {} (g false)
    s1, _ = res.step(s0, q0, set())
    assert s1 == s0  # no request: stay (cost 0)
    s2, _ = res.step(s0, q0, {"r"})
    assert system.labels[s2] == {"g"}  # a request: grant it at once (cheapest winning)


def test_verdicts_agree_on_random_formulas():
    """60 random formulas (Spot's randltl, seeded) over inputs r1, r2 and outputs g1, g2."""
    ins, outs = ["r1", "r2"], ["g1", "g2"]
    system = _system(outs)
    gen = spot.randltl(ins + outs, seed=7, tree_size=(8, 14), simplify=3)
    verdicts = []
    for _ in range(60):
        f = next(gen)
        mine = solve_game(_shift(str(f), outs), ins, system, optimise=False, counter=False)
        assert mine.realizable == _spot_realizable(str(f), outs), str(f)
        verdicts.append(mine.realizable)
    assert 0 < sum(verdicts) < len(verdicts)  # both verdicts occur
