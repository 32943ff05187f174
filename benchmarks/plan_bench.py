"""Planning benchmark (issue 2 §5, issue 9): product size and planning time.

Large coupled teams (issue 9): the chain and multi-task team families of
:mod:`ltlabs.planning.families`, each planned by ``ltlabs plan --json`` as a whole process (spec
written to a temporary folder), with wall time, peak memory (max RSS of the child), the plan's
optimality, lower bound and relative gap. Targets on 2 cores, ≤ 1 GB: 10 × 6 ≤ 20 s,
16 × 8 ≤ 60 s, 24 × 10 ≤ 120 s.

Cases: one agent on K regions on a ring (K = 20, 100, 200; every pair of regions connected by a
transition) with the tasks patrol-5 (GF r1 & … & GF r5) and visit-8-in-sequence; coupled teams of
3 and 5 agents chained by ``connected_to``, each patrolling two regions. The baseline is what
users have today (ltl_automaton_core, P_MAS_TG): the product built by BFS into a networkx
DiGraph in Python, searched with networkx Dijkstra (one search from the initial state, one per
reachable accepting state for the cycle). Both must find the same optimal cost.

The multi-patrol chain and the must-stay tree families (issue 16) run at the default time limit
with targets ≤ 60 s and ≤ 1 GB at 24 × 10 and a gap ≤ 5 % (the issue's target: met by the
multi-patrol chain, exact at every size; not by the tree, see docs/planning.md, Speed).
``--peer``: ``plan_mission`` end to end against the networkx baseline, and the whole ``ltlabs
plan`` process against its import floor.

Measured 2026-12-21 (issue 16; docs/planning.md, Speed): ``--peer`` at load 7.8, patrol-5
289.3 ms against 41.34 s (143×), visit-8 146.8 ms against 64.10 s (437×); the whole
``ltlabs plan specs/paper_cdc2017.yaml`` process at load 3.5–4.5 (paired medians of 9) 0.328 s
CPU / 0.579 s wall against the floor's 0.199 / 0.316 s + 0.014 s planned: 1.54× CPU, 1.75×
wall (target 1.5×, not met; 2.2× before, when scipy.sparse was imported); tree 24 × 10 at load
4.9: 9,384 against 8,172 (12.9 %, target 5 %, not met).

Run: ``.venv/bin/python benchmarks/plan_bench.py [--large | --peer]``
"""

from __future__ import annotations

import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import networkx as nx
import yaml
from spot import buddy

from ltlabs.abstraction import feasibility_matrix, transition_system
from ltlabs.logic import group_formula, must_stay_pairs, product, team_product, translate
from ltlabs.planning import plan_mission
from ltlabs.planning.families import FAMILIES
from ltlabs.planning.lasso import optimal_lasso
from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

D_BAR = 1.0


def ring_mission(k: int, agents: list[tuple[str, int, tuple[str, ...], str]], d_con: float):
    """K regions of radius 2 on a ring whose neighbours are 8 m apart."""
    rad = 8.0 * k / (2 * math.pi)
    regs = tuple(
        Region(
            f"r{i + 1}",
            (rad * math.cos(2 * math.pi * i / k), rad * math.sin(2 * math.pi * i / k)),
            2.0,
            frozenset({f"r{i + 1}"}),
        )
        for i in range(k)
    )
    ags = tuple(
        AgentSpec(n, RobotSpec(), regs[s].center, (0.0,), d_con, c, task)
        for n, s, c, task in agents
    )
    return Mission("bench", Workspace(rad + 10, 2), regs, ags, planner=PlannerOptions())


def baseline_product(ts, buchi) -> tuple[nx.DiGraph, tuple, set]:
    """The product as users' tools build it: a networkx DiGraph grown by BFS in Python, one
    Büchi edge guard evaluated per (Büchi state, entered region)."""
    aut = buchi.aut
    val = {r: buchi.valuation_bdd(ts.label(r)) for r in ts.states}
    g = nx.DiGraph()
    init = ("init", -1)
    stack = []
    for r in ts.initial:
        for e in aut.out(aut.get_init_state_number()):
            if (e.cond & val[r]) != buddy.bddfalse:
                g.add_edge(init, (r, e.dst), weight=0.0)
                stack.append((r, e.dst))
    seen = set(stack)
    while stack:
        r, q = stack.pop()
        for r2 in ts.states:
            for e in aut.out(q):
                if (e.cond & val[r2]) != buddy.bddfalse:
                    g.add_edge((r, q), (r2, e.dst), weight=ts.cost(r, r2))
                    if (r2, e.dst) not in seen:
                        seen.add((r2, e.dst))
                        stack.append((r2, e.dst))
    accepting = {s for s in seen if buchi.accepting[s[1]]}
    return g, init, accepting


