"""Spot's verdict on one task over one executed word (:func:`decide`, described in
:mod:`ltlabs.verification.check`), shared by the hard, soft and reactive checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import spot

from ltlabs.logic.buchi import translate
from ltlabs.verification.words import TRANSIT, ExecutedWord, Letter

if TYPE_CHECKING:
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


def word_kind(f: spot.formula) -> str:
    """The executed word a formula is decided on: every sample when it is stutter invariant,
    else one letter per round (:mod:`ltlabs.verification.words`)."""
    return "samples" if spot.is_stutter_invariant(f) else "rounds"


__all__ = ["Verdict", "decide", "word_kind"]
