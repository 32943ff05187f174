"""The LTL tasks of a spec (``agents.<name>.task`` over region labels, ``team_task`` over
``agent.label`` propositions): Spot's syntax check with the hints a user needs (a label that Spot
reads as an operator, a misspelt label or agent).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ltlabs.errors import SpecError
from ltlabs.spec.ltl import LtlSyntaxError, atomic_propositions, parse_ltl, reads_as_itself, suggest
from ltlabs.spec.model import AgentSpec
from ltlabs.spec.values import ValueReader, show

if TYPE_CHECKING:
    import spot

__all__ = ["TaskReader"]


class TaskReader(ValueReader):
    """``agents.<name>.task`` and ``team_task``."""

    def formula(self, value: object, loc: str, labels: Sequence[str] = ()) -> spot.formula:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(loc, f"expected an LTL formula (a string), got {show(value)}")
        try:
            return parse_ltl(value)
        except LtlSyntaxError as exc:
            # A label such as X, U or M is an operator to Spot unless quoted.
            words = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", value))
            ops = [lb for lb in labels if lb in words and not reads_as_itself(lb)]
            hint = (
                f'\n(label {ops[0]!r} is an LTL operator to Spot: quote it, e.g. F "{ops[0]}")'
                if ops
                else ""
            )
            raise self.fail(loc, f"LTL syntax error\n{exc.caret}{hint}") from None

    def unknown_label(self, loc: str, prop: str, labels: list[str], text: str, lead: str) -> None:
        hint = suggest(prop, labels)
        quoted = [lb for lb in labels if lb in text and not reads_as_itself(lb)]
        if quoted:
            hint += (
                f' (Spot reads {quoted[0]} as an operator applied to a name: write "{quoted[0]}")'
            )
        raise self.fail(
            loc, f"{lead} {prop!r} is not a label of any region{hint} (labels: {', '.join(labels)})"
        )

    def agent_task(self, value: object, loc: str, labels: list[str]) -> str:
        f = self.formula(value, loc, labels)
        for prop in atomic_propositions(f):
            if "." in prop:
                raise self.fail(
                    loc,
                    f"proposition {prop!r}: an agent's task uses plain region labels (write "
                    f"{prop.partition('.')[2]}); agent.label propositions belong in team_task",
                )
            if prop not in labels:
                self.unknown_label(loc, prop, labels, str(value), "proposition")
        return str(value)

    def team_task(self, value: object, agents: tuple[AgentSpec, ...], labels: list[str]) -> str:
        loc = "team_task"
        names = [a.name for a in agents]
        try:
            f = self.formula(value, loc, labels)
        except SpecError as exc:
            raise self.fail(loc, exc.message + self.operator_agents(names, value, labels)) from None
        for prop in atomic_propositions(f):
            agent, dot, label = prop.partition(".")
            if not dot and prop in getattr(self, "inputs", ()):
                continue  # an input of the environment (ltlabs.spec.environment)
            if not dot:
                raise self.fail(
                    loc,
                    f"proposition {prop!r} must name an agent: write agent.label "
                    f"(e.g. {names[0]}.{prop}){self.operator_agents(names, value, labels)}",
                )
            if agent not in names:
                raise self.fail(
                    loc,
                    f"proposition {prop!r}: {agent!r} is not an agent{suggest(agent, names)} "
                    f"(agents: {', '.join(names)}){self.operator_agents(names, value, labels)}",
                )
            if label not in labels:
                self.unknown_label(loc, label, labels, str(value), f"proposition {prop!r}: label")
        return str(value)

    @staticmethod
    def operator_agents(names: list[str], text: object, labels: list[str]) -> str:
        """The hint to quote ``agent.label`` for the first agent named in ``text`` whose name
        Spot reads as an operator (``Fa.pi1`` is ``F a.pi1``; ``X.pi1`` is ``X .pi1``)."""
        if not isinstance(text, str):
            return ""
        for name in names:
            used = re.search(rf"(?<![\w.\"]){re.escape(name)}\.(\w*)", text)
            if used:
                example = f"{name}.{used.group(1) or (labels[0] if labels else 'label')}"
                if not reads_as_itself(example):
                    return (
                        f"\n(Spot reads agent {name!r} as an LTL operator applied to the rest: "
                        f'quote its propositions, e.g. "{example}")'
                    )
        return ""
