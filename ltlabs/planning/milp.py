"""Plans of a large coupled group by a time-expanded mixed-integer programme (HiGHS through
:func:`scipy.optimize.milp`), a plan improvement of the anytime search.

For a fixed number of prefix layers P (the start included) and cycle rounds L, a team lasso is,
per agent, a path of T = P + L layers from its start whose last layer equals layer P − 1 (the
loop point). The agents are coupled only by the round ends: every must-stay pair feasible (agent
i in region k needs agent j in some k' with R[k, k'], R the pair's feasibility matrix) and no
region holding more agents than it fits alone (:func:`ltlabs.planning.large.region_capacity`).
One binary variable per agent, layer and move; constraints: flow conservation, the loop, the
task, the pairs, the capacities. The task of an agent is one of

- **visits** (its task is a conjunction of ``GF p`` and ``F p``, p a proposition, or absent):
  a word of regions satisfies it iff the cycle enters a p-region for every ``GF p`` and the
  lasso does for every ``F p``; the path is over regions;
- **product**: any other task; the path is over its product T_i ⊗ B_i, the loop point is a
  product state and the cycle must enter an accepting state (optimal only among lassos whose
  cycle closes in the product).

So the programme is exact for the given (P, L) (visits) and with stay cost 0 and
stutter-invariant tasks a plan with fewer rounds is one of these padded with idle rounds. It
does not see the whole-round test beyond the capacities: a solution whose rounds fail it is
rejected. HiGHS runs under the caller's deadline and its best solution so far is used when it
stops early; the planner keeps the result only when it is strictly cheaper, and checks it again
(Spot, the pairwise test).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import spot

from ltlabs.planning.anytime import AgentModel, JointLasso, MustStayTree

if TYPE_CHECKING:  # scipy.optimize takes ≈ 1 s to import, scipy.sparse 0.1 s: only HiGHS needs them
    from multiprocessing.connection import Connection

    from scipy.optimize import LinearConstraint

#: Binary variables one programme may have (beyond, it is not built).
MAX_VARIABLES = 400_000


@dataclass(frozen=True)
class Visits:
    """A task that is a conjunction of ``GF p`` (``recur``: the region masks of the p's, entered
    in the cycle) and ``F p`` (``once``: entered somewhere in the lasso); none: no task."""

    recur: tuple[np.ndarray, ...] = ()
    once: tuple[np.ndarray, ...] = ()


def visits_of(formula: spot.formula | None, labels: Sequence[frozenset[str]]) -> Visits | None:
    """The task as :class:`Visits` when it is a conjunction of ``GF p`` and ``F p`` (or absent),
    with region masks from the regions' labels; else None.

    >>> labs = [frozenset({"a"}), frozenset({"b"}), frozenset()]
    >>> v = visits_of(spot.formula("GF a & F b"), labs)
    >>> [m.tolist() for m in v.recur], [m.tolist() for m in v.once]
    ([[True, False, False]], [[False, True, False]])
    >>> visits_of(spot.formula("G a"), labs) is None
    True
    """
    if formula is None:
        return Visits()
    recur: list[str] = []
    once: list[str] = []

    def walk(f: spot.formula) -> bool:
        k = f.kind()
        if k == spot.op_tt:
            return True
        if k == spot.op_And:
            return all(walk(g) for g in f)
        if k == spot.op_F and f[0].kind() == spot.op_ap:
            once.append(f[0].ap_name())
            return True
        if k == spot.op_G:
            g = f[0]
            parts = list(g) if g.kind() == spot.op_And else [g]
            if all(x.kind() == spot.op_F and x[0].kind() == spot.op_ap for x in parts):
                recur.extend(x[0].ap_name() for x in parts)
                return True
        return False

    if not walk(formula):
        return None

    def mask(p: str) -> np.ndarray:
        return np.array([p in lab for lab in labels], dtype=bool)

    return Visits(tuple(mask(p) for p in recur), tuple(mask(p) for p in once))


class _Rows:
    """A sparse constraint matrix built block by block: lo ≤ A x ≤ hi."""

    def __init__(self) -> None:
        self.r: list[np.ndarray] = []
        self.c: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.lo: list[np.ndarray] = []
        self.hi: list[np.ndarray] = []
        self.n = 0

    def block(
        self, keys: np.ndarray, cols: np.ndarray, vals: np.ndarray, lo: float, hi: float
    ) -> np.ndarray:
        """One row per distinct value of ``keys``: Σ vals · x[cols] over its entries. Returns
        the distinct keys (row order)."""
        uniq, inv = np.unique(keys, return_inverse=True)
        self.r.append(self.n + inv)
        self.c.append(np.asarray(cols, dtype=np.int64))
        self.v.append(np.asarray(vals, dtype=float))
        self.lo.append(np.full(uniq.size, lo))
        self.hi.append(np.full(uniq.size, hi))
        self.n += uniq.size
        return uniq

    def constraint(self, n_vars: int) -> LinearConstraint:
        from scipy.optimize import LinearConstraint
        from scipy.sparse import coo_matrix

        a = coo_matrix(
            (np.concatenate(self.v), (np.concatenate(self.r), np.concatenate(self.c))),
            shape=(self.n, n_vars),
        ).tocsr()
        return LinearConstraint(a, np.concatenate(self.lo), np.concatenate(self.hi))


@dataclass
class _Agent:
    """The layered graph of one free agent: per layer t = 1 … T−1 the moves entering it, as
    (first variable, source state, target state); a state is k · nq + q."""

    nq: int
    moves: list[tuple[int, np.ndarray, np.ndarray]]

    def occ(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """Variables occupying layer t and their states: the moves entering it (t ≥ 1) or
        leaving it (t = 0)."""
        off, src, dst = self.moves[max(0, t - 1)]
        return off + np.arange(src.size), (src if t == 0 else dst)


#: Share of its time HiGHS is given as its own limit; the child process that runs it is stopped
#: at the full time (HiGHS overshoots its limit by seconds on a loaded machine: 21 s for 5 s).
HIGHS_SHARE = 0.7


def _highs(c: np.ndarray, cons: LinearConstraint, limit: float) -> np.ndarray | None:
    from scipy.optimize import Bounds, milp

    res = milp(
        c,
        constraints=cons,
        integrality=np.ones(c.size, dtype=np.uint8),
        bounds=Bounds(0.0, 1.0),
        options={"time_limit": limit, "disp": False},
    )
    return None if res.x is None else np.asarray(res.x)


def _highs_child(c: np.ndarray, cons: LinearConstraint, limit: float, conn: Connection) -> None:
    conn.send(_highs(c, cons, limit))
    conn.close()


def _solve_in_child(c: np.ndarray, cons: LinearConstraint, seconds: float) -> np.ndarray | None:
    """HiGHS on the programme in a forked child stopped after ``seconds``: its solution, or
    None (infeasible, nothing found, or stopped)."""
    import multiprocessing  # ≈ 10 ms of start-up: only the child jobs need it

    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(
        target=_highs_child, args=(c, cons, HIGHS_SHARE * seconds, send), daemon=True
    )
    child.start()
    send.close()
    try:
        if not recv.poll(seconds):
            return None
        out: np.ndarray | None = recv.recv()
        return out
    except EOFError:
        return None
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        recv.close()


def _layers(
    md: AgentModel, task: Visits | None, C: np.ndarray, T: int, P: int, w: float, first: int
) -> tuple[_Agent, np.ndarray]:
    """The layered graph of one agent (variables from ``first`` on) and its move costs."""
    k_n = C.shape[0]
    if task is not None:  # over regions: every move, one state per region
        nq = 1
        trans = np.ones((1, k_n, 1), dtype=bool)
        src_mask = np.zeros((k_n, 1), dtype=bool)
        src_mask[md.start_region, 0] = True
    else:
        nq = md.num_q
        live = np.isfinite(md.H)
        trans = md.succ & live[None, :, :]  # (q, k', q')
        src_mask = np.zeros_like(live)
        src_mask[md.start_region, md.start_q & live[md.start_region]] = True
    moves, costs = [], []
    n = first
    for t in range(1, T):
        ks, qs = np.nonzero(src_mask)
        e, k2, q2 = np.nonzero(trans[qs])
        moves.append((n, ks[e] * nq + qs[e], k2 * nq + q2))
        costs.append((1.0 if t < P else w) * C[ks[e], k2])
        n += e.size
        src_mask = np.zeros_like(src_mask)
        src_mask[k2, q2] = True
    return _Agent(nq, moves), np.concatenate(costs)


def _one(rows: _Rows, cols: np.ndarray, lo: float, hi: float) -> None:
    """One row: lo ≤ Σ x[cols] ≤ hi."""
    rows.block(np.zeros(cols.size, dtype=np.int64), cols, np.ones(cols.size), lo, hi)


def _paths(rows: _Rows, ag: _Agent, md: AgentModel, task: Visits | None, T: int, P: int) -> bool:
    """One agent's rows: one start, conservation, the loop, its task (False: impossible)."""
    v0, _ = ag.occ(0)
    _one(rows, v0, 1.0, 1.0)
    for t in range(1, T - 1):  # what enters layer t leaves it
        vin, sin = ag.occ(t)
        off, sout, _ = ag.moves[t]
        vout = off + np.arange(sout.size)
        vals = np.concatenate([np.ones(vin.size), -np.ones(vout.size)])
        rows.block(np.concatenate([sin, sout]), np.concatenate([vin, vout]), vals, 0.0, 0.0)
    vl, sl = ag.occ(T - 1)  # the loop: layer T−1 is layer P−1
    vp, sp = ag.occ(P - 1)
    vals = np.concatenate([np.ones(vl.size), -np.ones(vp.size)])
    rows.block(np.concatenate([sl, sp]), np.concatenate([vl, vp]), vals, 0.0, 0.0)
    if task is None:  # an accepting product state entered in the cycle
        parts = [ag.occ(t) for t in range(P, T)]
        _one(rows, np.concatenate([v[md.accepting[s % ag.nq]] for v, s in parts]), 1.0, np.inf)
        return True
    for masks, first in ((task.recur, P), (task.once, 0)):
        for mk in masks:
            parts = [ag.occ(t) for t in range(first, T)]
            vs = np.concatenate([v[mk[s]] for v, s in parts])
            if vs.size == 0:
                return False
            _one(rows, vs, 1.0, np.inf)
    return True


