"""Large coupled groups: the anytime search of :mod:`ltlabs.planning.anytime` wrapped into a
group plan (checked by Spot and the feasibility test), with the product search as its fallback
when the rollouts find nothing and the group fits."""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import spot

from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.placement import place_round
from ltlabs.abstraction.system import (
    TransitionSystem,
)
from ltlabs.errors import (
    LtlabsError,
    PlanningError,
)
from ltlabs.logic.buchi import parse_formula
from ltlabs.logic.groups import group_product, placeable_rows
from ltlabs.logic.product import Product
from ltlabs.planning import anytime as at
from ltlabs.planning.anytime import AgentModel, JointLasso, MustStayTree, masks_of
from ltlabs.planning.bounds import dilated_bounds, pair_bound
from ltlabs.planning.diagnosis import diagnose_group
from ltlabs.planning.milp import (
    MilpJob,
    Visits,
    neighbourhood_search,
    visits_of,
    without_idle_rounds,
)
from ltlabs.planning.problem import GroupProblem, group_pairs
from ltlabs.planning.replan import History, sub_history
from ltlabs.planning.results import AgentPlan, GroupPlan, Joint, PlanCost
from ltlabs.planning.solve import Solved, drop_idle_rounds, group_plan, shorten, solve
from ltlabs.spec.model import Mission


def joint_count(mission: Mission, agents: Sequence[str], d_bars: Mapping[str, float]) -> float:
    """Number of joint regions feasible for the group's must-stay pairs along a spanning forest
    (exact for a tree, an upper bound otherwise), counted without enumerating them."""

    tree = MustStayTree(len(agents), _pair_masks(mission, agents, d_bars))
    k = len(mission.region_names)
    total = 1.0
    for order, parent in tree.orders(0):
        cnt = {v: np.ones(k) for v in order}
        for v in reversed(order[1:]):
            u = parent[v]
            cnt[u] = cnt[u] * (tree.adj[u][v].astype(float) @ cnt[v])
        total *= float(cnt[order[0]].sum())
    return total


@dataclass
class _Search:
    """The anytime search of one group: its agents' models, the must-stay tree, the best plan
    so far and the rollouts tried."""

    models: list[AgentModel]
    C: np.ndarray
    tree: MustStayTree
    w: float
    deadline: float
    #: every task stutter invariant: rounds in which nobody moves may be dropped
    stutter: bool = False
    best: JointLasso | None = None
    tried: int = 0

    def cost(self, lasso: JointLasso | None) -> float:
        if lasso is None:
            return math.inf
        return at.lasso_cost(self.C, lasso.regions, lasso.n_prefix, self.w)

    def keep(self, lasso: JointLasso | None) -> None:
        """``lasso`` improved by best responses replaces the best plan when cheaper."""
        if lasso is None:
            return
        if self.stutter:  # fewer layers for the best responses (tree 24 × 10: 74 rounds → 14)
            lasso = without_idle_rounds(lasso)
        lasso = at.improve(self.models, lasso, self.C, self.tree, self.w, self.deadline)
        if self.cost(lasso) < self.cost(self.best) - 1e-9:
            self.best = lasso

    def first_rollout(self) -> None:
        """The first rollout that succeeds; when plain rollouts find none, rollouts that repair
        crowded arrangements (slower) get as many tries."""
        for repair in REPAIR_PHASES:
            cap = self.tried + at.MAX_ROLLOUTS
            for order, lam in zip(at.orders_to_try(self.models), itertools.cycle(LAMBDAS)):
                if time.perf_counter() > self.deadline or self.tried >= cap:
                    break
                self.tried += 1
                lasso = self._rollout(order, lam, repair)
                if lasso is not None:
                    self.keep(lasso)
                    return

    def more_rollouts(self, bound: float) -> None:
        """Further rollouts (other orders and weights) while the plan is above ``bound``."""
        for order, lam in zip(at.orders_to_try(self.models, seed=1), itertools.cycle(LAMBDAS)):
            if time.perf_counter() > self.deadline or self.tried >= 2 * at.MAX_ROLLOUTS:
                break
            if self.cost(self.best) <= bound + 1e-9:
                break
            self.tried += 1
            self.keep(self._rollout(order, lam, False))

    def _rollout(self, order: list[int], lam: float, repair: bool) -> JointLasso | None:
        return at.rollout(
            self.models,
            self.C,
            self.tree,
            order,
            follower_weight=lam,
            deadline=self.deadline,
            repair=repair,
        )


