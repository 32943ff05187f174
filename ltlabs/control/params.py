"""The controller's parameters: one source, :class:`ltlabs.spec.model.ControllerOptions` (the
spec's ``controller:`` section). ``Gains`` is that class under the controller's name;
``Gains.resolve(mission, gains=None, **overrides)`` resolves a run's parameters once and
:func:`with_gains` puts them in the run's mission, which every later stage reads (goals, the
planner when it replans, the controller, the monitors). docs/control.md lists every parameter,
its default and why."""

from __future__ import annotations

import dataclasses

from ltlabs.spec.model import ControllerOptions as Gains
from ltlabs.spec.model import Mission

__all__ = ["Gains", "with_gains"]


def with_gains(mission: Mission, gains: Gains) -> Mission:
    """``mission`` whose ``controller:`` section is ``gains`` (the mission itself when they are
    its own, so the per-mission caches, e.g. ``build_team``, are kept)."""
    if gains == mission.controller:
        return mission
    return dataclasses.replace(mission, controller=gains)
