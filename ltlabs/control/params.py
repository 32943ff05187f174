"""The controller's parameters: one source, :class:`ltlabs.spec.model.ControllerOptions` (the
spec's ``controller:`` section). ``Gains`` is that class under the controller's name;
``Gains.from_mission(mission, **overrides)`` gives the mission's options with some replaced.
docs/control.md lists every parameter, its default and why."""

from __future__ import annotations

from ltlabs.spec.model import ControllerOptions as Gains

__all__ = ["Gains"]
