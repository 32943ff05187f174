"""Reactive synthesis with Spot: a parity game of the agents against the environment (issue 18).

The game is built explicitly, as the product of the agents' round graph with a deterministic
parity automaton (DPA) of ``assume -> tasks`` from Spot (``spot.translate(f, "parity max odd",
"deterministic", "complete", "colored")``), and solved by Spot's parity-game solver
(``spot.solve_parity_game``, Zielonka's algorithm, the solver behind ``ltlsynt``):

- an environment vertex E(s, q): the agents stand in state s (a joint region), the DPA is in q.
  The environment chooses the inputs v of the round; the DPA reads the letter v ∪ L(s) and moves
  to q' on an edge of colour c. Input valuations that lead to the same (q', c) are one arena edge
  E(s, q) → C(s, q') (its input condition is a BDD), so the arena never enumerates 2^inputs;
- a controller vertex C(s, q'): the agents choose the next state t among the states a round may
  end in (connectivity-feasible and placeable joint regions), edge C(s, q') → E(t, q') of colour 0
  (the least colour: neutral in a max-parity game whose every cycle also passes colour edges).

Word position k is (inputs of round k + 1) ∪ L(regions after k rounds), so the strategy reads the
inputs of a round before choosing where it ends (a Mealy machine; ``G (door -> X !pi3)``: a round
that starts with the door closed does not end in pi3). The agents (Spot's player 1) win a play iff
the DPA accepts its word. A winning strategy is positional in the arena: its memory is the DPA
state.

Among winning strategies, :func:`solve_game` prefers cheap rounds (``optimise=True``): the
decisions a play can reach are visited breadth-first from the start, and each is fixed to the
move with the least round cost + cost-to-go (the cheapest way, the environment cooperating, to
the automaton's next odd colour: :func:`_cost_to_go`) among those with which the start is still
won, given the decisions fixed before it (re-solving the restricted game; a move that loses once
loses for good, since later fixes only restrict the agents). That is a greedy, per-decision
preference; it does not minimise the worst case or the mean cost of a play. It stops at the time
limit, keeping Spot's moves for the rest.

When the environment wins, :func:`solve_game` returns its winning strategy (inputs as a function
of the agents' state and the DPA state) and, when one exists among the short ones, an *open-loop*
input lasso u·v^ω against which every sequence of agent moves loses (checked by solving the game
in which the environment must follow the lasso). Such a lasso need not exist: when the
environment must react to where the agents are (``G (ping <-> pi1)``), only the strategy beats
them, and the result says so.
"""

from __future__ import annotations

import itertools
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import spot
from spot import buddy

from ltlabs.errors import LtlabsError
from ltlabs.logic.buchi import translate_in_child

#: Most arena edges built (environment and controller edges together): ≈ 100 bytes each in Spot
#: and in the Python tables, so ≈ 0.6 GB at the limit.
MAX_ARENA_EDGES = 6_000_000
#: Most states of the deterministic parity automaton.
MAX_DPA_STATES = 50_000
#: Longest open-loop counter lasso (|u| + |v|) and most candidate lassos tried.
COUNTER_LASSO_LENGTH = 4
COUNTER_CANDIDATES = 3000
#: Formulas larger than this are translated in a forked child under the time limit.
_IN_PROCESS_LENGTH = 60


@dataclass(eq=False)
class GameSystem:
    """The agents' side of a game. ``labels[s]``: the propositions true in state s (``agent.label``
    for a group); ``targets``: the states a round may end in, the successors of every state;
    ``cost(s)``: the round cost of s → each of ``targets`` (an array); ``names[s]`` for display."""

    names: tuple[str, ...]
    labels: tuple[frozenset[str], ...]
    initial: int
    targets: np.ndarray
    cost: Callable[[int], np.ndarray]


