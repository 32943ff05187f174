"""Spot's translation in a forked child under a time limit (logic.buchi.translate_in_child),
which the task automata and the reactive games' parity automata share."""

import pytest
import spot

from ltlabs.errors import LtlabsError
from ltlabs.logic import synthesis
from ltlabs.logic.buchi import translate_in_child

FORMULA = spot.formula("GF a & GF b & G (c -> X !a) & F G (b | c)")


def test_the_child_gives_spots_own_automaton():
    child = translate_in_child(FORMULA, ("Buchi", "sbacc"), 60.0, "task", "too slow")
    assert spot.are_equivalent(child, spot.translate(FORMULA, "Buchi", "sbacc"))
    assert child.prop_state_acc().is_true()  # the options reached the child


def test_a_child_over_its_time_limit_is_an_error_naming_the_place():
    with pytest.raises(LtlabsError) as info:
        translate_in_child(FORMULA, ("Buchi", "sbacc"), 0.0, "agents.a1.task", "did not finish")
    assert str(info.value) == "agents.a1.task: did not finish"


def test_the_parity_automaton_of_a_large_formula_is_translated_in_a_child(monkeypatch):
    monkeypatch.setattr(synthesis, "_IN_PROCESS_LENGTH", 0)  # every formula counts as large
    aut = synthesis.parity_automaton(FORMULA, time_limit=60.0)
    ok, is_max, is_odd = aut.acc().is_parity(True)
    assert ok and is_max and is_odd and spot.is_deterministic(aut)
    assert spot.are_equivalent(aut, spot.translate(FORMULA))
    with pytest.raises(LtlabsError, match="deterministic parity automaton"):
        synthesis.parity_automaton(FORMULA, time_limit=0.0, location="group a1,a2")
