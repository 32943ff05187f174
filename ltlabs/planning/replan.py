"""Replanning from an execution's state: validated executed words and the automaton states
they reach (:func:`reached_states`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ltlabs.errors import (
    LtlabsError,
)
from ltlabs.logic.buchi import translate
from ltlabs.logic.groups import group_formula, groups_of, has_team_task, history_letters
from ltlabs.spec.model import Mission

#: Validated executed words (:func:`validated_history`): agent → regions, start first,
#: current last.
History = dict[str, tuple[str, ...]]


def validated_history(
    mission: Mission,
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
) -> History | None:
    """Validated executed words: agent → regions (start first, current last), all one length."""
    if history is None and start_regions is None:
        return None
    hist = {a: tuple(v) for a, v in (history or {}).items()}
    for a, r in (start_regions or {}).items():
        hist.setdefault(a, (r,))
    names = set(mission.region_names)
    for a, word in hist.items():
        if a not in mission.agent_names:
            raise LtlabsError(f"replanning: no agent named {a!r} (agents: {mission.agent_names})")
        bad = [r for r in word if r not in names]
        if not word or bad:
            raise LtlabsError(
                f"replanning: agent {a}'s executed word {list(word)} must be a non-empty list of "
                f"regions of the mission ({', '.join(mission.region_names)})"
            )
    lengths = {len(w) for w in hist.values()}
    if len(lengths) > 1:
        raise LtlabsError(
            f"replanning: executed words of different lengths {sorted(lengths)}: rounds are "
            f"synchronous, every agent's word has one region per round"
        )
    return hist


def reached_states(
    mission: Mission, history: Mapping[str, Sequence[str]]
) -> dict[tuple[str, ...], frozenset[int]]:
    """Per group of :func:`groups_of`, the states of the group's Büchi automaton
    (``translate(group_formula(mission, group))``) reached by reading the executed word
    ``history`` (agent → regions, start first, current last). An empty set means the group's
    tasks can no longer be satisfied. Informative: :func:`plan_mission` with ``history`` computes
    the states it needs itself."""
    hist = validated_history(mission, None, history)
    assert hist is not None  # history is given
    out: dict[tuple[str, ...], frozenset[int]] = {}
    for agents in groups_of(mission):
        single = len(agents) == 1 and not has_team_task(mission, agents)
        b = translate(group_formula(mission, agents))
        mask = b.states_after(
            history_letters(mission, agents, hist, prefixed=not single), ignore_unknown=True
        )
        out[agents] = frozenset(np.flatnonzero(mask).tolist())
    return out


def sub_history(hist: History | None, agents: Sequence[str]) -> History | None:
    return {a: hist[a] for a in agents} if hist else None


__all__ = [
    "History",
    "reached_states",
    "sub_history",
    "validated_history",
]
