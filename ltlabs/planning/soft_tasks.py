"""Soft tasks as the planner sees them: the tasks of a mission (:class:`SoftTask`), the verdict of
a plan on each (:class:`SoftVerdict`) and what a plan with soft tasks adds to its
:class:`~ltlabs.planning.results.TeamPlan` (:class:`SoftResult`); the definitions are in
:mod:`ltlabs.planning.soft`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import spot

from ltlabs.logic.buchi import parse_formula, rename_aps
from ltlabs.planning.results import PlanCost
from ltlabs.spec.model import Mission


@dataclass(frozen=True)
class SoftTask:
    """One soft task: ``subject`` an agent or ``"team"``; ``formula`` over ``agent.label``
    propositions; ``text`` as the spec wrote it; ``kind`` ``"soft"``, or ``"hard"`` for a hard
    task relaxed by ``on_infeasible: min-violation``; ``location`` its key in the spec."""

    subject: str
    text: str
    formula: str
    kind: str
    location: str

    def agents(self, mission: Mission) -> tuple[str, ...]:
        names = {p.ap_name().partition(".")[0] for p in spot.atomic_prop_collect(self.spot())}
        return tuple(a for a in mission.agent_names if a in names)

    def spot(self) -> spot.formula:
        return spot.formula(self.formula)


@dataclass(frozen=True)
class SoftVerdict:
    """The plan's verdict on one soft task: ``violation`` (definition in the module docstring),
    split into its ``prefix`` flips and its ``cycle`` flips per lap."""

    task: SoftTask
    violation: float
    prefix: float
    cycle: float

    @property
    def satisfied(self) -> bool:
        return self.violation == 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "subject": self.task.subject,
            "task": self.task.text,
            "kind": self.task.kind,
            "verdict": "satisfied" if self.satisfied else "violated",
            "violation": round(self.violation, 9),
            "prefix_flips": round(self.prefix, 9),
            "cycle_flips": round(self.cycle, 9),
        }


@dataclass(frozen=True)
class SoftResult:
    """What a plan with soft tasks adds to :class:`~ltlabs.planning.results.TeamPlan`:
    ``plan_cost`` the movement cost (``TeamPlan.cost`` is the objective cost + soft_weight ·
    violation), the verdict of every soft task, and ``relaxed`` (with ``reason``) when the hard
    tasks were planned as soft (``planner.on_infeasible: min-violation``)."""

    weight: float
    plan_cost: PlanCost
    verdicts: tuple[SoftVerdict, ...]
    relaxed: bool = False
    reason: str = ""
    status: str = ""

    @property
    def violation(self) -> float:
        return float(sum(v.violation for v in self.verdicts))

    def verdict_of(self, subject: str, kind: str = "soft") -> SoftVerdict | None:
        for v in self.verdicts:
            if v.task.subject == subject and v.task.kind == kind:
                return v
        return None

    def to_dict(self, objective: PlanCost) -> dict[str, Any]:
        """The ``soft`` entry of ``plan --json``; ``objective``: ``TeamPlan.cost``."""
        c = self.plan_cost
        return {
            "objective": "plan cost + soft_weight * violation (Guo & Dimarogonas 2015 relaxed "
            "product; violation: fewest proposition flips, prefix + suffix_weight * one cycle, "
            "that make the plan's word satisfy the task); optimality, lower_bound, gap and "
            "alignment_cost are the objective's",
            "objective_cost": {
                "prefix": round(objective.prefix, 9),
                "suffix": round(objective.suffix, 9),
                "total": round(objective.total, 9),
            },
            "soft_weight": self.weight,
            "plan_cost": {
                "prefix": round(c.prefix, 9),
                "suffix": round(c.suffix, 9),
                "total": round(c.total, 9),
            },
            "violation": round(self.violation, 9),
            "tasks": [v.to_dict() for v in self.verdicts],
            "hard_tasks_relaxed": self.relaxed,
            **(
                {"relaxed_because": self.reason, "hard_status": self.status} if self.relaxed else {}
            ),
        }


def soft_tasks(mission: Mission, *, relax_hard: bool = False) -> list[SoftTask]:
    """The mission's soft tasks (agent ones renamed ``agent.label``), and with ``relax_hard`` its
    hard tasks too, as soft tasks of kind ``"hard"``."""
    out: list[SoftTask] = []
    src = mission.source
    for a in mission.agents:
        if relax_hard and a.task:
            f = rename_aps(
                parse_formula(a.task, location=f"agents.{a.name}.task", source=src), a.name
            )
            out.append(SoftTask(a.name, a.task, str(f), "hard", f"agents.{a.name}.task"))
        if a.soft_task:
            loc = f"agents.{a.name}.soft_task"
            f = rename_aps(parse_formula(a.soft_task, location=loc, source=src), a.name)
            out.append(SoftTask(a.name, a.soft_task, str(f), "soft", loc))
    if relax_hard and mission.team_task:
        f = parse_formula(mission.team_task, location="team_task", source=src)
        out.append(SoftTask("team", mission.team_task, str(f), "hard", "team_task"))
    if mission.team_soft_task:
        f = parse_formula(mission.team_soft_task, location="team_soft_task", source=src)
        out.append(SoftTask("team", mission.team_soft_task, str(f), "soft", "team_soft_task"))
    return out


def has_soft(mission: Mission) -> bool:
    return bool(mission.team_soft_task) or any(a.soft_task for a in mission.agents)


def takes_over(mission: Mission) -> bool:
    """Whether :func:`ltlabs.planning.plan_mission` plans this mission here (its hook)."""
    return has_soft(mission) or mission.planner.on_infeasible == "min-violation"


def hard_only(mission: Mission) -> Mission:
    """The mission without soft tasks, failing with exit 2 when infeasible (today's planner)."""
    return dataclasses.replace(
        mission,
        agents=tuple(dataclasses.replace(a, soft_task=None) for a in mission.agents),
        team_soft_task=None,
        planner=dataclasses.replace(mission.planner, on_infeasible="error"),
    )


def relaxed_mission(mission: Mission) -> Mission:
    """The hard tasks removed (they are planned as soft tasks of kind "hard")."""
    return dataclasses.replace(
        mission,
        agents=tuple(dataclasses.replace(a, task=None) for a in mission.agents),
        team_task=None,
    )


__all__ = [
    "SoftResult",
    "SoftTask",
    "SoftVerdict",
    "hard_only",
    "has_soft",
    "relaxed_mission",
    "soft_tasks",
    "takes_over",
]
