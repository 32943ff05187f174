"""Spot's verdict on the soft tasks of an executed run (:mod:`ltlabs.planning.soft`).

Each soft task is decided on the executed word exactly as a hard task is
(:func:`ltlabs.verification.verdict.decide`), but its verdict is reported apart, under
``verification.soft``, and never makes the run's verification fail: a soft task may be violated
by design (the plan says by how much).
"""

from __future__ import annotations

from typing import Any

import spot

from ltlabs.verification.verdict import decide, word_kind
from ltlabs.verification.words import executed_word

__all__ = ["soft_verdicts", "soft_verification_lines"]


def soft_verdicts(mission: Any, plan: Any, trace: Any, letters: Any) -> list[dict[str, Any]]:
    """One verdict dict per soft task (``subject``, ``status``, …, plus ``location`` and the
    plan's ``planned_violation`` when the plan measured it)."""
    planned: dict[str, float] = {}
    soft = getattr(plan, "soft", None)
    if soft is not None:
        planned = {v.task.location: v.violation for v in soft.verdicts}
    out: list[dict[str, Any]] = []
    items = [(a.name, a.soft_task, f"agents.{a.name}.soft_task") for a in mission.agents]
    items.append(("team", mission.team_soft_task, "team_soft_task"))
    for subject, text, loc in items:
        if not text:
            continue
        f = spot.formula(text)
        team = subject == "team"
        word = executed_word(
            mission,
            plan,
            trace,
            kind=word_kind(f),
            letters=letters,
            **({} if team else {"agents": [subject]}),
        )
        d = decide(mission, f, word, trace.t, team=team).to_dict()
        d["location"] = loc
        if loc in planned:
            d["planned_violation"] = planned[loc]
        out.append(d)
    return out


def soft_verification_lines(verification: dict[str, Any] | None) -> list[str]:
    """``verification (Spot), soft task: …`` lines (not counted against the run)."""
    if not verification:
        return []
    lines = []
    for v in verification.get("soft", []):
        text = f"verification (Spot), soft task of {v['subject']} ({v['formula']}): {v['status']}"
        if v.get("planned_violation"):
            text += f" (planned: violation {v['planned_violation']:g})"
        if v["status"] != "satisfied":
            text += "; a soft task, not counted against the run"
        lines.append(text)
    return lines