def baseline(ts, buchi, w: float) -> float:
    """networkx: build the product (:func:`baseline_product`), Dijkstra from the initial state,
    and for every reachable accepting state the cheapest cycle through it (one Dijkstra per
    accepting state on the reversed graph)."""
    g, init, accepting = baseline_product(ts, buchi)
    d0 = nx.single_source_dijkstra_path_length(g, init)
    best = math.inf
    rev = g.reverse(copy=False)
    for s in accepting:
        if s not in d0:
            continue
        dist_to_s = nx.single_source_dijkstra_path_length(rev, s)
        cyc = min(
            (g[s][t]["weight"] + dist_to_s[t] for t in g.successors(s) if t in dist_to_s),
            default=math.inf,
        )
        best = min(best, d0[s] + w * cyc)
    return best


def timed(fn, repeat=3):
    best, out = math.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def single(k: int, task_name: str, task: str, run_baseline: bool):
    m = ring_mission(k, [("a1", 0, (), task)], 100.0)
    ts = transition_system(m, "a1", d_bar=D_BAR)
    b = translate(task)
    w = m.planner.suffix_weight

    def plan():
        p = product(ts, b)
        return p, optimal_lasso(p, w)

    sec, (p, lasso) = timed(plan)
    total = lasso.prefix_cost + w * lasso.suffix_cost
    line = (
        f"K={k:4d} {task_name:8s} product {p.num_states:5d} states "
        f"({int(p.accepting.sum()):3d} accepting) {p.num_edges:7d} edges  "
        f"ltlabs {sec * 1e3:8.1f} ms  cost {total:9.2f}"
    )
    if run_baseline:
        bsec, bcost = timed(lambda: baseline(ts, b, w), repeat=1)
        line += f"  | networkx {bsec:7.2f} s  cost {bcost:9.2f}  ({bsec / sec:.0f}x)"
    print(line, flush=True)


def team(n: int, k: int, d_con: float):
    agents = []
    for i in range(n):
        a, b = 2 * i % k, (2 * i + 1) % k
        nxt = (f"a{i + 2}",) if i + 1 < n else ()
        agents.append((f"a{i + 1}", a, nxt, f"GF r{a + 1} & GF r{b + 1}"))
    m = ring_mission(k, agents, d_con)
    d = {a: D_BAR for a in m.agent_names}
    tss = [transition_system(m, a, d_bar=D_BAR) for a in m.agent_names]
    w = m.planner.suffix_weight
    tsec, buchi = timed(lambda: translate(group_formula(m, m.agent_names)), repeat=1)
    pairs = must_stay_pairs(m)
    feas = {p: feasibility_matrix(m, d, *p) for p in pairs}
    bsec, p = timed(lambda: team_product(tss, buchi, feas), repeat=1)
    lsec, lasso = timed(lambda: optimal_lasso(p, w), repeat=1)
    print(
        f"team of {n} on K={k:2d} ({len(pairs)} must-stay pairs, d_con {d_con:g}): Büchi "
        f"{buchi.num_states} states ({tsec:.2f} s in Spot); product {p.num_states} states "
        f"{p.num_edges} edges explored in {bsec:.3f} s, lasso in {lsec:.3f} s: "
        f"{p.num_edges / (bsec + lsec) / 1e6:.1f}·10⁶ product edges/s; cost "
        f"{lasso.prefix_cost + w * lasso.suffix_cost:.2f}",
        flush=True,
    )


#: (family, N, K, target seconds) of issue 9
LARGE = [
    ("chain", 10, 6, 20),
    ("chain", 16, 8, 60),
    ("chain", 24, 10, 120),
    ("team", 10, 6, 20),
    ("team", 16, 8, 60),
    ("team", 24, 10, 120),
    ("multipatrol", 10, 6, 20),
    ("multipatrol", 16, 8, 60),
    ("multipatrol", 24, 10, 60),
    ("tree", 10, 6, 20),
    ("tree", 16, 8, 60),
    ("tree", 24, 10, 60),
]


