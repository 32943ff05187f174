"""Anytime planning of a large coupled group: a first valid plan fast, then improvement, never the
joint product.

A coupled group of m agents on K regions has up to K^m joint regions (24 agents on 10 regions in
a chain: ≈ 10¹²), and the Büchi automaton of the conjunction of their tasks can be exponential in
m (``F p1 & … & F p23``: 2²³ states). This module works with each agent's own product
T_i ⊗ B_i instead (K · |Q_i| states) and couples the agents only through the round feasibility
of the must-stay pairs.

Per agent, H_i(k, q) is the cost (round costs plus :data:`~ltlabs.planning.lasso.ROUND_TIE` per
round) from product state (k, q) to the nearest accepting state that lies on a cycle of
T_i ⊗ B_i: a reverse multi-source Dijkstra. H_i = ∞ exactly where the agent's task can no longer
be satisfied.

**First plan: a prioritised rollout** (:func:`rollout`). Rounds are generated one at a time. The
*priority* agent p is the first agent, in a given order, that has not been at an accepting state
since the last completed lap; it must make progress (H_p strictly decreases, so it reaches an
accepting state within finitely many rounds; from an accepting state any live successor is
allowed). Every other agent i takes the region k' that
minimises C[k_i, k'] + λ · H_i(k', q'), and all of them together must end the round feasible for
every must-stay pair: an exact min-sum dynamic programme over the must-stay tree rooted at p
(one pass gives the best arrangement for every choice of p's region). A lap completes when every
agent has been accepting since the previous lap. When the joint state (regions and automaton
states) at the end of a lap repeats, the rounds between the two laps are a cycle in which every
agent's automaton visits an accepting state, so prefix · cycle^ω is a plan. Must-stay graphs with
cycles: one endpoint of every pair off a spanning tree is cut and its regions enumerated (at most
:data:`MAX_CUT_ASSIGNMENTS` assignments), which keeps the DP exact; beyond that, arrangements of
the tree DP that break an off-tree pair are rejected.

**Improvement: best responses** (:func:`best_response`). With the other agents' rounds fixed,
agent i's cheapest lasso with the same prefix and cycle lengths, feasible with its neighbours in
every round and accepted by its automaton with the same loop point, is a dynamic programme over
the rounds (layers) of T_i ⊗ B_i. Replacing agent i's rounds by it keeps the team plan valid and
never raises the cost; agents take turns until no one improves (coordinate descent). Several
rollouts (agent orders, follower weights λ) are tried while time remains.

The result is valid by construction and checked again by the caller (each agent's ω-word is
accepted by Spot; every round feasible). It is not optimal in general: the planner reports the
admissible lower bound (each agent's own optimum with connectivity relaxed) and the gap.
"""

from __future__ import annotations

import itertools
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ltlabs.logic.product import Product
from ltlabs.planning.lasso import distances_to_accepting_cycles

#: Rollouts (agent orders × follower weights) tried at most per group.
MAX_ROLLOUTS = 12
#: Cells of one best-response DP block (bounds its memory: 8 bytes each).
_DP_CELLS = 4_000_000
#: solve(k_root) of the min-sum DPs: the (m,) regions with the root in k_root, or None.
_Solver = Callable[[int], "np.ndarray | None"]
#: A BFS tree of the must-stay forest: (order, parent of each vertex, -1 at the root).
_Forest = tuple[list[int], dict[int, int]]
#: Rounds one rollout may take before it gives up (per agent and region of the group).
ROLLOUT_ROUNDS_PER_AGENT_REGION = 4


@dataclass(eq=False)
class AgentModel:
    """One agent's T_i ⊗ B_i as dense arrays: ``H[k, q]`` (∞: no product state or no accepting
    continuation), ``succ[q, k]`` the Büchi successors entering region k (bool (Q, K, Q)),
    ``accepting[q]``, ``start`` the initial (region, Büchi states mask)."""

    agent: str
    H: np.ndarray
    succ: np.ndarray
    accepting: np.ndarray
    start_region: int
    start_q: np.ndarray

    @property
    def num_q(self) -> int:
        return self.accepting.size


