"""Speed of plan execution: robot kind × team size, per-RHS cost and real-time factor.

Scenarios: the paper's example (specs/paper_cdc2017.yaml, both transitions, planned by
``plan_mission``); generated swaps: pairs of agents, each pair with its two regions A_k, B_k on a
grid of bands (up to 4 pairs a band), every agent crossing to the other region and back (two
rounds); each pair must stay connected, every agent senses its neighbours' columns. Robot kinds:
the paper's agent (2, 6, 12, 24 and 100 agents), planar arms of 2 and 3 links, a 3-joint spatial
arm in a 3-D workspace, and TIAGo (``tiago_no_hand.urdf`` of example-robot-data; skipped with a
note when that package is missing: ``pip install ltlabs[robots]``).

Printed per scenario: agents, rounds, simulated s, wall s and CPU s of ``execute`` (goals,
integration, monitors, trace), RHS evaluations, µs per RHS (wall inside the right-hand side),
real-time factors simulated / wall and simulated / CPU (the CPU figure moves less with the load
of a shared machine) and status. Targets (issue 7): paper team ≤ 100 µs per RHS; 24 paper agents
≥ 10× real time; 100 paper agents ≥ 1×; every robot kind ≥ 2× on a two-agent swap.

    .venv/bin/python benchmarks/sim_bench.py [--quick] [--only NAME] [--method M] [--rhs] [--aba]

``--quick``: the paper spec, the 2-agent swaps of every kind with one round, 24 agents with one
round (no 100-agent run). ``--only``: run the scenarios whose name contains NAME. ``--rhs``:
instead of running, the CPU µs of one right-hand side (compiled kernel, plant, ABA) at each
scenario's start state, next to the numpy reference controller evaluation alone. ``--aba``:
interleaved in one process, the team's forward dynamics as one Pinocchio call per agent against
the team model's call (``ltlabs/robots/team_model.py``), alone and inside the RHS.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

from ltlabs.planning import plan_mission
from ltlabs.robots.team import build_team
from ltlabs.sim import execute
from ltlabs.spec import load_mission
from ltlabs.spec.model import (
    AgentSpec,
    ControllerOptions,
    LinkSpec,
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

PAPER = RobotSpec()
PLANAR2 = RobotSpec(model="planar_arm", links=(LinkSpec(0.6, 1.0, 0.06), LinkSpec(0.5, 0.5, 0.05)))
PLANAR3 = RobotSpec(
    model="planar_arm",
    links=(LinkSpec(0.5, 1.0, 0.06), LinkSpec(0.4, 0.6, 0.05), LinkSpec(0.3, 0.4, 0.04)),
)
SPATIAL = RobotSpec(
    model="spatial_arm",
    links=(LinkSpec(0.4, 2.0, 0.06), LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.4, 0.5, 0.04)),
)


class RoundPlan:
    """A fixed list of rounds with the planner's interface (``rounds()``, prefix length)."""

    def __init__(self, rounds):
        self._rounds = rounds
        self.num_prefix_rounds = len(rounds)

    def rounds(self):
        return self._rounds


def tiago_spec() -> RobotSpec | None:
    """TIAGo without hand from example-robot-data, or None if the package is not installed."""
    from ltlabs.spec.packages import resolve_example

    try:
        urdf = resolve_example("tiago_no_hand")
    except LookupError:  # example-robot-data missing: the row says so
        return None
    return RobotSpec(model="urdf", urdf=str(urdf))