#: Follower weights λ of the rollouts, cycled.
LAMBDAS = (1.0, 0.5, 0.0)


def anytime_group(p: GroupProblem) -> GroupPlan:
    """A large group by the anytime search (docs/planning.md): the bounds, time-expanded
    programmes over few rounds, rollouts, large-neighbourhood search; checked before it is
    returned."""
    search = _Search(_models(p), _cost_of(p), _tree(p), p.w, p.deadline)
    texts = [p.mission.agent(a).task for a in p.agents]
    search.stutter = all(spot.is_stutter_invariant(parse_formula(t)) for t in texts if t)
    dil, single = _first_bounds(p)
    relaxed = max(p.relaxed, sum(single))
    tasks = [milp_task(p.mission, a, p.tss[a]) for a in p.agents]
    # programmes over few rounds in a child process beside the rollouts: they move the whole
    # chain at once, which rollouts and best responses cannot (multipatrol 24 × 10: 20,148 =
    # the bound, against 28,656)
    job = MilpJob(search.models, tasks, search.C, search.tree, p.w, relaxed, _left(p.deadline))
    try:
        _first_plan(search, job, relaxed)
        if search.best is None:
            return after_failed_rollouts(p, relaxed, search.tried)
        relaxed = max(relaxed, pair_bound(p, dil))
        _better_plan(search, job, tasks, single, relaxed)
    finally:
        job.stop()
    return _finish(p, search, relaxed)


def _left(deadline: float) -> float:
    return max(0.0, deadline - time.perf_counter())


def _first_bounds(p: GroupProblem) -> tuple[dict[str, float], list[float]]:
    """The dilated bounds, and per agent the larger of them and its own optimum. They come
    first, on a share of the time: with a slow first plan (24 × 10 under load) they would
    otherwise get none."""
    share = time.perf_counter() + BOUND_SHARE * _left(p.deadline)
    dil = dilated_bounds(p.mission, p.agents, p.tss, p.d_bars, p.hist, p.w, min(share, p.deadline))
    alone = p.alone
    single = [
        max(alone[a][0].lower_bound if a in alone else 0.0, dil.get(a, 0.0)) for a in p.agents
    ]
    return dil, single


def _first_plan(search: _Search, job: MilpJob, relaxed: float) -> None:
    """The first programme alone (no rollout competing for the CPU: often the answer), the
    rollouts when it is above the bound, then what the other programmes found meanwhile."""
    for lasso in job.poll(wait=FIRST_SHAPE_SHARE * _left(search.deadline), first_shape=True):
        search.keep(lasso)
    if search.cost(search.best) > relaxed + 1e-9:
        search.first_rollout()
    for lasso in job.poll(wait=0.0 if search.best is not None else _left(search.deadline)):
        search.keep(lasso)


def _better_plan(
    search: _Search,
    job: MilpJob,
    tasks: Sequence[Visits | None],
    single: Sequence[float],
    relaxed: float,
) -> None:
    """Improve the first plan while it is above ``relaxed``: the programmes' plans, a
    large-neighbourhood search on a share of the time, more rollouts, the programmes again."""
    for lasso in job.poll():
        search.keep(lasso)
    if search.cost(search.best) > relaxed + 1e-9:
        assert search.best is not None
        start = without_idle_rounds(search.best) if search.stutter else search.best
        until = time.perf_counter() + LNS_SHARE * _left(search.deadline)
        search.keep(
            neighbourhood_search(
                search.models, tasks, search.C, search.tree, search.w, start, single, until
            )
        )
    search.more_rollouts(relaxed)
    for lasso in job.poll():
        search.keep(lasso)


def _models(p: GroupProblem) -> list[AgentModel]:
    """Each agent's T_i ⊗ B_i as arrays (agents without a task: the automaton of true)."""
    models = []
    for a in p.agents:
        if a in p.alone:
            prod = p.alone[a][1]
        else:
            prod = group_product(
                p.mission,
                (a,),
                p.tss,
                p.d_bars,
                tasks=False,
                team=False,
                history=sub_history(p.hist, (a,)),
            )
        models.append(at.agent_model(prod))
    return models


def _cost_of(p: GroupProblem) -> np.ndarray:
    return p.tss[p.agents[0]].cost_matrix()