@dataclass(frozen=True)
class CounterStrategy:
    """The environment's win. ``table``: (state name, DPA state, inputs) rows of its strategy,
    for the vertices a play against it can reach where the inputs make a difference (elsewhere
    any inputs do); ``lasso``: an input lasso (prefix, cycle, each a
    list of input sets) that beats every agent move sequence, or None when none of length at most
    :data:`COUNTER_LASSO_LENGTH` does (``lasso_searched`` candidates tried)."""

    table: tuple[tuple[str, int, frozenset[str]], ...]
    lasso: tuple[tuple[frozenset[str], ...], tuple[frozenset[str], ...]] | None
    lasso_searched: int
    choose: Callable[[int, int], frozenset[str]] = field(repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        lasso = None
        if self.lasso is not None:
            lasso = {
                "prefix": [sorted(x) for x in self.lasso[0]],
                "cycle": [sorted(x) for x in self.lasso[1]],
            }
        return {
            "lasso": lasso,
            "lasso_searched": self.lasso_searched,
            "strategy": [
                {"agents_in": s, "memory": q, "inputs": sorted(v)} for s, q, v in self.table
            ],
        }


@dataclass(eq=False)
class GameResult:
    """A solved game. ``realizable``: the agents win from the start. Then ``move[(s, q')]`` is the
    next state the strategy chooses in controller vertex C(s, q') for every vertex a play can
    reach, and :meth:`step` runs it; else ``counter`` is the environment's win."""

    formula: str
    inputs: tuple[str, ...]
    system: GameSystem
    dpa: spot.twa_graph
    realizable: bool
    move: dict[tuple[int, int], int]
    counter: CounterStrategy | None
    arena_states: int
    arena_edges: int
    seconds: float
    optimised: str  # "greedy" | "partial (time limit)" | "none"
    solves: int = 1

    @property
    def init_memory(self) -> int:
        return int(self.dpa.get_init_state_number())

    def next_memory(self, s: int, q: int, inputs: Iterable[str]) -> int:
        """δ(q, inputs ∪ L(s)) of the DPA (deterministic and complete: exactly one edge)."""
        val = _cube(self.dpa, set(inputs) | set(self.system.labels[s]), None)
        for e in self.dpa.out(q):
            if (e.cond & val) != buddy.bddfalse:
                return int(e.dst)
        raise AssertionError("the parity automaton is complete")  # pragma: no cover

    def step(self, s: int, q: int, inputs: Iterable[str]) -> tuple[int, int]:
        """The strategy: from state s with memory q, reading the round's ``inputs``, returns
        (next state, next memory)."""
        q2 = self.next_memory(s, q, inputs)
        return self.move[(s, q2)], q2

    def letter(self, s: int, inputs: Iterable[str]) -> frozenset[str]:
        return frozenset(inputs) | self.system.labels[s]

    def mealy(self) -> spot.twa_graph:
        """The strategy as a Spot Mealy machine: states (s, q) reachable from the start, edges
        labelled (input condition) ∧ (output one-hot ``go:NAME`` of the next state), synthesis
        outputs set (``spot.is_mealy`` holds)."""
        if not self.realizable:
            raise LtlabsError("the game is not realizable: no strategy to export")
        d = self.dpa.get_dict()
        m = spot.make_twa_graph(d)
        for p in self.inputs:
            m.register_ap(p)
        states, edges = self.machine()
        outs = sorted({self.system.names[states[b][0]] for _, _, b in edges})
        out_var = {n: m.register_ap(f"go:{n}") for n in outs}
        m.new_states(len(states))
        for src, cond, dst in edges:
            t = states[dst][0]
            o = buddy.bddtrue
            for n, var in out_var.items():
                o &= buddy.bdd_ithvar(var) if n == self.system.names[t] else buddy.bdd_nithvar(var)
            m.new_edge(src, dst, cond & o)
        m.set_init_state(0)
        spot.set_synthesis_outputs(m, o_bdd(m, out_var.values()))
        m.set_state_names([f"{self.system.names[s]}/q{q}" for s, q in states])
        return m

    def machine(self) -> tuple[list[tuple[int, int]], list[tuple[int, buddy.bdd, int]]]:
        """States (s, q) reachable under the strategy (start first) and edges (src index, input
        condition BDD, dst index): the Mealy machine of :meth:`mealy`, as tables."""
        s0 = (self.system.initial, self.init_memory)
        index = {s0: 0}
        order = [s0]
        edges: list[tuple[int, buddy.bdd, int]] = []
        k = 0
        while k < len(order):
            s, q = order[k]
            by_dst: dict[tuple[int, int], buddy.bdd] = {}
            for q2, _, cond in _env_edges(self.dpa, q, self.system.labels[s], self._agent_aps):
                nxt = (self.move[(s, q2)], q2)
                by_dst[nxt] = by_dst.get(nxt, buddy.bddfalse) | cond
            for nxt, cond in by_dst.items():
                if nxt not in index:
                    index[nxt] = len(order)
                    order.append(nxt)
                edges.append((k, cond, index[nxt]))
            k += 1
        return order, edges

    @property
    def _agent_aps(self) -> list[str]:
        return [p.ap_name() for p in self.dpa.ap() if p.ap_name() not in self.inputs]

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "formula": self.formula,
            "inputs": list(self.inputs),
            "realizable": self.realizable,
            "parity_automaton_states": int(self.dpa.num_states()),
            "arena_states": self.arena_states,
            "arena_edges": self.arena_edges,
            "seconds": round(self.seconds, 6),
            "optimised": self.optimised,
        }
        if self.realizable:
            d = self.dpa.get_dict()
            states, edges = self.machine()
            out["mealy"] = {
                "states": [
                    {"id": k, "agents_in": self.system.names[s], "memory": q}
                    for k, (s, q) in enumerate(states)
                ],
                "edges": [
                    {
                        "from": a,
                        "inputs": spot.bdd_format_formula(d, c),
                        "to": b,
                        "move": self.system.names[states[b][0]],
                    }
                    for a, c, b in edges
                ],
            }
        elif self.counter is not None:
            out["counter_strategy"] = self.counter.to_dict()
        return out


