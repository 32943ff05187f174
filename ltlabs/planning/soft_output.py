"""What ``ltlabs plan`` and ``ltlabs run`` print for a plan with soft tasks
(:mod:`ltlabs.planning.soft`): the warning and exit code of a plan that relaxed hard tasks, and
the verdict and objective lines.
"""

from __future__ import annotations

import sys

from ltlabs.planning.results import TeamPlan

#: Exit code of ``ltlabs plan`` for a plan that violates hard tasks (``min-violation``).
RELAXED_EXIT = 4


def relaxed_exit(plan: TeamPlan, *, note_exit: bool = True) -> int:
    """0, or :data:`RELAXED_EXIT` (after a warning on stderr, saying the exit code when
    ``note_exit``) when the plan relaxed hard tasks."""
    soft = getattr(plan, "soft", None)
    if soft is None or not soft.relaxed:
        return 0
    print(
        f"ltlabs: WARNING: no plan satisfies the hard tasks ({soft.status}); this plan treats "
        "them as soft (planner.on_infeasible: min-violation) and violates "
        + ", ".join(
            f"{v.task.location} by {v.violation:g}"
            for v in soft.verdicts
            if v.task.kind == "hard" and not v.satisfied
        )
        + (f" (exit {RELAXED_EXIT})" if note_exit else ""),
        file=sys.stderr,
    )
    return RELAXED_EXIT


def soft_lines(plan: TeamPlan) -> list[str]:
    """The lines ``ltlabs plan`` and ``ltlabs run`` print for a plan with soft tasks."""
    soft = getattr(plan, "soft", None)
    if soft is None:
        return []
    c = soft.plan_cost
    out = []
    if soft.relaxed:
        out.append(
            f"WARNING: the hard tasks are {soft.status}; planned with them treated as soft "
            f"(planner.on_infeasible: min-violation): {soft.reason}"
        )
    for v in soft.verdicts:
        what = "hard (relaxed)" if v.task.kind == "hard" else "soft"
        if v.satisfied:
            out.append(f"{v.task.subject}: {what}: satisfied  ({v.task.text})")
        else:
            out.append(
                f"{v.task.subject}: {what}: violated, violation {v.violation:g} = "
                f"{v.prefix:g} prefix flips + {c.suffix_weight:g} × {v.cycle:g} cycle flips "
                f"({v.task.text})"
            )
    out.append(
        f"objective: plan cost {c.total:.3f} + soft_weight {soft.weight:g} × violation "
        f"{soft.violation:g} = {plan.cost.total:.3f}"
    )
    return out


__all__ = ["RELAXED_EXIT", "relaxed_exit", "soft_lines"]
