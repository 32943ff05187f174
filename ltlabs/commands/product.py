"""``ltlabs product SPEC [--agent A] [--buchi] --format {hoa,dot,json}``: print an automaton.

With ``--agent``: T_i ⊗ B_i of that agent alone (its own task; connectivity is a team matter).
Without: the product each group plans on (one automaton per group; HOA and DOT print them one
after the other, JSON as ``{"groups": [...]}``). With ``--buchi``: the task's Büchi automaton
B_i alone, as Spot translates it (``--agent A``: agent A's task; without: the team task), in
Spot's own HOA or DOT, or as JSON (states, initial state, accepting states, edges with guards).
"""

from __future__ import annotations

import argparse
import difflib
import json
from typing import TYPE_CHECKING

from ltlabs.abstraction import transition_system
from ltlabs.abstraction.actions import planning_mission
from ltlabs.errors import LtlabsError
from ltlabs.logic import product, translate
from ltlabs.planning import d_bars_of, group_product, groups_of

if TYPE_CHECKING:
    from ltlabs.logic.buchi import Buchi
    from ltlabs.logic.product import Product
    from ltlabs.spec.model import Mission

__all__ = ["buchi_of", "products_of", "run_product"]

#: Products printed at most this large: every feasible joint region is a successor of every
#: product state, so n joint regions mean ≥ n² edges per Büchi state (≈ 40 bytes of text each).
EXPORT_MAX_JOINT = 1_500
EXPORT_MAX_EDGES = 2_000_000


def products_of(mission: Mission, agent: str | None = None) -> list[Product]:
    """The products ``ltlabs product`` prints."""
    d_bars = d_bars_of(mission)
    mission = planning_mission(mission)  # actions: the sites π@a (ltlabs.abstraction.actions)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if agent is not None:
        _agent_named(mission, agent)
        task = mission.agent(agent).task or "true"
        return [product(tss[agent], translate(task, location=f"agents.{agent}.task"))]
    from ltlabs.planning.large import joint_count

    out = []
    for g in groups_of(mission):
        n = joint_count(mission, g, d_bars) if len(g) > 1 else len(mission.region_names)
        if n > EXPORT_MAX_JOINT:
            raise LtlabsError(
                f"the product of the group {', '.join(g)} has {n:,.0f} feasible joint regions, "
                f"so at least {n * n:,.0f} edges per Büchi state, more than {EXPORT_MAX_JOINT:,} "
                f"joint regions / {EXPORT_MAX_EDGES:,} edges are printed: use --agent A for one "
                f"agent's product (the planner does not build this product either)"
            )
        p = group_product(mission, g, tss, d_bars)
        if p.num_edges > EXPORT_MAX_EDGES:
            raise LtlabsError(
                f"the product of the group {', '.join(g)} has {p.num_states:,} states and "
                f"{p.num_edges:,} edges, more than {EXPORT_MAX_EDGES:,} edges are printed: use "
                f"--agent A for one agent's product"
            )
        out.append(p)
    return out


def buchi_of(mission: Mission, agent: str | None = None) -> Buchi:
    """The Büchi automaton of ``agent``'s task, or of the team task when ``agent`` is None."""
    if agent is not None:
        _agent_named(mission, agent)
        return translate(mission.agent(agent).task or "true", location=f"agents.{agent}.task")
    if mission.team_task is None:
        raise LtlabsError("--buchi: the spec has no team_task; name an agent with --agent A")
    return translate(mission.team_task, location="team_task")


def _agent_named(mission: Mission, agent: str) -> None:
    if agent not in mission.agent_names:
        near = difflib.get_close_matches(agent, mission.agent_names, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        names = ", ".join(mission.agent_names)
        raise LtlabsError(f"--agent: no agent named {agent!r}{hint} (agents: {names})")


def _print_buchi(b: Buchi, fmt: str) -> None:
    if fmt == "json":
        data = {
            "formula": b.formula,
            "aps": list(b.aps),
            "states": b.num_states,
            "initial": b.init,
            "accepting": [int(q) for q in b.accepting.nonzero()[0]],
            "edges": [{"src": s, "guard": g, "dst": d} for s, g, d in b.edges()],
        }
        print(json.dumps(data, indent=1, ensure_ascii=False))
    else:
        print(b.aut.to_str(fmt), end="\n")


def run_product(args: argparse.Namespace) -> int:
    from ltlabs.commands.check import load_valid

    mission = load_valid(args.spec)
    if getattr(args, "strategy", False) or mission.environment is not None:  # issue 18
        from ltlabs.commands.reactive import run_strategy

        rc = run_strategy(args, mission)
        if rc >= 0:
            return rc
    if args.format == "html":  # drawings of B_i and T_i ⊗ B_i with the plan's lasso
        from ltlabs.report.automata import product_html

        print(product_html(mission, args.agent), end="")
        return 0
    if getattr(args, "buchi", False):
        _print_buchi(buchi_of(mission, args.agent), args.format)
        return 0
    prods = products_of(mission, args.agent)
    if args.format == "hoa":
        print("".join(p.to_hoa() for p in prods), end="")
    elif args.format == "dot":
        print("".join(p.to_dot() for p in prods), end="")
    else:
        data = prods[0].to_dict() if args.agent else {"groups": [p.to_dict() for p in prods]}
        print(json.dumps(data, indent=1, ensure_ascii=False))
    return 0
