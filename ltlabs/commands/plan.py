"""``ltlabs plan SPEC [--json] [--time-limit S]``: a connectivity-feasible team plan, optimal or
with a lower bound and gap.

Exit codes: 0 a plan was found; 1 invalid spec; 2 no plan exists (status ``unsatisfiable`` or
``infeasible``, with the diagnosis); 4 a plan that violates hard tasks, planned with them as soft
(``planner.on_infeasible: min-violation``, warned on stderr); 130 interrupted (handled by
:mod:`ltlabs.cli`).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ltlabs.errors import PlanningError
from ltlabs.planning import TeamPlan, plan_mission
from ltlabs.planning.planner import EXACT_OVER
from ltlabs.planning.soft import relaxed_exit, soft_lines
from ltlabs.spec.model import Mission

__all__ = ["format_plan", "run_plan"]


def _load(path: str) -> Mission:
    """Load and validate; fatal checks raise, the others are warnings on stderr."""
    from ltlabs.commands.check import load_valid

    return load_valid(path)


def format_plan(mission: Mission, plan: TeamPlan) -> str:
    """The readable table: one row per team state, each agent's region and F_i (the regions of
    its must-stay neighbours, paper eq. (TS)); rows after the prefix are one suffix cycle."""
    agents = list(plan.agents)
    states = plan.states()
    n_pre = plan.num_prefix_rounds

    def cell(a: str, st: dict[str, str]) -> str:
        f = plan.F(a, st)
        return st[a] + (f"  F=({','.join(f)})" if f else "")

    rows = [["round", "", *agents]]
    for k, st in enumerate(states):
        part = "start" if k == 0 else ("prefix" if k <= n_pre else "suffix")
        rows.append([str(k), part, *(cell(a, st) for a in agents)])
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = [
        f"{mission.name}: {'optimal ' if plan.optimality == 'exact' else ''}team plan "
        f"({len(agents)} agent{'s' if len(agents) != 1 else ''}, {len(plan.groups)} "
        f"group{'s' if len(plan.groups) != 1 else ''}, connectivity: {plan.connectivity})"
    ]
    for r in rows:
        lines.append("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)).rstrip())
    n_suf = len(states) - 1 - n_pre
    span = f"round {n_pre + 1}" if n_suf == 1 else f"rounds {n_pre + 1}–{n_pre + n_suf}"
    lines.append(
        f"prefix: {n_pre} round{'s' if n_pre != 1 else ''}, then the {n_suf}-round suffix "
        f"({span}) repeats forever"
    )
    c = plan.cost if plan.soft is None else plan.soft.plan_cost  # soft: the objective below
    lines.append(
        f"cost: prefix {c.prefix:.3f} + {c.suffix_weight:g} × suffix {c.suffix:.3f} = {c.total:.3f}"
    )
    lines.append(_optimality_line(plan, len(states) - 1 - n_pre))
    lines += _group_lines(plan)
    lines += soft_lines(plan)  # soft tasks: ltlabs.planning.soft
    lines.append(f"planned in {plan.seconds:.3f} s")
    return "\n".join(lines)


def _optimality_line(plan: TeamPlan, n_suf: int) -> str:
    """What the plan's label claims: exact, or bounded with the lower bound, the gap and why."""
    of = "" if plan.soft is None else " of the objective"
    if plan.optimality == "exact":
        return (
            f"optimality{of}: exact (lower bound {plan.lower_bound:.3f}, gap 0; optimal over "
            f"{EXACT_OVER})"
        )
    why = []
    over = ",".join(a for g in plan.groups if g.optimality != "exact" for a in g.agents)
    if over:
        why.append(f"not proven optimal for {over} within the time limit or the search budget")
    if plan.alignment_cost > 0:
        why.append(
            f"aligning the groups' cycles to one suffix of {n_suf} rounds "
            f"costs {plan.alignment_cost:.3f} more than the groups' own plans"
        )
    return (
        f"optimality{of}: bounded (lower bound {plan.lower_bound:.3f}, gap "
        f"{100 * plan.gap:.1f} %; {'; '.join(why)})"
    )


def _group_lines(plan: TeamPlan) -> list[str]:
    """One line per coupled group: its formula, how it was searched, its cost and label."""
    lines = []
    what = "cost" if plan.soft is None else "objective"
    for g in plan.groups:
        if g.method == "anytime":
            how = f"anytime search on the agents' own products, {g.product_states} states"
        else:
            how = f"product {g.product_states} states, {g.product_edges} edges"
        lines.append(
            f"group {','.join(g.agents)}: {g.formula}  ({how}; {what} {g.cost.total:.3f}, "
            f"{g.optimality}, lower bound {g.lower_bound:.3f})"
        )
    return lines


#: what plan prints without --torques: the prediction needs the compiled controller (numba and
#: its cached kernels cost ≈ 1 s of start-up, several times a small plan's whole process)
TORQUES_HINT = (
    "predicted start torques: not computed (ltlabs check, or plan --torques; loads the compiled "
    "controller)"
)


def _start_torques(
    mission: Mission, plan: TeamPlan, wanted: bool
) -> tuple[str, dict[str, Any] | None]:
    """The predicted start torques of the plan's first moving round when ``wanted``."""
    if not wanted:
        return TORQUES_HINT, None
    from ltlabs.commands.check import start_torques

    return start_torques(mission, plan)  # the controller at the first round's start


def run_plan(args: argparse.Namespace) -> int:
    mission = _load(args.spec)
    if getattr(mission, "environment", None) is not None:  # reactive: a strategy (issue 18)
        from ltlabs.commands.reactive import run_reactive_plan

        return run_reactive_plan(args, mission)
    try:
        plan = plan_mission(mission, time_limit=getattr(args, "time_limit", None))
    except PlanningError as exc:
        if not args.json:
            raise
        print(json.dumps(exc.to_dict(), indent=1, ensure_ascii=False))
        return exc.exit_code
    text, item = _start_torques(mission, plan, getattr(args, "torques", False))
    if args.json:
        extra = {} if item is None else {"start_torques": item}
        print(json.dumps({**plan.to_dict(), **extra}, indent=1, ensure_ascii=False))
    else:
        print(format_plan(mission, plan))
        print(text)
    return relaxed_exit(plan)  # 4: hard tasks violated under on_infeasible: min-violation
