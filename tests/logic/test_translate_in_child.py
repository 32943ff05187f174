"""Spot's translation in a forked child under a time limit (logic.buchi.translate_in_child),
which the task automata and the reactive games' parity automata share."""

import time

import pytest
import spot

from ltlabs.errors import LtlabsError
from ltlabs.logic import buchi, synthesis
from ltlabs.logic.buchi import translate_in_child

FORMULA = spot.formula("GF a & GF b & G (c -> X !a) & F G (b | c)")


def test_the_child_gives_spots_own_automaton():
    child = translate_in_child(FORMULA, ("Buchi", "sbacc"), 60.0, "task", "too slow")
    assert spot.are_equivalent(child, spot.translate(FORMULA, "Buchi", "sbacc"))
    assert child.prop_state_acc().is_true()  # the options reached the child


@pytest.fixture
def slow_child(monkeypatch):
    """A child that needs 30 s before Spot's translation: over any limit below that, whatever the
    load (a fast translation under a 0 s limit raced the parent's poll and sometimes won)."""
    translate = buchi._translate_child

    def late(*args):
        time.sleep(30.0)
        translate(*args)

    monkeypatch.setattr(buchi, "_translate_child", late)


def test_a_child_over_its_time_limit_is_an_error_naming_the_place(slow_child):
    started = time.monotonic()
    with pytest.raises(LtlabsError) as info:
        translate_in_child(FORMULA, ("Buchi", "sbacc"), 0.5, "agents.a1.task", "did not finish")
    assert time.monotonic() - started < 20.0  # killed at the limit, not waited for
    assert str(info.value) == "agents.a1.task: did not finish"


def test_the_parity_automaton_of_a_large_formula_is_translated_in_a_child(monkeypatch):
    monkeypatch.setattr(synthesis, "_IN_PROCESS_LENGTH", 0)  # every formula counts as large
    aut = synthesis.parity_automaton(FORMULA, time_limit=60.0)
    ok, is_max, is_odd = aut.acc().is_parity(True)
    assert ok and is_max and is_odd and spot.is_deterministic(aut)
    assert spot.are_equivalent(aut, spot.translate(FORMULA))


def test_a_large_parity_translation_over_its_limit_names_the_game(monkeypatch, slow_child):
    monkeypatch.setattr(synthesis, "_IN_PROCESS_LENGTH", 0)
    with pytest.raises(LtlabsError, match=r"group a1,a2: .*deterministic parity automaton"):
        synthesis.parity_automaton(FORMULA, time_limit=0.5, location="group a1,a2")
