"""Soft tasks: plans that satisfy every hard task and violate the soft ones as little as possible.

**Violation** (the relaxed product of Guo & Dimarogonas, "Multi-agent plan reconfiguration under
local LTL specifications", IJRR 34(2), 2015, whose P_MAS_TG implements it: a Büchi edge with
guard g may be taken on a letter l at the cost of the Hamming distance from l to the nearest
valuation satisfying g). Here it is measured on the plan's lasso. A plan prefix · suffix^ω has
the word u · v^ω, u the letters of ``prefix[0 … n−2]`` and v those of
``suffix[−1], suffix[0 … m−2]`` (one per round: the region a round leaves). Over the soft task's
propositions AP,

    violation(u, v) = min { H(u, u') + w · H(v, v') : u' · v'^ω ⊨ φ_soft, |u'| = |u|, |v'| = |v| },

H the number of (round, proposition) pairs whose truth value differs, w = ``suffix_weight``:
the fewest proposition flips, the prefix's counted once and the cycle's once per lap weighted as
the cycle's cost is, that turn the plan's word into one satisfying the soft task. It is 0 iff the
plan satisfies the soft task (w > 0: a soft task with ``suffix_weight`` 0 is refused, the cycle's
flips would be free), defined for every lasso, and finite for every satisfiable soft task
(a soft task no word satisfies is refused by the loader). :func:`lasso_violation` computes it
with a lap-relation DP independent of the search; the tests check it against the enumeration of
every edited word, decided by Spot.

**Objective** (additive, as P_MAS_TG's relaxed product): cost + ``planner.soft_weight`` ·
Σ violation, one scalar, so the planner's searches (product lasso, re-prefix, the exact pass over
region lassos of :mod:`ltlabs.planning.exact`) and its labels ``exact`` / ``bounded`` with a
lower bound and gap apply to it unchanged. A lexicographic order (violation first) is the limit
of a large weight: a violated plan costs at least C_h + soft_weight · δ (C_h the cheapest hard
plan, δ = min(1, w) the least positive violation), so when soft_weight · δ > C_s − C_h (C_s the
cheapest plan satisfying hard and soft) the soft tasks are satisfied whenever such a plan exists
(default weight 1000).

**Search.** Each soft task j gets a *flip column* in the system: a system state is (joint region,
f_1, …, f_S), f_j ⊆ AP_j the propositions of task j flipped in that state, and the automaton is
the one of (hard tasks) ∧ ⋀_j φ_j with AP_j renamed to its flipped copy (``softj.agent.label``
holds iff ``agent.label`` XOR it is flipped). A round leaving a state costs soft_weight · Σ_j
|f_j| more, so the lasso cost on this system is the objective above, and a cycle repeats its
flips every lap, which is the definition's v'^ω. The states multiply by Π_j 2^|AP_j|, at most
:data:`~ltlabs.planning.soft_product.MAX_EDIT_COMBINATIONS`.

``planner.on_infeasible: min-violation``: when no plan satisfies the hard tasks (unsatisfiable or
infeasible), every hard task (and the team task) is planned as a soft task instead, the plan says
so (:attr:`SoftResult.relaxed`), ``ltlabs plan`` warns on stderr and exits 4.

Modules: :mod:`ltlabs.planning.soft_tasks` (the tasks, verdicts and result),
:mod:`ltlabs.planning.violation` (the measure), :mod:`ltlabs.planning.soft_product` (the flip
columns and the group's product), :mod:`ltlabs.planning.soft_output` (the printed lines and exit
code); this module plans. The hard-task planner is handed in by
:func:`ltlabs.planning.plan_mission`'s hook (``hard=``), so this module does not import it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ltlabs.abstraction.system import TransitionSystem, d_bars_of, transition_system
from ltlabs.errors import (
    InfeasibleError,
    LtlabsError,
    PlacementError,
    PlanningError,
    UnsatisfiableError,
)
from ltlabs.logic.buchi import translate
from ltlabs.logic.groups import groups_of, has_team_task
from ltlabs.planning.alignment import stutter_invariant_text, team_plan
from ltlabs.planning.diagnosis import check_placeable
from ltlabs.planning.large import joint_count
from ltlabs.planning.replan import validated_history
from ltlabs.planning.results import GroupPlan, PlanCost, TeamPlan
from ltlabs.planning.soft_output import RELAXED_EXIT, relaxed_exit, soft_lines
from ltlabs.planning.soft_product import MAX_EDIT_COMBINATIONS, soft_group_product, soft_system
from ltlabs.planning.soft_tasks import (
    SoftResult,
    SoftTask,
    SoftVerdict,
    hard_only,
    has_soft,
    relaxed_mission,
    soft_tasks,
    takes_over,
)
from ltlabs.planning.solve import group_plan, solve
from ltlabs.planning.violation import lasso_violation, measure, plan_letters, start_mask
from ltlabs.spec.model import Mission

#: The hard-task planner (:func:`ltlabs.planning.planner.plan_mission`), handed over by its hook
#: so that this module does not import it back.
HardPlanner = Callable[..., TeamPlan]


def _groups(mission: Mission, tasks: Sequence[SoftTask]) -> list[tuple[str, ...]]:
    """:func:`ltlabs.logic.groups.groups_of`, with the agents of each soft task merged too."""
    parts = [list(g) for g in groups_of(mission)]
    for t in tasks:
        who = set(t.agents(mission))
        if len(who) < 2:
            continue
        meet = [g for g in parts if who & set(g)]
        merged = [a for a in mission.agent_names if any(a in g for g in meet)]
        parts = [g for g in parts if g not in meet] + [merged]
    parts.sort(key=lambda g: mission.agent_names.index(g[0]))
    return [tuple(g) for g in parts]


def _plan_soft(
    mission: Mission,
    tasks: Sequence[SoftTask],
    d_bars: Mapping[str, float],
    tss: Mapping[str, TransitionSystem],
    hist: Mapping[str, Sequence[str]] | None,
    deadline: float,
    t0: float,
    max_joint: int,
) -> TeamPlan | None:
    """The team plan of the objective, or None when the hard tasks allow none."""
    parts = _groups(mission, tasks)
    done: dict[tuple[str, ...], tuple[GroupPlan, list[SoftTask]]] = {}
    while True:
        for agents in parts:
            if agents in done:
                continue
            mine = [
                t
                for t in tasks
                if set(t.agents(mission)) <= set(agents)
                and (t.agents(mission) or agents == parts[0])
            ]
            group = _plan_soft_group(mission, agents, mine, d_bars, tss, hist, deadline, max_joint)
            if group is None:
                return None
            done[agents] = (group, mine)
        groups = [done[g][0] for g in parts]
        pad = [_pads(mission, part, done[part][1]) for part in parts]
        plan = team_plan(mission, groups, pad, t0)
        try:
            try:
                check_placeable(mission, plan, d_bars)
            except PlacementError:
                if not any(pad):
                    raise
                plan = team_plan(mission, groups, [False] * len(groups), t0)
                check_placeable(mission, plan, d_bars)
        except PlacementError as exc:
            parts = _merge_crowded(mission, parts, exc)
            continue
        return plan


def _plan_soft_group(
    mission: Mission,
    agents: tuple[str, ...],
    mine: Sequence[SoftTask],
    d_bars: Mapping[str, float],
    tss: Mapping[str, TransitionSystem],
    hist: Mapping[str, Sequence[str]] | None,
    deadline: float,
    max_joint: int,
) -> GroupPlan | None:
    """One group's plan on its soft product (``mine``: its soft tasks), or None."""
    if len(agents) > 1:
        n = joint_count(mission, agents, d_bars)
        if n > max_joint:
            raise LtlabsError(
                f"soft tasks are planned on the group's product; the group "
                f"{', '.join(agents)} has {n:,} feasible joint regions, more than "
                f"{max_joint:,} (EXACT_MAX_JOINT): split the group or drop its "
                f"soft tasks"
            )
    prod = soft_group_product(
        mission,
        agents,
        tss,
        d_bars,
        mine,
        history=None if hist is None else {a: hist[a] for a in agents},
        time_limit=max(1.0, deadline - time.perf_counter()),
    )
    res = solve(prod, mission.planner.suffix_weight, exact=True, deadline=deadline)
    if res is None:
        return None
    res = dataclasses.replace(res, plans={a: res.plans[a] for a in agents})
    return group_plan(agents, prod, res, "product")


