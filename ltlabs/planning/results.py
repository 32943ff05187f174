"""Result types of the planner: :class:`AgentPlan`, :class:`PlanCost`, :class:`GroupPlan` and
:class:`TeamPlan` (with its optimality label, lower bound and gap, and their JSON form)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

#: A joint region: one region name per agent of a group, in group order.
Joint = tuple[str, ...]


#: What "exact" is optimal over (printed by ``ltlabs plan`` and in its JSON).
EXACT_OVER = (
    "lassos of joint regions whose every round passes the pairwise connectivity test and "
    "place_round (a sufficient placement test: a round it cannot place is never planned, "
    "even when some placement exists)"
)


@dataclass(frozen=True)
class AgentPlan:
    """One agent's regions: ``prefix`` (``prefix[0]`` = start region), then ``suffix`` forever;
    ``prefix[-1] == suffix[-1]``."""

    prefix: tuple[str, ...]
    suffix: tuple[str, ...]


@dataclass(frozen=True)
class PlanCost:
    prefix: float
    suffix: float
    total: float
    suffix_weight: float


@dataclass(frozen=True)
class GroupPlan:
    """The optimal plan of one group before alignment, and the size of its product."""

    agents: tuple[str, ...]
    formula: str
    plans: dict[str, AgentPlan]
    cost: PlanCost
    product_states: int
    product_edges: int
    product_cost: float = 0.0
    #: "exact": optimal over all region lassos (the exact search of :mod:`ltlabs.planning.exact`
    #: finished, or the cost meets the lower bound); "bounded": within ``gap`` of the optimum.
    optimality: str = "bounded"
    #: Admissible lower bound on the group's optimal cost (module docstring, "Bounds").
    lower_bound: float = 0.0
    #: "product": searched on the group's product automaton; "anytime": rollout and best
    #: responses on the agents' own products (:mod:`ltlabs.planning.anytime`).
    method: str = "product"

    @property
    def gap(self) -> float:
        """(cost − lower_bound) / cost, 0 when the cost is 0."""
        return relative_gap(self.cost.total, self.lower_bound)


#: Relative tolerance of "the cost meets the bound".
COST_TOL = 1e-9


def relative_gap(cost: float, lower: float) -> float:
    if cost <= 0:
        return 0.0
    return max(0.0, (cost - lower) / cost)


@dataclass(frozen=True)
class TeamPlan:
    """The team's plan (see the module docstring for alignment)."""

    agents: dict[str, AgentPlan]
    cost: PlanCost
    groups: tuple[GroupPlan, ...]
    neighbours: dict[str, tuple[str, ...]]
    seconds: float = 0.0
    connectivity: str = "exists"
    #: Soft tasks (:class:`ltlabs.planning.soft_tasks.SoftResult`): then ``cost`` is the objective,
    #: plan cost + soft_weight · violation, and the labels below are the objective's.
    soft: Any = None

    @property
    def product_states(self) -> int:
        return sum(g.product_states for g in self.groups)

    @property
    def product_edges(self) -> int:
        return sum(g.product_edges for g in self.groups)

    def states(self) -> list[dict[str, str]]:
        """Team states {agent: region}: the prefix, then one suffix cycle."""
        names = list(self.agents)
        n_p = len(self.agents[names[0]].prefix)
        n_s = len(self.agents[names[0]].suffix)
        seq = {a: list(p.prefix) + list(p.suffix) for a, p in self.agents.items()}
        return [{a: seq[a][k] for a in names} for k in range(n_p + n_s)]

    def rounds(self) -> list[dict[str, tuple[str, str]]]:
        """The rounds to execute, each ``{agent: (from_region, to_region)}``: the prefix rounds,
        then one cycle of the suffix (``prefix[-1] → suffix[0] → … → suffix[-1]``)."""
        st = self.states()
        return [{a: (st[k][a], st[k + 1][a]) for a in st[k]} for k in range(len(st) - 1)]

    @property
    def num_prefix_rounds(self) -> int:
        return len(next(iter(self.agents.values())).prefix) - 1

    def F(self, agent: str, state: Mapping[str, str]) -> tuple[str, ...]:
        """F_i (paper eq. (TS)): the regions of agent i's must-stay neighbours in ``state``."""
        return tuple(state[j] for j in self.neighbours[agent])

    @property
    def optimality(self) -> str:
        """ "exact" when every group's plan is optimal over region lassos (see
        :attr:`GroupPlan.optimality`) and aligning them cost nothing (the team's cost is the sum
        of the groups' costs), else "bounded"."""
        ok = all(g.optimality == "exact" for g in self.groups)
        return (
            "exact"
            if ok and self.alignment_cost <= COST_TOL * max(1.0, self.cost.total)
            else ("bounded")
        )

    @property
    def alignment_cost(self) -> float:
        """What the team plan costs more than its groups' own plans: repeated cycles and prefix
        rounds that alignment added (0 when the cycles could be padded for free)."""
        return max(0.0, self.cost.total - float(sum(g.cost.total for g in self.groups)))

    @property
    def lower_bound(self) -> float:
        """Σ of the groups' lower bounds: the team plan restricted to a group is a plan of the
        group, so no team plan costs less."""
        return float(sum(g.lower_bound for g in self.groups))

    @property
    def gap(self) -> float:
        """(cost − :attr:`lower_bound`) / cost, of the team plan as printed."""
        return relative_gap(self.cost.total, self.lower_bound)

    def to_dict(self) -> dict[str, Any]:
        c = self.cost if self.soft is None else self.soft.plan_cost  # soft: the movement cost
        return {
            "status": "ok",
            "cost": {
                "prefix": round(c.prefix, 9),
                "suffix": round(c.suffix, 9),
                "total": round(c.total, 9),
                "suffix_weight": c.suffix_weight,
            },
            "agents": {
                a: {"prefix": list(p.prefix), "suffix": list(p.suffix)}
                for a, p in self.agents.items()
            },
            "product": {"states": self.product_states, "edges": self.product_edges},
            "seconds": round(self.seconds, 4),
            "connectivity": self.connectivity,
            "optimality": self.optimality,
            "lower_bound": round(self.lower_bound, 9),
            "gap": round(self.gap, 9),
            "alignment_cost": round(self.alignment_cost, 9),
            "exact_over": EXACT_OVER,
            "groups": [
                {
                    "agents": list(g.agents),
                    "formula": g.formula,
                    "cost": {
                        "prefix": round(g.cost.prefix, 9),
                        "suffix": round(g.cost.suffix, 9),
                        "total": round(g.cost.total, 9),
                    },
                    "product": {"states": g.product_states, "edges": g.product_edges},
                    "method": g.method,
                    "optimality": g.optimality,
                    "lower_bound": round(g.lower_bound, 9),
                    "gap": round(g.gap, 9),
                }
                for g in self.groups
            ],
            **({"soft": self.soft.to_dict(self.cost)} if self.soft is not None else {}),
        }


__all__ = [
    "EXACT_OVER",
    "AgentPlan",
    "GroupPlan",
    "Joint",
    "PlanCost",
    "TeamPlan",
    "relative_gap",
]
