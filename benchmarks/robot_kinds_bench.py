"""Every robot kind with the spec's defaults: simulated and wall time, RHS count, integrator,
stiffness at the round start, peak ‖τ‖ and min β (issue 7 item 1).

    .venv/bin/python benchmarks/robot_kinds_bench.py [SPEC ...] [--method M] [--max-time T]

Default specs: specs/planar_arms.yaml, specs/spatial_arms_3d.yaml, specs/tiago.yaml and the
paper's. ``--method`` overrides the automatic choice (to compare), ``--max-time`` caps each round.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from ltlabs.planning import plan_mission
from ltlabs.sim import execute
from ltlabs.spec import load_mission

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ["planar_arms.yaml", "spatial_arms_3d.yaml", "tiago.yaml", "paper_cdc2017.yaml"]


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
    tr = execute(m, plan)
    wall = time.perf_counter() - t0
    simt = sum(r.duration for r in tr.rounds)
    rhs = sum(r.rhs_evaluations for r in tr.rounds)
    tau = max(max(r.max_tau.values()) for r in tr.rounds)
    beta = min(min(r.min_beta.values()) for r in tr.rounds)
    status = "ok" if tr.violation is None else tr.violation.guarantee
    methods = "+".join(
        f"{r.method}({r.stiffness:.3g}/s)" if r.stiffness else r.method for r in tr.rounds
    )
    print(
        f"{m.name:<16} {status:<10} {simt:>8.2f} {wall:>8.1f} {rhs:>7d} {simt / wall:>6.2f}x "
        f"{tau:>10.4g} {beta:>10.3g}  {methods}",
        flush=True,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*")
    ap.add_argument("--method", default=None)
    ap.add_argument("--max-time", type=float, default=None)
    a = ap.parse_args(argv)
    specs = a.specs or [ROOT / "specs" / s for s in DEFAULT]
    print(
        f"{'mission':<16} {'status':<10} {'sim [s]':>8} {'wall [s]':>8} {'rhs':>7} {'speed':>7} "
        f"{'max‖τ‖':>10} {'min β':>10}  method(stiffness) per round"
    )
    for s in specs:
        run(s, a.method, a.max_time)


if __name__ == "__main__":
    main()