def swap_scenario(n_agents: int, robot: RobotSpec = PAPER, *, dim=2, rounds=2, d_con=None):
    """n_agents/2 pairs on a grid of bands; pair k has regions A_k (up) and B_k (down) and
    starts with u_k in A_k, d_k in B_k (offset sideways so they pass). Region radius, spacing
    and sensing radius grow with the robot's d̄_B."""
    probe = Mission(
        "probe",
        Workspace(100.0, dim),
        (Region("p", (0.0,) * dim, 50.0, frozenset({"p"})),),
        (AgentSpec("p", robot, (0.0, 0.0), (), 10.0),),
    )
    probe_team = build_team(probe)
    d_B, n_joints = probe_team.d_B[0], probe_team.n[0] - 2
    # first joint turned so the pair's links point away from each other (the paper agent's
    # scenario of earlier versions: −1.2 and 1.9 rad), the others at 0
    turn = n_joints and robot.model != "urdf"
    ju = (-1.2,) + (0.0,) * (n_joints - 1) if turn else ()
    jd = (1.9,) + (0.0,) * (n_joints - 1) if turn else ()
    z = (robot.base_height,) if dim == 3 else ()
    r = max(2.5, d_B + 1.5)
    h = r + d_B + 0.5  # A_k, B_k centres 2h apart: disjoint with a margin of 2 d̄_B + 1 m
    spacing = max(8.0, 2 * r + 2 * d_B + 1.0)
    band = 2 * h + spacing
    d_con = d_con or max(12.0, 2 * h + 4.0)
    pairs = n_agents // 2
    bands = math.ceil(pairs / 4)
    cols = math.ceil(pairs / bands)
    cells = [(b, c) for b in range(bands) for c in range(cols)][:pairs]
    off = min(0.8, r - d_B - 0.3)
    regions, agents = [], []
    for k, (b, c) in enumerate(cells):
        x = (c - (cols - 1) / 2) * spacing
        y = (b - (bands - 1) / 2) * band
        regions.append(Region(f"A{k}", (x, y + h, *z), r, frozenset({f"A{k}"})))
        regions.append(Region(f"B{k}", (x, y - h, *z), r, frozenset({f"B{k}"})))
        agents.append(AgentSpec(f"u{k}", robot, (x - off, y + h), ju, d_con, (f"d{k}",)))
        agents.append(AgentSpec(f"d{k}", robot, (x + off, y - h), jd, d_con, (f"u{k}",)))
    far = max(math.hypot(abs(reg.center[0]) + r, abs(reg.center[1]) + r) for reg in regions)
    mission = Mission(
        name=f"swap-{n_agents}",
        workspace=Workspace(far + 2 * d_B + 2.0, dim),
        regions=tuple(regions),
        agents=tuple(agents),
        controller=ControllerOptions(),
        simulation=SimulationOptions(
            friction=tuple((a.name, FRICTION) for a in agents), max_time_per_round=120.0
        ),
    )
    there, back = {}, {}
    for k in range(pairs):
        there[f"u{k}"], there[f"d{k}"] = (f"A{k}", f"B{k}"), (f"B{k}", f"A{k}")
        back[f"u{k}"], back[f"d{k}"] = (f"B{k}", f"A{k}"), (f"A{k}", f"B{k}")
    return mission, RoundPlan([there, back][:rounds])


def run(name, mission, plan, method):
    if method:
        mission = dataclasses.replace(
            mission, simulation=dataclasses.replace(mission.simulation, method=method)
        )
    build_team(mission)  # robot models (URDF fitting) are built once per process, not timed
    t0, c0 = time.perf_counter(), time.process_time()
    trace = execute(mission, plan)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = sum(r.duration for r in trace.rounds)
    evals = sum(r.rhs_evaluations for r in trace.rounds)
    rhs_s = sum(r.rhs_seconds for r in trace.rounds)
    status = "ok" if trace.violation is None else f"{trace.violation.guarantee}"
    status = next((r.status for r in trace.rounds if r.status != "ok"), status)
    rounds = " + ".join(f"{r.duration:.1f}" for r in trace.rounds)
    print(
        f"{name:<16} {len(mission.agents):>3} {len(trace.rounds):>3} {sim:>8.1f} {wall:>8.2f} "
        f"{cpu:>8.2f} {evals:>8d} {1e6 * rhs_s / max(evals, 1):>8.0f} {sim / wall:>7.2f}x "
        f"{sim / cpu:>7.2f}x  {status:<12} "
        f"rounds {rounds} s",
        flush=True,
    )
    return trace


