"""Whole-process ``ltlabs run SPEC`` with the defaults (plots, GIF, view.html), and where its
time goes.

Run: ``.venv/bin/python benchmarks/run_bench.py [SPEC ...] [--runs N] [--phases] [--ab]
[--lean] [--vs CHECKOUT]`` (default specs: ``specs/paper_cdc2017.yaml`` and
``specs/tiago_station.yaml``).

- For each spec: the median of ``--runs`` (default 5) whole processes after one warm-up run
  (numba's cache and the bytecode written), wall and CPU (user + system of the process and the
  drawing processes it waited for), the real-time factor (simulated seconds / wall seconds) and
  the 1-minute load average before and after. Issue 15's targets: the paper spec ≥ 10× real
  time, every kind of robot ≥ 2×, quiet machine.
- ``--ab``: the same, alternating runs with the figures drawn beside the simulation
  (``LTLABS_REPORT_PROCESSES=2``) and in the run's own process (``=0``), paired, so the ratio
  holds while the machine's speed drifts.
- ``--lean``: ``ltlabs run --no-animation --no-view`` (issue 15's 10× figure is of this run).
- ``--vs CHECKOUT``: the same, alternating runs of this checkout and of another one (its
  ``ltlabs`` package first on ``PYTHONPATH``, e.g. a ``git worktree`` of main), paired: the
  wall and CPU ratios this / other hold while the machine's speed drifts.
- ``--phases``: one run in-process with a timer on each step (imports, load and checks, plan,
  execute, summary, each figure, the view): wall and CPU per phase, serial drawing (the
  drawing processes' own CPU is not in this process's clock).

The children run with bytecode caching on (``PYTHONDONTWRITEBYTECODE`` removed), as a user's
Python does.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECS = ("specs/paper_cdc2017.yaml", "specs/tiago_station.yaml")
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def once(
    spec: str, out: Path, env: dict[str, str], extra: tuple[str, ...] = ()
) -> tuple[float, float, float]:
    """(wall, CPU, simulated seconds) of one whole ``ltlabs run``."""
    shutil.rmtree(out, ignore_errors=True)
    cmd = [sys.executable, "-m", "ltlabs", "run", spec, "--out", str(out), "--quiet", *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    simulated = float(re.search(r"([0-9.]+) s simulated in", proc.stdout).group(1))
    return wall, cpu, simulated


def bench(
    spec: str, runs: int, tmp: Path, ab: bool, extra: tuple[str, ...] = (), vs: Path | None = None
) -> None:
    variants = {"": ENV}
    if ab:
        variants = {
            "beside": {**ENV, "LTLABS_REPORT_PROCESSES": "2"},
            "serial": {**ENV, "LTLABS_REPORT_PROCESSES": "0"},
        }
    if vs is not None:
        other = os.pathsep.join([str(vs.resolve()), *filter(None, [ENV.get("PYTHONPATH")])])
        variants = {"this": ENV, "other": {**ENV, "PYTHONPATH": other}}
    for env in variants.values():
        once(spec, tmp / "warm", env, extra)
    load0 = os.getloadavg()[0]
    results: dict[str, list[tuple[float, float, float]]] = {k: [] for k in variants}
    for _ in range(runs):
        for name, env in variants.items():
            results[name].append(once(spec, tmp / (name or "run"), env, extra))
    load1 = os.getloadavg()[0]
    for name, rows in results.items():
        wall = statistics.median(r[0] for r in rows)
        cpu = statistics.median(r[1] for r in rows)
        sim = rows[0][2]
        label = f" [{name}]" if name else ""
        print(
            f"{spec}{label}: {sim:.2f} s simulated in {wall:.2f} s wall (median of {runs}; "
            f"{min(r[0] for r in rows):.2f}–{max(r[0] for r in rows):.2f}) = {sim / wall:.1f}× "
            f"real time, {cpu:.2f} s CPU; load {load0:.1f} → {load1:.1f}",
            flush=True,
        )
    if ab or vs is not None:
        a, b = ("beside", "serial") if ab else ("this", "other")
        for k, what in ((0, "wall"), (1, "CPU")):
            ratios = [x[k] / y[k] for x, y in zip(results[a], results[b], strict=True)]
            print(f"  {what} {a} / {b}, paired: median {statistics.median(ratios):.3f}")


def phases(spec: str, out: Path) -> None:
    """One run with a timer around each step, in a fresh interpreter (imports included)."""
    cmd = [sys.executable, __file__, "--phases-here", spec, "--out", str(out)]
    subprocess.run(cmd, cwd=ROOT, env=ENV, check=True)


def phases_here(spec: str, out: Path) -> None:
    """:func:`phases` in this process."""
    rows: list[tuple[str, float, float]] = []
    last = [time.perf_counter(), time.process_time()]

    def mark(label: str) -> None:
        w, c = time.perf_counter(), time.process_time()
        rows.append((label, w - last[0], c - last[1]))
        last[:] = [w, c]

    import importlib

    import ltlabs.cli

    mark("import ltlabs.cli")
    for mod in ("ltlabs.commands.run", "ltlabs.planning", "ltlabs.sim.execute"):
        importlib.import_module(mod)
        mark(f"import {mod}")
    os.environ["LTLABS_REPORT_PROCESSES"] = "0"

    def timed(module: str, attr: str, label: str) -> None:
        mod = importlib.import_module(module)
        f = getattr(mod, attr)

        def g(*a, **k):
            mark("(between the steps)")
            try:
                return f(*a, **k)
            finally:
                mark(label)

        setattr(mod, attr, g)

    timed("ltlabs.commands.run", "load_valid", "load the spec and check it")
    timed("ltlabs.planning", "plan_mission", "plan")
    timed("ltlabs.sim", "execute", "execute (the simulation)")
    timed("ltlabs.report.writer", "summary_dict", "summary (verification by Spot)")
    timed("ltlabs.report.writer", "draw_figure", "figures (the first imports matplotlib)")
    timed("ltlabs.report.writer", "_write_view", "view.html")
    with contextlib.redirect_stdout(io.StringIO()):
        ltlabs.cli.main(["run", spec, "--out", str(out), "--quiet"])
    mark("(rest)")
    merged: dict[str, list[float]] = {}
    for label, w, c in rows:
        entry = merged.setdefault(label, [0.0, 0.0, 0])
        entry[0] += w
        entry[1] += c
        entry[2] += 1
    print(f"\nphases of one in-process run of {spec} (figures drawn serially):")
    for label, (w, c, n) in merged.items():
        times = f" ×{n}" if n > 1 else ""
        print(f"  {label + times:44s} {w:6.3f} s wall {c:6.3f} s CPU")
    wall, cpu = sum(r[1] for r in rows), sum(r[2] for r in rows)
    print(f"  {'total':44s} {wall:6.3f} s wall {cpu:6.3f} s CPU; load {os.getloadavg()[0]:.1f}")


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("specs", nargs="*", default=list(SPECS))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--ab", action="store_true", help="figures beside vs serial, paired")
    ap.add_argument("--lean", action="store_true", help="run --no-animation --no-view")
    ap.add_argument("--vs", type=Path, help="another checkout, paired A/B (PYTHONPATH)")
    ap.add_argument("--phases", action="store_true", help="one in-process run, timed by step")
    ap.add_argument("--phases-here", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.phases_here:
        phases_here(args.specs[0], args.out)
        return
    tmp = Path(tempfile.mkdtemp(prefix="ltlabs_run_bench_"))
    try:
        for spec in args.specs:
            if args.phases:
                phases(spec, tmp / "phases")
            else:
                extra = ("--no-animation", "--no-view") if args.lean else ()
                bench(spec, args.runs, tmp, args.ab, extra, args.vs)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1:])
