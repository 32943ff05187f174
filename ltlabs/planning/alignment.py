"""One team plan from the groups' plans: one prefix length and one suffix length
(:func:`align`), and the cost of the aligned plan (:func:`plan_cost`)."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import spot

from ltlabs.abstraction.actions import plan_step
from ltlabs.abstraction.system import (
    must_stay_neighbours,
)
from ltlabs.logic.buchi import parse_formula
from ltlabs.logic.groups import has_team_task
from ltlabs.planning.results import AgentPlan, GroupPlan, PlanCost, TeamPlan
from ltlabs.spec.model import Mission


def align(
    plans: Sequence[Mapping[str, AgentPlan]],
    *,
    paddable: Sequence[bool] | None = None,
    lap_costs: Sequence[float] | None = None,
    stay_cost: float = 0.0,
    cost_of: Callable[[Mapping[str, AgentPlan]], float] | None = None,
) -> dict[str, AgentPlan]:
    """One prefix length (the longest) and one suffix length L for all groups (module
    docstring, "Alignment"), without changing any agent's ω-word up to stuttering.

    A group whose ``paddable`` flag is set (its tasks are stutter invariant) may have its cycle
    padded with idle rounds (all its agents stay; ``stay_cost`` each, against ``lap_costs``, the
    cost of one lap of each group's cycle) and its prefix lengthened by idling at a round end;
    the others repeat their cycle (L a multiple of its length) and continue around it in the
    prefix. L is the length of least total suffix cost (one group's cycle of 2 rounds and
    another's of 3 give L = 3 with one idle round at stay cost 0, not lcm = 6). ``cost_of``
    (aligned plans of one group → its cost) chooses the cheapest prefix extension; without it
    the groups continue around their cycles.

    >>> g1 = {"x": AgentPlan(("a",), ("b", "a"))}
    >>> g2 = {"y": AgentPlan(("a",), ("b", "c", "a"))}
    >>> align([g1, g2])["x"].suffix            # lcm: the 2-round cycle three times
    ('b', 'a', 'b', 'a', 'b', 'a')
    >>> align([g1, g2], paddable=[True, True])["x"].suffix   # one idle round instead
    ('b', 'a', 'a')
    """
    if paddable is None:
        paddable = [False] * len(plans)
    if lap_costs is None:
        lap_costs = [0.0] * len(plans)
    firsts = [next(iter(p.values())) for p in plans]
    n_p = max(len(f.prefix) for f in firsts)
    lens = [len(f.suffix) for f in firsts]
    sizes = [len(p) for p in plans]
    n_s = cycle_length(sizes, lens, paddable, lap_costs, stay_cost)
    out: dict[str, AgentPlan] = {}
    for p, n_c, pad, lap in zip(plans, lens, paddable, lap_costs, strict=True):
        cyc = _group_cycle(p, n_c, n_s, pad, lap, stay_cost)
        out.update(_longer_prefix(p, cyc, n_p, pad, cost_of))
    return out


def _group_cycle(
    p: Mapping[str, AgentPlan], n_c: int, n_s: int, pad: bool, lap: float, stay_cost: float
) -> dict[str, list[str]]:
    """Each agent's cycle of the group stretched from ``n_c`` to ``n_s`` rounds: laps of it,
    and idle rounds at its end when the group may be padded."""
    laps, idle = n_s // n_c, n_s % n_c
    if pad and idle == 0 and laps > 1:
        laps, idle = laps_or_idle(len(p), n_c, laps, lap, stay_cost)
    elif pad:
        laps, idle = 1, n_s - n_c
    return {a: list(ap.suffix) * laps + [ap.suffix[-1]] * idle for a, ap in p.items()}


def _longer_prefix(
    p: Mapping[str, AgentPlan],
    cyc: Mapping[str, list[str]],
    n_p: int,
    pad: bool,
    cost_of: Callable[[Mapping[str, AgentPlan]], float] | None,
) -> dict[str, AgentPlan]:
    """The group's prefix lengthened to ``n_p`` rounds: j rounds along the cycle, then the
    rest idle in a round end; the cheapest j by ``cost_of`` when the group may be padded, else
    all along the cycle."""
    pre = {a: list(ap.prefix) for a, ap in p.items()}
    extra = n_p - len(next(iter(pre.values())))
    # j ≥ 1 when the prefix is the start alone, which need not be feasible for the group's
    # pairs (one agent has no pair: it may idle at its start)
    lo = 0 if len(next(iter(pre.values()))) > 1 or len(p) == 1 else min(1, extra)
    choices = range(lo, extra + 1) if pad and cost_of is not None else [extra]
    best: tuple[float, dict[str, AgentPlan]] | None = None
    for j in choices:
        cand: dict[str, AgentPlan] = {}
        for a in p:
            c = cyc[a]
            along = [c[k % len(c)] for k in range(j)]  # around the cycle, laps if need be
            hold = along[-1] if j > 0 else pre[a][-1]
            r = j % len(c)
            new_pre = pre[a] + along + [hold] * (extra - j)
            cand[a] = AgentPlan(tuple(new_pre), tuple(c[r:] + c[:r]))
        cost = cost_of(cand) if cost_of is not None and len(choices) > 1 else 0.0
        if best is None or cost < best[0] - 1e-12:
            best = (cost, cand)
    assert best is not None
    return best[1]


def laps_or_idle(
    n_agents: int, n_c: int, laps: int, lap: float, stay_cost: float
) -> tuple[int, int]:
    """(laps, idle rounds) filling laps · n_c rounds: the laps, or one lap and idle rounds when
    that is cheaper (a positive stay cost may make repeating the cycle the cheaper)."""
    idle = stay_cost * n_agents * (laps - 1) * n_c
    return (1, (laps - 1) * n_c) if idle < (laps - 1) * lap else (laps, 0)


def cycle_length(
    sizes: Sequence[int],
    lens: Sequence[int],
    paddable: Sequence[bool],
    laps: Sequence[float],
    stay_cost: float,
) -> int:
    """The team's cycle length: lcm of the cycles that cannot be padded, then the length of
    least Σ suffix cost up to lcm of all (padded groups pay ``stay_cost`` per agent per idle
    round, the others repeat their cycle)."""
    full = math.lcm(*lens)
    if not any(paddable):
        return full
    fixed = math.lcm(*[n for n, pad in zip(lens, paddable, strict=True) if not pad] or [1])
    longest = max(lens)
    best = (math.inf, full)
    n = fixed * max(1, -(-longest // fixed))  # the least multiple of fixed ≥ longest
    for _ in range(10_000):
        if n > full:
            break
        total = 0.0
        for size, n_c, pad, lap in zip(sizes, lens, paddable, laps, strict=True):
            if n % n_c == 0:
                rep = (n // n_c) * lap
                total += min(rep, lap + stay_cost * size * (n - n_c)) if pad else rep
            else:  # only padded groups get here (fixed divides n)
                total += lap + stay_cost * size * (n - n_c)
        if total < best[0] - 1e-12:
            best = (total, n)
        n += fixed
    return best[1]


def plan_cost(mission: Mission, plans: Mapping[str, AgentPlan]) -> PlanCost:
    """Cost of aligned plans: rounds inside the prefix, and one cycle
    ``prefix[-1] → suffix[0] → … → suffix[-1]``."""
    idx = {r: k for k, r in enumerate(mission.region_names)}
    p = np.array([r.center for r in mission.regions], dtype=float)
    stay = mission.planner.stay_cost

    def region_step(u: str, v: str) -> float:
        return stay if u == v else float(np.linalg.norm(p[idx[u]] - p[idx[v]]))

    step = plan_step(mission, region_step)  # action rounds cost their action (actions)
    pre = suf = 0.0
    for ap in plans.values():
        pre += sum(step(u, v) for u, v in itertools.pairwise(ap.prefix))
        cyc = [ap.prefix[-1], *ap.suffix]
        suf += sum(step(u, v) for u, v in itertools.pairwise(cyc))
    w = mission.planner.suffix_weight
    return PlanCost(pre, suf, pre + w * suf, w)


def team_plan(
    mission: Mission, groups: Sequence[GroupPlan], pad: Sequence[bool], t0: float
) -> TeamPlan:
    """The groups' plans aligned (:func:`align`, idle rounds where ``pad`` allows) as one."""

    def cost_of(plans: Mapping[str, AgentPlan]) -> float:
        return plan_cost(mission, plans).total

    aligned = align(
        [g.plans for g in groups],
        paddable=pad,
        lap_costs=[g.cost.suffix for g in groups],
        stay_cost=mission.planner.stay_cost,
        cost_of=cost_of,
    )
    aligned = {a: aligned[a] for a in mission.agent_names}
    return TeamPlan(
        agents=aligned,
        cost=plan_cost(mission, aligned),
        groups=tuple(groups),
        neighbours=must_stay_neighbours(mission),
        seconds=time.perf_counter() - t0,
        connectivity=mission.planner.connectivity,
    )


def stutter_invariant(mission: Mission, agents: Sequence[str]) -> bool:
    """Whether the group's formula is stutter invariant (Spot), so that idle rounds of the whole
    group keep every agent's word accepted: each task (and the team task, if it concerns the
    group) is; a conjunction of stutter-invariant formulas is."""
    texts = [mission.agent(a).task for a in agents]
    if has_team_task(mission, agents):
        texts.append(mission.team_task)
    return all(stutter_invariant_text(t) for t in texts if t)


_STUTTER: dict[str, bool] = {}


def stutter_invariant_text(text: str) -> bool:
    if text not in _STUTTER:
        f = parse_formula(text)
        # X-free formulas are stutter invariant (syntactic, instant); others are decided by
        # Spot only when small, else not padded
        _STUTTER[text] = bool(
            f.is_syntactic_stutter_invariant()
            or (spot.length(f) <= 40 and spot.is_stutter_invariant(f))
        )
    return _STUTTER[text]


__all__ = [
    "align",
    "cycle_length",
    "laps_or_idle",
    "plan_cost",
    "stutter_invariant",
    "stutter_invariant_text",
    "team_plan",
]
