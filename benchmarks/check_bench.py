"""``ltlabs check`` on large specs: N agents × K regions (issue 21: 100 × 500 took 35.7 s and
500 × 1,000 — within ``MAX_AGENTS`` and ``MAX_REGIONS`` — 321 s, 40 of 48 s in the start-clear
check's exact separation test of every agent–region pair).

Target: 500 agents × 1,000 regions ≤ 10 s for the whole ``ltlabs check`` process.

The spec: K regions of radius 3 m on a square grid 10 m apart (so every check passes: disjoint,
separated by more than 2 d̄_B), agent i in region i at its centre with the paper's robot, the
agents chained in must-stay pairs (neighbours 10 m apart, sensing radius 12 m), a patrol task for
every tenth agent. Usage::

    python benchmarks/check_bench.py                 # 100 × 500, then 500 × 1000
    python benchmarks/check_bench.py --agents 500 --regions 1000
"""

from __future__ import annotations

import argparse
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def big_spec(n_agents: int, n_regions: int) -> str:
    side = math.ceil(math.sqrt(n_regions))
    spacing = 10.0
    centres = [
        ((k % side - (side - 1) / 2) * spacing, (k // side - (side - 1) / 2) * spacing)
        for k in range(n_regions)
    ]
    radius = max(math.hypot(x, y) for x, y in centres) + 3.0 + 10.0
    lines = [f"name: check-bench-{n_agents}x{n_regions}", f"workspace: {{radius: {radius:.1f}}}"]
    lines.append("regions:")
    lines += [f"  r{k}: {{center: [{x:g}, {y:g}], radius: 3}}" for k, (x, y) in enumerate(centres)]
    lines.append("agents:")
    # agents in a snake along the grid rows, so consecutive agents are neighbours 10 m apart
    order = [
        r * side + (c if r % 2 == 0 else side - 1 - c) for r in range(side) for c in range(side)
    ]
    order = [k for k in order if k < n_regions][:n_agents]
    for i, k in enumerate(order):
        x, y = centres[k]
        link = f", connected_to: [a{i - 1}]" if i and _adjacent(order[i - 1], k, side) else ""
        task = f", task: 'GF r{order[i - 1]}'" if i % 10 == 1 else ""
        lines.append(f"  a{i}: {{start: {{base: [{x:g}, {y:g}]}}, sensing_radius: 12{link}{task}}}")
    return "\n".join(lines) + "\n"


def _adjacent(a: int, b: int, side: int) -> bool:
    return abs(a % side - b % side) + abs(a // side - b // side) == 1


def time_check(n_agents: int, n_regions: int) -> tuple[float, float, int, str]:
    """Wall and CPU seconds of the ``ltlabs check`` process, its exit code and last line."""
    with tempfile.TemporaryDirectory() as d:
        spec = Path(d) / "big.yaml"
        spec.write_text(big_spec(n_agents, n_regions))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "ltlabs", "check", str(spec)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=False,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    last = (proc.stdout.strip().splitlines() or [proc.stderr.strip()])[-1]
    return wall, cpu, proc.returncode, last


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int)
    ap.add_argument("--regions", type=int)
    args = ap.parse_args()
    sizes = [(100, 500), (500, 1000)]
    if args.agents or args.regions:
        sizes = [(args.agents or 500, args.regions or 1000)]
    for n, k in sizes:
        wall, cpu, rc, last = time_check(n, k)
        target = "  (target ≤ 10 s)" if (n, k) == (500, 1000) else ""
        print(f"ltlabs check, {n} agents × {k} regions: {wall:.2f} s wall, {cpu:.2f} s CPU{target}")
        print(f"  exit {rc}: {last}")


if __name__ == "__main__":
    main()
