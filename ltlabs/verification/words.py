"""Executed region words: what the team actually did, letter by letter, read from a trace.

At every sample, agent i is *in* region π_k when Definition 1 holds for it,
‖p_Bi − p_k‖ ≤ r_k − d̄_Bi (its bounding ball lies inside π_k); the regions are disjoint
(Assumption 2), so at most one holds. A sample in no region is the *transit* letter: no label of
any region holds, so ``G !b`` is checked while the agent moves, and a region crossed on the way
(Definition 1 met on the way) shows up as its own letter.

Runs of equal letters are merged (a stutter-invariant formula cannot tell them apart, Spot's
``is_stutter_invariant`` says which formulas are). The executed lasso is the word up to the start
of the last executed repetition of the plan's suffix cycle (the prefix) and the letters of that
repetition (the cycle, repeated forever); a plan whose suffix is "stay" has the last letter as
its cycle.

For a formula that is not stutter-invariant (it uses ``X``), the executed word with its transit
letters is not the word the plan was made for (one letter per round); such formulas are checked
on the *round word*: the letter measured at the end of every round of the schedule (an idle
round repeats the letter before it).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ltlabs import rules

if TYPE_CHECKING:
    from ltlabs.planning.results import TeamPlan
    from ltlabs.robots import Robot
    from ltlabs.sim.trace import RoundRecord, Trace
    from ltlabs.spec.model import Mission

TRANSIT = None  # the region of a sample in no region (the transit letter)
#: The region (or TRANSIT) of each agent of a word at one sample.
Letter = tuple[str | None, ...]
# round statuses in which every agent reached its target (a torque status still arrived)
NOT_ARRIVED = ("timeout", "violated", "stalled", "interrupted")


@dataclass
class ExecutedWord:
    """A lasso prefix · cycle^ω of letters; a letter is the region name (or ``TRANSIT``) of each
    agent, in ``agents`` order. ``prefix_samples[k]`` / ``cycle_samples[k]`` is the first trace
    sample of letter k. ``complete`` is False for a run that stopped before its plan ended (then
    ``cycle`` is empty and only the finite prefix can be judged)."""

    agents: tuple[str, ...]
    kind: str  # "samples" (every sample, transit letters) or "rounds" (one letter per round)
    prefix: list[Letter] = field(default_factory=list)
    prefix_samples: list[int] = field(default_factory=list)
    cycle: list[Letter] = field(default_factory=list)
    cycle_samples: list[int] = field(default_factory=list)
    complete: bool = True

    def letters(self) -> Iterator[tuple[Letter, int, bool]]:
        """(letter, first sample, in_cycle) of the prefix, then of the cycle."""
        yield from ((x, s, False) for x, s in zip(self.prefix, self.prefix_samples, strict=True))
        yield from ((x, s, True) for x, s in zip(self.cycle, self.cycle_samples, strict=True))


def _robots(mission: Mission) -> list[Robot]:
    from ltlabs.robots import build_robot

    return [build_robot(a.robot, mission.workspace.dim) for a in mission.agents]


def executed_letters(
    mission: Mission, trace: Trace, robots: Sequence[Robot] | None = None
) -> dict[str, list[str | None]]:
    """Per agent, the region (name, or ``TRANSIT``) holding it by Definition 1 at every sample."""
    robots = robots if robots is not None else _robots(mission)
    centers = np.array([r.center for r in mission.regions], float)
    radii = np.array([r.radius for r in mission.regions], float)
    names = mission.region_names
    out: dict[str, list[str | None]] = {}
    for ag, robot in zip(mission.agents, robots, strict=True):
        a = ag.name
        q = np.asarray(trace.q[a])
        if len(q) == 0:  # nothing was executed (every round idle): the team at its start
            q = np.array([robot.q_from(ag.start_base, ag.start_joints)])
        base = np.array([robot.base_position(x) for x in q]).reshape(len(q), -1)
        inside = rules.in_region(base[:, None, :], centers[None, :, :], radii, robot.d_B_bar)
        out[a] = [names[int(np.argmax(row))] if row.any() else TRANSIT for row in inside]
    from ltlabs.sim.actions import action_letters

    return action_letters(trace, out)  # the action propositions of the holds (actions)


def _schedule_shape(mission: Mission, plan: TeamPlan) -> tuple[int, int]:
    """(rounds in the executed schedule, rounds of one suffix cycle)."""
    rounds = plan.rounds()
    n_p = getattr(plan, "num_prefix_rounds", len(rounds))
    n_s = len(rounds) - n_p
    return n_p + mission.simulation.suffix_repeats * n_s, n_s


def _last_sample(trace: Trace, pos: int) -> int:
    sel = np.flatnonzero(trace.round == pos)
    return int(sel[-1]) if sel.size else -1


def executed_word(
    mission: Mission,
    plan: TeamPlan,
    trace: Trace,
    *,
    kind: str = "samples",
    letters: dict[str, list[str | None]] | None = None,
    agents: Sequence[str] | None = None,
) -> ExecutedWord:
    """The executed lasso of ``agents`` (all by default), see the module docstring.

    ``letters``: :func:`executed_letters` of the trace (computed when not given).
    """
    letters = letters if letters is not None else executed_letters(mission, trace)
    agents = tuple(agents or mission.agent_names)
    T = len(letters[agents[0]]) if agents else 0  # ≥ 1: an empty trace reads the start
    joint = [tuple(letters[a][s] for a in agents) for s in range(T)]
    offset = int(getattr(trace, "replan_offset", 0))  # rounds ≥ offset follow ``plan``
    n_sched, n_suffix = _schedule_shape(mission, plan)
    # schedule index of the last suffix repetition's first round
    cycle_from = offset + n_sched - n_suffix
    recs = list(trace.rounds)
    complete = (
        trace.violation is None
        and not getattr(trace, "partial", False)
        and T > 0
        and _plan_finished(mission, plan, recs, offset)
    )
    word = ExecutedWord(agents=agents, kind=kind, complete=complete)
    if T == 0:
        return word
    if kind == "samples":
        _sample_lasso(word, trace, joint, recs, cycle_from)
    else:
        _round_lasso(word, trace, joint, recs, offset + n_sched, cycle_from)
    return word


def _sample_lasso(
    word: ExecutedWord, trace: Trace, joint: list[Letter], recs: list[RoundRecord], cycle_from: int
) -> None:
    """``kind="samples"``: every sample's letter, stutter collapsed; the cycle is the last
    executed repetition of the suffix."""
    T = len(joint)
    # the boundary: last sample of the last executed round before the final cycle
    boundary = 0
    for pos, r in enumerate(recs):
        if r.index < cycle_from:
            boundary = max(boundary, _last_sample(trace, pos))
    pre = range(0, boundary + 1) if word.complete else range(T)
    _collapse(joint, pre, word.prefix, word.prefix_samples)
    if word.complete:
        # the cycle starts where the prefix ends: a repeat of that letter is stutter
        cyc, at = [word.prefix[-1]], [word.prefix_samples[-1]]
        _collapse(joint, range(boundary + 1, T), cyc, at)
        word.cycle, word.cycle_samples = cyc[1:], at[1:]
        if not word.cycle:  # the suffix is "stay": the last letter forever
            word.cycle, word.cycle_samples = [joint[-1]], [T - 1]


def _round_lasso(
    word: ExecutedWord,
    trace: Trace,
    joint: list[Letter],
    recs: list[RoundRecord],
    n_rounds: int,
    cycle_from: int,
) -> None:
    """``kind="rounds"``: the letter at the end of every schedule round."""
    by_index = {r.index: pos for pos, r in enumerate(recs)}
    seq, at = [joint[0]], [0]
    for k in range(n_rounds):
        if k in by_index:
            s = _last_sample(trace, by_index[k])
            if s < 0 or recs[by_index[k]].status in NOT_ARRIVED:
                break  # a round that did not end in its targets reads no letter
            seq.append(joint[s])
            at.append(s)
        elif recs and k > recs[-1].index:
            break  # not executed: the run stopped before this round
        else:
            seq.append(seq[-1])
            at.append(at[-1])
    if word.complete:
        c = 1 + cycle_from
        word.prefix, word.prefix_samples = seq[:c], at[:c]
        word.cycle, word.cycle_samples = seq[c:] or [seq[-1]], at[c:] or [at[-1]]
    else:
        word.prefix, word.prefix_samples = seq, at


def _plan_finished(
    mission: Mission, plan: TeamPlan, recs: list[RoundRecord], offset: int = 0
) -> bool:
    """Whether the trace's rounds reach the last non-idle round of the schedule, all ok (after a
    replan: the new plan's rounds, numbered from ``offset``)."""
    from ltlabs.sim.execute import schedule

    moving = [
        offset + k
        for k, (_, mv) in enumerate(schedule(mission, plan))
        if any(s != d for s, d in mv.values())  # action and release rounds are executed too
    ]
    if any(r.status in NOT_ARRIVED for r in recs if r.index >= offset):
        return False
    if not moving:
        return True
    return bool(recs) and recs[-1].index == moving[-1]


def _collapse(
    joint: list[Letter], samples: range, out_letters: list[Letter], out_first: list[int]
) -> None:
    for s in samples:
        if not out_letters or joint[s] != out_letters[-1]:
            out_letters.append(joint[s])
            out_first.append(s)
