"""The public facade ``ltlabs.load_mission / require_valid / plan_mission / execute /
write_report``: the package modules' own functions, imported only when first used."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import ltlabs

ROOT = Path(__file__).resolve().parents[2]


def test_import_ltlabs_is_cheap():
    code = "import sys, ltlabs; print(*sorted(m for m in sys.modules if m.split('.')[0] in "
    code += "('numpy', 'spot', 'pinocchio', 'scipy', 'matplotlib')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_facade_names_are_the_package_functions():
    from ltlabs.abstraction.assumptions import require_valid
    from ltlabs.planning import plan_mission
    from ltlabs.report.writer import write_report
    from ltlabs.sim.execute import execute
    from ltlabs.spec.loader import load_mission

    assert ltlabs.load_mission is load_mission and ltlabs.plan_mission is plan_mission
    assert ltlabs.execute is execute and ltlabs.write_report is write_report
    assert ltlabs.require_valid is require_valid
    assert {"load_mission", "plan_mission", "execute", "write_report"} <= set(dir(ltlabs))


def test_facade_plans_the_paper_mission():
    mission = ltlabs.load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
    ltlabs.require_valid(mission)
    plan = ltlabs.plan_mission(mission)
    # the paper's two transitions (π1, π2, π1) → (π2, π1, π3) → (π1, π2, π2)
    assert [tuple(step[a][1] for a in ("a1", "a2", "a3")) for step in plan.rounds()[:2]] == [
        ("pi2", "pi1", "pi3"),
        ("pi1", "pi2", "pi2"),
    ]
