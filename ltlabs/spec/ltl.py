"""Syntax and vocabulary checks of the LTL tasks of a spec, with Spot's own parser.

Only parsing happens here (``spot.parse_infix_psl``); translation to automata is
:mod:`ltlabs.logic`'s job. What Spot 2.13 accepts, measured with ``spot.formula``:

- ``a1.pi2`` and ``"a1.pi2"`` are the same atomic proposition (a dot inside a name is fine,
  quotes are optional);
- a name that starts with ``F``, ``G`` or ``X`` followed by a lower-case letter is read as that
  operator applied to the rest: ``Fred`` is ``F red``, ``Xray.pi1`` is ``X ray.pi1``; such names
  must be quoted (``"Fred"``);
- ``true``/``false`` (also ``TRUE``, ``FALSE``, ``1``, ``0``) are constants, refused as labels;
- a syntax error comes with caret text (``>>> formula`` / ``^^^`` / reason), kept verbatim.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from typing import TypeGuard

import spot

__all__ = [
    "IDENTIFIER",
    "LtlSyntaxError",
    "atomic_propositions",
    "is_constant",
    "is_identifier",
    "parse_ltl",
    "reads_as_itself",
    "suggest",
]

#: Names of regions, labels and agents: usable as Spot atomic propositions. Match it with
#: ``fullmatch`` (:func:`is_identifier`): Python's ``$`` also matches before a final newline, so
#: ``match`` passes ``"a2\n"``. (The pattern keeps ``^…$`` for the JSON Schema, whose ECMA ``$``
#: is the end of the text.)
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def is_identifier(name: object) -> TypeGuard[str]:
    r"""Whether ``name`` is a valid region, label or agent name (the whole text, no newline).

    >>> is_identifier("a2"), is_identifier("a2\n"), is_identifier("2a")
    (True, False, False)
    """
    return isinstance(name, str) and IDENTIFIER.fullmatch(name) is not None


class LtlSyntaxError(ValueError):
    """Spot rejected a formula; ``caret`` is Spot's caret text."""

    def __init__(self, caret: str):
        super().__init__(caret)
        self.caret = caret


def parse_ltl(text: str) -> spot.formula:
    """Parse ``text`` with Spot's infix (P)LTL parser.

    Raises
    ------
    LtlSyntaxError
        with Spot's own caret text when Spot reports any error (Spot recovers from some errors
        and still returns a formula; such a formula is not what the user wrote, so it is refused).
    """
    parsed = spot.parse_infix_psl(text)
    if parsed.errors:
        try:
            spot.formula(text)
        except SyntaxError as exc:  # Spot formats the carets in this message
            raise LtlSyntaxError(str(exc).strip("\n")) from None
        raise LtlSyntaxError(f">>> {text}\nsyntax error")  # pragma: no cover (Spot always raises)
    return parsed.f


def atomic_propositions(f: spot.formula) -> list[str]:
    """The atomic propositions of ``f``, by name (quotes removed), in order of first occurrence."""
    return [ap.ap_name() for ap in spot.atomic_prop_collect(f)]


def reads_as_itself(name: str) -> bool:
    """Whether Spot reads ``name`` unquoted as the single atomic proposition ``name``."""
    parsed = spot.parse_infix_psl(name)
    return (
        not parsed.errors
        and parsed.f.is_leaf()
        and parsed.f.kind() == spot.op_ap
        and (parsed.f.ap_name() == name)
    )


def is_constant(name: str) -> bool:
    """Whether Spot reads ``name`` unquoted as the constant true or false (``true``, ``TRUE``…)."""
    parsed = spot.parse_infix_psl(name)
    return not parsed.errors and (parsed.f.is_tt() or parsed.f.is_ff())


def suggest(word: str, choices: Iterable[object]) -> str:
    """'; did you mean 'x'?' for the closest choice (difflib), or '' when none is close."""
    close = difflib.get_close_matches(word, [str(c) for c in choices], n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""
