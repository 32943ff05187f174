"""Plan the paper's mission from Python and walk through its rounds.

Run: python examples/plan_and_inspect.py
"""

from pathlib import Path

from ltlabs.abstraction import require_valid
from ltlabs.planning import plan_mission
from ltlabs.spec import load_mission

SPEC = Path(__file__).resolve().parent.parent / "specs" / "paper_cdc2017.yaml"

mission = load_mission(SPEC)
require_valid(mission)
plan = plan_mission(mission)
print(f"{mission.name}: cost {plan.cost.total:.3f} (prefix {plan.cost.prefix:.3f})")
for k, moves in enumerate(plan.rounds()):
    print(f"round {k}: " + ", ".join(f"{a} {src}→{dst}" for a, (src, dst) in moves.items()))
# The paper's two transitions (Section V).
assert plan.rounds()[0] == {"a1": ("pi1", "pi2"), "a2": ("pi2", "pi1"), "a3": ("pi1", "pi3")}
