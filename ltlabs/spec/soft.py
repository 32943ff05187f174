"""Soft tasks in a spec file: ``agents.A.soft_task``, ``team_soft_task``, ``planner.soft_weight``
and ``planner.on_infeasible`` (the planning side: :mod:`ltlabs.planning.soft`).

The loader calls :func:`apply_soft` on the mission it built and :func:`soft_planner_options` on
the planner options it read (its two hooks), so every check and message of a hard task applies to
a soft one too (syntax with Spot's caret, unknown propositions with a suggestion, ``agent.label``
in a team formula), at the soft key's own location.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from ltlabs.errors import SpecError
from ltlabs.spec.model import Mission, PlannerOptions

#: ``planner.on_infeasible``: exit 2 with the diagnosis, or plan with the hard tasks as soft.
ON_INFEASIBLE = ("error", "min-violation")

__all__ = ["ON_INFEASIBLE", "apply_soft", "soft_planner_options"]


def _satisfiable(parser: Any, text: str, loc: str) -> None:
    """A soft task no word satisfies has no violation measure (no edit of the word helps)."""
    import spot

    from ltlabs.spec.ltl import parse_ltl

    if spot.translate(parse_ltl(text), "Buchi", "sbacc").is_empty():
        raise parser.fail(
            loc,
            f"the soft task {text!r} is unsatisfiable (no word satisfies it, so no plan can "
            "come closer to it than another); write a satisfiable formula",
        )


def apply_soft(parser: Any, top: Mapping[str, Any], mission: Mission) -> Mission:
    """``mission`` with the soft tasks of the file's ``agents.A.soft_task`` and
    ``team_soft_task`` (validated as ``task`` and ``team_task`` are, at their own locations)."""
    labels = sorted(set().union(*(r.labels for r in mission.regions)))
    raw_agents = top["agents"]
    agents = []
    for a in mission.agents:
        entry = raw_agents[a.name]
        value = entry.get("soft_task") if isinstance(entry, Mapping) else None
        if value is None:
            agents.append(a)
            continue
        loc = f"agents.{a.name}.soft_task"
        text = parser.agent_task(value, loc, labels)
        _satisfiable(parser, text, loc)
        agents.append(dataclasses.replace(a, soft_task=text))
    team_soft = None
    if top.get("team_soft_task") is not None:
        try:
            team_soft = parser.team_task(top["team_soft_task"], mission.agents, labels)
        except SpecError as exc:  # the team task's checks, located at this key
            raise parser.fail("team_soft_task", exc.message) from None
        _satisfiable(parser, team_soft, "team_soft_task")
    soft = team_soft is not None or any(a.soft_task for a in agents)
    if mission.planner.suffix_weight == 0 and (soft or mission.planner.on_infeasible != "error"):
        raise parser.fail(
            "planner.suffix_weight",
            "0 with soft tasks (or on_infeasible: min-violation): a violation in the repeated "
            "cycle would cost nothing (violation = prefix flips + suffix_weight × cycle flips); "
            "use a positive suffix_weight",
        )
    if mission.environment is not None and (soft or mission.planner.on_infeasible != "error"):
        where = (
            "team_soft_task"
            if team_soft is not None
            else (
                next(
                    (f"agents.{a.name}.soft_task" for a in agents if a.soft_task),
                    "planner.on_infeasible",
                )
            )
        )
        raise parser.fail(
            where,
            "soft tasks and on_infeasible: min-violation are planned for closed missions only; "
            "this mission is reactive (environment:), whose strategies satisfy hard tasks only",
        )
    return dataclasses.replace(mission, agents=tuple(agents), team_soft_task=team_soft)


def soft_planner_options(
    parser: Any, section: Mapping[str, Any], options: PlannerOptions
) -> PlannerOptions:
    """``options`` with ``planner.soft_weight`` (a positive number) and ``planner.on_infeasible``
    (one of :data:`ON_INFEASIBLE`) from the file's ``planner`` section."""
    d = PlannerOptions()
    weight = parser.number(
        section.get("soft_weight", d.soft_weight), "planner.soft_weight", kind="positive"
    )
    mode = parser.choice(
        section.get("on_infeasible", d.on_infeasible), "planner.on_infeasible", ON_INFEASIBLE
    )
    return dataclasses.replace(options, soft_weight=weight, on_infeasible=mode)
