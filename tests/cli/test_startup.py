"""``ltlabs check`` and ``ltlabs plan`` import only what they use (their CPU time is shown by
``benchmarks/startup_bench.py``; tests never assert times)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("matplotlib", "scipy.integrate", "PIL", "numba")


def modules_after(command: str) -> set[str]:
    code = (
        "import sys\n"
        "from ltlabs.cli import main\n"
        f"rc = main([{command!r}, 'specs/paper_cdc2017.yaml'])\n"
        "print(rc, *sorted(sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    rc, *names = out.split("\n")[-2].split()
    assert rc == "0"
    return set(names)


@pytest.mark.parametrize(
    ("command", "unused"),
    [
        ("check", (*HEAVY, "networkx", "scipy", "ltlabs.planning")),
        # plan uses scipy.sparse.csgraph (Dijkstra) and scipy.spatial (cdist of region centres)
        ("plan", (*HEAVY, "ltlabs.sim", "ltlabs.control", "ltlabs.report")),
    ],
)
def test_commands_import_only_what_they_use(command, unused):
    loaded = modules_after(command)
    assert not {m for m in loaded if m in unused or m.startswith(tuple(u + "." for u in unused))}
