"""Reactive missions (issue 18): synthesis sizes and times, and the 100-seed sweep of the door
patrol against random environments; prints counts and wall times.

    python benchmarks/reactive_bench.py synth              # strategy sizes and synthesis times
    python benchmarks/reactive_bench.py sweep [--runs 100] [--workers 2]

``sweep`` is ``ltlabs sweep specs/reactive/door_patrol.yaml --runs N --vary
environment.seed=run`` (run r: environment.random.seed = simulation.seed = r): every run
synthesizes the strategy, plays it against its own random inputs, executes the play with the
controller and has Spot verify the executed word with its inputs against assume -> tasks. The
done-when target: N verified, 0 violations.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs" / "reactive"


def synth() -> None:
    from ltlabs.errors import PlanningError
    from ltlabs.planning.strategy import synthesize
    from ltlabs.spec import load_mission

    for path in sorted(SPECS.glob("*.yaml")):
        m = load_mission(path)
        t0 = time.perf_counter()
        try:
            syn = synthesize(m)
        except PlanningError as exc:
            print(f"{path.name}: {exc.status} in {time.perf_counter() - t0:.3f} s")
            continue
        for g in syn.groups:
            r = g.result
            print(
                f"{path.name}: group {','.join(g.agents)}: DPA {r.dpa.num_states()} states, "
                f"arena {r.arena_states} vertices / {r.arena_edges} edges, strategy "
                f"{len(r.machine()[0])} states, {r.solves} solves, {r.seconds:.3f} s "
                f"(moves {r.optimised})"
            )


def sweep(runs: int, workers: int) -> int:
    out = Path(tempfile.mkdtemp(prefix="reactive-sweep-"))
    cmd = [
        sys.executable, "-m", "ltlabs", "sweep", str(SPECS / "door_patrol.yaml"),
        "--runs", str(runs), "--vary", "environment.seed=run", "--workers", str(workers),
        "--out", str(out / "sweep"), "--quiet",
    ]  # fmt: skip
    t0 = time.perf_counter()
    rc = subprocess.call(cmd)
    wall = time.perf_counter() - t0
    data = json.loads((out / "sweep" / "sweep.json").read_text())
    res = data["results"]
    verified = sum(r.get("verification") == "satisfied" for r in res)
    violated = sum(r.get("guarantee") not in (None, "") for r in res)
    statuses: dict[str, int] = {}
    for r in res:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    # runs whose random inputs break environment.assume (their verdict is vacuous)
    from ltlabs.planning.strategy import reactive_plan, with_seed
    from ltlabs.spec import load_mission
    from ltlabs.verification.reactive import assumption_status

    m = load_mission(SPECS / "door_patrol.yaml")
    vacuous = [
        r["run"]
        for r in res
        if assumption_status(m, reactive_plan(with_seed(m, r["seed"]))) == "violated"
    ]
    print(
        f"{len(res)} runs: verified {verified}, guarantee violations {violated}, statuses "
        f"{statuses}; inputs breaking the assumption (vacuous): {len(vacuous)} {vacuous}; "
        f"{wall:.1f} s wall (exit {rc}); files in {out}/sweep"
    )
    return 0 if verified == len(res) == runs and violated == 0 else 1


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("synth", "sweep"))
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    if a.what == "synth":
        synth()
        return 0
    return sweep(a.runs, a.workers)


if __name__ == "__main__":
    raise SystemExit(main())
