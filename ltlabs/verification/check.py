"""Spot decides whether the executed lasso satisfies each task.

For every agent with a task (over its region labels) and for the team (the conjunction of every
agent task, renamed ``agent.label``, and the team task), the executed word of
:mod:`ltlabs.verification.words` becomes a Spot ``twa_word`` (prefix; cycle{...}) whose letters
are full valuations of the formula's propositions, and ``aut.intersects(word.as_automaton())``
decides acceptance (Spot's own emptiness check of the product).

The first sample that breaks a task: the automaton of the formula, trimmed of the states from
which no accepting run exists (``purge_dead_states``), is run on the letters; the first letter
after which no state is left is a *bad prefix*: nothing the team could do afterwards would
satisfy the task. A task can also be broken only by the cycle (``F b`` never met, ``GF b`` not
in the cycle): then there is no bad prefix and the verdict says so.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import spot
from spot import buddy

from ltlabs.logic.buchi import rename_aps
from ltlabs.verification.words import TRANSIT, executed_letters, executed_word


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

    def to_dict(self) -> dict:
        d = asdict(self)
        d["satisfied"] = self.satisfied
        return d


def _labels(mission, agents, letter, team: bool) -> set[str]:
    """The propositions true on a joint letter: ``label`` in an agent's own task,
    ``agent.label`` in the team's vocabulary."""
    out = set()
    for a, region in zip(agents, letter, strict=True):
        if region is TRANSIT:
            continue
        for lab in mission.region(region).labels:
            out.add(f"{a}.{lab}" if team else lab)
    return out


def _valuation(aut, aps, true: set[str]):
    d = aut.get_dict()
    v = buddy.bddtrue
    for p in aps:
        var = d.varnum(spot.formula.ap(p))
        v &= buddy.bdd_ithvar(var) if p in true else buddy.bdd_nithvar(var)
    return v


def _describe(agents, letter) -> str:
    return ", ".join(
        f"{a} {'transit' if r is TRANSIT else 'in ' + r}"
        for a, r in zip(agents, letter, strict=True)
    )


def decide(mission, formula, word, t, *, team: bool) -> Verdict:
    """Spot's verdict on one formula over one executed word (see module docstring)."""
    agents = word.agents
    subject = "team" if team else agents[0]
    aut = spot.translate(formula, "Buchi", "sbacc")
    aut.purge_dead_states()
    aps = [str(ap.ap_name()) for ap in aut.ap()]
    n_letters = len(word.prefix) + len(word.cycle)
    verdict = Verdict(subject, str(formula), "satisfied", word.kind, n_letters)
    # the first bad prefix, by running the trimmed automaton on the letters
    states = {aut.get_init_state_number()} if aut.num_states() else set()
    for letter, sample, _in_cycle in word.letters():
        v = _valuation(aut, aps, _labels(mission, agents, letter, team))
        states = {e.dst for s in states for e in aut.out(s) if (e.cond & v) != buddy.bddfalse}
        if not states:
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
    w = spot.twa_word(aut.get_dict())
    for letter in word.prefix:
        w.prefix.append(_valuation(aut, aps, _labels(mission, agents, letter, team)))
    for letter in word.cycle:
        w.cycle.append(_valuation(aut, aps, _labels(mission, agents, letter, team)))
    if not aut.intersects(w.as_automaton()):
        verdict.status = "violated"
        verdict.reason = "the executed suffix cycle, repeated forever, does not satisfy the task"
    return verdict


def team_formula(mission):
    """Every agent's task (renamed ``agent.label``) and the team task, conjoined (or None)."""
    parts = [rename_aps(spot.formula(a.task), a.name) for a in mission.agents if a.task]
    if mission.team_task:
        parts.append(spot.formula(mission.team_task))
    return spot.formula.And(parts) if parts else None


def _kind(f) -> str:
    return "samples" if spot.is_stutter_invariant(f) else "rounds"


def verify_trace(mission, plan, trace, *, robots=None) -> dict:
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


def _overall(verdicts) -> str:
    if any(v["status"] == "violated" for v in verdicts):
        return "violated"
    if any(v["status"] == "incomplete" for v in verdicts):
        return "incomplete"
    return "satisfied"