def agent_model(prod: Product) -> AgentModel:
    """The arrays of :class:`AgentModel` from one agent's product T_i ⊗ B_i."""
    sysm = prod.system
    k_n = len(sysm.region_names)
    q_n = prod.buchi.num_states
    delta = prod.buchi.delta(sysm.valuations)  # (Q, Λ, Q)
    succ = delta[:, sysm.valuation, :]  # (Q, K, Q): region k has label set valuation[k]
    n = prod.num_states
    H = np.full((k_n, q_n), np.inf)
    if n:
        H[prod.state_sys, prod.state_q] = distances_to_accepting_cycles(prod)
    init = prod.initial
    start_region = int(prod.state_sys[init[0]]) if init.size else int(sysm.initial[0])
    start_q = np.zeros(q_n, dtype=bool)
    start_q[prod.state_q[init]] = True
    return AgentModel(sysm.agents[0], H, succ, prod.buchi.accepting.copy(), start_region, start_q)


@dataclass(frozen=True)
class JointLasso:
    """Rounds of a group: ``regions[t]`` (m,) region indices and ``qs[t]`` Büchi states for
    t = 0 … T−1; the plan is prefix = rounds 0 … n_prefix−1, then rounds n_prefix … T−1 forever,
    with rounds T−1 and n_prefix−1 equal (the loop point)."""

    regions: np.ndarray  # (T, m)
    qs: np.ndarray  # (T, m)
    n_prefix: int


class MustStayTree:
    """The must-stay graph of a group as a spanning forest plus the pairs off the forest."""

    def __init__(
        self,
        m: int,
        masks: Mapping[tuple[int, int], np.ndarray],
        joint: Callable[[np.ndarray], np.ndarray] | None = None,
    ):
        self.m = m
        # the whole-round test on (N, m) joint regions (planner.placeable_rows), or None
        self.joint = joint
        #: capacity[k]: most agents of the group the whole-round test places in region k alone
        #: (set by the caller; None: unknown, no repair)
        self.capacity: np.ndarray | None = None
        self.adj: list[dict[int, np.ndarray]] = [{} for _ in range(m)]
        for (i, j), mk in masks.items():
            # mask[k_i, k_j]; store both directions, combining repeated pairs
            self.adj[i][j] = self.adj[i][j] & mk if j in self.adj[i] else mk
            self.adj[j][i] = self.adj[i][j].T
        self.pairs = [(i, j, self.adj[i][j]) for i in range(m) for j in self.adj[i] if i < j]

    def orders(self, root: int) -> list[_Forest]:
        """BFS forests: list of (order, parent) per tree, the first tree rooted at ``root``."""
        seen = np.zeros(self.m, dtype=bool)
        out: list[_Forest] = []
        for r in [root, *range(self.m)]:
            if seen[r]:
                continue
            order, parent = [r], {r: -1}
            seen[r] = True
            dq = deque([r])
            while dq:
                u = dq.popleft()
                for v in self.adj[u]:
                    if not seen[v]:
                        seen[v] = True
                        parent[v] = u
                        order.append(v)
                        dq.append(v)
            out.append((order, parent))
        return out

    def feasible(self, ks: np.ndarray) -> bool:
        """Joint regions (m,) that end a round: every pair's mask, then the whole round."""
        if not all(mk[ks[i], ks[j]] for i, j, mk in self.pairs):
            return False
        if (
            self.capacity is not None
            and (np.bincount(ks, minlength=self.capacity.size) > self.capacity).any()
        ):
            return False
        return self.joint is None or bool(self.joint(np.asarray(ks)[None, :])[0])