def _pads(mission: Mission, part: tuple[str, ...], mine: Sequence[SoftTask]) -> bool:
    """Whether the group may be padded with idle rounds: all its tasks stutter invariant."""
    texts = [mission.agent(a).task for a in part]
    if has_team_task(mission, part):
        texts.append(mission.team_task)
    texts += [t.text for t in mine]
    return all(stutter_invariant_text(x) for x in texts if x)


def _merge_crowded(
    mission: Mission, parts: list[tuple[str, ...]], exc: PlacementError
) -> list[tuple[str, ...]]:
    """The groups with those that crowd the region of ``exc`` merged into one (re-raises when
    a single group crowds it)."""
    diag = exc.diagnosis
    crowd = {a for a, r in diag["targets"].items() if r == diag["region"]}
    meet = [g for g in parts if crowd & set(g)]
    if len(meet) < 2:
        raise exc
    merged = tuple(a for a in mission.agent_names if any(a in g for g in meet))
    parts = [g for g in parts if g not in meet] + [merged]
    parts.sort(key=lambda g: mission.agent_names.index(g[0]))
    return parts


def _with_soft(
    mission: Mission,
    plan: TeamPlan,
    tasks: Sequence[SoftTask],
    hist: Mapping[str, Sequence[str]] | None,
    **extra: Any,
) -> TeamPlan:
    """``plan`` with its objective as ``cost`` and its :class:`SoftResult`."""
    sw = mission.planner.soft_weight
    verdicts = []
    for t in tasks:
        start = None
        if hist is not None:
            b = translate(t.formula, location=t.location)
            who = t.agents(mission) or mission.agent_names[:1]
            start = start_mask(b, mission, who, {a: hist[a] for a in who}, list(b.aps))
            start = start if start.any() else None
        verdicts.append(measure(mission, plan.agents, t, start=start))
    c = plan.cost
    vp = float(sum(v.prefix for v in verdicts))
    vc = float(sum(v.cycle for v in verdicts))
    cost = PlanCost(c.prefix + sw * vp, c.suffix + sw * vc, 0.0, c.suffix_weight)
    cost = dataclasses.replace(cost, total=cost.prefix + c.suffix_weight * cost.suffix)
    soft = SoftResult(sw, c, tuple(verdicts), **extra)
    return dataclasses.replace(plan, cost=cost, soft=soft)


