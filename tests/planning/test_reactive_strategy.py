"""Strategies of the shipped reactive missions (issue 18), checked by explicit enumeration.

The door patrol's strategy plays against every input lasso of length ≤ 3 (228 of them, 2
inputs); Spot decides every resulting joint word against ``assume -> tasks``, and every round it
chooses is connectivity-feasible by the pairwise test of the planner and placeable by
``place_round``. The unrealizable patrol's counter-lasso beats random agent move sequences.
"""

from __future__ import annotations

import itertools
import random
from pathlib import Path

import pytest
import spot

from ltlabs.abstraction.feasibility import round_feasible
from ltlabs.abstraction.placement import place_round
from ltlabs.logic.synthesis import valuations
from ltlabs.planning import d_bars_of, plan_mission
from ltlabs.planning.strategy import (
    ReactivePlan,
    UnrealizableError,
    input_word,
    play,
    reactive_formula,
    synthesize,
)
from ltlabs.spec import load_mission, parse_mission
from ltlabs.spec.yamlio import read_yaml

SPECS = Path(__file__).resolve().parents[2] / "specs" / "reactive"


def _accepts(formula, prefix, cycle):
    aut = spot.translate(formula)
    d = aut.get_dict()
    aps = sorted({p.ap_name() for p in spot.atomic_prop_collect(formula)})

    def val(true):
        v = spot.buddy.bddtrue
        for p in aps:
            var = d.varnum(spot.formula.ap(p))
            v &= spot.buddy.bdd_ithvar(var) if p in true else spot.buddy.bdd_nithvar(var)
        return v

    w = spot.twa_word(d)
    for x in prefix:
        w.prefix.append(val(x))
    for x in cycle:
        w.cycle.append(val(x))
    return bool(aut.intersects(w.as_automaton()))


def _joint_letter(mission, regions, inputs):
    out = set(inputs)
    for a, r in regions.items():
        out |= {f"{a}.{lab}" for lab in mission.region(r).labels}
    return out


@pytest.fixture(scope="module")
def patrol():
    m = load_mission(SPECS / "door_patrol.yaml")
    return m, synthesize(m)


def test_patrol_strategy_wins_every_input_lasso_up_to_3(patrol):
    m, syn = patrol
    (g,) = syn.groups
    res = g.result
    phi = reactive_formula(m, g.agents)
    d_bars = d_bars_of(m)
    chosen = set()
    count = 0
    for n in range(1, 4):
        for word in itertools.product(valuations(m.environment.inputs), repeat=n):
            for loop in range(n):
                node = (res.system.initial, res.init_memory, 0)
                seen, seq = {}, []
                while node not in seen:
                    seen[node] = len(seq)
                    seq.append(node)
                    s, q, pos = node
                    s2, q2 = res.step(s, q, word[pos])
                    chosen.add(s2)
                    node = (s2, q2, pos + 1 if pos + 1 < n else loop)
                letters = [_joint_letter(m, g.regions(s, m), word[pos]) for s, _, pos in seq]
                k = seen[node]
                assert _accepts(phi, letters[:k], letters[k:]), (word, loop)
                count += 1
    assert count == 228
    for s in chosen:  # every round the strategy may choose is feasible and placeable
        regions = g.regions(s, m)
        assert round_feasible(m, d_bars, "a1", "a2", regions["a1"], regions["a2"])
        assert place_round(m, d_bars, regions).ok


def test_patrol_play_is_a_lasso_with_the_inputs(patrol):
    m, syn = patrol
    plan = play(m, syn)
    assert isinstance(plan, ReactivePlan) and plan.optimality == "strategy"
    pre, cyc = input_word(m)
    assert pre == [] and len(cyc) == m.environment.length
    rounds = plan.rounds()
    assert len(plan.inputs) == len(rounds) + 1
    for a, p in plan.agents.items():
        assert p.prefix[-1] == p.suffix[-1] and p.prefix[0] == {"a1": "pi1", "a2": "pi2"}[a]
    # the inputs follow the drawn cycle round by round
    assert list(plan.inputs[: len(rounds)]) == [cyc[k % len(cyc)] for k in range(len(rounds))]
    # the play's word satisfies assume -> tasks (Spot); the same word with the door closed in
    # a round that ends in pi3 does not
    states = plan.states()
    letters = [_joint_letter(m, st, plan.inputs[k]) for k, st in enumerate(states[:-1])]
    n_p = plan.num_prefix_rounds
    phi = reactive_formula(m, ("a1", "a2"))
    assert _accepts(phi, letters[:n_p], letters[n_p:])
    bad = [k for k in range(len(states) - 1) if states[k + 1]["a1"] == "pi3"]
    assert bad
    tampered = list(letters)
    tampered[bad[-1]] = tampered[bad[-1]] | {"door"}
    assert not _accepts(phi, tampered[:n_p], tampered[n_p:])
    # plan_mission delegates to the strategy for a reactive mission
    again = plan_mission(m)
    assert isinstance(again, ReactivePlan) and again.rounds() == rounds