def _min_sum(
    tree: MustStayTree, U: np.ndarray, root: int
) -> tuple[np.ndarray, _Solver, list[_Forest]]:
    """Exact min-sum over the spanning forest of Σ_i U[i, k_i] subject to the forest pairs.

    Returns (root_values (K,), solve(k_root) -> (m,) regions or None): root_values[k] is the
    least cost with the root in k (∞ if none)."""
    m, k_n = U.shape
    forests = tree.orders(root)
    val = U.copy()
    arg: dict[int, np.ndarray] = {}
    for order, parent in forests:
        for v in reversed(order[1:]):
            u = parent[v]
            mk = tree.adj[u][v]  # [k_u, k_v]
            cand = np.where(mk, val[v][None, :], np.inf)  # (K_u, K_v)
            best = cand.argmin(axis=1)
            val[u] = val[u] + cand[np.arange(k_n), best]
            arg[v] = best

    def solve(k_root: int) -> np.ndarray | None:
        ks = np.full(m, -1, dtype=np.int64)
        for ti, (order, parent) in enumerate(forests):
            r = order[0]
            ks[r] = k_root if ti == 0 else int(np.argmin(val[r]))
            if not np.isfinite(val[r][ks[r]]):
                return None
            for v in order[1:]:
                ks[v] = int(arg[v][ks[parent[v]]])
        return ks

    return val[root], solve, forests


#: Assignments of the agents cut out of must-stay cycles enumerated at most per DP
#: (:func:`_min_sum_all`); beyond, the spanning-tree DP's answer is only checked.
MAX_CUT_ASSIGNMENTS = 4096


def _min_sum_all(tree: MustStayTree, U: np.ndarray, root: int) -> tuple[np.ndarray, _Solver]:
    """Exact min-sum subject to *every* must-stay pair, also when the must-stay graph has cycles:
    one endpoint of each pair off the spanning forest is cut, and for every assignment of the cut
    agents (at most :data:`MAX_CUT_ASSIGNMENTS`) the off-forest pairs become unary restrictions
    of the tree DP. Returns (root_values (K,), solve(k_root) -> regions or None)."""
    forests = tree.orders(root)
    on = {(p, v) for _, parent in forests for v, p in parent.items() if p >= 0}
    extra = [(i, j, mk) for i, j, mk in tree.pairs if (i, j) not in on and (j, i) not in on]
    k_n = U.shape[1]
    cut = sorted({i for i, _, _ in extra})
    if not extra or k_n ** len(cut) > MAX_CUT_ASSIGNMENTS:
        val, solve, _ = _min_sum(tree, U, root)
        return val, solve
    best = np.full(k_n, np.inf)
    solvers: list[_Solver | None] = [None] * k_n
    for assign in itertools.product(range(k_n), repeat=len(cut)):
        at = dict(zip(cut, assign, strict=True))
        Uc = U.copy()
        for c, kc in at.items():
            keep = Uc[c, kc]
            Uc[c] = np.inf
            Uc[c, kc] = keep
        ok = True
        for i, j, mk in extra:
            if j in at:
                ok &= bool(mk[at[i], at[j]])
            else:
                Uc[j][~mk[at[i]]] = np.inf
        if not ok:
            continue
        val, solve, _ = _min_sum(tree, Uc, root)
        for kp in np.flatnonzero(val < best).tolist():
            solvers[kp] = solve
        best = np.minimum(best, val)

    def solve_all(k_root: int) -> np.ndarray | None:
        solver = solvers[k_root]
        return solver(k_root) if solver is not None else None

    return best, solve_all


#: Root regions per round whose arrangement :func:`_repair` tries to mend when it fails the
#: whole-round test, and re-solves per repair.
REPAIR_ROOTS = 3
REPAIR_STEPS = 6