def _systems(
    mission: Mission,
    d_bars: Mapping[str, float],
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
) -> tuple[dict[str, TransitionSystem], dict[str, tuple[str, ...]] | None]:
    """Every agent's T_i, started in its current region, and the executed words (None without
    ``history``: with ``start_regions`` alone the tasks start afresh, the start letter counts)."""
    hist = validated_history(mission, start_regions, history)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if not hist:
        return tss, None
    tss = {a: (ts.starting_in(hist[a][-1]) if a in hist else ts) for a, ts in tss.items()}
    if history is None:
        return tss, None
    n = len(next(iter(hist.values())))
    return tss, {a: hist.get(a, (sorted(tss[a].initial)[0],) * n) for a in mission.agent_names}


def plan_mission_soft(
    mission: Mission,
    *,
    hard: HardPlanner,
    max_joint: int,
    d_bars: Mapping[str, float] | None = None,
    start_regions: Mapping[str, str] | None = None,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
) -> TeamPlan:
    """:func:`ltlabs.planning.plan_mission` for a mission with soft tasks or
    ``on_infeasible: min-violation`` (module docstring); raises as it does otherwise.
    ``hard``: the hard-task planner, which plans the mission without its soft tasks (and says
    why the hard tasks allow no plan); ``max_joint``: the most feasible joint regions of a group
    with soft tasks (:data:`ltlabs.planning.planner.EXACT_MAX_JOINT`)."""
    t0 = time.perf_counter()
    limit = mission.planner.time_limit if time_limit is None else float(time_limit)
    deadline = t0 + limit
    if d_bars is None:
        d_bars = d_bars_of(mission)
    kw: dict[str, Any] = {
        "d_bars": d_bars,
        "start_regions": start_regions,
        "history": history,
        "time_limit": limit,
    }
    try:
        if not has_soft(mission):
            return hard(hard_only(mission), **kw)
        tss, hist = _systems(mission, d_bars, start_regions, history)
        tasks = soft_tasks(mission)
        plan = _plan_soft(mission, tasks, d_bars, tss, hist, deadline, t0, max_joint)
        if plan is None:  # no plan satisfies the hard tasks: today's planner says why
            hard(hard_only(mission), **kw)
            raise PlanningError(
                "no plan satisfies the hard tasks together with the soft tasks' groups"
            )
        return _with_soft(mission, plan, tasks, hist)
    except (UnsatisfiableError, InfeasibleError) as exc:
        if mission.planner.on_infeasible != "min-violation":
            raise
        relaxed = relaxed_mission(mission)
        tasks = soft_tasks(mission, relax_hard=True)
        tss, hist = _systems(mission, d_bars, start_regions, history)
        plan = _plan_soft(relaxed, tasks, d_bars, tss, hist, deadline, t0, max_joint)
        if plan is None:
            raise
        return _with_soft(
            relaxed, plan, tasks, hist, relaxed=True, reason=str(exc), status=exc.status
        )


__all__ = [
    "MAX_EDIT_COMBINATIONS",
    "RELAXED_EXIT",
    "HardPlanner",
    "SoftResult",
    "SoftTask",
    "SoftVerdict",
    "has_soft",
    "lasso_violation",
    "measure",
    "plan_letters",
    "plan_mission_soft",
    "relaxed_exit",
    "soft_lines",
    "soft_system",
    "soft_tasks",
    "takes_over",
]
