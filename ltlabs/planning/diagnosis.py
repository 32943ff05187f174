"""Why a mission has no plan: the unsatisfiable task, the pair(s) and regions that block, or
the round that cannot be placed (the errors :func:`ltlabs.planning.plan_mission` raises)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NoReturn

from ltlabs.abstraction.feasibility import explain_pair, feasibility_matrix
from ltlabs.abstraction.placement import place_round
from ltlabs.abstraction.system import (
    TransitionSystem,
    must_stay_neighbours,
)
from ltlabs.errors import (
    InfeasibleError,
    PlacementError,
    UnsatisfiableError,
)
from ltlabs.logic.groups import group_product, must_stay_pairs, team_task_agents
from ltlabs.planning.alignment import plan_cost
from ltlabs.planning.results import AgentPlan, TeamPlan
from ltlabs.planning.solve import solve
from ltlabs.spec.model import Mission


def check_placeable(
    mission: Mission,
    plan: TeamPlan,
    d_bars: Mapping[str, float],
    agents: Sequence[str] | None = None,
) -> None:
    """Every round of the team plan (independent groups together; ``agents``: those of the plan,
    default all) can be placed; raise :class:`PlacementError` naming the first one that cannot."""
    seen: set[tuple[str, ...]] = set()
    rounds = plan.rounds()
    for n, rnd in enumerate(rounds):
        targets = {a: rnd[a][1] for a in agents or mission.agent_names}
        key = tuple(targets.values())
        if key in seen:
            continue
        seen.add(key)
        res = place_round(mission, d_bars, targets)
        if not res.ok:
            shown = ", ".join(f"{a} → {r}" for a, r in targets.items())
            raise PlacementError(
                f"round {n} of the plan (into row {n + 1} of its table: {shown}) cannot be placed: "
                f"{res.reason}. The regions "
                "are too small for the agents sent there together: enlarge them, lower "
                "controller.goal_clearance / planner.connectivity_margin, or give the agents "
                "tasks that do not crowd one region",
                diagnosis={
                    "kind": "placement",
                    "round": n,
                    "targets": targets,
                    "agent": res.agent,
                    "region": res.region,
                    "reason": res.reason,
                },
            )


def unsat_agent(
    mission: Mission, a: str, ts: TransitionSystem, *, replanning: bool = False
) -> NoReturn:
    task = mission.agent(a).task
    after = " after the executed word" if replanning else ""
    raise UnsatisfiableError(
        f"agent {a}'s task is unsatisfiable on its own{after}: no run of T_{a} (regions "
        f"{', '.join(ts.states)}) satisfies {task!r}",
        diagnosis={"kind": "agent-task", "agent": a, "task": task},
    )


def diagnose_group(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
) -> NoReturn:
    """Raise the error that says why the group has no plan (called when it has none)."""
    w = mission.planner.suffix_weight
    mode = mission.planner.connectivity
    tt = mission.team_task if set(team_task_agents(mission)) <= set(agents) else None
    free = None
    if tt:
        if solve(group_product(mission, agents, tss, d_bars, pairs=(), tasks=False), w) is None:
            raise UnsatisfiableError(
                f"the team task is unsatisfiable on its own: no synchronous run of "
                f"{', '.join(agents)} satisfies {tt!r}",
                diagnosis={"kind": "team-task", "team_task": tt, "agents": list(agents)},
            )
        free = solve(group_product(mission, agents, tss, d_bars, pairs=()), w)
        if free is None:
            tasked = [a for a in agents if mission.agent(a).task]
            raise UnsatisfiableError(
                f"the team task {tt!r} conflicts with the tasks of {', '.join(tasked)}: each is "
                f"satisfiable alone, not together (even without connectivity constraints)",
                diagnosis={"kind": "team-conflict", "team_task": tt, "agents": tasked},
            )
    pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
    for i, j in pairs:
        sub = group_product(mission, (i, j), tss, d_bars, pairs=[(i, j)], team=False)
        if solve(sub, w) is not None:
            continue
        loose = solve(group_product(mission, (i, j), tss, d_bars, pairs=(), team=False), w)
        raise infeasible(mission, d_bars, [(i, j)], loose.plans if loose else {}, mode)
    if free is None:
        free = solve(group_product(mission, agents, tss, d_bars, pairs=()), w)
    unplaceable_group(mission, agents, tss, d_bars)  # pairwise feasible, but not placeable?
    raise infeasible(mission, d_bars, pairs, free.plans if free else {}, mode, joint=True)


def unplaceable_group(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
) -> None:
    """Raise PlacementError when the group has plans whose rounds pass the pairwise tests, but
    none whose rounds can all be placed (agents crowding a region, or a must-stay chain)."""
    w = mission.planner.suffix_weight
    res = solve(group_product(mission, agents, tss, d_bars, placement=False), w)
    if res is None:
        return
    aligned = {a: res.plans[a] for a in agents}
    plan = TeamPlan(aligned, plan_cost(mission, aligned), (), must_stay_neighbours(mission))
    try:
        check_placeable(mission, plan, d_bars, agents)
    except PlacementError as exc:
        raise PlacementError(
            f"the group {', '.join(agents)} has no plan whose rounds can all be placed; the "
            f"best plan of the pairwise tests fails: {exc}",
            diagnosis=exc.diagnosis,
        ) from None


def infeasible(
    mission: Mission,
    d_bars: Mapping[str, float],
    pairs: Sequence[tuple[str, str]],
    loose_plans: Mapping[str, AgentPlan],
    mode: str,
    *,
    joint: bool = False,
) -> InfeasibleError:
    """InfeasibleError naming the pair(s) and the region pairs that block, read off the plan the
    agents would follow without connectivity constraints."""
    blocks: list[list[str]] = []
    lines: list[str] = []
    feas = {p: feasibility_matrix(mission, d_bars, *p, mode) for p in pairs}
    names = mission.region_names
    for i, j in pairs:
        if i not in loose_plans or j not in loose_plans:
            continue
        a, b = loose_plans[i], loose_plans[j]
        seq_i, seq_j = list(a.prefix) + list(a.suffix), list(b.prefix) + list(b.suffix)
        for ri, rj in zip(seq_i[1:], seq_j[1:], strict=True):
            if not feas[(i, j)][names.index(ri), names.index(rj)] and [i, j, ri, rj] not in blocks:
                blocks.append([i, j, ri, rj])
                lines.append(explain_pair(mission, d_bars, i, j, ri, rj, mode))
    who = " and ".join(f"{i}–{j}" for i, j in pairs)
    head = f"the tasks are satisfiable alone but not under connectivity ({mode}): " + (
        f"jointly, pairs {who} cannot all stay connected" if joint else f"pair {who} blocks"
    )
    if lines:
        head += "; the unconstrained plan needs " + "; ".join(lines)
    return InfeasibleError(
        head,
        diagnosis={
            "kind": "connectivity",
            "mode": mode,
            "pairs": [list(p) for p in pairs],
            "blocking": [{"agents": [i, j], "regions": [ri, rj]} for i, j, ri, rj in blocks],
        },
    )


__all__ = [
    "check_placeable",
    "diagnose_group",
    "infeasible",
    "unplaceable_group",
    "unsat_agent",
]
