"""The registry of the assumption checks: what a check is given (:class:`Context`, the mission with
its robot models and start configurations, each computed once), what it returns
(:class:`Outcome`) and what is reported (:class:`Check`). A check is one function registered with
:func:`assumption_check` in :data:`ASSUMPTIONS`; :mod:`ltlabs.abstraction.assumptions` holds the
paper's checks and runs them, :mod:`ltlabs.abstraction.action_reach` the actions' one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs import rules
from ltlabs.errors import LtlabsError, SpecError
from ltlabs.spec.model import AgentSpec, Mission

if TYPE_CHECKING:
    from ltlabs.geometry import Ellipsoid

__all__ = [
    "ASSUMPTIONS",
    "Agents",
    "Assumption",
    "Check",
    "Context",
    "Failures",
    "Outcome",
    "assumption_check",
    "plural",
]

Failures = list[tuple[str, str]]


@dataclass(frozen=True)
class Check:
    """One named check. ``failures`` lists (location in the spec file, message) per failing item;
    ``fatal`` failures make planning meaningless (:func:`require_valid` raises on them)."""

    name: str
    passed: bool
    detail: str
    fatal: bool = False
    failures: tuple[tuple[str, str], ...] = field(default=())

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "passed": self.passed,
            "detail": self.detail,
            "fatal": self.fatal,
            "failures": [{"location": loc, "message": msg} for loc, msg in self.failures],
        }


@dataclass(frozen=True)
class Outcome:
    """What one assumption function returns: its failures, the detail printed when it passes, and
    whether the failures are fatal (None: the assumption's default)."""

    failures: Failures
    detail: str
    fatal: bool | None = None


@dataclass(frozen=True)
class Assumption:
    """A registered check: ``check(ctx) -> Outcome``; ``needs_robots`` checks are left out when a
    robot model cannot be built."""

    name: str
    check: Callable[[Context], Outcome]
    fatal: bool
    needs_robots: bool
    #: listed only for a spec with actions
    only_with_actions: bool = False

    def run(self, ctx: Context) -> Check:
        out = self.check(ctx)
        fatal = self.fatal if out.fatal is None else out.fatal
        if out.failures:
            detail = "; ".join(m for _, m in out.failures)
            return Check(self.name, False, detail, fatal, tuple(out.failures))
        return Check(self.name, True, out.detail, fatal)


#: Every assumption check, by name, in the order they run and print.
ASSUMPTIONS: dict[str, Assumption] = {}


def assumption_check(
    name: str, *, fatal: bool = False, needs_robots: bool = True, only_with_actions: bool = False
) -> Callable[[Callable[[Context], Outcome]], Callable[[Context], Outcome]]:
    """Register the decorated ``check(ctx) -> Outcome`` in :data:`ASSUMPTIONS` under ``name``."""

    def register(fn: Callable[[Context], Outcome]) -> Callable[[Context], Outcome]:
        ASSUMPTIONS[name] = Assumption(name, fn, fatal, needs_robots, only_with_actions)
        return fn

    return register


def plural(count: int, noun: str) -> str:
    """``count`` and ``noun``, plural unless the count is 1: "1 link", "3 links"."""
    return f"{count} {noun}{'s' * (count != 1)}"


class Agents:
    """Robot models and start configurations, built once per agent."""

    def __init__(self, mission: Mission):
        from ltlabs.robots.team import robot_of

        dim = mission.workspace.dim
        self.robot: dict[str, Any] = {}
        self.q: dict[str, np.ndarray] = {}
        self.errors: Failures = []
        cache: dict[Any, Any] = {}
        for a in mission.agents:
            loc = f"agents.{a.name}.robot"
            try:
                if a.robot not in cache:
                    cache[a.robot] = robot_of(a.robot, dim)
                robot = cache[a.robot]
            except LtlabsError as exc:
                msg = exc.message if isinstance(exc, SpecError) else str(exc)
                self.errors.append((loc, f"{a.name}: cannot build the robot model: {msg}"))
                continue
            self.robot[a.name] = robot
            n_joints = robot.n_start_joints  # held joints (robot.hold_joints) are listed too
            if len(a.start_joints) != n_joints:
                self.errors.append(
                    (
                        f"agents.{a.name}.start.joints",
                        f"{a.name}: the robot has {plural(n_joints, 'joint')}, start.joints gives "
                        f"{len(a.start_joints)}",
                    )
                )
                continue
            self.q[a.name] = robot.q_from(np.asarray(a.start_base), np.asarray(a.start_joints))

    def base(self, a: AgentSpec) -> np.ndarray:
        return np.asarray(self.robot[a.name].base_position(self.q[a.name]), dtype=float)


class Context:
    """What the checks share, each part computed once when first asked for."""

    def __init__(self, mission: Mission):
        self.mission = mission
        self.r0 = mission.workspace.radius
        self.centers = {r.name: np.asarray(r.center, dtype=float) for r in mission.regions}
        #: (K, dim) region centres and (K,) radii, in the spec's order
        self.center_array = np.array([r.center for r in mission.regions], dtype=float)
        self.radii = np.array([r.radius for r in mission.regions], dtype=float)

    @cached_property
    def agents(self) -> Agents:
        return Agents(self.mission)

    @cached_property
    def d_bar(self) -> dict[str, float]:
        return {a.name: float(self.agents.robot[a.name].d_B_bar) for a in self.mission.agents}

    @cached_property
    def d_max(self) -> float:
        return max(self.d_bar.values())

    @cached_property
    def start_region(self) -> dict[str, str]:
        """The region each agent starts in (Definition 1), nearest centre first."""
        out = {}
        names = self.mission.region_names
        for a in self.mission.agents:
            base = self.agents.base(a)
            dist = np.linalg.norm(self.center_array - base, axis=1)
            inside = np.flatnonzero(
                rules.in_region(base, self.center_array, self.radii, self.d_bar[a.name])
            )
            if inside.size:
                # nearest centre; on a tie the first name in sort order (as min over tuples)
                best = min((float(dist[k]), names[k]) for k in inside)
                out[a.name] = best[1]
        return out

    @cached_property
    def link_spheres(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per agent, its links' bounding spheres at the start: centres (L, dim) and radii (L,)
        (an ellipsoid lies in the ball of its largest semi-axis about its centre). Pairs whose
        spheres are apart are disjoint: the pre-filter of the exact separation tests."""
        return {
            name: (
                np.array([e.center for e in links], dtype=float).reshape(len(links), -1),
                np.array([float(np.max(e.semi_axes)) for e in links], dtype=float),
            )
            for name, links in self.links.items()
        }

    @cached_property
    def links(self) -> dict[str, list[Ellipsoid]]:
        """Every agent's link ellipsoids at its start configuration."""
        from ltlabs.geometry import Ellipsoid

        out = {}
        for a in self.mission.agents:
            robot = self.agents.robot[a.name]
            kin = robot.kinematics(self.agents.q[a.name])
            out[a.name] = [
                Ellipsoid(
                    semi_axes=np.asarray(robot.link_semi_axes[m], dtype=float),
                    rotation=np.asarray(kin.rotations[m], dtype=float),
                    center=np.asarray(kin.centers[m], dtype=float),
                )
                for m in range(len(robot.link_names))
            ]
        return out