def _repair(
    tree: MustStayTree, U: np.ndarray, root: int, k_root: int, cand: np.ndarray
) -> np.ndarray | None:
    """An arrangement with the root in ``k_root`` that passes the whole-round test, from one that
    fails it: the min-sum DP knows the pairs but not how many agents a region holds
    (:attr:`MustStayTree.capacity`), so it sends followers together into the cheapest region
    (seven agents starting in one region all stay). Forbid each overfull region to the agents
    (not the root) whose cost rises least by leaving it, as many as it holds too many, and solve
    again; None when that leaves no arrangement or the round fails for another reason."""
    cap = tree.capacity
    if cap is None:
        return None
    Ur = U.copy()
    for _ in range(REPAIR_STEPS):
        counts = np.bincount(cand, minlength=U.shape[1])
        over = np.flatnonzero(counts > cap)
        if over.size == 0:
            return cand if tree.feasible(cand) else None
        for r in over.tolist():
            movers = [i for i in range(tree.m) if cand[i] == r and i != root]
            alt = [float(np.min(np.delete(Ur[i], r))) - float(Ur[i, r]) for i in movers]
            for n in np.argsort(alt, kind="stable")[: counts[r] - cap[r]].tolist():
                Ur[movers[n], r] = np.inf
        val, solve = _min_sum_all(tree, Ur, root)
        if not np.isfinite(val[k_root]):
            return None
        nxt = solve(k_root)
        if nxt is None:
            return None
        cand = nxt
    return None


def rollout(
    models: Sequence[AgentModel],
    C: np.ndarray,
    tree: MustStayTree,
    order: Sequence[int],
    *,
    follower_weight: float = 1.0,
    deadline: float = np.inf,
    repair: bool = False,
) -> JointLasso | None:
    """A first plan by the prioritised rollout (module docstring), or None (no progress, or no
    repeated lap within the round limit). ``repair``: mend arrangements that fail the
    whole-round test (:func:`_repair`; slower, tried when plain rollouts find nothing)."""
    m = len(models)
    k_n = C.shape[0]
    start = _rollout_start(models)
    if start is None:
        return None
    ks, qs = start
    seen = np.array([md.accepting[qs[i]] for i, md in enumerate(models)])
    regions, states = [ks.copy()], [qs.copy()]
    laps: dict[bytes, int] = {}  # joint state at a lap's end → its round
    if seen.all():
        laps[ks.tobytes() + qs.tobytes()] = 0
        seen[:] = False
    max_rounds = ROLLOUT_ROUNDS_PER_AGENT_REGION * m * k_n + 10
    for t in range(1, max_rounds + 1):
        if time.perf_counter() > deadline:
            return None
        U, Q2, H2 = _follower_costs(models, C, ks, qs, follower_weight)
        chosen = _next_round(models, C, tree, order, seen, ks, qs, U, H2, repair)
        if chosen is None:
            return None
        ks = chosen
        qs = Q2[np.arange(m), ks]
        regions.append(ks.copy())
        states.append(qs.copy())
        seen |= np.array([md.accepting[qs[i]] for i, md in enumerate(models)])
        if seen.all():
            key = ks.tobytes() + qs.tobytes()
            if key in laps:
                t1 = laps[key]
                return JointLasso(np.array(regions[: t + 1]), np.array(states[: t + 1]), t1 + 1)
            laps[key] = t
            seen[:] = False
    return None


def _rollout_start(models: Sequence[AgentModel]) -> tuple[np.ndarray, np.ndarray] | None:
    """Every agent's start region and its start Büchi state nearest acceptance, or None when
    some agent's task cannot be satisfied from its start."""
    ks = np.array([md.start_region for md in models], dtype=np.int64)
    qs = np.array(
        [int(np.argmin(np.where(md.start_q, md.H[md.start_region], np.inf))) for md in models],
        dtype=np.int64,
    )
    if not all(np.isfinite(md.H[ks[i], qs[i]]) for i, md in enumerate(models)):
        return None
    return ks, qs


