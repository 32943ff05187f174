"""The generic readers of a spec's values (numbers, names, vectors, choices, mappings), each
failing with a :class:`~ltlabs.errors.SpecError` that names the file and the dotted location, and
the limits every spec obeys. The sections are read by :mod:`ltlabs.spec.loader` and its section
modules (:mod:`~ltlabs.spec.robot_fields`, :mod:`~ltlabs.spec.task_fields`,
:mod:`~ltlabs.spec.options`), all subclasses of :class:`ValueReader`.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping
from typing import Any

from ltlabs.errors import SpecError
from ltlabs.spec.ltl import is_identifier, suggest

__all__ = ["MAX_MAGNITUDE", "ValueReader", "is_number", "show"]


def show(value: object) -> str:
    """A value as the user wrote it, for messages (YAML spelling of null and booleans), at most
    80 characters, in time bounded whatever the value's size (a list of 10⁹ items from YAML
    aliases, an integer of 5,000 digits that Python refuses to print)."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        return "a mapping" if value else "an empty mapping"
    if isinstance(value, int) and abs(value) >= 10**20:  # beyond float range, 400 digits
        digits = int(abs(value).bit_length() * math.log10(2)) + 1
        if digits > 4000:  # str() refuses beyond 4,300 digits (sys.get_int_max_str_digits)
            return f"an integer of about {digits} digits"
        return f"an integer of {len(str(abs(value)))} digits"
    text = SHORT_REPR.repr(value)
    return text if len(text) <= 80 else text[:77] + "…"


SHORT_REPR = reprlib.Repr()
SHORT_REPR.maxlevel, SHORT_REPR.maxlist, SHORT_REPR.maxtuple, SHORT_REPR.maxdict = 2, 6, 6, 4
SHORT_REPR.maxstring, SHORT_REPR.maxother, SHORT_REPR.maxlong = 78, 78, 40


#: Largest magnitude of any number in a spec (metres, seconds, kilograms, weights). Beyond it
#: squares of distances lose all precision or overflow (1e200 m → inf), and the numbers make no
#: sense for a robot team; refused with the place in the file.
MAX_MAGNITUDE = 1e6
#: Smallest robot dimension (link length and width, base semi-axis) in metres: thinner ellipsoids
#: make the separation tests of ltlabs.geometry ill-conditioned (1e-300 overflows).
MIN_LENGTH = 1e-4
#: Smallest mass in kilograms: lighter links make the mass matrix numerically singular.
MIN_MASS = 1e-4
#: Most regions and agents of a spec: the assumption checks compare every pair, and the plan's
#: products grow with both (limits far above what the planner can solve, so never in the way).
MAX_REGIONS = 1000
MAX_AGENTS = 500
#: Most times the suffix cycle is executed (``simulation.suffix_repeats``).
MAX_SUFFIX_REPEATS = 1000
#: Most samples of one round, ``simulation.max_time_per_round / simulation.sample_dt`` (each
#: sample stores every link's pose; the default is 120 s / 0.05 s = 2,400).
MAX_SAMPLES_PER_ROUND = 100_000


def is_number(value: object) -> bool:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an int beyond float range (10**400)
        return False


class ValueReader:
    """Reads the values of one spec file (``source`` names it in every message)."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, location: str, message: str) -> SpecError:
        return SpecError(location, message, source=self.source)

    # ----------------------------------------------------------------- generic values
    def mapping(
        self,
        value: object,
        loc: str,
        allowed: tuple[str, ...],
        required: tuple[str, ...] = (),
        *,
        what: str = "a mapping",
    ) -> dict[Any, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(loc, f"expected {what}, got {show(value)}")
        for key in value:
            if key not in allowed:
                hint = suggest(str(key), allowed) or f" (expected one of: {', '.join(allowed)})"
                raise self.fail(loc, f"unknown key {show(key)}{hint}")
        for key in required:
            if key not in value:
                raise self.fail(loc, f"missing required key {key!r}")
        return dict(value)

    def number(
        self, value: object, loc: str, *, kind: str = "any", minimum: float | None = None
    ) -> float:
        """``kind``: "any", "positive" or "non-negative"; ``minimum``: a lower bound (for
        positive lengths). Every number is at most :data:`MAX_MAGNITUDE` in magnitude."""
        text = {"any": "a number", "positive": "a positive number"}.get(kind, f"a {kind} number")
        if not is_number(value):
            raise self.fail(loc, f"expected {text}, got {show(value)}")
        x = float(value)  # type: ignore[arg-type]  # _is_number: an int or a float
        if (kind == "positive" and x <= 0) or (kind == "non-negative" and x < 0):
            raise self.fail(loc, f"expected {text}, got {show(value)}")
        if abs(x) > MAX_MAGNITUDE:
            raise self.fail(loc, f"expected {text} of at most {MAX_MAGNITUDE:g}, got {show(value)}")
        if minimum is not None and x < minimum:
            raise self.fail(loc, f"expected {text} of at least {minimum:g}, got {show(value)}")
        return x

    def integer(self, value: object, loc: str, *, minimum: int, maximum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(loc, f"expected an integer ≥ {minimum}, got {show(value)}")
        if maximum is not None and value > maximum:
            raise self.fail(loc, f"expected an integer of at most {maximum:,}, got {show(value)}")
        return int(value)

    def choice(self, value: object, loc: str, choices: tuple[str, ...]) -> str:
        if value not in choices:
            hint = suggest(str(value), choices) if isinstance(value, str) else ""
            listed = " or ".join(f"{c!r}" for c in choices)
            if len(choices) > 2:
                listed = "one of " + ", ".join(f"{c!r}" for c in choices)
            raise self.fail(loc, f"expected {listed}, got {show(value)}{hint}")
        return str(value)

    def name(self, value: object, loc: str, what: str) -> str:
        if not is_identifier(value):
            hint = ""
            if isinstance(value, bool) or value is None:
                # YAML 1.1 reads unquoted on/off/yes/no/y/n/true/false as booleans, ~/null as null
                hint = (
                    "; YAML reads an unquoted on, off, yes, no, true, false (or null, ~) as "
                    "that value, not as a name: quote it, e.g. 'on'"
                )
            raise self.fail(
                loc,
                f"{what} {show(value)} is not a valid name (letters, digits and '_', "
                f"not starting with a digit){hint}",
            )
        return value

    def vector(self, value: object, loc: str, dim: int, what: str) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or not all(is_number(v) for v in value):
            raise self.fail(loc, f"expected a list of {dim} numbers, got {show(value)}")
        if len(value) != dim:
            raise self.fail(
                loc,
                f"expected {dim} coordinates ({what}; workspace.dim is {dim}), got {len(value)}",
            )
        return tuple(self.number(v, f"{loc}[{n}]") for n, v in enumerate(value))

    def string_list(self, value: object, loc: str, what: str) -> list[str]:
        if not isinstance(value, (list, tuple)):
            raise self.fail(loc, f"expected a list of {what}, got {show(value)}")
        out: list[str] = []
        for n, item in enumerate(value):
            if not isinstance(item, str):
                raise self.fail(f"{loc}[{n}]", f"expected a name, got {show(item)}")
            if item in out:
                raise self.fail(loc, f"{item!r} is listed twice")
            out.append(item)
        return out