def rename_except(f: spot.formula, agent: str, keep: Iterable[str]) -> spot.formula:
    """``f`` with every proposition p renamed ``agent.p``, except those in ``keep`` (inputs).

    >>> str(rename_except(spot.formula("G (door -> X !pi3)"), "a1", {"door"}))
    'G(door -> X!a1.pi3)'
    """
    kept = set(keep)

    def ren(g: spot.formula) -> spot.formula:
        if g.kind() == spot.op_ap:
            return g if g.ap_name() in kept else spot.formula.ap(f"{agent}.{g.ap_name()}")
        return g.map(ren)

    return ren(f)


def o_bdd(m: spot.twa_graph, variables: Iterable[int]) -> buddy.bdd:
    out = buddy.bddtrue
    for v in variables:
        out &= buddy.bdd_ithvar(v)
    return out


def _cube(aut: spot.twa_graph, true: set[str], only: Sequence[str] | None) -> buddy.bdd:
    """The conjunction fixing every proposition of ``aut`` (or of ``only``) true iff in ``true``."""
    d = aut.get_dict()
    v = buddy.bddtrue
    known = [p.ap_name() for p in aut.ap()]
    names = known if only is None else [p for p in only if p in known]  # inputs it never reads
    for p in names:
        var = d.varnum(spot.formula.ap(p))
        v &= buddy.bdd_ithvar(var) if p in true else buddy.bdd_nithvar(var)
    return v


def _env_edges(
    dpa: spot.twa_graph, q: int, labels: frozenset[str], agent_aps: Sequence[str]
) -> list[tuple[int, int, buddy.bdd]]:
    """The DPA edges from q that some inputs take in a state labelled ``labels``: (q', colour,
    input condition)."""
    cube = _cube(dpa, set(labels), agent_aps)
    out = []
    for e in dpa.out(q):
        cond = buddy.bdd_restrict(e.cond, cube) if agent_aps else e.cond
        if cond != buddy.bddfalse:
            sets = list(e.acc.sets())
            out.append((int(e.dst), int(sets[0]) if sets else 0, cond))
    return out


#: Spot's options of the deterministic parity automaton of a game.
DPA_OPTIONS = ("parity max odd", "deterministic", "complete", "colored")


def parity_automaton(
    f: spot.formula, *, time_limit: float | None, location: str = "the game"
) -> spot.twa_graph:
    """Spot's deterministic, complete, colored parity-max-odd automaton of ``f``; in a forked
    child stopped after ``time_limit`` seconds when the formula is large."""
    if time_limit is None or spot.length(f) <= _IN_PROCESS_LENGTH:
        aut = spot.translate(f, *DPA_OPTIONS)
    else:
        aut = translate_in_child(
            f,
            DPA_OPTIONS,
            time_limit,
            location,
            f"Spot's translation of assume -> tasks to a deterministic parity automaton "
            f"({spot.length(f)} operators) did not finish within {time_limit:g} s "
            f"(planner.time_limit / --time-limit)",
        )
    if aut.num_states() > MAX_DPA_STATES:
        raise LtlabsError(
            f"{location}: the deterministic parity automaton of assume -> tasks has "
            f"{aut.num_states():,} states, more than {MAX_DPA_STATES:,}: split the tasks"
        )
    ok, is_max, is_odd = aut.acc().is_parity(True)
    if not (ok and is_max and is_odd) or not spot.is_deterministic(aut):  # pragma: no cover
        raise AssertionError(f"Spot returned {aut.get_acceptance()}, not a max-odd DPA")
    return aut


