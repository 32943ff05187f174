"""The ``environment:`` section of a spec: the inputs of a reactive mission (issue 18).

A reactive mission has propositions the *environment* sets at the start of every round
(``inputs``: a door closed, a request made). Round k + 1 starts at word position k: the agents
stand in the regions of position k, the environment sets the inputs of position k, and only then
the agents' strategy chooses the regions of position k + 1 (a Mealy machine reading the inputs of
the round it moves in). So ``G (door -> X !pi3)`` says "a round that starts with the door closed
does not end in pi3", and ``G (call -> F pi2)`` "every call is followed, now or later, by a visit
to pi2".

``assume`` is an LTL formula over the inputs only (what the environment promises: ``GF !door``);
the strategy must satisfy ``assume -> tasks``. How the simulation draws the inputs:

- ``script``: a list of rounds, each the list of inputs true in that round (``[]``: none); after
  the last entry the list repeats (``after: cycle``, the default) or the last entry holds forever
  (``after: hold``);
- ``random: {seed, p, length}``: every input is true with probability ``p`` (one number, or one per
  input) independently in each of ``length`` rounds drawn with ``numpy.random.default_rng(seed)``;
  the drawn rounds then repeat. Inputs are therefore an ω-word u·v^ω, and so is the executed play
  (the strategy is finite-state), which is what lets Spot verify the executed run exactly.

Without ``script`` or ``random`` the default is ``random: {seed: 0, p: 0.5, length: 12}``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from ltlabs.errors import SpecError
from ltlabs.spec.ltl import (
    LtlSyntaxError,
    atomic_propositions,
    is_constant,
    is_identifier,
    parse_ltl,
    suggest,
)

__all__ = ["MAX_INPUTS", "MAX_SCRIPT", "EnvironmentSpec", "parse_environment"]

#: Most inputs of a mission: the strategy's table has 2^inputs input letters per state.
MAX_INPUTS = 8
#: Most entries of a script, and largest ``random.length``.
MAX_SCRIPT = 1000
#: Most rounds a reactive run executes (``environment.max_rounds`` is at most this).
MAX_ROUNDS = 10_000

_KEYS = ("inputs", "assume", "script", "after", "random", "max_rounds")
_RANDOM = ("seed", "p", "length")

#: Builds the located error: fail(location, message).
_Fail = Callable[[str, str], SpecError]


@dataclass(frozen=True)
class EnvironmentSpec:
    """The validated ``environment:`` section (module docstring).

    ``script`` holds the inputs true in each round (``mode == "script"``); for ``mode ==
    "random"``, ``p`` is (input, probability) pairs, ``seed`` and ``length`` as in the spec.
    ``max_rounds``: the executed play (until it closes its cycle) may have at most this many
    rounds; a longer one is refused before any simulation.
    """

    inputs: tuple[str, ...]
    assume: str | None = None
    mode: str = "random"
    script: tuple[frozenset[str], ...] = ()
    after: str = "cycle"
    seed: int = 0
    p: tuple[tuple[str, float], ...] = ()
    length: int = 12
    max_rounds: int = 200

    def probability(self, name: str) -> float:
        return dict(self.p).get(name, 0.5)


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "…"


def parse_environment(
    value: object,
    *,
    source: str,
    region_names: Sequence[str],
    labels: Sequence[str],
    agent_names: Sequence[str],
) -> EnvironmentSpec:
    """Validate the ``environment:`` mapping of a spec; every error is a :class:`SpecError` at
    ``environment.…``. An input may not be a region name, a label or an agent name (a task could
    not tell them apart); ``assume`` may only use inputs; script entries only name inputs."""

    def fail(loc: str, message: str) -> SpecError:
        return SpecError(loc, message, source=source)

    if not isinstance(value, Mapping):
        raise fail("environment", f"expected a mapping with 'inputs', got {_show(value)}")
    for key in value:
        if key not in _KEYS:
            hint = suggest(str(key), _KEYS) or f" (expected one of: {', '.join(_KEYS)})"
            raise fail("environment", f"unknown key {_show(key)}{hint}")
    if "inputs" not in value:
        raise fail("environment", "missing required key 'inputs' (the names the environment sets)")
    inputs = _inputs(value["inputs"], fail, set(region_names), set(labels), set(agent_names))
    assume = None
    if value.get("assume") is not None:
        assume = _assume(value["assume"], inputs, fail)
    has_script, has_random = "script" in value, "random" in value
    if has_script and has_random:
        raise fail("environment", "give either 'script' or 'random', not both")
    after = value.get("after", "cycle")
    if after not in ("cycle", "hold"):
        raise fail("environment.after", f"expected 'cycle' or 'hold', got {_show(after)}")
    if "after" in value and not has_script:
        raise fail("environment.after", "applies to a 'script' only")
    max_rounds = _max_rounds(value.get("max_rounds", 200), fail)
    if has_script:
        script = _script(value["script"], inputs, fail)
        return EnvironmentSpec(
            tuple(inputs),
            assume,
            mode="script",
            script=script,
            after=str(after),
            max_rounds=max_rounds,
        )
    seed, probs, length = _random(value.get("random", {}), inputs, fail)
    return EnvironmentSpec(
        tuple(inputs),
        assume,
        mode="random",
        seed=seed,
        p=probs,
        length=length,
        max_rounds=max_rounds,
    )


def _inputs(
    raw: object, fail: _Fail, regions: set[str], labels: set[str], agents: set[str]
) -> list[str]:
    """``environment.inputs``: distinct valid names, none a region, label or agent name."""
    if not isinstance(raw, (list, tuple)) or not raw:
        raise fail("environment.inputs", f"expected a non-empty list of names, got {_show(raw)}")
    if len(raw) > MAX_INPUTS:
        raise fail(
            "environment.inputs",
            f"{len(raw)} inputs; a mission has at most {MAX_INPUTS} (the strategy reads "
            f"2^inputs letters in every state)",
        )
    inputs: list[str] = []
    for n, name in enumerate(raw):
        loc = f"environment.inputs[{n}]"
        if not is_identifier(name):
            raise fail(
                loc,
                f"input {_show(name)} is not a valid name (letters, digits and '_', not "
                f"starting with a digit; quote YAML's on/off/yes/no)",
            )
        if is_constant(name):
            raise fail(loc, f"{name!r} is a constant in LTL, not usable as an input")
        if name in inputs:
            raise fail("environment.inputs", f"{name!r} is listed twice")
        if name in regions:
            raise fail(loc, f"input {name!r} is also a region name; rename one of them")
        if name in labels:
            raise fail(loc, f"input {name!r} is also a region label; rename one of them")
        if name in agents:
            raise fail(loc, f"input {name!r} is also an agent name; rename one of them")
        inputs.append(name)
    return inputs


def _max_rounds(value: object, fail: _Fail) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise fail("environment.max_rounds", f"expected an integer ≥ 1, got {_show(value)}")
    if value > MAX_ROUNDS:
        raise fail("environment.max_rounds", f"expected at most {MAX_ROUNDS:,}, got {value}")
    return int(value)


def _random(
    rnd: object, inputs: list[str], fail: _Fail
) -> tuple[int, tuple[tuple[str, float], ...], int]:
    """``environment.random`` (absent or null: the defaults): (seed, per-input p, length)."""
    if rnd is None:
        rnd = {}
    if not isinstance(rnd, Mapping):
        raise fail(
            "environment.random", f"expected a mapping {{seed, p, length}}, got {_show(rnd)}"
        )
    for key in rnd:
        if key not in _RANDOM:
            hint = suggest(str(key), _RANDOM) or f" (expected one of: {', '.join(_RANDOM)})"
            raise fail("environment.random", f"unknown key {_show(key)}{hint}")
    seed = rnd.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise fail("environment.random.seed", f"expected an integer ≥ 0, got {_show(seed)}")
    length = rnd.get("length", 12)
    if isinstance(length, bool) or not isinstance(length, int) or not 1 <= length <= MAX_SCRIPT:
        raise fail(
            "environment.random.length",
            f"expected an integer from 1 to {MAX_SCRIPT}, got {_show(length)}",
        )
    p_raw = rnd.get("p", 0.5)
    if isinstance(p_raw, Mapping):
        p: dict[str, float] = {}
        for name, x in p_raw.items():
            if name not in inputs:
                raise fail(
                    "environment.random.p",
                    f"{_show(name)} is not an input{suggest(str(name), inputs)} "
                    f"(inputs: {', '.join(inputs)})",
                )
            p[name] = _probability(x, f"environment.random.p.{name}", fail)
        probs = tuple((n, p.get(n, 0.5)) for n in inputs)
    else:
        x = _probability(p_raw, "environment.random.p", fail)
        probs = tuple((n, x) for n in inputs)
    return int(seed), probs, int(length)


def _probability(x: object, loc: str, fail: _Fail) -> float:
    ok = isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))
    if not ok or not 0.0 <= float(x) <= 1.0:  # type: ignore[arg-type]
        raise fail(loc, f"expected a probability from 0 to 1, got {_show(x)}")
    return float(x)  # type: ignore[arg-type]


def _assume(text: object, inputs: list[str], fail: _Fail) -> str:
    loc = "environment.assume"
    if not isinstance(text, str) or not text.strip():
        raise fail(loc, f"expected an LTL formula over the inputs (a string), got {_show(text)}")
    try:
        f = parse_ltl(text)
    except LtlSyntaxError as exc:
        raise fail(loc, f"LTL syntax error\n{exc.caret}") from None
    for prop in atomic_propositions(f):
        if prop not in inputs:
            raise fail(
                loc,
                f"proposition {prop!r} is not an input{suggest(prop, inputs)}: the assumption "
                f"is over the environment's inputs only (inputs: {', '.join(inputs)})",
            )
    return text


def _script(value: object, inputs: list[str], fail: _Fail) -> tuple[frozenset[str], ...]:
    loc = "environment.script"
    if not isinstance(value, (list, tuple)) or not value:
        raise fail(
            loc, f"expected a non-empty list of rounds (each a list of inputs), got {_show(value)}"
        )
    if len(value) > MAX_SCRIPT:
        raise fail(loc, f"{len(value)} rounds; a script has at most {MAX_SCRIPT}")
    out = []
    for n, entry in enumerate(value):
        if entry is None:
            entry = []
        if isinstance(entry, str):
            entry = [entry]
        if not isinstance(entry, (list, tuple)):
            raise fail(f"{loc}[{n}]", f"expected a list of inputs, got {_show(entry)}")
        names = set()
        for m, name in enumerate(entry):
            if name not in inputs:
                hint = suggest(str(name), inputs) if isinstance(name, str) else ""
                raise fail(
                    f"{loc}[{n}][{m}]",
                    f"{_show(name)} is not an input{hint} (inputs: {', '.join(inputs)})",
                )
            names.add(name)
        out.append(frozenset(names))
    return tuple(out)


def environment_schema(ltl: dict[str, object], names: dict[str, object]) -> dict[str, object]:
    """The JSON Schema of the ``environment:`` section (``ltlabs schema``; structure only)."""
    entry = {"type": "array", "items": {"type": "string"}}
    return {
        "type": "object",
        "required": ["inputs"],
        "additionalProperties": False,
        "properties": {
            "inputs": {**names, "minItems": 1, "maxItems": MAX_INPUTS},
            "assume": ltl,
            "script": {"type": "array", "minItems": 1, "maxItems": MAX_SCRIPT, "items": entry},
            "after": {"enum": ["cycle", "hold"]},
            "random": {
                "type": "object",
                "additionalProperties": False,
                "properties": {
                    "seed": {"type": "integer", "minimum": 0},
                    "p": {
                        "anyOf": [
                            {"type": "number", "minimum": 0, "maximum": 1},
                            {
                                "type": "object",
                                "additionalProperties": {
                                    "type": "number",
                                    "minimum": 0,
                                    "maximum": 1,
                                },
                            },
                        ]
                    },
                    "length": {"type": "integer", "minimum": 1, "maximum": MAX_SCRIPT},
                },
            },
            "max_rounds": {"type": "integer", "minimum": 1, "maximum": MAX_ROUNDS},
        },
    }