def _follower_costs(
    models: Sequence[AgentModel],
    C: np.ndarray,
    ks: np.ndarray,
    qs: np.ndarray,
    follower_weight: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per agent and target region: the unary cost U = C + λ · H of a follower, the best Büchi
    successor Q2 and its H2 (all (m, K))."""
    m, k_n = len(models), C.shape[0]
    U = np.empty((m, k_n))
    Q2 = np.empty((m, k_n), dtype=np.int64)
    H2 = np.empty((m, k_n))
    for i, md in enumerate(models):
        hq = np.where(md.succ[qs[i]], md.H, np.inf)  # (K, Q)
        Q2[i] = hq.argmin(axis=1)
        H2[i] = hq[np.arange(k_n), Q2[i]]
        # ∞ stays ∞ (no live successor) whatever the weight, also for λ = 0 (no 0 · ∞)
        live = np.isfinite(H2[i])
        U[i] = np.inf
        U[i][live] = C[ks[i]][live] + follower_weight * H2[i][live]
    return U, Q2, H2


def _next_round(
    models: Sequence[AgentModel],
    C: np.ndarray,
    tree: MustStayTree,
    order: Sequence[int],
    seen: np.ndarray,
    ks: np.ndarray,
    qs: np.ndarray,
    U: np.ndarray,
    H2: np.ndarray,
    repair: bool,
) -> np.ndarray | None:
    """The regions ending the next round: the first priority agent p (in ``order``, not yet
    accepting this lap) with a feasible arrangement in which it makes progress, its regions
    tried by increasing root value; None when no agent can."""
    for p in [i for i in order if not seen[i]]:
        h_now = models[p].H[ks[p], qs[p]]
        if models[p].accepting[qs[p]]:
            h_now = np.inf  # accepting now, at a lap's start: any live successor is progress
        Up = U.copy()
        Up[p] = C[ks[p]] + H2[p]
        Up[p][~(H2[p] < h_now - 1e-12)] = np.inf  # p must make progress
        root_val, solve = _min_sum_all(tree, Up, p)
        for n_kp, kp in enumerate(np.argsort(root_val, kind="stable").tolist()):
            if not np.isfinite(root_val[kp]):
                break
            cand = solve(kp)
            if repair and n_kp < REPAIR_ROOTS and cand is not None and not tree.feasible(cand):
                cand = _repair(tree, Up, p, kp, cand)
            if cand is not None and tree.feasible(cand):
                return cand
    return None


def lasso_cost(C: np.ndarray, regions: np.ndarray, n_prefix: int, w: float) -> float:
    """prefix + w · suffix of the rounds (see :class:`JointLasso`)."""
    steps = C[regions[:-1], regions[1:]].sum(axis=1)  # (T−1,)
    return float(steps[: n_prefix - 1].sum() + w * steps[n_prefix - 1 :].sum())


def best_response(
    md: AgentModel,
    i: int,
    lasso: JointLasso,
    C: np.ndarray,
    tree: MustStayTree,
    w: float,
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Agent i's cheapest rounds with everyone else's fixed (module docstring): (regions (T,),
    Büchi states (T,), its cost) or None when it has no valid rounds (cannot happen when the
    current ones are valid)."""
    T, n_p = len(lasso.regions), lasso.n_prefix
    allowed = _allowed_regions(md, i, lasso, tree)
    live = np.isfinite(md.H)  # states with an accepting continuation
    step = _layer_step(md.succ & live[None, :, :], C)
    # prefix layers 0 … n_p − 1
    D = np.full(md.H.shape, np.inf)
    D[md.start_region, md.start_q & live[md.start_region]] = 0.0
    back: list[tuple[np.ndarray, np.ndarray]] = []
    for t in range(1, n_p):
        D2, aq, ak = step(D)
        D2[~allowed[t]] = np.inf
        back.append((aq, ak))
        D = D2
    loops = np.argwhere(np.isfinite(D))  # candidate loop states (k*, q*)
    if loops.size == 0:
        return None
    best = _best_cycle(md, step, allowed, D, loops, n_p, T, w)
    if best is None:
        return None
    total, b, lp, cback = best
    cyc_k, cyc_q = _cycle_back(cback, b, int(lp[b, 0]), int(lp[b, 1]), n_p, T)
    pre_k, pre_q = _prefix_back(back, cyc_k[0], cyc_q[0], n_p)
    ks = np.array(pre_k + cyc_k[1:], dtype=np.int64)
    qv = np.array(pre_q + cyc_q[1:], dtype=np.int64)
    return ks, qv, total


#: One layer of a best-response DP: D (.., K, Q) → (D', argmin q, argmin k).
_Step = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: Back pointers of one cycle layer: (argmin q, argmin k, the "accepting seen" flag before).
_CycleBack = tuple[np.ndarray, np.ndarray, np.ndarray]


def _allowed_regions(md: AgentModel, i: int, lasso: JointLasso, tree: MustStayTree) -> np.ndarray:
    """(T, K): the regions agent i may end round t in, feasible with its neighbours' fixed
    regions (round 0: its start)."""
    regs = lasso.regions
    allowed = np.ones((len(regs), md.H.shape[0]), dtype=bool)
    for j, mk in tree.adj[i].items():
        allowed &= mk[:, regs[:, j]].T  # mask[k_i, k_j(t)]
    allowed[0] = False
    allowed[0, md.start_region] = True
    return allowed


def _layer_step(succ: np.ndarray, C: np.ndarray) -> _Step:
    """The DP layer over T_i ⊗ B_i: min over (k, q) of D + C[k, k'] entering (k', q') along
    ``succ`` (Q, K, Q), with the argmins to backtrack."""

    def step(D: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # E[.., q, k'] = min_k D[.., k, q] + C[k, k']
        Dq = np.moveaxis(D, -1, -2)  # (.., Q, K)
        full = Dq[..., :, :, None] + C  # (.., Q, K, K')
        arg_k = full.argmin(axis=-2)
        E = np.take_along_axis(full, arg_k[..., None, :], axis=-2)[..., 0, :]  # (.., Q, K')
        # F[.., k', q'] = min_q E[.., q, k'] where succ[q, k', q']
        F = np.where(succ, E[..., :, :, None], np.inf)  # (.., Q, K', Q')
        arg_q = F.argmin(axis=-3)
        return F.min(axis=-3), arg_q, arg_k

    return step


def _best_cycle(
    md: AgentModel,
    step: _Step,
    allowed: np.ndarray,
    D: np.ndarray,
    loops: np.ndarray,
    n_p: int,
    T: int,
    w: float,
) -> tuple[float, int, np.ndarray, list[_CycleBack]] | None:
    """The cheapest cycle layers n_p … T−1 back to a loop state (k*, q*) through an accepting
    state, over the candidate ``loops`` in chunks of :data:`_DP_CELLS`: (prefix + w · cycle,
    the loop's index in its chunk, the chunk's loops, the cycle's back pointers), or None."""
    k_n, q_n = md.H.shape
    chunk = max(1, _DP_CELLS // (2 * q_n * k_n * k_n))
    best: tuple[float, int, np.ndarray, list[_CycleBack]] | None = None
    for lo in range(0, len(loops), chunk):
        lp = loops[lo : lo + chunk]
        L = len(lp)
        # cycle layers n_p … T−1 from each loop state, with a flag "accepting seen"
        Z = np.full((L, 2, k_n, q_n), np.inf)
        Z[np.arange(L), 0, lp[:, 0], lp[:, 1]] = 0.0
        cback: list[_CycleBack] = []
        for t in range(n_p, T):
            Z2, aq, ak = step(Z)  # (L, 2, K, Q)
            Z2[:, :, ~allowed[t]] = np.inf
            acc = md.accepting[None, None, :]  # entering an accepting q' sets the flag
            Zf = np.where(acc, np.minimum(Z2[:, 0], Z2[:, 1]), Z2[:, 1])
            Zn = np.where(acc, np.inf, Z2[:, 0])
            src_flag = np.where(acc & (Z2[:, 0] < Z2[:, 1]), 0, 1)  # flag before entering
            cback.append((aq, ak, src_flag))
            Z = np.stack([Zn, Zf], axis=1)
        cyc = Z[np.arange(L), 1, lp[:, 0], lp[:, 1]]
        total = D[lp[:, 0], lp[:, 1]] + w * cyc
        b = int(np.argmin(total))
        if total[b] < (np.inf if best is None else best[0]):
            best = (float(total[b]), b, lp, cback)
    return best


def _cycle_back(
    cback: Sequence[_CycleBack], b: int, kk: int, qq: int, n_p: int, T: int
) -> tuple[list[int], list[int]]:
    """The cycle's regions and Büchi states, layers n_p − 1 (the loop state) … T−1, backtracked
    from the loop state (kk, qq) with the flag set."""
    ff = 1
    rk, rq = [kk], [qq]
    for t in range(T - 1, n_p - 1, -1):
        aq, ak, src_flag = cback[t - n_p]
        f_prev = int(src_flag[b, kk, qq]) if ff == 1 else 0
        q_prev = int(aq[b, f_prev, kk, qq])
        k_prev = int(ak[b, f_prev, q_prev, kk])
        kk, qq, ff = k_prev, q_prev, f_prev
        rk.append(kk)
        rq.append(qq)
    return rk[::-1], rq[::-1]


def _prefix_back(
    back: Sequence[tuple[np.ndarray, np.ndarray]], kk: int, qq: int, n_p: int
) -> tuple[list[int], list[int]]:
    """The prefix's regions and Büchi states, layers 0 … n_p − 1, backtracked from the loop
    state (kk, qq)."""
    pk, pq = [kk], [qq]
    for t in range(n_p - 1, 0, -1):
        aq, ak = back[t - 1]
        q_prev = int(aq[kk, qq])
        k_prev = int(ak[q_prev, kk])
        kk, qq = k_prev, q_prev
        pk.append(kk)
        pq.append(qq)
    return pk[::-1], pq[::-1]


def agent_cost(C: np.ndarray, ks: np.ndarray, n_prefix: int, w: float) -> float:
    steps = C[ks[:-1], ks[1:]]
    return float(steps[: n_prefix - 1].sum() + w * steps[n_prefix - 1 :].sum())


def improve(
    models: Sequence[AgentModel],
    lasso: JointLasso,
    C: np.ndarray,
    tree: MustStayTree,
    w: float,
    deadline: float,
) -> JointLasso:
    """Best responses in turn until no agent improves or the deadline (module docstring)."""
    regs, qs = lasso.regions.copy(), lasso.qs.copy()
    cur = JointLasso(regs, qs, lasso.n_prefix)
    improved = True
    while improved and time.perf_counter() < deadline:
        improved = False
        for i, md in enumerate(models):
            if time.perf_counter() > deadline:
                break
            res = best_response(md, i, cur, C, tree, w)
            if res is None:
                continue
            ks, qv, cost = res
            if cost < agent_cost(C, cur.regions[:, i], cur.n_prefix, w) - 1e-9:
                regs = cur.regions.copy()
                qsn = cur.qs.copy()
                regs[:, i], qsn[:, i] = ks, qv
                if tree.joint is not None and not tree.joint(regs[1:]).all():
                    continue  # the pairwise masks allow it, the whole round does not
                cur = JointLasso(regs, qsn, cur.n_prefix)
                improved = True
    return cur


def orders_to_try(models: Sequence[AgentModel], seed: int = 0) -> Iterator[list[int]]:
    """Agent orders for the rollouts: spec order, reversed, by decreasing H at the start, then
    seeded random permutations."""
    m = len(models)
    h0 = [float(np.min(np.where(md.start_q, md.H[md.start_region], np.inf))) for md in models]
    yield list(range(m))
    yield list(range(m))[::-1]
    yield sorted(range(m), key=lambda i: -h0[i])
    rng = np.random.default_rng(seed)
    for _ in itertools.count():
        yield rng.permutation(m).tolist()


def masks_of(
    agents: Sequence[str], feasible: Mapping[tuple[str, str], np.ndarray]
) -> dict[tuple[int, int], np.ndarray]:
    out: dict[tuple[int, int], np.ndarray] = {}
    for (a, b), mk in feasible.items():
        i, j = agents.index(a), agents.index(b)
        mk = np.asarray(mk, dtype=bool)
        out[(i, j) if i < j else (j, i)] = mk if i < j else mk.T
    return out


__all__ = [
    "AgentModel",
    "JointLasso",
    "agent_model",
    "best_response",
    "improve",
    "lasso_cost",
    "rollout",
]
