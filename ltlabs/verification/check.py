"""Spot decides whether the executed lasso satisfies each task.

For every agent with a task (over its region labels) and for the team (the conjunction of every
agent task, renamed ``agent.label``, and the team task), the executed word of
:mod:`ltlabs.verification.words` is decided by the formula's :class:`~ltlabs.logic.buchi.Buchi`
(the planner's automaton class): :meth:`~ltlabs.logic.buchi.Buchi.accepts` on the lasso
(prefix; cycle{...}) of full valuations, Spot's own emptiness check of the product.

The first sample that breaks a task: the automaton of the formula, trimmed of the states from
which no accepting run exists (:meth:`~ltlabs.logic.buchi.Buchi.without_dead_states`), is run
on the letters (:meth:`~ltlabs.logic.buchi.Buchi.step`); the first letter
after which no state is left is a *bad prefix*: nothing the team could do afterwards would
satisfy the task. A task can also be broken only by the cycle (``F b`` never met, ``GF b`` not
in the cycle): then there is no bad prefix and the verdict says so.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import spot

from ltlabs.logic.buchi import rename_aps
from ltlabs.verification.verdict import Verdict, decide, word_kind
from ltlabs.verification.words import executed_letters, executed_word

if TYPE_CHECKING:
    from ltlabs.planning.results import TeamPlan
    from ltlabs.robots import Robot
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission


def team_formula(mission: Mission) -> spot.formula | None:
    """Every agent's task (renamed ``agent.label``) and the team task, conjoined (or None)."""
    parts = [rename_aps(spot.formula(a.task), a.name) for a in mission.agents if a.task]
    if mission.team_task:
        parts.append(spot.formula(mission.team_task))
    return spot.formula.And(parts) if parts else None


def verify_trace(
    mission: Mission, plan: TeamPlan, trace: Trace, *, robots: Sequence[Robot] | None = None
) -> dict[str, Any]:
    """``{"agents": {name: verdict dict}, "team": verdict dict or None, "satisfied": bool}``:
    Spot's decision on the executed lasso of each agent task and of the team's specification.
    ``satisfied`` is True when every verdict is satisfied."""
    if getattr(mission, "environment", None) is not None:  # reactive (issue 18): with inputs
        from ltlabs.verification.reactive import verify_reactive

        return verify_reactive(mission, plan, trace, robots=robots)
    plan = getattr(trace, "final_plan", None) or plan  # after a replan: the plan it ended on
    letters = executed_letters(mission, trace, robots)
    agents_out = {}
    for a in mission.agents:
        if not a.task:
            continue
        f = spot.formula(a.task)
        word = executed_word(
            mission, plan, trace, kind=word_kind(f), letters=letters, agents=[a.name]
        )
        agents_out[a.name] = decide(mission, f, word, trace.t, team=False).to_dict()
    team = None
    f = team_formula(mission)
    if f is not None:
        word = executed_word(mission, plan, trace, kind=word_kind(f), letters=letters)
        team = decide(mission, f, word, trace.t, team=True).to_dict()
    verdicts = [*agents_out.values(), *([team] if team else [])]
    from ltlabs.verification.soft import soft_verdicts  # reported apart, never counted

    return {
        "agents": agents_out,
        "team": team,
        "satisfied": all(v["satisfied"] for v in verdicts),
        "status": _overall(verdicts),
        "soft": soft_verdicts(mission, plan, trace, letters),
    }


def _overall(verdicts: Sequence[dict[str, Any]]) -> str:
    if any(v["status"] == "violated" for v in verdicts):
        return "violated"
    if any(v["status"] == "incomplete" for v in verdicts):
        return "incomplete"
    return "satisfied"


__all__ = ["Verdict", "decide", "team_formula", "verify_trace"]