def _tree(p: GroupProblem) -> MustStayTree:
    """The group's must-stay pairs with their feasibility matrices, the whole-round test and
    the regions' capacities."""
    mission, agents, d_bars = p.mission, p.agents, p.d_bars
    masks = _pair_masks(mission, agents, d_bars)
    tree = at.MustStayTree(len(agents), masks, placeable_rows(mission, agents, d_bars))
    tree.capacity = region_capacity(mission, agents, d_bars)
    return tree


def _pair_masks(
    mission: Mission, agents: Sequence[str], d_bars: Mapping[str, float]
) -> dict[tuple[int, int], np.ndarray]:
    """The feasibility matrix of each must-stay pair of the group, by agent indices."""
    mode = mission.planner.connectivity
    pairs = group_pairs(mission, agents)
    return masks_of(agents, {q: feasibility_matrix(mission, d_bars, *q, mode) for q in pairs})


def _finish(p: GroupProblem, search: _Search, relaxed: float) -> GroupPlan:
    """The best plan shortened, without idle rounds when allowed, checked, as a group plan."""
    best = search.best
    assert best is not None
    agents = p.agents
    names = p.tss[agents[0]].states
    rows = [tuple(names[k] for k in r) for r in best.regions]
    pre, cyc = shorten(rows[: best.n_prefix], rows[best.n_prefix :])
    if search.stutter:
        pre, cyc = drop_idle_rounds(pre, cyc)
    check_plan(p.mission, agents, search.models, p.alone, p.tss, p.d_bars, pre, cyc, p.hist)
    cost = JointCost(p.tss[agents[0]]).cost(pre, cyc, search.w)
    plans = {
        a: AgentPlan(tuple(r[i] for r in pre), tuple(r[i] for r in cyc))
        for i, a in enumerate(agents)
    }
    res = Solved(plans, cost, cost.total, "bounded", 0.0)
    g = group_plan(agents, None, res, "anytime", relaxed)
    n_states = sum(int(np.isfinite(md.H).sum()) for md in search.models)  # all that was searched
    return dataclasses.replace(g, formula=formula_text(p.mission, agents), product_states=n_states)


def region_capacity(
    mission: Mission, agents: Sequence[str], d_bars: Mapping[str, float]
) -> np.ndarray:
    """(K,) the most agents of ``agents`` that ``place_round`` places in each region alone (no
    pair kept), taking the agents of least d̄_B first: the rollout's DP cannot see it."""
    by_size = sorted(agents, key=lambda a: d_bars[a])
    out = np.zeros(len(mission.region_names), dtype=np.int64)
    for k, r in enumerate(mission.region_names):
        c = 0
        while c < len(by_size):
            targets = dict.fromkeys(by_size[: c + 1], r)
            if not place_round(mission, d_bars, targets, pairs=()).ok:
                break
            c += 1
        out[k] = c
    return out


#: Share of the time left that the dilated bounds may take before the first plan.
BOUND_SHARE = 0.3
#: Share of the time left that the first programme may take alone, before the rollouts start.
FIRST_SHAPE_SHARE = 0.4
#: Share of the time left after the first plan and the pair bound that the large-neighbourhood
#: search may take (the rest: more rollouts).
LNS_SHARE = 0.3


def milp_task(mission: Mission, agent: str, ts: TransitionSystem) -> Visits | None:
    """The agent's task as visits of region sets for :mod:`ltlabs.planning.milp`, or None."""
    task = mission.agent(agent).task
    f = parse_formula(task, location=f"agents.{agent}.task") if task else None
    return visits_of(f, ts.labels)


#: Rollout phases: plain, then repairing crowded rounds (:func:`ltlabs.planning.anytime._repair`).
#: Plain first: a plain rollout that dies in a crowded round does so in its first rounds (cheap),
#: while a failing repairing rollout of the tree 24 × 10 took 3.5–4.7 s at load 7, so with
#: repairing rollouts first it found no plan in 15 s; plain first: a plan after 2 s.
REPAIR_PHASES = (False, True)


#: When every rollout of the anytime search fails, a group with at most this many feasible joint
#: regions is planned on its product instead (complete: it finds a plan whenever one exists).
FALLBACK_MAX_JOINT = 20_000


