"""Optimal connectivity-feasible team lasso plans (issue 2 §4) and diagnosis when none exists.

Semantics. Synchronous rounds: in every round each agent makes one transition of its T_i (paper
eq. (TS)), possibly staying. A plan is a lasso prefix · suffix^ω with the same lengths for all
agents. The cost of a round is Σ_i ‖p_k'i − p_ki‖ (region centres), a stay costs ``stay_cost``;
the cost of a plan is prefix + ``suffix_weight`` · suffix (one cycle).

Decomposition. Agents are grouped by the connected components of the must-stay graph Ñ, merged
with the set of agents a ``team_task`` mentions. An uncoupled agent plans alone on T_i ⊗ B_i; a
coupled group plans on the synchronous product of its T_i restricted to rounds that are feasible
for every must-stay pair of the group (:mod:`ltlabs.abstraction.feasibility`), against one Büchi
automaton for the conjunction of its tasks (:mod:`ltlabs.logic.buchi`). The plan of each group is
an optimal lasso of its product (:mod:`ltlabs.planning.lasso`): optimal among the lassos whose
cycle closes in the product automaton, i.e. the suffix is a cycle of product states (the usual
prefix–suffix optimality). That lasso is then shortened to the cheapest lasso of the same
ω-word (:func:`shorten`): Spot's automata often need one lap of the cycle before the run settles
(``GF a & GF c`` from a: product optimum a c a (c a)^ω, reported as a (c a)^ω), and the
region lasso is what the cost of issue 2 §4 counts. A word whose run needs several laps of a
short region cycle to close may still have a cheaper region lasso than the one found, so each
group's plan is then certified or improved by an exact search over region lassos
(:mod:`ltlabs.planning.exact`, Dijkstra over lap relations) that runs under a budget and the
time limit: :attr:`GroupPlan.optimality` says ``"exact"`` when it finished, ``"bounded"`` when it
ran out and the fast plan was kept.

Large groups. A coupled group with too many feasible joint regions (:data:`EXACT_MAX_JOINT`) or
tasked agents (:data:`EXACT_MAX_TASKED`) is planned without its product, by the anytime search
of :mod:`ltlabs.planning.anytime` (a prioritised rollout, then best responses until the time
limit) on the agents' own products T_i ⊗ B_i; its plan is checked by Spot and the feasibility
test before it is returned.

Bounds. Every group reports an admissible ``lower_bound`` on its optimal cost and the relative
``gap``: Σ of its agents' own optima with connectivity relaxed; for anytime groups also each
agent bound by its neighbours' monotone tasks dilated along the must-stay graph
(:func:`ltlabs.planning.bounds.dilated_bounds`) and a matching of must-stay pairs planned alone
(:func:`ltlabs.planning.bounds.pair_bound`);
the exact pass's frontier when it stopped early. A plan whose cost meets its bound is
``"exact"``.

Replanning. ``plan_mission(mission, history=...)`` plans the rest of the tasks from the agents'
current regions, with every automaton started in the states reached by reading the executed
word (:meth:`ltlabs.logic.buchi.Buchi.states_after`).

Alignment (:mod:`ltlabs.planning.alignment`). Groups are independent, but a team plan has one
prefix and one suffix length: the team prefix has the length of the longest group prefix, and
the team suffix is a common length L of the group cycles. A group whose tasks are stutter
invariant (Spot) is padded with idle rounds (every agent's ω-word changes only by stuttering);
the others repeat their cycle, so L is a multiple of their lengths; L is the length of least
cost. The team's cost is that of the aligned plan; when alignment costs more than the groups'
own plans (:attr:`TeamPlan.alignment_cost`), the team plan is ``"bounded"`` with the groups'
bounds summed as its lower bound, so its label, bound and gap describe the printed plan.

Modules: :mod:`ltlabs.planning.results` (result types), :mod:`ltlabs.logic.groups`
(decomposition and group products), :mod:`ltlabs.planning.solve` (a group on its product),
:mod:`ltlabs.planning.large` (large groups, anytime), :mod:`ltlabs.planning.bounds`,
:mod:`ltlabs.planning.alignment`, :mod:`ltlabs.planning.diagnosis`, :mod:`ltlabs.planning.replan`,
:mod:`ltlabs.planning.milp` (time-expanded programmes of the anytime search),
:mod:`ltlabs.planning.problem` (the group to plan, built once, read by all of them);
:mod:`ltlabs.planning.algorithms` holds the registered group algorithms; this module dispatches.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

from ltlabs.abstraction.actions import planning_mission
from ltlabs.abstraction.system import TransitionSystem, d_bars_of, transition_system
from ltlabs.errors import PlacementError
from ltlabs.logic import groups as _groups
from ltlabs.logic.groups import (
    group_formula,
    group_product,
    groups_of,
    has_team_task,
    must_stay_pairs,
    team_task_agents,
)
from ltlabs.logic.product import Product
from ltlabs.planning.algorithms import plan_group
from ltlabs.planning.alignment import align, plan_cost, stutter_invariant, team_plan
from ltlabs.planning.diagnosis import check_placeable, unsat_agent
from ltlabs.planning.large import joint_count
from ltlabs.planning.problem import GroupProblem
from ltlabs.planning.replan import History, reached_states, sub_history, validated_history
from ltlabs.planning.results import EXACT_OVER, AgentPlan, GroupPlan, PlanCost, TeamPlan
from ltlabs.planning.solve import Solved, group_plan, solve
from ltlabs.spec.model import Mission


def mission_products(
    mission: Mission,
    *,
    agent: str | None = None,
    d_bars: Mapping[str, float] | None = None,
) -> list[Product]:
    """The product automata the planner searches, one per group (with ``agent``: that agent's
    T_i ⊗ B_i): :func:`ltlabs.logic.groups.mission_products`, with d̄_B from the robot models
    (:func:`d_bars_of`) unless ``d_bars`` is given."""
    return _groups.mission_products(
        mission, d_bars_of(mission) if d_bars is None else d_bars, agent=agent
    )


#: A coupled group is planned on its product automaton when it has at most this many feasible
#: joint regions (the product has ≥ that number squared edges per Büchi state) and at most
#: :data:`EXACT_MAX_TASKED` agents with tasks (the conjunction's automaton can be exponential in
#: their number); otherwise by the anytime search (:mod:`ltlabs.planning.anytime`).
EXACT_MAX_JOINT = 2_000
EXACT_MAX_TASKED = 6


def plan_mission(
    mission: Mission,
    *,
    d_bars: Mapping[str, float] | None = None,
    start_regions: Mapping[str, str] | None = None,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
    algorithm: str | None = None,
) -> TeamPlan:
    """A connectivity-feasible team lasso plan, optimal or with a stated bound (module docstring).

    Parameters
    ----------
    mission : Mission
    d_bars : mapping agent → d̄_B_i, optional
        Computed from the robot models when omitted.
    start_regions : mapping agent → region, optional
        Plan from these regions instead of the spec's start (Π_i0); the tasks start afresh.
    history : mapping agent → sequence of regions, optional
        Replanning: the executed word of every agent (its region at the start and after every
        executed round, the current region last; all words one length). The plan starts in the
        last regions and each automaton in the states reached by reading the word, so the rest
        of the tasks is planned under the same connectivity rules. ``prefix[0]`` of the new plan
        is the current region; its cost counts the rounds still to go.
    time_limit : float, optional
        Seconds (default ``mission.planner.time_limit``) after which the search stops improving
        and returns the best plan with its bound; Spot's translations share it.
    algorithm : str, optional
        Plan every coupled group with this registered algorithm
        (:mod:`ltlabs.planning.algorithms`: ``"product"``, ``"anytime"``, …) instead of the
        first that applies.

    Raises
    ------
    UnsatisfiableError
        An agent's task has no run on its own T_i, or the team task is unsatisfiable or
        conflicts with the agents' tasks.
    InfeasibleError
        The tasks are satisfiable, but not under the connectivity constraints; the diagnosis
        names the pair(s) and the regions that block.
    PlanningError
        (kind ``search-limit``) the anytime search of a large group found no plan in time.
    """
    other = _other_planner(mission, d_bars, start_regions, history, time_limit)
    if other is not None:  # a reactive mission's strategy, or soft tasks
        return other
    t0 = time.perf_counter()
    deadline = t0 + float(mission.planner.time_limit if time_limit is None else time_limit)
    d_bars = dict(d_bars_of(mission) if d_bars is None else d_bars)
    mission = planning_mission(mission)  # actions: their sites as regions (abstraction.actions)
    tss, hist = _systems(mission, d_bars, start_regions, history)
    alone = _alone_plans(mission, tss, d_bars, hist, w := mission.planner.suffix_weight, deadline)

    def plan(agents: tuple[str, ...]) -> GroupPlan:
        return _plan_group(mission, agents, tss, d_bars, hist, alone, w, deadline, algorithm)

    return _placeable_team_plan(mission, plan, d_bars, t0)


def _placeable_team_plan(
    mission: Mission,
    plan_group: Callable[[tuple[str, ...]], GroupPlan],
    d_bars: Mapping[str, float],
    t0: float,
) -> TeamPlan:
    """Every group planned once, and groups planned apart that crowd one region merged and
    planned anew (:func:`_placeable_team`), until the aligned team plan places."""
    done: dict[tuple[str, ...], GroupPlan] = {}
    parts = groups_of(mission)
    while True:
        for agents in parts:
            if agents not in done:
                done[agents] = plan_group(agents)
        merged = _placeable_team(mission, [done[g] for g in parts], parts, d_bars, t0)
        if isinstance(merged, TeamPlan):
            return merged
        parts = merged


def _other_planner(
    mission: Mission,
    d_bars: Mapping[str, float] | None,
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
    time_limit: float | None,
) -> TeamPlan | None:
    """The plan of a mission the lasso planner below does not plan itself: a reactive mission's
    strategy play (:mod:`ltlabs.planning.strategy`), soft tasks or ``on_infeasible:
    min-violation`` (:mod:`ltlabs.planning.soft`); None for every other mission."""
    if getattr(mission, "environment", None) is not None:  # reactive (issue 18): a strategy
        from ltlabs.planning.strategy import reactive_plan

        replanning = bool(history or start_regions)
        return reactive_plan(mission, time_limit=time_limit, replanning=replanning)
    from ltlabs.planning import soft  # soft tasks, on_infeasible: min-violation

    if soft.takes_over(mission):
        return soft.plan_mission_soft(
            mission,
            hard=plan_mission,
            max_joint=EXACT_MAX_JOINT,
            d_bars=d_bars,
            start_regions=start_regions,
            history=history,
            time_limit=time_limit,
        )
    return None


def _systems(
    mission: Mission,
    d_bars: Mapping[str, float],
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
) -> tuple[dict[str, TransitionSystem], History | None]:
    """Every agent's T_i, started where the history (or ``start_regions``) leaves it, and the
    validated history (agents it omits stay at their start, with a word of the same length)."""
    hist = validated_history(mission, start_regions, history)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if hist:
        tss = {a: (ts.starting_in(hist[a][-1]) if a in hist else ts) for a, ts in tss.items()}
        missing = [a for a in mission.agent_names if a not in hist]
        if missing:
            n = len(next(iter(hist.values())))
            for a in missing:
                hist[a] = (sorted(tss[a].initial)[0],) * n
    return tss, hist


def _alone_plans(
    mission: Mission,
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: History | None,
    w: float,
    deadline: float,
) -> dict[str, tuple[Solved, Product]]:
    """Each tasked agent's own optimum on T_i ⊗ B_i (pruned product), connectivity relaxed:
    an uncoupled agent's plan and every group's relaxed bound."""
    alone: dict[str, tuple[Solved, Product]] = {}
    for a in mission.agent_names:
        if mission.agent(a).task:
            prod = group_product(
                mission,
                (a,),
                tss,
                d_bars,
                team=False,
                history=sub_history(hist, (a,)),
                time_limit=max(1.0, deadline - time.perf_counter()),
                prune=True,
            )
            res = solve(prod, w, exact=True, deadline=deadline)
            if res is None:
                unsat_agent(mission, a, tss[a], replanning=hist is not None)
            alone[a] = (res, prod)
    return alone


def _placeable_team(
    mission: Mission,
    groups: list[GroupPlan],
    parts: list[tuple[str, ...]],
    d_bars: Mapping[str, float],
    t0: float,
) -> TeamPlan | list[tuple[str, ...]]:
    """The aligned team plan when every round places; else the groups planned apart that
    crowd one region in the same round merged into one (its product keeps only placeable
    rounds): the new list of groups to plan."""
    pad = [stutter_invariant(mission, g.agents) for g in groups]
    plan = team_plan(mission, groups, pad, t0)
    try:
        try:
            check_placeable(mission, plan, d_bars)
        except PlacementError:
            if not any(pad):
                raise
            plan = team_plan(mission, groups, [False] * len(groups), t0)  # no idle rounds
            check_placeable(mission, plan, d_bars)
    except PlacementError as exc:
        diag = exc.diagnosis
        crowd = {a for a, r in diag["targets"].items() if r == diag["region"]}
        meet = [g for g in parts if crowd & set(g)]
        if len(meet) < 2:
            raise
        merged = tuple(a for a in mission.agent_names if any(a in g for g in meet))
        parts = [g for g in parts if g not in meet] + [merged]
        return sorted(parts, key=lambda g: mission.agent_names.index(g[0]))
    return plan


def _plan_group(
    mission: Mission,
    agents: tuple[str, ...],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    hist: History | None,
    alone: Mapping[str, tuple[Solved, Product]],
    w: float,
    deadline: float,
    algorithm: str | None = None,
) -> GroupPlan:
    """One group: an uncoupled agent's own plan, else the registered algorithms
    (:mod:`ltlabs.planning.algorithms`)."""
    team = has_team_task(mission, agents)
    # a team task over no agent ("false") concerns every group, so no shortcut then
    if len(agents) == 1 and agents[0] in alone and not team:
        res, prod = alone[agents[0]]
        return group_plan(agents, prod, res, "product")
    relaxed = float(sum(alone[a][0].lower_bound for a in agents if a in alone))
    problem = GroupProblem(
        mission,
        agents,
        tss,
        d_bars,
        hist,
        alone,
        relaxed,
        w,
        deadline,
        joint_count(mission, agents, d_bars),
        team,
    )
    return plan_group(problem, algorithm)


__all__ = [
    "EXACT_MAX_JOINT",
    "EXACT_MAX_TASKED",
    "EXACT_OVER",
    "AgentPlan",
    "GroupPlan",
    "PlanCost",
    "TeamPlan",
    "align",
    "check_placeable",
    "d_bars_of",
    "group_formula",
    "group_product",
    "groups_of",
    "mission_products",
    "must_stay_pairs",
    "plan_cost",
    "plan_mission",
    "reached_states",
    "team_task_agents",
]
