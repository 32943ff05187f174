"""CPU time of ``ltlabs check`` and ``ltlabs plan`` on the paper spec, against the CPU time of
importing what they cannot do without (``python -c "import numpy, spot, pinocchio"``); then the
whole process of ``ltlabs run specs/paper_cdc2017.yaml --no-animation`` (wall and CPU).

Targets (issue 7): ``ltlabs check specs/paper_cdc2017.yaml`` ≤ 1.3× that import (item 7); the
whole ``run`` ≤ 2.8 s wall, i.e. ≥ 10× real time for its 28 s simulated (item 6).
Median of 7 runs of each (5 of ``run``), user + system CPU of the child process
(resource.getrusage) and its wall time, after one run of each that is not counted (it also
fills numba's cache, so the kernels are loaded, not compiled, as on every run after the first).
``--run-only`` times ``run`` alone; ``--cold`` times the one-time numba compile
(``python -m ltlabs.sim.warmup`` into an empty cache) and the run after it. The children run
with bytecode caching on, as a user's Python does: with ``PYTHONDONTWRITEBYTECODE`` set (as in
some CI and agent shells) ltlabs's own modules would be compiled from source at every start
(measured +0.14 s CPU for ``check``, 1.18× → 1.25×), while numpy, Spot and Pinocchio come with
their ``.pyc`` from pip.
"""

from __future__ import annotations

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
RUNS = 7


#: The children's environment: bytecode written and read (see the module docstring).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


RUN_RUNS = 5


def timed(cmd: list[str], runs: int = RUNS, before_each=None) -> tuple[float, float, str]:
    """Median CPU (user + system) and median wall seconds of ``runs`` runs of ``cmd``, and the
    last run's stdout."""
    stdout = ""

    def once() -> tuple[float, float]:
        nonlocal stdout
        if before_each is not None:
            before_each()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True, env=ENV, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        stdout = proc.stdout
        return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, wall

    once()  # writes the .pyc (and numba's cache)
    cpu, wall = zip(*(once() for _ in range(runs)), strict=True)
    return statistics.median(cpu), statistics.median(wall), stdout


def cpu_seconds(cmd: list[str]) -> float:
    return timed(cmd)[0]


def bench_run() -> None:
    """The whole process of ``ltlabs run specs/paper_cdc2017.yaml --no-animation``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "paper"
        cmd = [sys.executable, "-m", "ltlabs", "run", "specs/paper_cdc2017.yaml"]
        cmd += ["--no-animation", "--quiet", "--out", str(out)]
        cpu, wall, stdout = timed(cmd, RUN_RUNS, before_each=lambda: shutil.rmtree(out, True))
    # "execution: ok; 2 rounds simulated (idle rounds skipped), 28.04 s simulated in ..."
    simulated = float(re.search(r"([0-9.]+) s simulated in", stdout).group(1))
    print(
        f"ltlabs run specs/paper_cdc2017.yaml --no-animation (whole process): {wall:.2f} s wall "
        f"= {simulated / wall:.1f}× real time for {simulated:.2f} s simulated, {cpu:.2f} s CPU "
        f"(median of {RUN_RUNS}; target ≤ 2.8 s wall); load average {os.getloadavg()[0]:.1f}"
    )


RUN_ARGS = [sys.executable, "-m", "ltlabs", "run", "specs/paper_cdc2017.yaml", "--no-animation"]


def bench_cold() -> None:
    """The one-time compile: ``python -m ltlabs.sim.warmup`` into an empty numba cache (a fresh
    ``LTLABS_CACHE_DIR``, as on a new machine), then one run in that cache (what ``make demo``
    does after its install), each once, wall and CPU with the load beside them."""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(ENV, LTLABS_CACHE_DIR=str(Path(tmp) / "cache"))
        out = Path(tmp) / "paper"
        steps = [
            ("warm-up, cold cache (compiles)", [sys.executable, "-m", "ltlabs.sim.warmup"]),
            (
                "ltlabs run specs/paper_cdc2017.yaml --no-animation after it",
                [*RUN_ARGS, "--out", str(out)],
            ),
        ]
        for name, cmd in steps:
            load = os.getloadavg()[0]
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True, env=env)
            wall = time.perf_counter() - start
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
            print(f"{name}: {wall:.1f} s wall, {cpu:.1f} s CPU; load average {load:.1f}")


def main() -> None:
    py = sys.executable
    if "--cold" in sys.argv:
        bench_cold()
        return
    if "--run-only" not in sys.argv:
        base = cpu_seconds([py, "-c", "import numpy, spot, pinocchio"])
        print(f"import numpy, spot, pinocchio: {base:.3f} s CPU (median of {RUNS})")
        for command in ("check", "plan"):
            t = cpu_seconds([py, "-m", "ltlabs", command, "specs/paper_cdc2017.yaml"])
            target = "  (target ≤ 1.30×)" if command == "check" else ""
            print(
                f"ltlabs {command} specs/paper_cdc2017.yaml: {t:.3f} s CPU = {t / base:.2f}×"
                f"{target}"
            )
    bench_run()


if __name__ == "__main__":
    main()