def test_unrealizable_patrol_names_group_tasks_and_counter_lasso():
    m = load_mission(SPECS / "unrealizable_door.yaml")
    with pytest.raises(UnrealizableError) as exc:
        synthesize(m)
    e = exc.value
    assert e.exit_code == 2 and e.status == "unrealizable"
    d = e.diagnosis
    assert d["group"] == ["a1", "a2"] and d["tasks"] == ["agents.a1.task", "agents.a2.task"]
    assert d["unrealizable_alone"] == ["agents.a1.task"]
    assert d["counter_strategy"]["lasso"] == {"prefix": [], "cycle": [["door"]]}
    assert "group (a1, a2)" in str(e) and "door" in str(e)
    # the lasso beats random agent move sequences (Spot decides each word)
    from ltlabs.abstraction.system import transition_system
    from ltlabs.planning.strategy import group_game

    d_bars = d_bars_of(m)
    tss = {a: transition_system(m, a, d_bar=d_bars[a]) for a in m.agent_names}
    system, _ = group_game(m, ("a1", "a2"), tss, d_bars)
    phi = reactive_formula(m, ("a1", "a2"))
    rng = random.Random(1)
    targets = system.targets.tolist()
    for _ in range(40):
        pre_len = rng.randrange(0, 6)
        cyc_len = rng.randrange(1, 6)
        path = [system.initial] + [rng.choice(targets) for _ in range(pre_len + cyc_len - 1)]
        letters = [set(system.labels[s]) | {"door"} for s in path]
        assert not _accepts(phi, letters[:pre_len], letters[pre_len:])


def test_script_hold_and_cycle(tmp_path):
    raw = read_yaml(SPECS / "door_patrol.yaml")
    raw["environment"] = {
        "inputs": ["door", "call"],
        "assume": "GF !door",
        "script": [["call"], ["door"], []],
        "after": "hold",
    }
    m = parse_mission(raw, source="x.yaml")
    pre, cyc = input_word(m)
    assert pre == [{"call"}, {"door"}] and cyc == [frozenset()]
    raw["environment"]["after"] = "cycle"
    m = parse_mission(raw, source="x.yaml")
    assert input_word(m) == ([], [{"call"}, {"door"}, frozenset()])
    plan = play(m, synthesize(m))
    assert [plan.inputs_at(k) for k in range(7)] == [{"call"}, {"door"}, set()] * 2 + [{"call"}]


def test_a_play_longer_than_max_rounds_is_refused():
    from ltlabs.errors import LtlabsError

    raw = read_yaml(SPECS / "door_patrol.yaml")
    raw["environment"]["max_rounds"] = 3
    m = parse_mission(raw, source="x.yaml")
    with pytest.raises(LtlabsError, match=r"environment\.max_rounds: the play .* within 3 rounds"):
        play(m, synthesize(m))


def test_sweep_environment_seed():
    import numpy as np

    from ltlabs.errors import SpecError
    from ltlabs.sweep.runs import apply_params

    m = load_mission(SPECS / "door_patrol.yaml")
    assert (
        apply_params(m, [("environment.seed", "run")], np.random.default_rng(17)).environment.seed
        == 17
    )
    assert apply_params(m, [("environment.seed", 5)], None).environment.seed == 5
    scripted = load_mission(SPECS / "tiago_fetch.yaml")
    with pytest.raises(SpecError, match="draws its inputs from a script"):
        apply_params(scripted, [("environment.seed", "run")], None)
    with pytest.raises(SpecError, match="expected an integer ≥ 0 or 'run'"):
        apply_params(m, [("environment.seed", "x")], None)


def test_an_environment_breaking_its_assumption_is_reported():
    """Seed 20 draws the door closed in all 4 rounds of its cycle: GF !door fails, the agents
    idle (assume -> tasks holds vacuously) and the verification says so."""
    from ltlabs.planning.strategy import with_seed
    from ltlabs.verification.reactive import assumption_status

    m = load_mission(SPECS / "door_patrol.yaml")
    assert assumption_status(m, plan_mission(with_seed(m, 0))) == "held"
    plan = plan_mission(with_seed(m, 20))
    assert all("door" in x for x in plan.inputs)
    assert assumption_status(m, plan) == "violated"
    assert all(s == d for st in plan.rounds() for s, d in st.values())


@pytest.mark.parametrize(
    "script", [[["call"], ["door"], [], ["door", "call"]], [["door"]], [[], ["call"]]]
)
def test_uncoupled_agents_are_separate_games_and_their_play_wins(script):
    """Two agents without a must-stay link: two games (one ignores the input 'call'); the
    combined play against a script satisfies every task under Spot."""
    raw = read_yaml(SPECS / "door_patrol.yaml")
    del raw["agents"]["a1"]["connected_to"]
    raw["agents"]["a1"]["task"] = "G (call -> F pi3) & GF pi1"
    raw["agents"]["a2"]["task"] = "G (door -> X pi2)"
    raw["environment"] = {"inputs": ["door", "call"], "script": script}
    m = parse_mission(raw, source="two.yaml")
    syn = synthesize(m)
    assert [g.agents for g in syn.groups] == [("a1",), ("a2",)]
    plan = play(m, syn)
    states = plan.states()
    letters = [_joint_letter(m, st, plan.inputs[k]) for k, st in enumerate(states[:-1])]
    n_p = plan.num_prefix_rounds
    for agents in (("a1",), ("a2",)):
        assert _accepts(reactive_formula(m, agents), letters[:n_p], letters[n_p:])