@dataclass
class _Arena:
    """The explicit game (module docstring). Vertices: env (s, q) and ctrl (s, q'), numbered in
    ``ids``; ``env_edges[v]``: (ctrl vertex, colour, input condition); ``ctrl_moves[v]``:
    (target state t, env vertex, cost) in increasing cost."""

    ids: dict[tuple[str, int, int], int]
    keys: list[tuple[str, int, int]]
    env_edges: dict[int, list[tuple[int, int, buddy.bdd]]]
    ctrl_moves: dict[int, list[tuple[int, int, float]]]
    n_edges: int
    num_sets: int
    acceptance: spot.acc_code

    def spot_game(
        self, allowed: dict[int, list[tuple[int, int, float]]], bdict: spot.bdd_dict
    ) -> tuple[spot.twa_graph, list[tuple[int, int]]]:
        """The game as a Spot twa_graph with state players set; ``allowed`` overrides the moves of
        some controller vertices. Returns it and, per Spot edge number − 1, (src, index of the
        edge among src's)."""
        g = spot.make_twa_graph(bdict)
        g.set_acceptance(self.num_sets, self.acceptance)
        g.new_states(len(self.keys))
        owners = []
        edge_of: list[tuple[int, int]] = []
        true = buddy.bddtrue
        for v, key in enumerate(self.keys):
            if key[0] == "E":
                owners.append(False)
                for k, (w, colour, _) in enumerate(self.env_edges[v]):
                    g.new_edge(v, w, true, [colour])
                    edge_of.append((v, k))
            else:
                owners.append(True)
                for k, (_, w, _) in enumerate(allowed.get(v, self.ctrl_moves[v])):
                    g.new_edge(v, w, true, [0])
                    edge_of.append((v, k))
        g.set_init_state(0)
        spot.set_state_players(g, owners)
        return g, edge_of


def _build_arena(
    dpa: spot.twa_graph,
    system: GameSystem,
    agent_aps: Sequence[str],
    deadline: float | None,
    location: str,
) -> _Arena:
    ids: dict[tuple[str, int, int], int] = {}
    keys: list[tuple[str, int, int]] = []

    def vid(key: tuple[str, int, int]) -> int:
        if key not in ids:
            ids[key] = len(keys)
            keys.append(key)
        return ids[key]

    targets = [int(t) for t in system.targets]
    env_edges: dict[int, list[tuple[int, int, buddy.bdd]]] = {}
    ctrl_moves: dict[int, list[tuple[int, int, float]]] = {}
    n_edges = 0
    cache: dict[tuple[int, int], list[tuple[int, int, buddy.bdd]]] = {}
    label_ids: dict[frozenset[str], int] = {}
    vid(("E", system.initial, int(dpa.get_init_state_number())))
    k = 0
    while k < len(keys):
        kind, s, q = keys[k]
        v = k
        k += 1
        if kind == "E":
            lk = label_ids.setdefault(system.labels[s], len(label_ids))
            if (lk, q) not in cache:
                cache[(lk, q)] = _env_edges(dpa, q, system.labels[s], agent_aps)
            env_edges[v] = [(vid(("C", s, q2)), c, cond) for q2, c, cond in cache[(lk, q)]]
            n_edges += len(env_edges[v])
        else:
            costs = np.asarray(system.cost(s), dtype=float)
            order = np.argsort(costs, kind="stable")
            ctrl_moves[v] = [
                (targets[j], vid(("E", targets[j], q)), float(costs[j])) for j in order.tolist()
            ]
            n_edges += len(targets)
        if n_edges > MAX_ARENA_EDGES:
            raise LtlabsError(
                f"{location}: the game arena has more than {MAX_ARENA_EDGES:,} edges already "
                f"({len(keys):,} vertices; {len(targets):,} joint regions a round may end in × "
                f"{dpa.num_states():,} parity-automaton states): use fewer regions or agents "
                f"per coupled group, or split the tasks"
            )
        if deadline is not None and k % 4096 == 0 and time.monotonic() > deadline:
            raise LtlabsError(
                f"{location}: building the game arena did not finish within the time limit "
                f"({len(keys):,} vertices, {n_edges:,} edges so far; planner.time_limit / "
                f"--time-limit)"
            )
    acc = dpa.get_acceptance()
    return _Arena(ids, keys, env_edges, ctrl_moves, n_edges, int(dpa.num_sets()), acc)