def rhs_cost(name, mission, plan, repeats=1000):
    """CPU µs of one right-hand side (``TeamODE``, compiled controller kernel + plant) and of the
    numpy reference evaluation of the controller (``evaluate_reference``) at the start state of
    the first round, with small random velocities (median of 5 blocks)."""
    import numpy as np

    from ltlabs.control import TeamController
    from ltlabs.sim.dynamics import TeamODE

    team = build_team(mission)
    ctrl = TeamController(team)
    rnd = plan.rounds()[0]  # {agent: (from, to)}: the avoided regions of the first round
    ctrl.start_round(
        ctrl.round_setup(None, {a: v[0] for a, v in rnd.items()}, {a: v[1] for a, v in rnd.items()})
    )
    q = np.concatenate(team.start_configurations())
    v = np.random.default_rng(0).normal(scale=0.1, size=q.size)
    y = np.concatenate([q, v, np.zeros(team.N)])
    ode = TeamODE(ctrl, np.zeros(team.N))
    qs, vs = team.split(q), team.split(v)
    c0 = np.zeros(team.N)

    def per_call(f, n):
        f()
        blocks = []
        for _ in range(5):
            t = time.process_time()
            for _ in range(n):
                f()
            blocks.append((time.process_time() - t) / n * 1e6)
        return sorted(blocks)[2]

    states = [y + 1e-12 * k for k in range(repeats)]  # distinct states: no cache hit
    it = iter(states * 6)
    kernel = per_call(lambda: ode(0.0, next(it)), repeats)
    sys.path.insert(0, str(ROOT / "tests" / "control"))  # the numpy law is the tests' oracle
    from reference_law import evaluate_reference

    ref = per_call(lambda: evaluate_reference(ctrl, qs, vs, c0), max(20, repeats // 20))
    print(f"{name:<16} {team.N:>3}  RHS {kernel:>9.1f} µs   numpy controller alone {ref:>9.1f} µs")


def aba_ab(name, mission, plan, blocks=15):
    """Interleaved A/B in one process (CPU µs, median of ``blocks`` alternating blocks): the
    forward dynamics as one ``pin.aba`` per agent (the loop ``TeamODE`` had before the team
    model) against the team model's call (``Team.dynamics``), and the whole right-hand side with
    each, at the start state of the first round."""
    import numpy as np
    import pinocchio as pin

    from ltlabs.control import TeamController
    from ltlabs.sim.dynamics import TeamODE

    team = build_team(mission)
    ctrl = TeamController(team)
    rnd = plan.rounds()[0]
    ctrl.start_round(
        ctrl.round_setup(None, {a: v[0] for a, v in rnd.items()}, {a: v[1] for a, v in rnd.items()})
    )
    q = np.concatenate(team.start_configurations())
    v = np.random.default_rng(0).normal(scale=0.1, size=q.size)
    y = np.concatenate([q, v, np.zeros(team.N)])
    nq = team.nq
    per_agent = [
        (r.model, r.data, slice(int(a), int(b)))
        for r, a, b in zip(team.robots, team.q_off[:-1], team.q_off[1:], strict=True)
    ]

    class PerAgent:
        def __init__(self):
            self.out = np.empty(nq)

        def forward_dynamics(self, qq, vv, tau):
            for model, data, sl in per_agent:
                self.out[sl] = pin.aba(model, data, qq[sl], vv[sl], tau[sl])
            return self.out

    loop = PerAgent()
    before = TeamODE(ctrl, np.zeros(team.N))
    before._forward = loop.forward_dynamics
    after = TeamODE(ctrl, np.zeros(team.N))
    tau = np.random.default_rng(1).normal(size=nq)
    qv = (y[:nq], y[nq : 2 * nq], tau)
    cases = {
        "ABA per agent": lambda: loop.forward_dynamics(*qv),
        "team ABA": lambda: team.dynamics.forward_dynamics(*qv),
        "RHS per-agent ABA": lambda: before(0.0, y),
        "RHS team ABA": lambda: after(0.0, y),
    }
    n = max(50, 40000 // max(team.N, 1))
    times = {k: [] for k in cases}
    for f in cases.values():
        f()
    for _ in range(blocks):
        for k, f in cases.items():
            t = time.process_time()
            for _ in range(n):
                f()
            times[k].append((time.process_time() - t) / n * 1e6)
    shown = "   ".join(f"{k} {sorted(x)[len(x) // 2]:.1f} µs" for k, x in times.items())
    print(f"{name:<16} {team.N:>3}  {shown}", flush=True)


def scenarios(quick: bool):
    """(name, thunk returning (mission, plan)) in the order they run."""
    r = 1 if quick else 2
    out = [
        (
            "paper_cdc2017",
            lambda: (
                (m := load_mission(ROOT / "specs" / "paper_cdc2017.yaml")),
                plan_mission(m),
            ),
        ),
        ("paper-2", lambda: swap_scenario(2, PAPER, rounds=r)),
        ("planar_arm2-2", lambda: swap_scenario(2, PLANAR2, rounds=r)),
        ("planar_arm3-2", lambda: swap_scenario(2, PLANAR3, rounds=r)),
        ("spatial_arm-3d-2", lambda: swap_scenario(2, SPATIAL, dim=3, rounds=r)),
        ("tiago-3d-2", lambda: (s := tiago_spec()) and swap_scenario(2, s, dim=3, rounds=r)),
    ]
    sizes = (24,) if quick else (6, 12, 24, 100)
    out += [(f"paper-{n}", lambda n=n: swap_scenario(n, PAPER, rounds=r)) for n in sizes]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default=None, help="solve_ivp method (default: the mission's)")
    ap.add_argument("--only", default=None, help="run the scenarios whose name contains this")
    ap.add_argument("--quick", action="store_true", help="one round, no 100-agent run")
    ap.add_argument(
        "--rhs",
        action="store_true",
        help="per-RHS CPU µs at the start state (kernel) against the numpy controller",
    )
    ap.add_argument(
        "--aba",
        action="store_true",
        help="interleaved A/B: per-agent ABA calls against the team model's (and the RHS)",
    )
    args = ap.parse_args(argv)
    if args.aba or args.rhs:
        measure = aba_ab if args.aba else rhs_cost
        for name, make in scenarios(args.quick):
            if args.only and args.only not in name:
                continue
            made = make()
            if made:
                measure(name, *made)
        return 0
    print(
        f"{'scenario':<16} {'N':>3} {'rnd':>3} {'sim [s]':>8} {'wall [s]':>8} {'cpu [s]':>8} "
        f"{'rhs':>8} {'µs/rhs':>8} {'rt wall':>8} {'rt cpu':>8}  status"
    )
    for name, make in scenarios(args.quick):
        if args.only and args.only not in name:
            continue
        made = make()
        if not made:
            print(f"{name:<16} skipped: example-robot-data is not installed (ltlabs[robots])")
            continue
        run(name, *made, args.method)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
