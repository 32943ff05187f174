"""The reactive half of ``ltlabs plan``, ``ltlabs product --strategy`` and ``ltlabs run`` for a
mission with an ``environment:`` section (issue 18; :mod:`ltlabs.planning.strategy`).

``plan``: every group's strategy (sizes, realizable), then the play against the spec's inputs,
round by round with the inputs of each round; exit 2 with status ``unrealizable``, the group,
its tasks and the counter-strategy table when the environment wins. ``product --strategy``: a
group's strategy as a Spot Mealy machine (HOA, DOT) or JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from ltlabs.errors import LtlabsError, PlanningError

if TYPE_CHECKING:
    from ltlabs.planning.strategy import GroupStrategy, ReactivePlan
    from ltlabs.spec.model import Mission

__all__ = ["format_reactive_plan", "reactive_brief", "run_reactive_plan", "run_strategy"]


def format_reactive_plan(mission: Mission, plan: ReactivePlan) -> str:
    """Strategies, then the play: one row per round with its inputs and where it ends."""
    syn, env = plan.synthesis, mission.environment
    assert syn is not None and env is not None, "a reactive plan of a reactive mission"
    lines = [
        f"{mission.name}: reactive mission, inputs {', '.join(plan.input_names)}"
        + (f"; assume {env.assume}" if env.assume else "")
    ]
    for g in syn.groups:
        r = g.result
        lines.append(
            f"group {','.join(g.agents)}: realizable; formula {r.formula}\n"
            f"  game: parity automaton {r.dpa.num_states()} states, arena {r.arena_states} "
            f"vertices, {r.arena_edges} edges, {len(r.system.targets)} joint regions a round may "
            f"end in; strategy {len(r.machine()[0])} states; moves {r.optimised} "
            f"({r.solves} solves, {r.seconds:.3f} s)"
        )
    how = (
        f"script ({len(env.script)} rounds, then {env.after})"
        if env.mode == "script"
        else f"random (seed {env.seed}, p {', '.join(f'{n}={p:g}' for n, p in env.p)}, "
        f"{env.length} rounds repeated)"
    )
    lines.append(f"play against the inputs drawn by {how}:")
    lines.append(reactive_brief(plan, header=False))
    c = plan.cost
    lines.append(
        f"prefix: {plan.num_prefix_rounds} rounds, then the "
        f"{len(plan.rounds()) - plan.num_prefix_rounds}-round cycle repeats forever"
    )
    lines.append(
        f"cost of the play: prefix {c.prefix:.3f} + {c.suffix_weight:g} × cycle {c.suffix:.3f} "
        f"= {c.total:.3f}"
    )
    lines.append(
        "strategy moves: greedy, least round cost + cost-to-go per decision (docs/reactive.md)"
    )
    lines.append(f"synthesized in {syn.seconds:.3f} s")
    return "\n".join(lines)


def reactive_brief(plan: ReactivePlan, *, header: bool = True) -> str:
    """One line per round: its inputs, then every agent's move."""
    rounds = plan.rounds()
    lines = []
    if header:
        lines.append(
            f"reactive play: {len(rounds)} rounds ({plan.num_prefix_rounds} prefix + "
            f"{len(rounds) - plan.num_prefix_rounds} cycle), inputs {', '.join(plan.input_names)}"
        )
    width = max([len("(none)")] + [len(", ".join(sorted(x))) for x in plan.inputs])
    for k, step in enumerate(rounds):
        ins = ", ".join(sorted(plan.inputs[k])) or "(none)"
        moves = ", ".join(f"{a} {s}→{d}" for a, (s, d) in step.items())
        mark = "  ← cycle" if k == plan.num_prefix_rounds else ""
        lines.append(f"  round {k:>3}: inputs {ins.ljust(width)} | {moves}{mark}")
    return "\n".join(lines)


def run_reactive_plan(args: argparse.Namespace, mission: Mission) -> int:
    from ltlabs.planning.strategy import reactive_plan

    try:
        plan = reactive_plan(mission, time_limit=getattr(args, "time_limit", None))
    except PlanningError as exc:
        if not args.json:
            raise
        print(json.dumps(exc.to_dict(), indent=1, ensure_ascii=False))
        return exc.exit_code
    if args.json:
        print(json.dumps(plan.to_dict(), indent=1, ensure_ascii=False))
    else:
        print(format_reactive_plan(mission, plan))
    return 0


def strategies_of(mission: Mission, agent: str | None = None) -> list[GroupStrategy]:
    """The solved games ``product --strategy`` prints: the group of ``agent``, or every group."""
    from ltlabs.planning.strategy import is_reactive, synthesize

    if not is_reactive(mission):
        raise LtlabsError(
            "--strategy: the spec has no environment: section (a closed mission has a plan, "
            "not a strategy: ltlabs plan)"
        )
    if agent is not None and agent not in mission.agent_names:
        raise LtlabsError(
            f"--agent: no agent named {agent!r} (agents: {', '.join(mission.agent_names)})"
        )
    syn = synthesize(mission)
    return [g for g in syn.groups if agent is None or agent in g.agents]


def run_strategy(args: argparse.Namespace, mission: Mission) -> int:
    if not getattr(args, "strategy", False):
        if getattr(args, "buchi", False):
            return -1  # a task's Büchi automaton: as for any spec
        raise LtlabsError(
            "the spec is reactive (environment:): its groups play games against the inputs, "
            "they do not plan on products; --strategy prints their strategies, --buchi a "
            "task's automaton"
        )
    if args.format == "html":
        raise LtlabsError("--strategy: formats hoa, dot or json (not html)")
    groups = strategies_of(mission, args.agent)
    if args.format == "json":
        data = {
            "groups": [
                {"agents": list(g.agents), "tasks": list(g.tasks), **g.result.to_dict()}
                for g in groups
            ]
        }
        print(json.dumps(data, indent=1, ensure_ascii=False))
        return 0
    for g in groups:
        m = g.result.mealy()
        m.set_name(f"strategy of {','.join(g.agents)}: {g.result.formula}")
        sys.stdout.write(m.to_str("hoa" if args.format == "hoa" else "dot") + "\n")
    return 0
