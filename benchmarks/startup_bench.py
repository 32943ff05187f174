"""CPU time of ``ltlabs check`` and ``ltlabs plan`` on the paper spec, against the CPU time of
importing what they cannot do without (``python -c "import numpy, spot, pinocchio"``).

Target (issue 7 item 7): ``ltlabs check specs/paper_cdc2017.yaml`` ≤ 1.3× that import.
Median of 7 runs of each, user + system CPU of the child process (resource.getrusage), after one
run of each that is not counted. The children run with bytecode caching on, as a user's Python
does: with ``PYTHONDONTWRITEBYTECODE`` set (as in some CI and agent shells) ltlabs's own modules
would be compiled from source at every start (measured +0.14 s CPU for ``check``, 1.18× → 1.25×),
while numpy, Spot and Pinocchio come with their ``.pyc`` from pip.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNS = 7


#: The children's environment: bytecode written and read (see the module docstring).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def cpu_seconds(cmd: list[str]) -> float:
    subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True, env=ENV)  # writes the .pyc
    times = []
    for _ in range(RUNS):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True, env=ENV)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(times)


def main() -> None:
    py = sys.executable
    base = cpu_seconds([py, "-c", "import numpy, spot, pinocchio"])
    print(f"import numpy, spot, pinocchio: {base:.3f} s CPU (median of {RUNS})")
    for command in ("check", "plan"):
        t = cpu_seconds([py, "-m", "ltlabs", command, "specs/paper_cdc2017.yaml"])
        target = "  (target ≤ 1.30×)" if command == "check" else ""
        print(f"ltlabs {command} specs/paper_cdc2017.yaml: {t:.3f} s CPU = {t / base:.2f}×{target}")


if __name__ == "__main__":
    main()
