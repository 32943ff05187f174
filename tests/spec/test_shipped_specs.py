"""Every shipped spec loads (or fails with the message its comment promises), and nothing
reads a spec file without leaving it exactly as it was."""

import hashlib
from pathlib import Path

import pytest

from ltlabs.abstraction.assumptions import check_assumptions
from ltlabs.errors import SpecError
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"
VALID = sorted(SPECS.glob("*.yaml")) + sorted((SPECS / "infeasible").glob("*.yaml"))
INVALID = sorted((SPECS / "invalid").glob("*.yaml"))


def test_there_are_specs():
    names = {p.stem for p in VALID}
    assert {"paper_cdc2017", "patrol", "sequenced_visits", "team_meeting", "relay_chain"} <= names
    assert {"unsatisfiable_agent", "connectivity", "team_conflict"} <= names
    assert len(INVALID) >= 8


@pytest.mark.parametrize("path", VALID, ids=lambda p: p.stem)
def test_valid_specs_pass_every_check(path):
    mission = load_mission(path)
    failed = [c for c in check_assumptions(mission) if not c.passed]
    assert failed == []


def test_relay_chain_has_five_connected_agents():
    m = load_mission(SPECS / "relay_chain.yaml")
    assert len(m.agents) >= 5
    assert m.connectivity_pairs == (("a1", "a2"), ("a2", "a3"), ("a3", "a4"), ("a4", "a5"))


def test_paper_spec_matches_the_paper():
    m = load_mission(SPECS / "paper_cdc2017.yaml")
    assert (m.workspace.radius, m.workspace.dim) == (12.0, 2)
    assert [(r.name, r.center, r.radius) for r in m.regions] == [
        ("pi1", (-5.0, -5.0), 4.0),
        ("pi2", (6.0, -4.0), 4.0),
        ("pi3", (-3.0, 6.0), 4.0),
    ]
    assert [a.start_base for a in m.agents] == [(-3.0, -4.0), (3.0, -4.0), (-4.0, -5.0)]
    assert [a.connected_to for a in m.agents] == [("a2",), ("a1", "a3"), ("a2",)]
    assert {a.sensing_radius for a in m.agents} == {8.0}
    c = m.controller
    assert (c.k, c.lambda_, c.rho, c.sigma) == (5.0, 10.0, 1.0, 0.01)


# The invalid specs that fail at load, with their message (relative to specs/invalid/).
LOAD_ERRORS = {
    "wrong_type": "agents.a2.sensing_radius: expected a positive number, got 'far'",
    "unknown_key": "agents.a2: unknown key 'sensing_radus'; did you mean 'sensing_radius'?",
    "ltl_syntax": "agents.a1.task: LTL syntax error\n>>> F (pi2 & F pi1\n      ^^^^^^^^^^^^\n"
    "missing closing parenthesis",
    "unknown_proposition": "agents.a1.task: proposition 'pi3' is not a label of any region; "
    "did you mean 'pi2'? (labels: pi1, pi2)",
    "team_unknown_agent": "team_task: proposition 'a3.pi2': 'a3' is not an agent (agents: a1, a2)",
    "unknown_neighbour": "agents.a1.connected_to: 'a3' is not an agent (agents: a1, a2)",
    "wrong_dimension": "regions.pi1.center: expected 2 coordinates (the region's centre; "
    "workspace.dim is 2), got 3",
}
# The ones that load but fail a check, with the failing check's name.
CHECK_ERRORS = {
    "neighbour_out_of_range": "initial neighbours within sensing radius (Problem 1)",
    "not_in_region": "agents start in a region (Definition 1)",
    "start_collision": "start collision-free (Problem 1)",
}


@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_specs_fail_as_documented(path):
    if path.stem == "yaml_syntax":
        with pytest.raises(SpecError, match=r"^.*yaml_syntax\.yaml:10:4: YAML syntax error"):
            load_mission(path)
    elif path.stem in LOAD_ERRORS:
        with pytest.raises(SpecError) as info:
            load_mission(path)
        assert str(info.value) == f"{path}: {LOAD_ERRORS[path.stem]}"
    else:
        failed = [c.name for c in check_assumptions(load_mission(path)) if not c.passed]
        assert CHECK_ERRORS[path.stem] in failed


def _snapshot():
    return {
        p: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(SPECS.rglob("*"))
        if p.is_file()
    }


def test_no_input_file_is_modified():
    before = _snapshot()
    for p in before:
        if p.suffix == ".yaml":
            try:
                check_assumptions(load_mission(p))
            except SpecError:
                pass
    assert _snapshot() == before  # same files, same bytes, not even touched


def test_paper_tasks_admit_exactly_the_papers_word():
    # Oracle: Spot's language equivalence. With one region label true at each position, each
    # task has exactly one word, the paper's: a1 pi1 pi2 pi1^ω, a2 pi2 pi1 pi2^ω, a3 pi1 pi3 pi2^ω.
    import spot

    m = load_mission(SPECS / "paper_cdc2017.yaml")
    one = "G((pi1 & !pi2 & !pi3) | (!pi1 & pi2 & !pi3) | (!pi1 & !pi2 & pi3))"
    words = {"a1": ("pi1", "pi2", "pi1"), "a2": ("pi2", "pi1", "pi2"), "a3": ("pi1", "pi3", "pi2")}
    for name, (w0, w1, w2) in words.items():
        task = spot.formula(f"({m.agent(name).task}) & {one}")
        word = spot.formula(f"{w0} & X({w1} & X G {w2}) & {one}")
        assert spot.are_equivalent(task, word), name
        delayed = spot.formula(f"{w0} & X({w0} & X({w1} & X G {w2})) & {one}")
        assert not spot.are_equivalent(task, delayed)


def test_paper_plan_is_the_papers_two_rounds():
    from ltlabs.planning import plan_mission

    plan = plan_mission(load_mission(SPECS / "paper_cdc2017.yaml"))
    assert {a: (p.prefix, p.suffix) for a, p in plan.agents.items()} == {
        "a1": (("pi1", "pi2", "pi1"), ("pi1",)),
        "a2": (("pi2", "pi1", "pi2"), ("pi2",)),
        "a3": (("pi1", "pi3", "pi2"), ("pi2",)),
    }
    # Hand-computed: round 1 = 2·√122 + √125, round 2 = 2·√122 + √181, suffix 0.
    expected = 4 * 122**0.5 + 125**0.5 + 181**0.5
    assert abs(plan.cost.prefix - expected) < 1e-9 and plan.cost.suffix == 0.0
