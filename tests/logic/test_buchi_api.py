"""Buchi's word API refuses what is not a word of label sets (issue 16: a plan's region names
passed as letters were read character by character and returned False silently)."""

import pytest

from ltlabs.logic import translate


def test_strings_are_refused_not_iterated():
    b = translate("GF pi1 & GF pi2")
    with pytest.raises(TypeError, match="a word is a sequence of letters"):
        b.accepts("pi1", [{"pi2"}])
    with pytest.raises(TypeError, match="a letter is a set of propositions"):
        b.accepts(["pi1", "pi2"], [{"pi2"}, {"pi1"}])  # region names, not label sets
    with pytest.raises(TypeError, match="a letter is a set"):
        b.letter("pi2")
    with pytest.raises(TypeError, match="a letter is a set"):
        b.states_after(["pi1"])
    with pytest.raises(TypeError, match="propositions are strings"):
        b.accepts([{1}], [{"pi1"}])


def test_unknown_propositions_are_refused_unless_asked_to_drop_them():
    b = translate("GF pi1 & GF pi2")
    with pytest.raises(ValueError, match=r"'pi3' not in the automaton's alphabet \(pi1, pi2\)"):
        b.accepts([{"pi3"}], [{"pi1"}, {"pi2"}])
    with pytest.raises(ValueError, match="not in the automaton's alphabet"):
        b.letter({"p", "i", "2"})
    # dropped on request: the word reads as if they were absent
    assert b.accepts([{"pi3"}], [{"pi1", "dock"}, {"pi2"}], ignore_unknown=True)
    assert not b.accepts([{"pi3"}], [{"pi1", "dock"}], ignore_unknown=True)
    assert b.letter({"pi2", "dock"}, ignore_unknown=True) == "!pi1 & pi2"


def test_well_formed_words_still_decide_acceptance():
    b = translate("F(pi1 & X pi2)")
    assert b.accepts([{"pi1"}, {"pi2"}], [set()])
    assert not b.accepts([{"pi1"}, set()], [{"pi1"}])  # pi1 never followed by pi2 … repeated
    assert b.accepts([], [{"pi1"}, {"pi2"}])
    assert b.states_after([{"pi1"}, {"pi2"}]).any()
