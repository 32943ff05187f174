"""Product automata T ⊗ B (Baier & Katoen, Principles of Model Checking, Def. 4.62).

Convention (B&K Def. 4.62): the Büchi automaton reads the label of the state being *entered*.

- states: pairs (s, q) of a system state s and a Büchi state q;
- initial states: (s0, q) with s0 ∈ Π_0 and q ∈ δ(q0, L(s0)): the first letter of the word is the
  label of the start state, read before any transition;
- edges: (s, q) → (s', q') iff s → s' and q' ∈ δ(q, L(s')), with the round cost of s → s';
- accepting: (s, q) with q ∈ F (state-based Büchi, :mod:`ltlabs.logic.buchi`).

A run (s0, q1)(s1, q2)… of the product visits an accepting state infinitely often iff the word
L(s0) L(s1) … is accepted by B along the run q0 q1 q2 …. Only the part reachable from the
initial states is built.

For one agent the system is T_i (paper eq. (TS)): s ranges over regions. With ``prune=True``
(what the planner uses) and stay cost 0, the product of one agent leaves out the edges between
two *distinct* regions with the same label set L(s) ∩ AP (self-loops kept): in a lasso, a run of
such regions can be replaced by its first region (the same ω-word, so the same Büchi runs, and no
higher cost: ‖x − z‖ ≤ ‖x − y‖ + ‖y − z‖), except the run that ends at the loop point, which
needs one move into it as the prefix's last round. The planner's searches add that move
(:func:`ltlabs.planning.lasso.prefix_distances`; without it, issue 16: 264 instead of 252). So
optimal costs are unchanged, and on a map of many
regions, most of which no task mentions, the product has O(K · labelled regions) edges instead of
K². (Not for groups: y may be needed to stay connected.)

For a coupled group of agents the system is their synchronous product restricted to
connectivity-feasible rounds: s ranges over the joint regions (k_1, …, k_m) that pass
:func:`ltlabs.abstraction.feasibility.feasibility_matrix` for every must-stay pair of the group,
every agent moves in every round, L(s) = {agent.label} and the cost of a round is
Σ_i C[k_i, k'_i]. A round's feasibility depends only on where it ends, so every state has the
same set of system successors (the feasible joint regions); the product is built layer-free, one
Büchi state at a time, with numpy (no Python loop over edges).
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import spot

if TYPE_CHECKING:  # imported by csr() only: scipy.sparse costs ≈ 0.1 s of every start-up
    from scipy.sparse import csr_matrix

from ltlabs.abstraction.system import TransitionSystem
from ltlabs.errors import LtlabsError
from ltlabs.logic.buchi import Buchi

#: Largest number of product edges materialised in one numpy block.
_BLOCK = 1 << 22
#: Products larger than this are refused with a message: 24 bytes an edge while built, about as
#: much again for the sparse matrices of the searches, so ≈ 0.5 GB at the limit.
MAX_EDGES = 25_000_000
#: Joint regions enumerated at most. Every feasible joint region is a successor of every product
#: state, so a product with n of them has at least n² edges: beyond √MAX_EDGES ≈ 3,200 it is
#: refused anyway, and the enumeration itself (n × agents int64) must not exhaust memory first.
MAX_TUPLES = 4_000_000

#: A product state as :meth:`Product.state` names it: (region, q) or ((region, …), q).
ProductState = tuple[str | tuple[str, ...], int]


@dataclass(eq=False)
class System:
    """The system side of a product: one agent's T_i or a group's synchronous product.

    ``tuples[s]`` holds the region index (into ``region_names``) of each of ``agents`` in system
    state s; ``targets[s]`` whether a round may end in s (connectivity-feasible); ``initial`` the
    start states; ``valuation[s]`` indexes ``valuations``, the label set L(s) over the Büchi
    automaton's propositions; ``C`` the (K, K) round cost of one agent.
    """

    agents: tuple[str, ...]
    region_names: tuple[str, ...]
    tuples: np.ndarray
    initial: np.ndarray
    targets: np.ndarray
    valuation: np.ndarray
    valuations: list[frozenset[str]]
    C: np.ndarray
    #: L(π_k) of every region, and whether propositions read ``agent.label`` (a group)
    labels: tuple[frozenset[str], ...] = ()
    prefixed: bool = False
    #: One agent with stay cost 0, ``prune=True``: no edges between distinct regions of one label
    #: set (module docstring).
    prune_same_label: bool = False

    def label_of(self, regions: Sequence[str], aps: Sequence[str]) -> frozenset[str]:
        """L(s) ∩ ``aps`` of the system state with these regions (one per agent)."""
        idx = {r: k for k, r in enumerate(self.region_names)}
        if not self.prefixed:
            return frozenset(p for p in aps if p in self.labels[idx[regions[0]]])
        out = set()
        for p in aps:
            agent, _, lab = p.partition(".")
            if agent in self.agents and lab in self.labels[idx[regions[self.agents.index(agent)]]]:
                out.add(p)
        return frozenset(out)

    def name(self, s: int) -> str:
        regs = [self.region_names[k] for k in self.tuples[s]]
        return regs[0] if len(regs) == 1 else "(" + ",".join(regs) + ")"


def _valuations(
    tuples: np.ndarray,
    agents: Sequence[str],
    labels: Sequence[frozenset[str]],
    aps: Sequence[str],
    prefixed: bool,
) -> tuple[np.ndarray, list[frozenset[str]]]:
    """L(s) ∩ AP for every system state, deduplicated: (valuation index per state, label sets)."""
    m = len(tuples)
    bits = np.zeros((m, len(aps)), dtype=bool)
    for c, p in enumerate(aps):
        if prefixed:
            agent, _, lab = p.partition(".")
            if agent not in agents:
                continue
            col = tuples[:, agents.index(agent)]
        else:
            lab, col = p, tuples[:, 0]
        has = np.array([lab in ls for ls in labels], dtype=bool)
        bits[:, c] = has[col]
    if len(aps) == 0:
        return np.zeros(m, dtype=np.int64), [frozenset()]
    uniq, inv = np.unique(bits, axis=0, return_inverse=True)
    vals = [frozenset(p for p, b in zip(aps, row, strict=True) if b) for row in uniq]
    return inv.reshape(-1).astype(np.int64), vals


def agent_system(ts: TransitionSystem, buchi: Buchi) -> System:
    """T_i as a :class:`System` (propositions are the plain region labels)."""
    k = len(ts.states)
    tuples = np.arange(k, dtype=np.int64)[:, None]
    labels = list(ts.labels)
    val, vals = _valuations(tuples, (ts.agent,), labels, buchi.aps, prefixed=False)
    initial = np.array(sorted(ts.states.index(r) for r in ts.initial), dtype=np.int64)
    return System(
        (ts.agent,),
        ts.states,
        tuples,
        initial,
        np.ones(k, bool) if ts.enterable is None else ts.enterable.copy(),  # actions
        val,
        vals,
        ts.cost_matrix(),
        tuple(labels),
        False,
    )


def feasible_tuples(k: int, m: int, pair_masks: Mapping[tuple[int, int], np.ndarray]) -> np.ndarray:
    """All joint regions (k_0, …, k_{m−1}) ∈ K^m with ``mask[k_i, k_j]`` for every constrained pair
    (i < j), enumerated agent by agent so infeasible partial tuples are dropped early."""
    t = np.arange(k, dtype=np.int64)[:, None]
    for a in range(1, m):
        if len(t) * k > MAX_TUPLES:
            raise LtlabsError(
                f"a coupled group of {m} agents on {k} regions has {len(t) * k:,} joint "
                f"regions of its first {a + 1} agents to enumerate, more than {MAX_TUPLES:,}: "
                f"split the group (fewer connected_to links or a smaller team task) or use "
                f"fewer regions"
            )
        t = np.concatenate(
            [np.repeat(t, k, axis=0), np.tile(np.arange(k, dtype=np.int64), len(t))[:, None]],
            axis=1,
        )
        ok = np.ones(len(t), dtype=bool)
        for (i, j), mask in pair_masks.items():
            if j == a:
                ok &= mask[t[:, i], t[:, j]]
        t = t[ok]
    return t


def group_system(
    tss: Sequence[TransitionSystem],
    buchi: Buchi,
    feasible: Mapping[tuple[str, str], np.ndarray] | None = None,
    joint: Callable[[np.ndarray], np.ndarray] | None = None,
) -> System:
    """The synchronous product of several agents' T_i restricted to feasible rounds.

    ``feasible`` maps an agent pair (i, j) to a (K, K) bool matrix [k_i, k_j] (from
    :func:`ltlabs.abstraction.feasibility.feasibility_matrix`); pairs not listed are free.
    ``joint`` keeps the joint regions (rows of an (N, m) array of region indices) a whole-round
    test accepts (:func:`ltlabs.abstraction.placement.place_round`); it sees only rows that pass
    ``feasible``. Propositions are ``agent.label``.
    """
    agents = tuple(ts.agent for ts in tss)
    regions = tss[0].states
    k, m = len(regions), len(agents)
    masks: dict[tuple[int, int], np.ndarray] = {}
    for (i, j), mask in (feasible or {}).items():
        a, b = agents.index(i), agents.index(j)
        mask = np.asarray(mask, dtype=bool)
        key, mk = ((a, b), mask) if a < b else ((b, a), mask.T)
        masks[key] = masks[key] & mk if key in masks else mk
    tuples = feasible_tuples(k, m, masks)
    for a, ts in enumerate(tss):  # actions: no agent enters a site it may not act at
        if ts.enterable is not None:
            tuples = tuples[ts.enterable[tuples[:, a]]]
    if joint is not None and len(tuples):
        tuples = tuples[np.asarray(joint(tuples), dtype=bool)]
    targets = np.ones(len(tuples), dtype=bool)
    code = tuples @ (k ** np.arange(m, dtype=np.int64))
    starts = itertools.product(*[sorted(regions.index(r) for r in ts.initial) for ts in tss])
    init = []
    extra = []
    for st in starts:
        c = int(np.dot(st, k ** np.arange(m)))
        hit = np.flatnonzero(code == c)
        if hit.size:
            init.append(int(hit[0]))
        else:  # a start that no round may end in: a state with no incoming edge
            extra.append(st)
            init.append(len(tuples) + len(extra) - 1)
    if extra:
        tuples = np.concatenate([tuples, np.array(extra, dtype=np.int64)])
        targets = np.concatenate([targets, np.zeros(len(extra), dtype=bool)])
    labels = list(tss[0].labels)
    val, vals = _valuations(tuples, agents, labels, buchi.aps, prefixed=True)
    return System(
        agents,
        regions,
        tuples,
        np.array(init, np.int64),
        targets,
        val,
        vals,
        tss[0].cost_matrix(),
        tuple(labels),
        True,
    )


def _edges(p: Product) -> Iterator[tuple[int, int, float]]:
    return zip(p.src.tolist(), p.dst.tolist(), p.cost.tolist(), strict=True)


@dataclass(eq=False)
class Product:
    """The reachable part of T ⊗ B (module docstring), as arrays a test can inspect.

    Product state ``s`` is (system state ``state_sys[s]``, Büchi state ``state_q[s]``);
    ``initial`` and ``accepting`` are state ids / a bool mask; edge ``e`` goes
    ``src[e] → dst[e]`` with round cost ``cost[e]``.
    """

    system: System
    buchi: Buchi
    state_sys: np.ndarray
    state_q: np.ndarray
    initial: np.ndarray
    accepting: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    cost: np.ndarray
    _csr: csr_matrix | None = field(default=None, repr=False)

    @property
    def num_states(self) -> int:
        return len(self.state_sys)

    @property
    def num_edges(self) -> int:
        return len(self.src)

    def csr(self) -> csr_matrix:
        """The weighted adjacency matrix (explicit zeros are edges for scipy's csgraph)."""
        if self._csr is None:
            from scipy.sparse import csr_matrix

            n = self.num_states
            self._csr = csr_matrix((self.cost, (self.src, self.dst)), shape=(n, n))
        return self._csr

    def regions(self, s: int) -> tuple[str, ...]:
        """The region of each agent in product state s."""
        return tuple(self.system.region_names[k] for k in self.system.tuples[self.state_sys[s]])

    def label_of(self, regions: Sequence[str]) -> frozenset[str]:
        """L(s) over the Büchi automaton's propositions of the system state with these regions."""
        return self.system.label_of(regions, self.buchi.aps)

    def state(self, s: int) -> ProductState:
        """(region, q) for one agent, ((region, …), q) for a group."""
        regs = self.regions(s)
        return (regs[0] if len(regs) == 1 else regs), int(self.state_q[s])

    def state_name(self, s: int) -> str:
        return f"{self.system.name(self.state_sys[s])}|q{int(self.state_q[s])}"

    # -- sets for tests and users ------------------------------------------------------------
    @property
    def states(self) -> set[ProductState]:
        return {self.state(s) for s in range(self.num_states)}

    @property
    def initial_states(self) -> set[ProductState]:
        return {self.state(s) for s in self.initial}

    @property
    def accepting_states(self) -> set[ProductState]:
        return {self.state(int(s)) for s in np.flatnonzero(self.accepting)}

    def edge_set(self, *, costs: bool = False) -> set[tuple[Any, ...]]:
        if costs:
            return {
                (self.state(a), self.state(b), round(float(c), 9))
                for a, b, c in zip(self.src, self.dst, self.cost, strict=True)
            }
        return {(self.state(a), self.state(b)) for a, b in zip(self.src, self.dst, strict=True)}

    # -- export ----------------------------------------------------------------------------
    def to_spot(self) -> spot.twa_graph:
        """The product as a Spot automaton over the Büchi automaton's propositions.

        One state per product state plus a pre-initial state ``init`` (Spot has one initial
        state); an edge into (s', q') carries the valuation L(s'), so the automaton's language is
        the set of words L(s0) L(s1) … of the accepting runs. State-based Büchi acceptance.
        """
        b = self.buchi
        aut = spot.make_twa_graph(b.aut.get_dict())
        aut.copy_ap_of(b.aut)
        aut.set_buchi()
        aut.prop_state_acc(True)
        n = self.num_states
        aut.new_states(n + 1)
        aut.set_init_state(n)
        vals = [b.valuation_bdd(v) for v in self.system.valuations]
        lab = self.system.valuation[self.state_sys]
        for s in self.initial:
            aut.new_edge(n, int(s), vals[lab[s]])
        acc = self.accepting
        for a, c in zip(self.src.tolist(), self.dst.tolist(), strict=True):
            aut.new_edge(a, c, vals[lab[c]], [0] if acc[a] else [])
        aut.set_state_names([self.state_name(s) for s in range(n)] + ["init"])
        return aut

    def to_hoa(self) -> str:
        """HOA v1, written by Spot (round costs are in :meth:`to_json`; HOA has no weights)."""
        return str(self.to_spot().to_str("hoa")) + "\n"

    def to_dot(self) -> str:
        """Graphviz DOT: accepting states double-circled, edges labelled with their cost."""
        lines = [
            "digraph product {",
            "  rankdir=LR;",
            '  node [shape=circle, fontname="Helvetica"];',
            '  init [shape=point, label=""];',
        ]
        for s in range(self.num_states):
            shape = "doublecircle" if self.accepting[s] else "circle"
            lines.append(f'  {s} [label="{self.state_name(s)}", shape={shape}];')
        for s in self.initial:
            lines.append(f"  init -> {s};")
        for a, c, w in _edges(self):
            lines.append(f'  {a} -> {c} [label="{w:.6g}"];')
        lines.append("}")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        b = self.buchi
        init = set(self.initial.tolist())
        return {
            "agents": list(self.system.agents),
            "formula": b.formula,
            "convention": "Baier & Katoen Def. 4.62: the Büchi automaton reads the label of the "
            "state entered; initial states (s0, q) with q in delta(q0, L(s0))",
            "buchi": {
                "states": b.num_states,
                "initial": b.init,
                "accepting": np.flatnonzero(b.accepting).tolist(),
                "aps": list(b.aps),
                "edges": [[s, g, d] for s, g, d in b.edges()],
            },
            "states": [
                {
                    "id": s,
                    "name": self.state_name(s),
                    "regions": list(self.regions(s)),
                    "buchi": int(self.state_q[s]),
                    "initial": s in init,
                    "accepting": bool(self.accepting[s]),
                }
                for s in range(self.num_states)
            ],
            "initial": self.initial.tolist(),
            "accepting": np.flatnonzero(self.accepting).tolist(),
            "edges": [[a, c, round(w, 9)] for a, c, w in _edges(self)],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, ensure_ascii=False) + "\n"


def _block(
    system: System,
    sid: npt.NDArray[np.int64],
    q: int | np.intp,
    s_sys: npt.NDArray[np.intp],
    p_sys: npt.NDArray[np.intp],
    q2: npt.NDArray[np.intp],
    src_l: list[np.ndarray],
    dst_l: list[np.ndarray],
    cost_l: list[np.ndarray],
) -> None:
    """Edges (s, q) → (p, q2) for every source s and every (target, Büchi state) pair, in blocks
    of at most :data:`_BLOCK` edges; round cost Σ_agents C[k_s, k_p]."""
    if s_sys.size == 0 or p_sys.size == 0:
        return
    tuples = system.tuples
    p_ids = sid[p_sys, q2]
    s_ids = sid[s_sys, q]
    p_tup = tuples[p_sys]
    rows = max(1, _BLOCK // p_ids.size)
    for lo in range(0, s_sys.size, rows):
        blk = slice(lo, lo + rows)
        s_tup = tuples[s_sys[blk]]
        c = np.zeros((s_tup.shape[0], p_ids.size))
        for a in range(tuples.shape[1]):
            c += system.C[s_tup[:, a][:, None], p_tup[:, a][None, :]]
        fin = np.isfinite(c.ravel())  # ∞: no transition (an action site from elsewhere)
        src_l.append(np.repeat(s_ids[blk], p_ids.size)[fin])
        dst_l.append(np.tile(p_ids, s_tup.shape[0])[fin])
        cost_l.append(c.ravel()[fin])


def build_product(system: System, buchi: Buchi, start: np.ndarray | None = None) -> Product:
    """The reachable part of ``system`` ⊗ ``buchi`` (module docstring), built with numpy.

    ``start`` (bool mask over Q) replaces δ(q0, L(s0)) for the initial states: the Büchi states
    reached by reading an executed word whose last letter is L(s0) (replanning,
    :meth:`ltlabs.logic.buchi.Buchi.states_after`)."""
    q_n = buchi.num_states
    delta = buchi.delta(system.valuations)  # (Q, Λ, Q)
    tgt = np.flatnonzero(system.targets)
    present, init_mask, reach = _product_states(system, buchi, delta, tgt, start)
    ts_, qs_ = np.nonzero(present)
    sid = np.full((len(system.tuples), q_n), -1, dtype=np.int64)
    sid[ts_, qs_] = np.arange(ts_.size)
    if tgt.size:
        n_edges = _edge_count(system, delta, present, reach, tgt)
        if n_edges > MAX_EDGES:
            raise LtlabsError(
                f"the product of {', '.join(system.agents)} would have {n_edges:,} edges "
                f"({len(tgt):,} feasible joint regions × {q_n} Büchi states), more than "
                f"{MAX_EDGES:,}: split the group (fewer connected_to links or a smaller team "
                f"task) or use fewer regions"
            )
    src, dst, cost = _product_edges(system, delta, present, reach, tgt, sid)
    return Product(
        system=system,
        buchi=buchi,
        state_sys=ts_.astype(np.int64),
        state_q=qs_.astype(np.int64),
        initial=np.sort(sid[init_mask]),
        accepting=buchi.accepting[qs_],
        src=src,
        dst=dst,
        cost=cost,
    )


def _product_states(
    system: System,
    buchi: Buchi,
    delta: np.ndarray,
    tgt: np.ndarray,
    start: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The product states as a (system states, Q) mask, the initial ones, and the Büchi states
    reachable: the closure of the initial ones under the labels of feasible targets."""
    lab = system.valuation
    q_n = buchi.num_states
    present = np.zeros((len(system.tuples), q_n), dtype=bool)
    for t in system.initial:
        present[t, delta[buchi.init, lab[t]] if start is None else start] = True
    init_mask = present.copy()
    step = (
        np.asarray(delta[:, np.unique(lab[tgt]), :].any(axis=1))
        if tgt.size
        else np.zeros((q_n, q_n), bool)
    )
    reach = init_mask.any(axis=0)
    while True:
        nxt = reach | step[reach].any(axis=0)
        if (nxt == reach).all():
            break
        reach = nxt
    if tgt.size and reach.any():
        by_lab = delta[reach].any(axis=0)  # (Λ, Q): entered from some reachable q
        present[tgt] |= by_lab[lab[tgt]]
    return present, init_mask, reach


def _edge_count(
    system: System, delta: np.ndarray, present: np.ndarray, reach: np.ndarray, tgt: np.ndarray
) -> int:
    """The number of edges :func:`_product_edges` will build, counted without building them."""
    lab = system.valuation
    if not system.prune_same_label:
        out_deg = delta[:, lab[tgt], :].sum(axis=(1, 2))  # product successors per Büchi state
        return int(present.sum(axis=0) @ out_deg)
    # per Büchi state and source label set: targets of another label set, + self
    n_edges = 0
    n_lab = len(system.valuations)
    tgt_lab = np.bincount(lab[tgt], minlength=n_lab)
    for q in np.flatnonzero(reach):
        succ_q = delta[q].sum(axis=1)  # successors per label set entered
        src_lab = np.bincount(lab[present[:, q]], minlength=n_lab)
        to_all = int(succ_q @ tgt_lab)
        n_edges += int(src_lab @ (to_all - succ_q * tgt_lab + succ_q))
    return n_edges


def _product_edges(
    system: System,
    delta: np.ndarray,
    present: np.ndarray,
    reach: np.ndarray,
    tgt: np.ndarray,
    sid: npt.NDArray[np.int64],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(src, dst, cost) of every product edge, one Büchi state at a time; with
    ``prune_same_label`` per source label class, without moves within it but the stays."""
    lab = system.valuation
    prune = system.prune_same_label
    src_l: list[np.ndarray] = []
    dst_l: list[np.ndarray] = []
    cost_l: list[np.ndarray] = []
    for q in np.flatnonzero(reach):
        s_sys = np.flatnonzero(present[:, q])
        if s_sys.size == 0 or tgt.size == 0:
            continue
        i_t, q2 = np.nonzero(delta[q][lab[tgt]])
        if i_t.size == 0:
            continue
        p_sys = tgt[i_t]
        classes = np.unique(lab[s_sys]) if prune else [None]
        for v in classes:
            src = s_sys if v is None else s_sys[lab[s_sys] == v]
            keep = slice(None) if v is None else lab[p_sys] != v
            _block(system, sid, q, src, p_sys[keep], q2[keep], src_l, dst_l, cost_l)
            if v is not None:  # staying: the self-loops of the sources
                q_self = np.flatnonzero(delta[q][v])
                for q3 in q_self.tolist():
                    src_l.append(sid[src, q])
                    dst_l.append(sid[src, q3])
                    cost_l.append(system.C[src, src].astype(float))

    def cat(xs: list[np.ndarray], dt: npt.DTypeLike) -> np.ndarray:
        return np.concatenate(xs).astype(dt) if xs else np.zeros(0, dt)

    return cat(src_l, np.int64), cat(dst_l, np.int64), cat(cost_l, float)


def product(
    ts: TransitionSystem, buchi: Buchi, start: np.ndarray | None = None, *, prune: bool = False
) -> Product:
    """T_i ⊗ B_i (Baier & Katoen Def. 4.62; T_i of paper eq. (TS)).

    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> from ltlabs.abstraction import transition_system
    >>> from ltlabs.logic.buchi import translate
    >>> rs = tuple(Region(n, (6.0 * i, 0.0), 2.0, frozenset({n})) for i, n in enumerate("abc"))
    >>> a = AgentSpec("r", RobotSpec(), (0.0, 0.0), (), 8.0)
    >>> m = Mission("m", Workspace(20.0, 2), rs, (a,))
    >>> p = product(transition_system(m, "r", d_bar=1.0), translate("F c"))
    >>> sorted(p.initial_states), sorted(p.accepting_states)
    ([('a', 1)], [('a', 0), ('b', 0), ('c', 0)])
    >>> p.num_states, p.num_edges
    (5, 15)
    >>> product(transition_system(m, "r", d_bar=1.0), translate("F c"), prune=True).num_edges
    11
    """
    system = agent_system(ts, buchi)
    # with action sites C is no metric (∞ into a site from elsewhere): the pruning argument fails
    system.prune_same_label = prune and ts.stay_cost == 0.0 and ts.costs is None
    return build_product(system, buchi, start)


def team_product(
    tss: Sequence[TransitionSystem],
    buchi: Buchi,
    feasible: Mapping[tuple[str, str], np.ndarray] | None = None,
    start: np.ndarray | None = None,
    joint: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Product:
    """(T_1 × … × T_m restricted to feasible rounds) ⊗ B for a coupled group (module docstring);
    ``buchi`` is over propositions ``agent.label``; ``start`` as in :func:`build_product`;
    ``joint`` as in :func:`group_system`."""
    return build_product(group_system(tss, buchi, feasible, joint), buchi, start)
