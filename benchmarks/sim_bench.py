"""Speed of plan execution: wall time, simulated time and right-hand-side evaluations.

Scenarios: the paper's example (specs/paper_cdc2017.yaml, both transitions, planned by
``plan_mission``) and generated teams of 6, 12 and 24 paper agents: pairs of agents, each pair
with its two regions A_k, B_k 8 m apart, on a grid of bands (up to 4 pairs a band), swap regions
twice; each pair must stay connected, every agent senses its neighbours' columns (d_con = 12 m).
Targets (issue 4 §5): the paper spec in ≤ 5 s wall; 24 agents at ≥ 1× real time.

    .venv/bin/python benchmarks/sim_bench.py [--method RK45] [--only paper|6|12|24]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.spec import load_mission
from ltlabs.spec.model import (
    AgentSpec,
    ControllerOptions,
    Mission,
    Region,
    RobotSpec,
    SimulationOptions,
    Workspace,
)

ROOT = Path(__file__).resolve().parents[1]

# True c_i of Assumption 1 in the generated scenarios. The bound is c_i ‖q_i‖ ‖q̇_i‖ with q_i
# measured from the workspace centre: agents 20 m out feel ~3× the friction of the paper's agents
# (‖q‖ ≈ 6 m) at the same c_i, so c_i = 0.2 gives them about the paper's damping.
FRICTION = 0.2


class RoundPlan:
    """A fixed list of rounds with the planner's interface (``rounds()``, prefix length)."""

    def __init__(self, rounds):
        self._rounds = rounds
        self.num_prefix_rounds = len(rounds)

    def rounds(self):
        return self._rounds


def swap_scenario(n_agents: int, *, spacing=8.0, h=4.0, band=16.0, r=2.5, d_con=12.0):
    """n_agents/2 pairs on a grid of bands; pair k has regions A_k = (x, y_b + h) and
    B_k = (x, y_b − h) and starts with u_k in A_k, d_k in B_k (offset sideways so they pass)."""
    pairs = n_agents // 2
    bands = math.ceil(pairs / 4)
    cols = math.ceil(pairs / bands)
    cells = [(b, c) for b in range(bands) for c in range(cols)][:pairs]
    regions, agents = [], []
    for k, (b, c) in enumerate(cells):
        x = (c - (cols - 1) / 2) * spacing
        y = (b - (bands - 1) / 2) * band
        regions.append(Region(f"A{k}", (x, y + h), r, frozenset({f"A{k}"})))
        regions.append(Region(f"B{k}", (x, y - h), r, frozenset({f"B{k}"})))
        agents.append(AgentSpec(f"u{k}", RobotSpec(), (x - 0.8, y + h), (-1.2,), d_con, (f"d{k}",)))
        agents.append(AgentSpec(f"d{k}", RobotSpec(), (x + 0.8, y - h), (1.9,), d_con, (f"u{k}",)))
    far = max(math.hypot(abs(reg.center[0]) + r, abs(reg.center[1]) + r) for reg in regions)
    r0 = far + 4.0
    mission = Mission(
        name=f"swap-{n_agents}",
        workspace=Workspace(r0, 2),
        regions=tuple(regions),
        agents=tuple(agents),
        controller=ControllerOptions(),
        simulation=SimulationOptions(
            friction=tuple((a.name, FRICTION) for a in agents), max_time_per_round=120.0
        ),
    )
    there = {}
    back = {}
    for k in range(pairs):
        there[f"u{k}"], there[f"d{k}"] = (f"A{k}", f"B{k}"), (f"B{k}", f"A{k}")
        back[f"u{k}"], back[f"d{k}"] = (f"B{k}", f"A{k}"), (f"A{k}", f"B{k}")
    return mission, RoundPlan([there, back])


def run(name, mission, plan, method):
    if method:
        mission = dataclasses.replace(
            mission, simulation=dataclasses.replace(mission.simulation, method=method)
        )
    t0 = time.perf_counter()
    trace = execute(mission, plan)
    wall = time.perf_counter() - t0
    sim = sum(r.duration for r in trace.rounds)
    evals = sum(r.rhs_evaluations for r in trace.rounds)
    status = "ok" if trace.violation is None else f"{trace.violation.guarantee}"
    rounds = " + ".join(f"{r.duration:.1f}" for r in trace.rounds)
    print(
        f"{name:<14} {len(mission.agents):>3} {len(trace.rounds):>3} {sim:>9.1f} {wall:>8.2f} "
        f"{evals:>8d} {sim / wall:>8.1f}x  {status:<8} rounds {rounds} s",
        flush=True,
    )
    return trace


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default=None, help="solve_ivp method (default: the mission's)")
    ap.add_argument("--only", default=None, help="paper, 6, 12 or 24")
    args = ap.parse_args(argv)
    print(
        f"{'scenario':<14} {'N':>3} {'rnd':>3} {'sim [s]':>9} {'wall [s]':>8} "
        f"{'rhs':>8} {'speed':>9}  status"
    )
    if args.only in (None, "paper"):
        m = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
        run("paper_cdc2017", m, plan_mission(m), args.method)
    for n in (6, 12, 24):
        if args.only in (None, str(n)):
            m, plan = swap_scenario(n)
            run(f"swap-{n}", m, plan, args.method)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
