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
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import spot

from ltlabs.logic.buchi import rename_aps, translate
from ltlabs.verification.words import (
    TRANSIT,
    ExecutedWord,
    Letter,
    executed_letters,
    executed_word,
)

if TYPE_CHECKING:
    from ltlabs.planning.results import TeamPlan
    from ltlabs.robots import Robot
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission


@dataclass
class Verdict:
    """Spot's verdict on one task. ``status``: ``"satisfied"``, ``"violated"`` or
    ``"incomplete"`` (the run stopped before its plan ended and no bad prefix is in it).
    ``first_sample`` / ``first_time``: the sample that completes the first bad prefix (None when
    there is none); ``word``: ``"samples"`` or ``"rounds"`` (see the words module)."""

    subject: str  # agent name or "team"
    formula: str
    status: str
    word: str
    letters: int
    first_sample: int | None = None
    first_time: float | None = None
    reason: str = ""

    @property
    def satisfied(self) -> bool:
        return self.status == "satisfied"

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["satisfied"] = self.satisfied
        return d


def _labels(mission: Mission, agents: Sequence[str], letter: Letter, team: bool) -> set[str]:
    """The propositions true on a joint letter: ``label`` in an agent's own task,
    ``agent.label`` in the team's vocabulary."""
    out = set()
    for a, region in zip(agents, letter, strict=True):
        if region is TRANSIT:
            continue
        for lab in mission.region(region).labels:
            out.add(f"{a}.{lab}" if team else lab)
    return out


def _describe(agents: Sequence[str], letter: Letter) -> str:
    return ", ".join(
        f"{a} {'transit' if r is TRANSIT else 'in ' + r}"
        for a, r in zip(agents, letter, strict=True)
    )


def decide(
    mission: Mission,
    formula: spot.formula,
    word: ExecutedWord,
    t: npt.NDArray[np.float64],
    *,
    team: bool,
) -> Verdict:
    """Spot's verdict on one formula over one executed word (see module docstring)."""
    agents = word.agents
    subject = "team" if team else agents[0]
    buchi = translate(formula, time_limit=None).without_dead_states()
    n_letters = len(word.prefix) + len(word.cycle)
    verdict = Verdict(subject, str(formula), "satisfied", word.kind, n_letters)
    # the first bad prefix, by running the trimmed automaton on the letters
    states = buchi.initial_states()
    for letter, sample, _in_cycle in word.letters():
        labels = _labels(mission, agents, letter, team)
        states = buchi.step(states, labels, ignore_unknown=True)
        if not states.any():
            verdict.status = "violated"
            verdict.first_sample = int(sample)
            verdict.first_time = float(t[sample]) if len(t) else 0.0
            verdict.reason = (
                f"no continuation satisfies the task after t = {verdict.first_time:.2f} s "
                f"({_describe(agents, letter)})"
            )
            return verdict
    if not word.complete:
        verdict.status = "incomplete"
        verdict.reason = "the run stopped before its plan ended; no bad prefix so far"
        return verdict
    prefix = [_labels(mission, agents, letter, team) for letter in word.prefix]
    cycle = [_labels(mission, agents, letter, team) for letter in word.cycle]
    if not buchi.accepts(prefix, cycle, ignore_unknown=True):
        verdict.status = "violated"
        verdict.reason = "the executed suffix cycle, repeated forever, does not satisfy the task"
    return verdict


def team_formula(mission: Mission) -> spot.formula | None:
    """Every agent's task (renamed ``agent.label``) and the team task, conjoined (or None)."""
    parts = [rename_aps(spot.formula(a.task), a.name) for a in mission.agents if a.task]
    if mission.team_task:
        parts.append(spot.formula(mission.team_task))
    return spot.formula.And(parts) if parts else None


def _kind(f: spot.formula) -> str:
    return "samples" if spot.is_stutter_invariant(f) else "rounds"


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
        word = executed_word(mission, plan, trace, kind=_kind(f), letters=letters, agents=[a.name])
        agents_out[a.name] = decide(mission, f, word, trace.t, team=False).to_dict()
    team = None
    f = team_formula(mission)
    if f is not None:
        word = executed_word(mission, plan, trace, kind=_kind(f), letters=letters)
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