def estimate_arena(num_targets: int, dpa_states: int, num_states: int) -> int:
    """An upper bound on the arena's edges before it is built: every controller vertex (state ×
    DPA state) has one edge per target."""
    return num_states * dpa_states * (num_targets + 1)


def solve_game(
    formula: spot.formula | str,
    inputs: Sequence[str],
    system: GameSystem,
    *,
    time_limit: float | None = 15.0,
    optimise: bool = True,
    counter: bool = True,
    location: str = "the game",
) -> GameResult:
    """Solve the game of ``system`` against the environment setting ``inputs`` for the
    specification ``formula`` (module docstring)."""
    t0 = time.monotonic()
    deadline = None if time_limit is None else t0 + time_limit
    f = spot.formula(formula) if isinstance(formula, str) else formula
    dpa = parity_automaton(f, time_limit=time_limit, location=location)
    _refuse_large_arena(system, dpa, location)
    input_set = set(inputs)
    agent_aps = [p.ap_name() for p in dpa.ap() if p.ap_name() not in input_set]
    arena = _build_arena(dpa, system, agent_aps, deadline, location)
    bdict = dpa.get_dict()
    g, edge_of = arena.spot_game({}, bdict)
    won = bool(spot.solve_parity_game(g))
    solves = 1
    common = {
        "formula": str(f),
        "inputs": tuple(inputs),
        "system": system,
        "dpa": dpa,
        "arena_states": len(arena.keys),
        "arena_edges": arena.n_edges,
    }
    if not won:
        cs = _counter(arena, g, edge_of, dpa, system, inputs, deadline) if counter else None
        return GameResult(
            realizable=False,
            move={},
            counter=cs,
            seconds=time.monotonic() - t0,
            optimised="none",
            **common,
        )
    strategy = _strategy(arena, g, edge_of, {})
    optimised = "none"
    if optimise:
        strategy, optimised, extra = _greedy_strategy(arena, strategy, g, edge_of, bdict, deadline)
        solves += extra
    move = {(arena.keys[v][1], arena.keys[v][2]): t for v, t in strategy.items()}
    return GameResult(
        realizable=True,
        move=move,
        counter=None,
        seconds=time.monotonic() - t0,
        optimised=optimised,
        solves=solves,
        **common,
    )


def _refuse_large_arena(system: GameSystem, dpa: spot.twa_graph, location: str) -> None:
    """Refuse, before building it, an arena whose edge bound exceeds 4 × MAX_ARENA_EDGES."""
    bound = estimate_arena(len(system.targets), int(dpa.num_states()), len(system.names))
    if bound > 4 * MAX_ARENA_EDGES:
        raise LtlabsError(
            f"{location}: the game arena would have up to {bound:,} edges ({len(system.names):,} "
            f"agent states × {dpa.num_states():,} parity-automaton states × "
            f"{len(system.targets):,} moves), more than {4 * MAX_ARENA_EDGES:,}: use fewer "
            f"regions or agents per coupled group, or split the tasks"
        )


