"""Admissible lower bounds of a large coupled group's cost (docs/planning.md, "Optimality, lower
bound and gap"): dilated bounds along the must-stay graph and a matching of must-stay pairs
planned alone."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import spot

from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.system import (
    TransitionSystem,
    must_stay_neighbours,
)
from ltlabs.errors import (
    LtlabsError,
)
from ltlabs.logic.buchi import parse_formula, translate
from ltlabs.logic.groups import group_product
from ltlabs.logic.product import product
from ltlabs.planning.problem import GroupProblem
from ltlabs.planning.replan import History, sub_history
from ltlabs.planning.solve import solve
from ltlabs.spec.model import Mission


def pair_bound(p: GroupProblem, dil: Mapping[str, float] | None = None) -> float:
    """A lower bound at least the relaxed one: for a matching M of must-stay pairs,
    Σ_{(i,j) ∈ M} opt_ij + Σ_{i unmatched} opt_i, opt_ij the optimum of the pair alone (its two
    tasks, connectivity between the two only; a lower bound of it when its exact search stops
    early). The group's plan restricted to a pair is a plan of the pair, so this is admissible;
    the matching of most gain (opt_ij − opt_i − opt_j) among the pairs of a spanning forest of
    the must-stay graph is taken (exact tree DP; on a chain, all pairs)."""
    agents, deadline = p.agents, p.deadline
    single = {a: (p.alone[a][0].lower_bound if a in p.alone else 0.0) for a in agents}
    if dil is None:
        dil = dilated_bounds(p.mission, agents, p.tss, p.d_bars, p.hist, p.w, deadline)
    single = {a: max(single[a], dil.get(a, 0.0)) for a in agents}
    gains: dict[tuple[str, str], float] = {}
    for i, j in p.pairs:
        if time.perf_counter() > deadline:
            break
        left = max(0.5, deadline - time.perf_counter())
        try:
            prod = group_product(
                p.mission,
                (i, j),
                p.tss,
                p.d_bars,
                pairs=[(i, j)],
                team=False,
                history=sub_history(p.hist, (i, j)),
                time_limit=left,
            )
        except LtlabsError:
            continue
        res = solve(prod, p.w, exact=True, deadline=deadline)
        if res is None:
            continue
        gain = res.lower_bound - single[i] - single[j]
        if gain > 1e-9:
            gains[(i, j)] = gains[(j, i)] = gain
    return float(sum(single.values()) + forest_matching(agents, gains))


def is_positive(f: spot.formula) -> bool:
    """Whether no proposition occurs negated in the negative normal form of f (f is then
    monotone: making more propositions true keeps a word accepted)."""
    nnf = spot.negative_normal_form(f)
    found: list[spot.formula] = []

    def walk(g: spot.formula) -> None:
        if g.kind() == spot.op_Not:
            found.append(g)
        for c in g:
            walk(c)

    walk(nnf)
    return not found


def dilated_bounds(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: History | None,
    w: float,
    deadline: float,
) -> dict[str, float]:
    """Per agent j, a lower bound on its own cost in any plan of the group: the largest over
    witnesses i (agents with a task φ_i in which no proposition is negated) of j's optimum for
    φ_j ∧ φ_i dilated along the must-stay path i → j.

    Every round ends feasible for each pair of the path, so when i is in region k', j is in a
    region k with R[k', k], R the composition of the pairs' feasibility matrices along the path.
    Renaming each proposition p of φ_i to one that holds where some p-region relates by R gives
    a formula j's word satisfies whenever i's satisfies φ_i, since φ_i is monotone (the start
    letter, not constrained by feasibility, gets every renamed proposition, which monotonicity
    allows). So j's optimum for the conjunction bounds j's cost: the chain's tip patrolling both
    ends forces the agents behind it to sweep too, which the relaxed bound does not see.

    Several patrols at once: j's word satisfies every witness's dilated formula, so j's
    optimum for φ_j ∧ all of them (those of the recurrence class, ``GF …``, whose conjunction
    stays small; 2ⁿ states for n ``F`` tasks) bounds j's cost too, and sees that an agent
    between several patrollers is pulled by each."""
    own_bound = _own_bound_solver(mission, tss, hist, w, deadline)
    items = _dilated_tasks(mission, agents, d_bars)
    out: dict[str, float] = {}
    joint_ok = _patrols_at_once(items, own_bound, out, len(mission.region_names), deadline)
    _witnesses_one_by_one(items, own_bound, out, joint_ok, deadline)
    return out


#: One witness i's task dilated to a target j: (i, the dilated formula, the renamed propositions
#: that hold in each region, and for φ_i = ⋀ GF p the regions where each p's renaming holds).
_Dilated = tuple[str, spot.formula, list[set[str]], list[np.ndarray] | None]
#: own_bound(j, formulas, extra): j's optimum for φ_j ∧ the formulas, or None.
_OwnBound = Callable[[str, list[spot.formula], list[set[str]]], float | None]


def _own_bound_solver(
    mission: Mission,
    tss: Mapping[str, TransitionSystem],
    hist: History | None,
    w: float,
    deadline: float,
) -> _OwnBound:
    """own_bound(j, formulas, extra): j's optimum for φ_j ∧ the dilated ``formulas``, whose
    renamed propositions hold in region k as ``extra[k]`` says (None when it cannot be computed
    in time)."""
    k_n = len(mission.region_names)

    def own_bound(j: str, formulas: list[spot.formula], extra: list[set[str]]) -> float | None:
        parts = list(formulas)
        task_j = mission.agent(j).task
        if task_j:
            parts.append(parse_formula(task_j, location=f"agents.{j}.task"))
        ts = tss[j]
        ts2 = dataclasses.replace(
            ts, labels=tuple(frozenset(ts.labels[k] | extra[k]) for k in range(k_n))
        )
        left = max(0.5, deadline - time.perf_counter())
        try:
            buchi = translate(spot.formula.And(parts), location=f"agents.{j}", time_limit=left)
        except LtlabsError:
            return None
        # the start letter (and any executed round) gets every renamed proposition
        renamed = set().union(*extra)
        past = [hist[j][t] for t in range(len(hist[j]))] if hist else [sorted(ts.initial)[0]]
        letters = [set(mission.region(r).labels) | renamed for r in past]
        start = buchi.states_after(letters, ignore_unknown=True)
        res = solve(product(ts2, buchi, start, prune=True), w, exact=True, deadline=deadline)
        return None if res is None else res.lower_bound  # None cannot happen with a plan

    return own_bound


def _dilated_tasks(
    mission: Mission, agents: Sequence[str], d_bars: Mapping[str, float]
) -> dict[str, list[_Dilated]]:
    """Per target j, every monotone witness task dilated along the must-stay path to j (those
    dilated to "everywhere" left out: nothing to learn)."""
    mode = mission.planner.connectivity
    nb = {a: [b for b in must_stay_neighbours(mission)[a] if b in agents] for a in agents}
    k_n = len(mission.region_names)
    feas: dict[tuple[str, str], np.ndarray] = {}

    def mask(a: str, b: str) -> np.ndarray:
        if (a, b) not in feas:
            feas[(a, b)] = feasibility_matrix(mission, d_bars, a, b, mode)
        return feas[(a, b)]

    labels = [r.labels for r in mission.regions]
    items: dict[str, list[_Dilated]] = {}
    for i, f_i in _monotone_tasks(mission, agents):
        queue, rel = _relations_from(i, nb, mask, k_n)
        aps = sorted(p.ap_name() for p in spot.atomic_prop_collect(f_i))
        atoms = gf_atoms(f_i)  # f_i = ⋀ GF p: joined with the other patrols
        for j in queue[1:]:
            dilated = _dilated_to(i, f_i, aps, atoms, rel[j], labels)
            if dilated is not None:
                items.setdefault(j, []).append(dilated)
    return items


def _monotone_tasks(mission: Mission, agents: Sequence[str]) -> list[tuple[str, spot.formula]]:
    """The witnesses: agents whose task negates no proposition, with the parsed task."""
    out: list[tuple[str, spot.formula]] = []
    for i in agents:
        task = mission.agent(i).task
        if task:
            f = parse_formula(task, location=f"agents.{i}.task", source=mission.source)
            if is_positive(f):
                out.append((i, f))
    return out


def _relations_from(
    i: str,
    nb: Mapping[str, Sequence[str]],
    mask: Callable[[str, str], np.ndarray],
    k_n: int,
) -> tuple[list[str], dict[str, np.ndarray]]:
    """The agents reached from i in BFS order along the must-stay graph, and per agent v the
    relation R[k_i, k_v] composed of the pairs' feasibility matrices along its BFS path."""
    parent: dict[str, str | None] = {i: None}
    queue = [i]
    for u in queue:
        for v in nb[u]:
            if v not in parent:
                parent[v] = u
                queue.append(v)
    rel = {i: np.eye(k_n, dtype=bool)}
    for v in queue[1:]:
        pv = parent[v]
        assert pv is not None  # only i has no parent
        rel[v] = (rel[pv].astype(np.uint8) @ mask(pv, v).astype(np.uint8)) > 0
    return queue, rel


def _dilated_to(
    i: str,
    f_i: spot.formula,
    aps: Sequence[str],
    atoms: Sequence[str] | None,
    rel_j: np.ndarray,
    labels: Sequence[frozenset[str]],
) -> _Dilated | None:
    """φ_i with each proposition p renamed to "@i.p", which holds for j in the regions related
    by ``rel_j`` to a p-region; None when every renamed proposition holds everywhere."""
    k_n = rel_j.shape[0]
    holds = {
        p: np.asarray(rel_j[[k for k in range(k_n) if p in labels[k]]].any(axis=0)) for p in aps
    }
    if all(h.all() for h in holds.values()):
        return None
    ren = {p: f"@{i}.{p}" for p in aps}

    def sub(g: spot.formula) -> spot.formula:
        if g.kind() == spot.op_ap:
            return spot.formula.ap(ren[g.ap_name()])
        return g.map(sub)

    extra = [{ren[p] for p in aps if holds[p][k]} for k in range(k_n)]
    masks = None if atoms is None else [holds[p] for p in atoms]
    return i, sub(f_i), extra, masks


def _patrols_at_once(
    items: Mapping[str, list[_Dilated]],
    own_bound: _OwnBound,
    out: dict[str, float],
    k_n: int,
    deadline: float,
) -> set[str]:
    """Several patrols at once first (j's word satisfies every dilated formula, so their
    conjunction; it is at least each of its members' bound): raise ``out[j]`` for every j with
    two or more patrolling witnesses; the targets so bounded."""
    joint_ok: set[str] = set()
    for j, its in items.items():
        masks = [mk for _, _, _, ms in its if ms is not None for mk in ms]
        if len({i for i, _, _, ms in its if ms is not None}) < 2 or time.perf_counter() > deadline:
            continue
        # GF over a region set that contains another one's is implied by it: keep the least
        uniq = {mk.tobytes(): mk for mk in masks}.values()
        least = [a for a in uniq if not any((b <= a).all() and (b != a).any() for b in uniq)]
        props = [spot.formula.ap(f"@gf{n}") for n in range(len(least))]
        gf = [spot.formula.G(spot.formula.F(p)) for p in props]
        extra = [{f"@gf{n}" for n, mk in enumerate(least) if mk[k]} for k in range(k_n)]
        bound = own_bound(j, gf, extra)
        if bound is not None:
            out[j] = max(out.get(j, 0.0), bound)
            joint_ok.add(j)
    return joint_ok


def _witnesses_one_by_one(
    items: Mapping[str, list[_Dilated]],
    own_bound: _OwnBound,
    out: dict[str, float],
    joint_ok: set[str],
    deadline: float,
) -> None:
    """The other witnesses one by one, raising ``out[j]``; the same dilated formula and labels
    (witness names aside) solved once."""
    done: dict[tuple[str, str, tuple[frozenset[str], ...]], float | None] = {}
    for j, its in items.items():
        for i, f, extra, ms in its:
            if ms is not None and j in joint_ok:
                continue
            if time.perf_counter() > deadline:
                return
            canon = str(f).replace(f"@{i}.", "@.")
            key = (j, canon, tuple(frozenset(x.replace(f"@{i}.", "@.") for x in e) for e in extra))
            if key not in done:
                done[key] = own_bound(j, [f], extra)
            bound = done[key]
            if bound is not None:
                out[j] = max(out.get(j, 0.0), bound)


def gf_atoms(f: spot.formula) -> list[str] | None:
    """The propositions p_1 … p_n when f is syntactically ⋀ GF p_i (Spot writes ``GF a & GF b``
    as ``G(Fa & Fb)``), else None.

    >>> gf_atoms(spot.formula("GF a & GF b")), gf_atoms(spot.formula("GF a & F b"))
    (['a', 'b'], None)
    """
    if f.kind() == spot.op_And:
        out: list[str] = []
        for g in f:
            sub = gf_atoms(g)
            if sub is None:
                return None
            out += sub
        return out
    if f.kind() == spot.op_G:
        (g,) = list(f)
        parts = list(g) if g.kind() == spot.op_And else [g]
        if all(x.kind() == spot.op_F and next(iter(x)).kind() == spot.op_ap for x in parts):
            return [next(iter(x)).ap_name() for x in parts]
    return None


def forest_matching(agents: Sequence[str], gains: Mapping[tuple[str, str], float]) -> float:
    """Largest total gain of a matching among the edges of a BFS spanning forest of the graph
    ``gains`` (both directions listed): the tree DP "v matched to a child or not"."""
    adj: dict[str, list[str]] = {a: [] for a in agents}
    for i, j in gains:
        adj[i].append(j)
    seen: set[str] = set()
    total = 0.0
    for r in agents:
        if r in seen:
            continue
        order = [r]
        parent: dict[str, str | None] = {r: None}
        seen.add(r)
        for u in order:  # BFS (the list grows while read)
            for v in adj[u]:
                if v not in seen:
                    seen.add(v)
                    parent[v] = u
                    order.append(v)
        free = dict.fromkeys(order, 0.0)  # best of the subtree with v unmatched
        best = dict.fromkeys(order, 0.0)  # best of the subtree
        for v in reversed(order):
            kids = [c for c in adj[v] if parent.get(c) == v]
            free[v] = sum(best[c] for c in kids)
            best[v] = max([free[v]] + [free[v] - best[c] + free[c] + gains[(v, c)] for c in kids])
        total += best[r]
    return total


__all__ = [
    "dilated_bounds",
    "forest_matching",
    "gf_atoms",
    "is_positive",
    "pair_bound",
]