def after_failed_rollouts(p: GroupProblem, relaxed: float, tried: int) -> GroupPlan:
    """The rollouts are incomplete (a greedy round choice can lead where no lap closes): fall
    back to the complete product search when the group fits it, else say what stopped."""

    agents, deadline, joint = p.agents, p.deadline, p.joint
    why = ""
    if joint <= FALLBACK_MAX_JOINT:
        left = max(1.0, deadline - time.perf_counter())
        try:
            prod = group_product(
                p.mission,
                agents,
                p.tss,
                p.d_bars,
                history=sub_history(p.hist, agents),
                time_limit=left,
            )
        except LtlabsError as exc:
            why = f"; the product search it falls back to could not run: {exc}"
        else:
            res = solve(prod, p.w, exact=True, deadline=max(deadline, time.perf_counter() + 1.0))
            if res is None:
                diagnose_group(p.mission, agents, p.tss, p.d_bars)
            return group_plan(agents, prod, res, "product", relaxed)
    else:
        why = (
            f"; the group has {joint:,.0f} feasible joint regions, more than the "
            f"{FALLBACK_MAX_JOINT:,} of the complete product search"
        )
    out_of_time = time.perf_counter() > deadline
    stop = (
        "within the time limit (planner.time_limit / --time-limit)"
        if out_of_time
        else f"after all {tried} rollouts it tries (2 × anytime.MAX_ROLLOUTS = {at.MAX_ROLLOUTS}: "
        "plain, then repairing crowded rounds)"
    )
    hint = (
        "Raise the time limit, or loosen the must-stay links"
        if out_of_time
        else "More time does not help; loosen the must-stay links or split the group"
    )
    raise PlanningError(
        f"no plan found for the group {', '.join(agents)} ({len(agents)} coupled agents) {stop}: "
        f"the anytime search is incomplete; its tasks are satisfiable alone{why}. {hint}",
        diagnosis={
            "kind": "search-limit",
            "agents": list(agents),
            "rollouts": tried,
            "out_of_time": out_of_time,
        },
    )


def formula_text(mission: Mission, agents: Sequence[str]) -> str:
    return " & ".join(f"({mission.agent(a).task}) for {a}" for a in agents if mission.agent(a).task)


class JointCost:
    def __init__(self, ts: TransitionSystem) -> None:
        self.names = {r: k for k, r in enumerate(ts.states)}
        self.C = ts.cost_matrix()

    def cost(self, pre: Sequence[Joint], cyc: Sequence[Joint], w: float) -> PlanCost:
        def step(x: Joint, y: Joint) -> float:
            return float(
                sum(self.C[self.names[u], self.names[v]] for u, v in zip(x, y, strict=True))
            )

        p = sum(step(x, y) for x, y in itertools.pairwise(pre))
        q = sum(step(x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
        return PlanCost(p, q, p + w * q, w)


def check_plan(
    mission: Mission,
    agents: tuple[str, ...],
    models: Sequence[AgentModel],
    alone: Mapping[str, tuple[Solved, Product]],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    pre: Sequence[Joint],
    cyc: Sequence[Joint],
    hist: History | None,
) -> None:
    """The anytime plan is valid: every agent's ω-word accepted by its automaton (Spot), every
    round feasible for every must-stay pair. A failure is a bug, not bad input."""
    mode = mission.planner.connectivity
    names = tss[agents[0]].states
    idx = {r: k for k, r in enumerate(names)}
    for i, j in group_pairs(mission, agents):
        mk = feasibility_matrix(mission, d_bars, i, j, mode)
        ia, ib = agents.index(i), agents.index(j)
        for row in [*pre[1:], *cyc]:
            if not mk[idx[row[ia]], idx[row[ib]]]:
                raise AssertionError(f"anytime plan: round ending in {row} infeasible for {i}–{j}")
    for n, a in enumerate(agents):
        if a not in alone:
            continue
        buchi = alone[a][1].buchi
        past = list(hist[a][:-1]) if hist else []
        word_pre = [mission.region(r).labels for r in [*past, *(row[n] for row in pre)]]
        word_cyc = [mission.region(row[n]).labels for row in cyc]
        if not buchi.accepts(word_pre, word_cyc, ignore_unknown=True):
            raise AssertionError(f"anytime plan: agent {a}'s word is not accepted by its task")


__all__ = [
    "FALLBACK_MAX_JOINT",
    "JointCost",
    "after_failed_rollouts",
    "anytime_group",
    "check_plan",
    "formula_text",
    "joint_count",
]