def _greedy_strategy(
    arena: _Arena,
    strategy: dict[int, int],
    g: spot.twa_graph,
    edge_of: list[tuple[int, int]],
    bdict: spot.bdd_dict,
    deadline: float | None,
) -> tuple[dict[int, int], str, int]:
    """The greedy pass of the module docstring over Spot's winning ``strategy`` (of game ``g``,
    no moves restricted yet): returns the strategy, ``"greedy"`` or ``"partial (time limit)"``,
    and the number of games re-solved."""
    allowed: dict[int, list[tuple[int, int, float]]] = {}
    optimised = "greedy"
    solves = 0
    togo = _cost_to_go(arena)
    fixed: set[int] = set()
    while True:
        pending = [v for v in _reachable_ctrl(arena, strategy) if v not in fixed]
        if not pending:
            break
        v = pending[0]
        moves = allowed.get(v, arena.ctrl_moves[v])
        current = strategy[v]
        key = {m[0]: m[2] + togo[m[1]] for m in moves}
        cheaper = sorted((m for m in moves if key[m[0]] < key[current] - 1e-12), key=_by(key))
        chosen = None
        for m in cheaper:
            if deadline is not None and time.monotonic() > deadline:
                optimised = "partial (time limit)"
                break
            trial = dict(allowed)
            trial[v] = [m]
            g2, e2 = arena.spot_game(trial, bdict)
            solves += 1
            if spot.solve_parity_game(g2):
                chosen, allowed, g, edge_of = m, trial, g2, e2
                break
        if chosen is None:
            allowed[v] = [next(m for m in moves if m[0] == current)]
        if chosen is not None:
            strategy = _strategy(arena, g, edge_of, allowed)
        fixed.add(v)
        if optimised != "greedy":
            break
    return strategy, optimised, solves


def _by(key: dict[int, float]) -> Callable[[tuple[int, int, float]], float]:
    return lambda m: key[m[0]]


def _cost_to_go(arena: _Arena) -> list[float]:
    """For every vertex, the least cost of the agents' moves on a path to an environment vertex
    with an edge of odd colour (the automaton's progress in a max-odd game), the environment
    cooperating: Dijkstra on the reversed arena. The greedy pass orders a decision's moves by
    round cost + this, so it heads for the next obligation instead of the cheapest next round."""
    import heapq

    n = len(arena.keys)
    back: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    dist = [float("inf")] * n
    heap: list[tuple[float, int]] = []
    for v, edges in arena.env_edges.items():
        for w, _, _ in edges:
            back[w].append((v, 0.0))
        if any(colour % 2 == 1 for _, colour, _ in edges):
            dist[v] = 0.0
            heap.append((0.0, v))
    for v, moves in arena.ctrl_moves.items():
        for _, w, c in moves:
            back[w].append((v, c))
    heapq.heapify(heap)
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        for u, c in back[v]:
            if d + c < dist[u]:
                dist[u] = d + c
                heapq.heappush(heap, (d + c, u))
    big = 1e18
    return [x if x < float("inf") else big for x in dist]


def _strategy(
    arena: _Arena,
    g: spot.twa_graph,
    edge_of: list[tuple[int, int]],
    allowed: dict[int, list[tuple[int, int, float]]],
) -> dict[int, int]:
    """Controller vertex → chosen target state, for the controller vertices the agents win."""
    strat = spot.get_strategy(g)
    winners = spot.get_state_winners(g)
    out = {}
    for v, key in enumerate(arena.keys):
        if key[0] == "C" and winners[v]:
            src, k = edge_of[strat[v] - 1]
            assert src == v
            out[v] = allowed.get(v, arena.ctrl_moves[v])[k][0]
    return out


def _reachable_ctrl(arena: _Arena, strategy: dict[int, int]) -> list[int]:
    """Controller vertices a play from the start can reach under ``strategy``, breadth-first."""
    seen = {0}
    queue = deque([0])
    order = []
    while queue:
        v = queue.popleft()
        if arena.keys[v][0] == "E":
            nxt = [w for w, _, _ in arena.env_edges[v]]
        else:
            order.append(v)
            q = arena.keys[v][2]
            nxt = [arena.ids[("E", strategy[v], q)]]
        for w in nxt:
            if w not in seen:
                seen.add(w)
                queue.append(w)
    return order


def valuations(inputs: Sequence[str]) -> list[frozenset[str]]:
    """Every set of ``inputs``, fewest true first (then in input order)."""
    out = []
    for n in range(len(inputs) + 1):
        for combo in itertools.combinations(inputs, n):
            out.append(frozenset(combo))
    return out


def _first_valuation(cond: buddy.bdd, dpa: spot.twa_graph, inputs: Sequence[str]) -> frozenset[str]:
    for v in valuations(inputs):
        if (cond & _cube(dpa, set(v), list(inputs))) != buddy.bddfalse:
            return v
    raise AssertionError("an unsatisfiable edge condition")  # pragma: no cover


