"""Every robot kind with the spec's defaults: simulated and wall time, RHS count, integrator,
stiffness at the round start, peak ‖τ‖ and min β (issue 7 item 1), and the Spot verdict of the
executed run (issue 15).

    .venv/bin/python benchmarks/robot_kinds_bench.py [SPEC ...] [--method M] [--max-time T]
    .venv/bin/python benchmarks/robot_kinds_bench.py --issue15   # the plausible missions

Default specs: specs/planar_arms.yaml, specs/spatial_arms_3d.yaml, specs/tiago.yaml and the
paper's; ``--issue15``: the missions of issue 15 (spatial arms crossing from the sensing limit,
the mixed TIAGo + spatial arm + Panda team, TIAGo into a station, the planar-arm swap, the full
47-coordinate TIAGo swap last). ``--method`` overrides the automatic choice (to compare),
``--max-time`` caps each round. The wall column is this process's execution only; whole-process
figures (start-up and numba's cache load included) come from timing ``ltlabs run`` itself, e.g.
``/usr/bin/time ltlabs run SPEC --no-animation``. The load average is printed on every row.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.spec import load_mission
from ltlabs.verification import verify_trace

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ["planar_arms.yaml", "spatial_arms_3d.yaml", "tiago.yaml", "paper_cdc2017.yaml"]
ISSUE15 = [
    "spatial_arms_crossing.yaml",
    "mixed_team_3d.yaml",
    "tiago_station.yaml",
    "planar_arm_swap.yaml",
    "tiago_full_swap.yaml",
]


def run(path, method=None, max_time=None):
    m = load_mission(path)
    sim = m.simulation
    if method:
        sim = dataclasses.replace(sim, method=method)
    if max_time:
        sim = dataclasses.replace(sim, max_time_per_round=max_time)
    m = dataclasses.replace(m, simulation=sim)
    plan = plan_mission(m)
    t0 = time.perf_counter()
    c0 = time.process_time()
    tr = execute(m, plan)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    verdict = verify_trace(m, plan, tr)["status"]
    simt = sum(r.duration for r in tr.rounds)
    rhs = sum(r.rhs_evaluations for r in tr.rounds)
    tau = max(max(r.max_tau.values()) for r in tr.rounds)
    beta = min(min(r.min_beta.values()) for r in tr.rounds)
    status = tr.rounds[-1].status if tr.violation is None else tr.violation.guarantee
    if tr.violation is None and any(r.status != "ok" for r in tr.rounds):
        status = next(r.status for r in tr.rounds if r.status != "ok")
    stalls = sum(e.kind == "stall" for e in tr.events)
    load = os.getloadavg()[0]
    methods = "+".join(
        f"{r.method}({r.stiffness:.3g}/s)" if r.stiffness else r.method for r in tr.rounds
    )
    print(
        f"{m.name:<22} {status:<10} {verdict:<10} {stalls:>3d} {simt:>8.2f} {wall:>8.1f} "
        f"{cpu:>7.1f} {rhs:>7d} {simt / wall:>6.2f}x {simt / cpu:>6.2f}x "
        f"{tau:>10.4g} {beta:>10.3g} {load:>5.2f}  {methods}",
        flush=True,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*")
    ap.add_argument("--method", default=None)
    ap.add_argument("--max-time", type=float, default=None)
    ap.add_argument("--issue15", action="store_true", help="the plausible missions of issue 15")
    a = ap.parse_args(argv)
    specs = a.specs or [ROOT / "specs" / s for s in (ISSUE15 if a.issue15 else DEFAULT)]
    print(
        f"{'mission':<22} {'status':<10} {'Spot':<10} {'st.':>3} {'sim [s]':>8} {'wall [s]':>8} "
        f"{'CPU [s]':>7} {'rhs':>7} {'rt wall':>7} {'rt CPU':>7} {'max‖τ‖':>10} {'min β':>10} "
        f"{'load':>5}  method(stiffness) per round"
    )
    for s in specs:
        run(s, a.method, a.max_time)


if __name__ == "__main__":
    main()
