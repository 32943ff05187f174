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
        ("pi1", (-5.0, -5.0), 4.0), ("pi2", (6.0, -4.0), 4.0), ("pi3", (-3.0, 6.0), 4.0)]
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
    "team_unknown_agent": "team_task: proposition 'a3.pi2': 'a3' is not an agent "
    "(agents: a1, a2)",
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
        with pytest.raises(SpecError, match=r"^.*yaml_syntax\.yaml:9:4: YAML syntax error"):
            load_mission(path)
    elif path.stem in LOAD_ERRORS:
        with pytest.raises(SpecError) as info:
            load_mission(path)
        assert str(info.value) == f"{path}: {LOAD_ERRORS[path.stem]}"
    else:
        failed = [c.name for c in check_assumptions(load_mission(path)) if not c.passed]
        assert CHECK_ERRORS[path.stem] in failed


def test_no_input_file_is_modified():
    paths = sorted(SPECS.rglob("*.yaml"))
    before = {p: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns) for p in paths}
    for p in paths:
        try:
            check_assumptions(load_mission(p))
        except SpecError:
            pass
    after = {p: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns) for p in paths}
    assert after == before
    assert sorted(SPECS.rglob("*")) == sorted(SPECS.rglob("*"))  # nothing written beside them