def whole_process(spec: dict, time_limit: float | None = None) -> tuple[dict, float, float]:
    """``ltlabs plan --json`` on ``spec`` in a child process: (plan JSON, seconds, peak MB)."""
    exe = Path(sys.executable).with_name("ltlabs")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spec.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False))
        cmd = [str(exe), "plan", "--json", str(path)]
        if time_limit is not None:
            cmd += ["--time-limit", str(time_limit)]
        t = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, check=False)
        sec = time.perf_counter() - t
    # RUSAGE_CHILDREN keeps the largest child so far: the cases run in increasing size
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    if out.returncode != 0:
        raise RuntimeError(f"ltlabs plan failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout), sec, peak


def large(time_limit: float | None = None):
    print(
        "large coupled teams, `ltlabs plan --json` as a whole process"
        + (f" (--time-limit {time_limit:g})" if time_limit else " (default time limit)")
    )
    print(
        f"{'family':11s} {'N×K':>6s} {'seconds':>8s} {'target':>7s} {'peak MB':>8s} "
        f"{'cost':>9s} {'lower bound':>12s} {'gap':>6s}  optimality  method"
    )
    for fam, n, k, target in LARGE:
        spec = FAMILIES[fam](n, k)
        try:
            plan, sec, peak = whole_process(spec, time_limit)
        except RuntimeError as exc:
            print(f"{fam:11s} {f'{n}×{k}':>6s}  no plan: {str(exc)[:160]}", flush=True)
            continue
        (g,) = plan["groups"]
        print(
            f"{fam:11s} {f'{n}×{k}':>6s} {sec:8.1f} {target:7d} {peak:8.0f} "
            f"{plan['cost']['total']:9.1f} {plan['lower_bound']:12.1f} "
            f"{100 * plan['gap']:5.1f}%  {plan['optimality']:10s}  {g['method']}",
            flush=True,
        )


def peer_end_to_end():
    """In process, end to end (``plan_mission``: T_i, Spot, product, lasso, shortening, the exact
    pass) against the networkx baseline on the same instance (issue 16: ≥ 100×)."""
    patrol = " & ".join(f"GF r{i}" for i in range(1, 6))
    seq = "F(r1 & F(r2 & F(r3 & F(r4 & F(r5 & F(r6 & F(r7 & F r8)))))))"
    print("plan_mission end to end against the networkx baseline, best of 3 / once")
    for k, name, task in ((200, "patrol-5", patrol), (100, "visit-8", seq)):
        m = ring_mission(k, [("a1", 0, (), task)], 100.0)
        sec, plan = timed(lambda m=m: plan_mission(m, d_bars={"a1": D_BAR}))
        ts = transition_system(m, "a1", d_bar=D_BAR)
        bsec, bcost = timed(
            lambda m=m, ts=ts, task=task: baseline(ts, translate(task), m.planner.suffix_weight),
            repeat=1,
        )
        print(
            f"K={k:4d} {name:8s} ltlabs {sec * 1e3:7.1f} ms cost {plan.cost.total:8.2f} "
            f"({plan.optimality}) | networkx {bsec:6.2f} s cost {bcost:8.2f}  ({bsec / sec:.0f}x)",
            flush=True,
        )


def whole_process_ratio():
    """``ltlabs plan`` as a process against its import floor (``python -c "import numpy, spot,
    pinocchio"``) plus the in-process planning time it prints (issue 16: ≤ 1.5×), best of 3."""
    exe = Path(sys.executable).with_name("ltlabs")
    spec = Path(__file__).resolve().parents[1] / "specs" / "paper_cdc2017.yaml"

    def run(cmd):
        t = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, check=True)
        return time.perf_counter() - t, out.stdout

    floor = min(run([sys.executable, "-c", "import numpy, spot, pinocchio"])[0] for _ in range(3))
    best, inproc = math.inf, 0.0
    for _ in range(3):
        sec, out = run([str(exe), "plan", "--json", str(spec)])
        if sec < best:
            best, inproc = sec, json.loads(out)["seconds"]
    print(
        f"ltlabs plan {spec.name}: {best:.2f} s wall; import floor {floor:.2f} s + planning "
        f"{inproc:.3f} s = {floor + inproc:.2f} s: {best / (floor + inproc):.2f}x (target 1.5x)"
    )


def big_maps():
    """One agent, patrol-5, on K = 1,000 / 5,000 regions of a ring (5 of them labelled in the
    task): the planner's product leaves out moves between regions of one label set."""
    patrol = " & ".join(f"GF r{i}" for i in range(1, 6))
    print("one agent on a large map, patrol-5 (plan_mission end to end, once)")
    for k in (1000, 5000):
        m = ring_mission(k, [("a1", 0, (), patrol)], 100.0)
        sec, plan = timed(lambda m=m: plan_mission(m, d_bars={"a1": D_BAR}), repeat=1)
        print(
            f"K={k:5d}: {sec:6.2f} s, product {plan.product_states:,} states "
            f"{plan.product_edges:,} edges (K² = {k * k:,}), cost {plan.cost.total:.2f}, "
            f"{plan.optimality}",
            flush=True,
        )


def main():
    if "--large" in sys.argv:
        large()
        return
    if "--peer" in sys.argv:
        peer_end_to_end()
        whole_process_ratio()
        return
    large()
    peer_end_to_end()
    whole_process_ratio()
    big_maps()
    patrol = " & ".join(f"GF r{i}" for i in range(1, 6))
    seq = "F(r1 & F(r2 & F(r3 & F(r4 & F(r5 & F(r6 & F(r7 & F r8)))))))"
    print("single agent on a ring (all pairs of regions connected), best of 3")
    for k in (20, 100, 200):
        for name, task in (("patrol-5", patrol), ("visit-8", seq)):
            single(k, name, task, run_baseline=True)
    m = ring_mission(200, [("a1", 0, (), patrol)], 100.0)
    sec, plan = timed(lambda: plan_mission(m, d_bars={"a1": D_BAR}))
    print(
        f"K= 200 patrol-5 end to end (plan_mission: T_i, Spot, product, lasso, shortening): "
        f"{sec * 1e3:.1f} ms, cost {plan.cost.total:.2f} (prefix {plan.cost.prefix:.2f})"
    )
    print("coupled teams chained by connected_to, each agent patrolling two regions")
    team(3, 12, 20.0)
    team(5, 8, 12.0)


if __name__ == "__main__":
    main()