def _counter(
    arena: _Arena,
    g: spot.twa_graph,
    edge_of: list[tuple[int, int]],
    dpa: spot.twa_graph,
    system: GameSystem,
    inputs: Sequence[str],
    deadline: float | None,
) -> CounterStrategy:
    strat = spot.get_strategy(g)
    env_choice: dict[int, tuple[int, frozenset[str]]] = {}
    for v, key in enumerate(arena.keys):
        if key[0] == "E" and strat[v] > 0:
            _, k = edge_of[strat[v] - 1]
            w, _, cond = arena.env_edges[v][k]
            env_choice[v] = (w, _first_valuation(cond, dpa, inputs))
    # the vertices a play against the environment's strategy reaches (all agent moves)
    seen = {0}
    queue = deque([0])
    table: list[tuple[str, int, frozenset[str]]] = []
    while queue:
        v = queue.popleft()
        kind, s, q = arena.keys[v]
        if kind == "E":
            w, val = env_choice[v]
            if len(arena.env_edges[v]) > 1 or not table:  # rows where the inputs matter
                table.append((system.names[s], q, val))
            nxt = [w]
        else:
            nxt = [w for _, w, _ in arena.ctrl_moves[v]]
        for w in nxt:
            if w not in seen:
                seen.add(w)
                queue.append(w)

    def choose(s: int, q: int) -> frozenset[str]:
        return env_choice[arena.ids[("E", s, q)]][1]

    lasso, tried = _open_loop_lasso(arena, dpa, system, inputs, deadline)
    return CounterStrategy(tuple(table), lasso, tried, choose)


def _open_loop_lasso(
    arena: _Arena,
    dpa: spot.twa_graph,
    system: GameSystem,
    inputs: Sequence[str],
    deadline: float | None,
) -> tuple[tuple[tuple[frozenset[str], ...], tuple[frozenset[str], ...]] | None, int]:
    """The shortest input lasso (prefix, cycle) that beats every agent move sequence, among those
    of length ≤ :data:`COUNTER_LASSO_LENGTH` (at most :data:`COUNTER_CANDIDATES` tried)."""
    letters = valuations(inputs)
    tried = 0
    for n in range(1, COUNTER_LASSO_LENGTH + 1):
        for word in itertools.product(letters, repeat=n):
            for loop in range(n):
                if tried >= COUNTER_CANDIDATES or (
                    deadline is not None and time.monotonic() > deadline and tried > 0
                ):
                    return None, tried
                tried += 1
                if not _agents_can_win_against(arena, dpa, system, inputs, word, loop):
                    return (tuple(word[:loop]), tuple(word[loop:])), tried
    return None, tried


def _agents_can_win_against(
    arena: _Arena,
    dpa: spot.twa_graph,
    system: GameSystem,
    inputs: Sequence[str],
    word: Sequence[frozenset[str]],
    loop: int,
) -> bool:
    """Whether some agent move sequence wins when the inputs are word[:loop]·(word[loop:])^ω: the
    game in which the environment has no choice (vertices (s, q, position))."""
    n = len(word)
    agent_aps = [p.ap_name() for p in dpa.ap() if p.ap_name() not in set(inputs)]
    g = spot.make_twa_graph(dpa.get_dict())
    g.set_acceptance(arena.num_sets, arena.acceptance)
    ids: dict[tuple[str, int, int, int], int] = {}
    order: list[tuple[str, int, int, int]] = []

    def vid(key: tuple[str, int, int, int]) -> int:
        if key not in ids:
            ids[key] = len(order)
            order.append(key)
        return ids[key]

    vid(("E", system.initial, int(dpa.get_init_state_number()), 0))
    edges: list[tuple[int, int, int]] = []
    targets = [int(t) for t in system.targets]
    k = 0
    while k < len(order):
        kind, s, q, pos = order[k]
        if kind == "E":
            cube = _cube(dpa, set(word[pos]) | set(system.labels[s]), None)
            for e in dpa.out(q):
                if (e.cond & cube) != buddy.bddfalse:
                    sets = list(e.acc.sets())
                    edges.append((k, vid(("C", s, int(e.dst), pos)), int(sets[0]) if sets else 0))
                    break
        else:
            nxt = pos + 1 if pos + 1 < n else loop
            for t in targets:
                edges.append((k, vid(("E", t, q, nxt)), 0))
        k += 1
    del agent_aps
    g.new_states(len(order))
    for a, b, c in edges:
        g.new_edge(a, b, buddy.bddtrue, [c])
    g.set_init_state(0)
    spot.set_state_players(g, [key[0] == "C" for key in order])
    return bool(spot.solve_parity_game(g))
