"""Spot's verdict on the executed run of a reactive mission (issue 18): the executed word, with
the environment's inputs, against ``assume -> tasks``.

The word has one letter per round boundary (:func:`ltlabs.verification.words.executed_word`
with ``kind="rounds"``: where every agent stands by Definition 1 at the end of each executed
round, the start first), and letter k also holds the inputs of round k + 1 (the inputs set at
word position k, :mod:`ltlabs.spec.environment`). The inputs are a lasso and so is the play, so
the executed prefix and the last executed repetition of the cycle make the ω-word
u·v^ω that the strategies produce forever against those inputs; Spot decides it
(``aut.intersects(word.as_automaton())``) for the team (``assume ->`` every task, over
``agent.label`` and the inputs) and for every agent's own ``assume -> task``. A round that did
not end in its targets ends the word (status ``incomplete`` unless a bad prefix came first).
"""

from __future__ import annotations

from typing import Any

import spot

from ltlabs.logic.buchi import translate
from ltlabs.verification.verdict import Verdict
from ltlabs.verification.words import TRANSIT, executed_letters, executed_word

__all__ = ["reactive_word", "verify_reactive"]


def _formula(mission: Any, agents: list[str] | None) -> spot.formula:
    from ltlabs.logic.groups import has_team_task
    from ltlabs.logic.synthesis import rename_except

    env = mission.environment
    inputs = set(env.inputs)
    parts = []
    team = agents is None
    for a in mission.agents:
        if a.task and (agents is None or a.name in agents):
            f = spot.formula(a.task)
            parts.append(rename_except(f, a.name, inputs) if team else f)
    if team and mission.team_task and has_team_task(mission, mission.agent_names):
        parts.append(spot.formula(mission.team_task))
    goal = spot.formula.And(parts) if parts else spot.formula.tt()
    if env.assume:
        return spot.formula.Implies(spot.formula(env.assume), goal)
    return goal


def reactive_word(
    mission: Any, plan: Any, trace: Any, *, robots: Any = None, agents: Any = None
) -> tuple[Any, list[Any], list[Any]]:
    """The executed rounds word of ``agents`` (all by default) and the inputs of each letter:
    (word, prefix inputs, cycle inputs)."""
    letters = executed_letters(mission, trace, robots)
    word = executed_word(mission, plan, trace, kind="rounds", letters=letters, agents=agents)
    pre = [plan.inputs_at(k) for k in range(len(word.prefix))]
    base = len(word.prefix)
    cyc = [plan.inputs_at(base + k) for k in range(len(word.cycle))]
    return word, pre, cyc


def _props(
    mission: Any, agents: tuple[str, ...], letter: tuple[str | None, ...], prefixed: bool
) -> set[str]:
    out = set()
    for a, region in zip(agents, letter, strict=True):
        if region is TRANSIT:
            continue
        for lab in mission.region(region).labels:
            out.add(f"{a}.{lab}" if prefixed else lab)
    return out


def _decide(
    mission: Any, f: spot.formula, word: Any, pre_in: Any, cyc_in: Any, t: Any, subject: str
) -> Verdict:
    """Spot's verdict on the executed rounds word with its inputs: the first bad prefix (a run of
    the trimmed automaton that has no state left), else whether the cycle is accepted."""
    prefixed = subject == "team"
    buchi = translate(f, time_limit=None).without_dead_states()

    def labels(letters: Any, inputs: Any) -> list[set[str]]:
        return [
            _props(mission, word.agents, x, prefixed) | set(ins)
            for x, ins in zip(letters, inputs, strict=True)
        ]

    prefix, cycle = labels(word.prefix, pre_in), labels(word.cycle, cyc_in)
    samples = [*word.prefix_samples, *word.cycle_samples]
    verdict = Verdict(subject, str(f), "satisfied", "rounds", len(prefix) + len(cycle))
    states = buchi.initial_states()
    for k, (letter, sample, ins) in enumerate(
        zip([*prefix, *cycle], samples, [*pre_in, *cyc_in], strict=True)
    ):
        states = buchi.step(states, letter, ignore_unknown=True)
        if not states.any():
            verdict.status = "violated"
            verdict.first_sample = int(sample)
            verdict.first_time = float(t[sample]) if len(t) else 0.0
            verdict.reason = (
                f"no continuation satisfies assume -> tasks after word position {k} "
                f"(t = {verdict.first_time:.2f} s, inputs {sorted(ins)})"
            )
            return verdict
    if not word.complete:
        verdict.status = "incomplete"
        verdict.reason = "the run stopped before its play ended; no bad prefix so far"
        return verdict
    if not buchi.accepts(prefix, cycle, ignore_unknown=True):
        verdict.status = "violated"
        verdict.reason = "the executed cycle with its inputs, repeated forever, violates it"
    return verdict


def verify_reactive(mission: Any, plan: Any, trace: Any, *, robots: Any = None) -> dict[str, Any]:
    """The verification dict of :func:`ltlabs.verification.verify_trace` for a reactive run:
    ``agents`` (each agent's ``assume -> task``), ``team`` (``assume ->`` all tasks), ``inputs``
    (per letter of the team's word)."""
    robots = robots if robots is not None else None
    agents_out = {}
    for a in mission.agents:
        if not a.task:
            continue
        word, pre, cyc = reactive_word(mission, plan, trace, robots=robots, agents=[a.name])
        f = _formula(mission, [a.name])
        agents_out[a.name] = _decide(mission, f, word, pre, cyc, trace.t, a.name).to_dict()
    word, pre, cyc = reactive_word(mission, plan, trace, robots=robots)
    team = _decide(mission, _formula(mission, None), word, pre, cyc, trace.t, "team").to_dict()
    assumption = assumption_status(mission, plan)
    if assumption == "violated" and team["status"] == "satisfied":
        team["reason"] = (
            "vacuously: the inputs violate environment.assume, so assume -> tasks holds "
            "whatever the agents do"
        )
    verdicts = [*agents_out.values(), team]
    status = "satisfied"
    if any(v["status"] == "violated" for v in verdicts):
        status = "violated"
    elif any(v["status"] == "incomplete" for v in verdicts):
        status = "incomplete"
    return {
        "agents": agents_out,
        "team": team,
        "satisfied": status == "satisfied",
        "status": status,
        "inputs": {
            "prefix": [sorted(x) for x in pre],
            "cycle": [sorted(x) for x in cyc],
        },
        "assumption": assumption,
    }


def assumption_status(mission: Any, plan: Any) -> str:
    """Whether the play's input word satisfies ``environment.assume`` (Spot): ``"held"``,
    ``"violated"`` (the run's verdict is then vacuous), or ``"none"`` without an assumption."""
    env = mission.environment
    if not env.assume:
        return "none"
    n_p = plan.num_prefix_rounds
    prefix = [set(x) for x in plan.inputs[:n_p]]
    cycle = [set(x) for x in plan.inputs[n_p:-1]]
    held = translate(env.assume, time_limit=None).accepts(prefix, cycle, ignore_unknown=True)
    return "held" if held else "violated"
