"""Inspect the product automaton T_1 ⊗ B_1 of the paper's agent a1 in your own code.

Run: python examples/inspect_product.py
"""

from pathlib import Path

from ltlabs.abstraction import transition_system
from ltlabs.logic import product, translate
from ltlabs.spec import load_mission

SPEC = Path(__file__).resolve().parent.parent / "specs" / "paper_cdc2017.yaml"

mission = load_mission(SPEC)
agent = mission.agent("a1")
ts = transition_system(mission, "a1")
buchi = translate(agent.task)
prod = product(ts, buchi)

print(f"T_a1: states {ts.states}, initial {sorted(ts.initial)}")
print(f"B_a1 for {agent.task!r}: {buchi.num_states} states")
print(f"T_a1 ⊗ B_a1: {prod.num_states} states, {prod.num_edges} edges")
print("  initial:  ", sorted(prod.initial_states))
print("  accepting:", sorted(prod.accepting_states))
print("  edges:    ", sorted(prod.edge_set()))
# The only accepting cycle is a1 staying in pi1 forever (its task ends with G pi1).
cycles = {(u, v) for u, v in prod.edge_set() if u == v}
assert cycles and all(u in prod.accepting_states and u[0] == "pi1" for u, _ in cycles)
print(prod.to_hoa().splitlines()[0], "...")
