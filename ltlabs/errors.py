"""One exception hierarchy for everything ltlabs reports to a user.

The CLI catches :class:`LtlabsError` and prints its message (no traceback) and exits with its
``exit_code``: 1 for an invalid spec or input (:class:`SpecError`), 2 for a planning-level outcome
(:class:`PlanningError`: no plan, or a round that cannot be placed, :class:`PlacementError`), 3
for a violated guarantee during execution (:class:`GuaranteeViolation`). Any other exception is a
bug and exits with code 3.
"""

from __future__ import annotations

from typing import Any


class LtlabsError(Exception):
    """Root of every error ltlabs raises on purpose."""

    exit_code = 1


class SpecError(LtlabsError, ValueError):
    """A spec file is invalid. The message names the file and the place in it.

    >>> str(SpecError("agents.a2.sensing_radius", "expected a positive number, got 'far'",
    ...               source="specs/x.yaml"))
    "specs/x.yaml: agents.a2.sensing_radius: expected a positive number, got 'far'"
    """

    def __init__(self, location: str, message: str, *, source: str | None = None):
        self.location = location
        self.message = message
        self.source = source
        parts = [p for p in (source, location) if p]
        super().__init__(": ".join([*parts, message]))


class PlanningError(LtlabsError):
    """No plan exists; ``diagnosis`` says why (exit code 2)."""

    exit_code = 2
    status = "no-plan"

    def __init__(self, message: str, *, diagnosis: dict[str, Any] | None = None):
        super().__init__(message)
        self.diagnosis = diagnosis or {}

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` form of a failed plan: ``{status, message, diagnosis}``."""
        return {"status": self.status, "message": str(self), "diagnosis": self.diagnosis}


class UnsatisfiableError(PlanningError):
    """A task (an agent's, or the team's) has no accepting run on the transition systems."""

    status = "unsatisfiable"


class InfeasibleError(PlanningError):
    """The tasks are satisfiable alone but not under the connectivity constraints."""

    status = "infeasible"


class PlacementError(PlanningError):
    """A round's agents cannot all be given goal configurations: their footprints do not fit in
    a target region, or must-stay partners cannot be placed within reach
    (:func:`ltlabs.abstraction.placement.place_round`). A planning-level outcome: exit code 2,
    the spec itself is valid. ``diagnosis``: ``kind`` "placement", ``round``, ``targets``,
    ``reason``."""

    status = "unplaceable"


class GuaranteeViolation(LtlabsError):
    """A monitored guarantee of the paper failed during execution (exit code 3)."""

    exit_code = 3

    def __init__(
        self,
        message: str,
        *,
        agent: str | None = None,
        time: float | None = None,
        guarantee: str | None = None,
    ):
        super().__init__(message)
        self.agent = agent
        self.time = time
        self.guarantee = guarantee
