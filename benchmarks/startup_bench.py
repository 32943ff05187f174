"""CPU time of ``ltlabs check`` and ``ltlabs plan`` on the paper spec, against the CPU time of
importing what they cannot do without (``python -c "import numpy, spot, pinocchio"``).

Target (issue 7 item 7): ``ltlabs check specs/paper_cdc2017.yaml`` ≤ 1.3× that import.
Median of 7 runs of each, user + system CPU of the child process (resource.getrusage).
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUNS = 7


def cpu_seconds(cmd: list[str]) -> float:
    times = []
    for _ in range(RUNS):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)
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