def _coupling(
    rows: _Rows,
    agents: dict[int, _Agent],
    tree: MustStayTree,
    T: int,
    fixed: JointLasso | None,
) -> None:
    """The must-stay pairs and the capacities at every round end; agents not in ``agents``
    keep their regions of ``fixed``."""
    m = tree.m
    for t in range(1, T):
        reg = {i: (v, s // ag.nq) for i, ag in agents.items() for v, s in [ag.occ(t)]}
        for i, j, mk in tree.pairs:
            for a, b, mab in ((i, j, mk), (j, i, mk.T)):
                if a not in reg:
                    continue
                va, ka = reg[a]  # agent a in region k needs agent b in k' with mab[k, k']
                if b not in reg:
                    assert fixed is not None
                    bad = ~mab[ka, fixed.regions[t, b]]
                    if bad.any():
                        _one(rows, va[bad], 0.0, 0.0)
                    continue
                vb, kb = reg[b]
                ks = np.unique(ka)
                rk, cb = np.nonzero(mab[ks][:, kb])  # Σ_{a in k} x − Σ_{b ok for k} x ≤ 0
                vals = np.concatenate([np.ones(va.size), -np.ones(cb.size)])
                keys = np.concatenate([ka, ks[rk]])
                rows.block(keys, np.concatenate([va, vb[cb]]), vals, -np.inf, 0.0)
        if tree.capacity is None:
            continue
        room = tree.capacity.astype(float)
        if fixed is not None:
            others = [a for a in range(m) if a not in agents]
            room = room - np.bincount(fixed.regions[t, others], minlength=room.size)
        v = np.concatenate([x for x, _ in reg.values()])
        kk = np.concatenate([k for _, k in reg.values()])
        tight = room[kk] < len(agents)
        if tight.any():
            uniq = rows.block(kk[tight], v[tight], np.ones(int(tight.sum())), -np.inf, 0.0)
            rows.hi[-1] = room[uniq]


def milp_lasso(
    models: Sequence[AgentModel],
    tasks: Sequence[Visits | None],
    C: np.ndarray,
    tree: MustStayTree,
    w: float,
    n_prefix: int,
    n_cycle: int,
    deadline: float,
    *,
    fixed: JointLasso | None = None,
    free: Sequence[int] | None = None,
    here: bool = False,
) -> JointLasso | None:
    """The cheapest team lasso of ``n_prefix`` prefix layers (start included) and ``n_cycle``
    cycle rounds (module docstring), or None (none found in time, too large, or failing the
    whole-round test). ``tasks[i]``: agent i's task as :class:`Visits`, or None (product).
    With ``fixed`` (of ``n_prefix + n_cycle`` layers) and ``free``: only the agents ``free``
    move, the others keep their rounds of ``fixed`` (a large-neighbourhood step). ``here``:
    run HiGHS in this process (already a child, :class:`MilpJob`) instead of a forked one."""
    m = len(models)
    P, T = n_prefix, n_prefix + n_cycle
    ids = list(range(m)) if free is None else sorted(free)
    agents: dict[int, _Agent] = {}
    costs: list[np.ndarray] = []
    n_vars = 0
    for i in ids:
        agents[i], c = _layers(models[i], tasks[i], C, T, P, w, n_vars)
        costs.append(c)
        n_vars += c.size
        if n_vars > MAX_VARIABLES:
            return None
    rows = _Rows()
    if not all(_paths(rows, agents[i], models[i], tasks[i], T, P) for i in ids):
        return None
    _coupling(rows, agents, tree, T, fixed)
    left = deadline - time.perf_counter()
    if left <= 0.1 or n_vars == 0:
        return None
    c, cons = np.concatenate(costs), rows.constraint(n_vars)
    sol = _highs(c, cons, HIGHS_SHARE * left) if here else _solve_in_child(c, cons, left)
    if sol is None:
        return None
    x = sol > 0.5
    regions = np.zeros((T, m), dtype=np.int64) if fixed is None else fixed.regions.copy()
    qs = np.zeros((T, m), dtype=np.int64) if fixed is None else fixed.qs.copy()
    for i, ag in agents.items():
        for t in range(T):
            v, s = ag.occ(t)
            on = s[x[v]]
            if on.size != 1:
                return None
            regions[t, i], qs[t, i] = divmod(int(on[0]), ag.nq)
    if not all(tree.feasible(regions[t]) for t in range(1, T)):
        return None
    return JointLasso(regions, qs, P)


#: (prefix layers, cycle rounds) of the programmes tried, in order, by :class:`MilpJob`.
SHAPES = ((2, 2), (1, 2))


def _job_child(
    models: Sequence[AgentModel],
    tasks: Sequence[Visits | None],
    C: np.ndarray,
    tree: MustStayTree,
    w: float,
    lower_bound: float,
    seconds: float,
    conn: Connection,
) -> None:
    from ltlabs.planning.anytime import lasso_cost

    end = time.perf_counter() + seconds
    for P, L in SHAPES:
        now = time.perf_counter()
        if end - now < 0.2:
            break
        until = min(end, now + max(1.0, 0.7 * (end - now)))
        got = milp_lasso(models, tasks, C, tree, w, P, L, until, here=True)
        conn.send(("shape", got))
        if got is None:
            continue
        if lasso_cost(C, got.regions, got.n_prefix, w) <= lower_bound + 1e-6 * max(
            1.0, lower_bound
        ):
            break
    conn.send(None)  # done
    conn.close()


class MilpJob:
    """The programmes of :data:`SHAPES` solved one after the other in a forked child while the
    caller goes on (rollouts): each shape gets 70 % of the time left (at least 1 s), and the
    child stops at a plan that meets ``lower_bound``. :meth:`poll` collects the plans found so
    far; :meth:`stop` ends the child."""

    def __init__(
        self,
        models: Sequence[AgentModel],
        tasks: Sequence[Visits | None],
        C: np.ndarray,
        tree: MustStayTree,
        w: float,
        lower_bound: float,
        seconds: float,
    ) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self.recv, send = ctx.Pipe(duplex=False)
        args = (models, tasks, C, tree, w, lower_bound, seconds, send)
        self.child = ctx.Process(target=_job_child, args=args, daemon=True)
        self.child.start()
        send.close()
        self.done = False

    def poll(self, wait: float = 0.0, *, first_shape: bool = False) -> list[JointLasso]:
        """The plans sent since the last call; with ``wait``, waiting up to that many seconds
        for the first plan (``first_shape``: for the first shape's answer, plan or none) or
        for the child to finish."""
        out: list[JointLasso] = []
        end = time.perf_counter() + wait
        answered = False
        while not self.done:
            stop_waiting = bool(out) or (first_shape and answered)
            left = 0.0 if stop_waiting else end - time.perf_counter()
            if not self.recv.poll(max(0.0, left)):
                break
            try:
                msg = self.recv.recv()
            except EOFError:
                msg = None
            if msg is None:
                self.done = True
            else:
                answered = True
                if msg[1] is not None:
                    out.append(msg[1])
        return out

    def stop(self) -> None:
        if self.child.is_alive():
            self.child.kill()
        self.child.join()
        self.recv.close()


#: Agents freed together per large-neighbourhood step (:func:`neighbourhood_search`).
WINDOW = 4


def without_idle_rounds(lasso: JointLasso) -> JointLasso:
    """The lasso without rounds in which nobody moves (not the loop point's): the ω-words
    change only by stuttering (valid when every task is stutter invariant); fewer layers for
    :func:`neighbourhood_search`."""
    regs, P = lasso.regions, lasso.n_prefix
    T = len(regs)
    keep = [t for t in range(T) if t in (0, P - 1, T - 1) or not (regs[t] == regs[t - 1]).all()]
    new_p = sum(1 for t in keep if t < P)
    return JointLasso(regs[keep], lasso.qs[keep], new_p)


def neighbourhood_search(
    models: Sequence[AgentModel],
    tasks: Sequence[Visits | None],
    C: np.ndarray,
    tree: MustStayTree,
    w: float,
    lasso: JointLasso,
    bounds: Sequence[float],
    deadline: float,
) -> JointLasso:
    """Large-neighbourhood search: windows of :data:`WINDOW` agents connected by must-stay
    links (grown from the agent whose cost exceeds its lower bound ``bounds[i]`` most) are
    re-planned together by :func:`milp_lasso` with everyone else's rounds fixed, a window's
    plan kept when strictly cheaper, until a pass improves nothing or the deadline."""
    from ltlabs.planning.anytime import agent_cost

    m = len(models)
    P, T = lasso.n_prefix, len(lasso.regions)
    cur = lasso
    improved = True
    while improved and time.perf_counter() < deadline:
        improved = False
        own = [agent_cost(C, cur.regions[:, i], P, w) for i in range(m)]
        order = sorted(range(m), key=lambda i: bounds[i] - own[i])
        tried: set[tuple[int, ...]] = set()
        for root in order:
            if own[root] <= bounds[root] + 1e-9:
                break
            win = [root]
            for u in win:  # BFS over the must-stay links
                for v in sorted(tree.adj[u], key=lambda v: bounds[v] - own[v]):
                    if v not in win and len(win) < WINDOW:
                        win.append(v)
            key = tuple(sorted(win))
            if key in tried:
                continue
            tried.add(key)
            if time.perf_counter() > deadline:
                return cur
            got = milp_lasso(models, tasks, C, tree, w, P, T - P, deadline, fixed=cur, free=key)
            if got is None:
                continue
            old = sum(own[i] for i in key)
            new = sum(agent_cost(C, got.regions[:, i], P, w) for i in key)
            if new < old - 1e-9:
                cur = got
                own = [agent_cost(C, cur.regions[:, i], P, w) for i in range(m)]
                improved = True
    return cur


__all__ = [
    "MAX_VARIABLES",
    "SHAPES",
    "WINDOW",
    "MilpJob",
    "Visits",
    "milp_lasso",
    "neighbourhood_search",
    "visits_of",
    "without_idle_rounds",
]
