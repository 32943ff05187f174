"""The one description of a coupled group to plan (:class:`GroupProblem`), built once by the
planner and passed to the group algorithms (:mod:`ltlabs.planning.algorithms`), the anytime
search (:mod:`ltlabs.planning.large`) and its bounds (:mod:`ltlabs.planning.bounds`), instead of
the same ten arguments handed from function to function."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ltlabs.abstraction.system import TransitionSystem
from ltlabs.logic.groups import must_stay_pairs
from ltlabs.logic.product import Product
from ltlabs.planning.replan import History
from ltlabs.planning.solve import Solved
from ltlabs.spec.model import Mission


@dataclass(frozen=True)
class GroupProblem:
    """One coupled group to plan: the mission, the group's agents, every agent's T_i, d̄_B, the
    executed word (replanning) or None, each tasked agent's own plan on T_i ⊗ B_i (``alone``),
    the relaxed lower bound (Σ of those), the suffix weight, the deadline
    (``time.perf_counter()``), the number of feasible joint regions (a count over the
    must-stay tree), and whether a team task concerns the group."""

    mission: Mission
    agents: tuple[str, ...]
    tss: Mapping[str, TransitionSystem]
    d_bars: Mapping[str, float]
    hist: History | None
    alone: Mapping[str, tuple[Solved, Product]]
    relaxed: float
    w: float
    deadline: float
    joint: float
    team: bool

    @property
    def tasked(self) -> list[str]:
        return [a for a in self.agents if self.mission.agent(a).task]

    @property
    def pairs(self) -> list[tuple[str, str]]:
        """The must-stay pairs within the group."""
        return group_pairs(self.mission, self.agents)


def group_pairs(mission: Mission, agents: Sequence[str]) -> list[tuple[str, str]]:
    """The must-stay pairs of ``mission`` with both agents in ``agents``."""
    inside = set(agents)
    return [p for p in must_stay_pairs(mission) if p[0] in inside and p[1] in inside]


__all__ = ["GroupProblem", "group_pairs"]
