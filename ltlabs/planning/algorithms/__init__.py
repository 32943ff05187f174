"""The planner-algorithm seam: how one coupled group is planned.

Every algorithm is one module of this package that calls :func:`register` at import; the
package imports all of its modules the first time an algorithm is looked up, so a new
algorithm is **one file here plus its test** (docs/planning.md, "Adding a planner algorithm").
For each group the planner takes the registered algorithms in increasing ``order`` and runs the
first whose ``applies(problem)`` holds; an algorithm that finds, once started, that it cannot
handle the group after all raises :class:`NotApplicable` and the next one is tried.
``plan_mission(..., algorithm=NAME)`` runs only that one (tests force a path this way).

An algorithm returns a :class:`~ltlabs.planning.results.GroupPlan` whose ``method`` is its
name, whose plan is valid (every agent's word accepted, every round feasible and placeable)
and whose ``optimality``, ``lower_bound`` and ``gap`` are true (``"exact"`` only when no
region lasso of the group costs less; the bound admissible).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass

from ltlabs.planning.problem import GroupProblem
from ltlabs.planning.results import GroupPlan


class NotApplicable(Exception):
    """Raised by an algorithm that cannot plan the group after all: the next one is tried."""


@dataclass(frozen=True)
class Algorithm:
    """A registered algorithm: ``name`` (the ``method`` of its plans), ``order`` (smaller first),
    ``applies`` and ``plan``."""

    name: str
    order: int
    applies: Callable[[GroupProblem], bool]
    plan: Callable[[GroupProblem], GroupPlan]
    summary: str


_REGISTRY: dict[str, Algorithm] = {}
_loaded = False


def register(
    name: str, *, order: int, applies: Callable[[GroupProblem], bool], summary: str
) -> Callable[[Callable[[GroupProblem], GroupPlan]], Callable[[GroupProblem], GroupPlan]]:
    """Decorator registering ``plan(problem) -> GroupPlan`` as the algorithm ``name``."""

    def deco(fn: Callable[[GroupProblem], GroupPlan]) -> Callable[[GroupProblem], GroupPlan]:
        if name in _REGISTRY and _REGISTRY[name].plan is not fn:
            raise ValueError(f"planner algorithm {name!r} is registered twice")
        _REGISTRY[name] = Algorithm(name, order, applies, fn, summary)
        return fn

    return deco


def algorithms() -> list[Algorithm]:
    """Every registered algorithm, in the order the planner tries them."""
    global _loaded
    if not _loaded:
        for mod in pkgutil.iter_modules(__path__):
            importlib.import_module(f"{__name__}.{mod.name}")
        _loaded = True
    return sorted(_REGISTRY.values(), key=lambda a: (a.order, a.name))


def plan_group(problem: GroupProblem, algorithm: str | None = None) -> GroupPlan:
    """The group's plan by the first registered algorithm that applies (or by ``algorithm``)."""
    known = algorithms()
    if algorithm is not None:
        chosen = [a for a in known if a.name == algorithm]
        if not chosen:
            names = ", ".join(a.name for a in known)
            raise ValueError(f"unknown planner algorithm {algorithm!r} (known: {names})")
        return chosen[0].plan(problem)
    for alg in known:
        if alg.applies(problem):
            try:
                return alg.plan(problem)
            except NotApplicable:
                continue
    raise RuntimeError(f"no planner algorithm applies to the group {', '.join(problem.agents)}")


__all__ = [
    "Algorithm",
    "GroupProblem",
    "NotApplicable",
    "algorithms",
    "plan_group",
    "register",
]
