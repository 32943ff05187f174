"""The shipped specs: the paper's plan, and every spec plans or fails with a diagnosis."""

import dataclasses
from pathlib import Path

import pytest

from ltlabs.abstraction import round_feasible
from ltlabs.errors import InfeasibleError, PlanningError, UnsatisfiableError
from ltlabs.planning import d_bars_of, plan_mission
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"


def test_paper_plan_is_the_papers_two_transitions():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    plan = plan_mission(m)
    states = [tuple(st[a] for a in ("a1", "a2", "a3")) for st in plan.states()]
    assert states[:3] == [("pi1", "pi2", "pi1"), ("pi2", "pi1", "pi3"), ("pi1", "pi2", "pi2")]
    assert {a: p.suffix for a, p in plan.agents.items()} == {
        "a1": ("pi1",),
        "a2": ("pi2",),
        "a3": ("pi2",),
    }
    # hand-computed in the spec's comment: 33.271 + 35.544, suffix 0
    assert plan.cost.prefix == pytest.approx(68.815, abs=1e-3) and plan.cost.suffix == 0.0
    d = d_bars_of(m)
    for st in plan.states()[1:]:
        assert round_feasible(m, d, "a1", "a2", st["a1"], st["a2"])
        assert round_feasible(m, d, "a2", "a3", st["a2"], st["a3"])


def test_paper_plan_is_infeasible_under_strict_connectivity():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    strict = dataclasses.replace(m, planner=dataclasses.replace(m.planner, connectivity="strict"))
    with pytest.raises(InfeasibleError) as exc:
        plan_mission(strict)
    assert exc.value.diagnosis["mode"] == "strict"


@pytest.mark.parametrize(
    "path",
    sorted(SPECS.glob("*.yaml")) + sorted(SPECS.glob("infeasible/*.yaml")),
    ids=lambda p: p.name,
)
def test_every_spec_plans_or_is_diagnosed(path):
    m = load_mission(path)
    try:
        plan = plan_mission(m)
    except PlanningError as exc:
        assert path.parent.name == "infeasible", str(exc)
        assert exc.diagnosis.get("kind") in {
            "agent-task",
            "team-task",
            "team-conflict",
            "connectivity",
        }
        if "unsatisfiable" in path.name or "conflict" in path.name:
            assert isinstance(exc, UnsatisfiableError)
        return
    for p in plan.agents.values():
        assert p.prefix[-1] == p.suffix[-1]
    assert len({len(p.prefix) for p in plan.agents.values()}) == 1


def test_paper_product_automata():
    """Each paper agent's task pins one word, so T_i ⊗ B_i is a chain of 3 states ending in an
    accepting self-loop; likewise the team product over the joint regions."""
    from ltlabs.commands.product import products_of

    m = load_mission(SPECS / "paper_cdc2017.yaml")
    words = {"a1": ["pi1", "pi2", "pi1"], "a2": ["pi2", "pi1", "pi2"], "a3": ["pi1", "pi3", "pi2"]}
    for agent, word in words.items():
        (p,) = products_of(m, agent)
        assert p.num_states == 3 and p.num_edges == 3
        (s0,) = p.initial.tolist()
        chain = [s0]
        for _ in range(3):
            (nxt,) = p.dst[p.src == chain[-1]].tolist()
            chain.append(nxt)
        assert [p.regions(s)[0] for s in chain] == [*word, word[-1]]
        assert chain[2] == chain[3] and p.accepting[chain[2]]
    (team,) = products_of(m)
    joint = {(team.regions(a), team.regions(b)) for a, b in zip(team.src, team.dst, strict=True)}
    t0, t1, t2 = ("pi1", "pi2", "pi1"), ("pi2", "pi1", "pi3"), ("pi1", "pi2", "pi2")
    assert joint == {(t0, t1), (t1, t2), (t2, t2)}


def test_patrol_plan_is_no_worse_than_a_hand_built_plan():
    """patrol.yaml: a hand-built plan (a1 goes straight to west, then circles south, east,
    north, waits in north while a2 fetches the east charger, back to west) costs
    10 + 10 · (4 · 10√2 + 2 · 10) = 775.685. The product lasso alone returned 795.685 (its
    degeneralized automaton wanted a 30 m prefix); the plan must be accepted by Spot, feasible in
    every round and cost at most the hand-built one."""
    import math

    import spot

    m = load_mission(SPECS / "patrol.yaml")
    hand = 10 + 10 * (4 * 10 * math.sqrt(2) + 2 * 10)
    plan = plan_mission(m)
    assert plan.cost.total <= hand + 1e-6
    f = (
        " & ".join(f"GF a1.{r}" for r in ("north", "east", "south", "west"))
        + " & GF a2.control & GF a2.charger"
    )
    aut = spot.translate(f)
    labels = {r.name: r.labels for r in m.regions}

    def letter(st):
        true = {f"{a}.{lab}" for a in ("a1", "a2") for lab in labels[st[a]]}
        return " & ".join(f'"{p}"' if str(p) in true else f'!"{p}"' for p in aut.ap())

    states = plan.states()
    n_p = plan.num_prefix_rounds + 1
    word = (
        "; ".join(map(letter, states[:n_p]))
        + "; cycle{"
        + "; ".join(map(letter, states[n_p:]))
        + "}"
    )
    assert aut.intersects(spot.parse_word(word).as_automaton())
    d = d_bars_of(m)
    for st in states[1:]:
        assert round_feasible(m, d, "a1", "a2", st["a1"], st["a2"])
