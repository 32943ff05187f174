"""YAML spec → validated, frozen :class:`~ltlabs.spec.model.Mission`.

Every problem is a :class:`~ltlabs.errors.SpecError` whose text is ``file: location: message``,
the location being the dotted path of the offending key (``agents.a2.sensing_radius``). The
format of the file is documented in ``docs/spec.md``. The input is never modified: the loader
reads the file once and builds new objects.

The file is read in sections: the top level, workspace, regions and agents here
(:class:`MissionReader`; a new top-level section is a key of :data:`TOP_KEYS` and one line of
:meth:`MissionReader.mission`), the generic values in :mod:`ltlabs.spec.values`, robots in
:mod:`ltlabs.spec.robot_fields`, LTL tasks in :mod:`ltlabs.spec.task_fields`, and the
``planner``/``controller``/``simulation`` options in :mod:`ltlabs.spec.options`.

Checks that need the robot models (d̄_B, collisions at the start, joint counts of URDF robots,
initial neighbours in range, …) are in :mod:`ltlabs.abstraction.assumptions`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ltlabs.spec import actions as action_fields
from ltlabs.spec.environment import EnvironmentSpec, parse_environment
from ltlabs.spec.ltl import is_constant, suggest
from ltlabs.spec.model import BUILTIN_MODELS, AgentSpec, Mission, Region, Workspace
from ltlabs.spec.options import (  # re-exported: the JSON Schema (ltlabs.spec.schema) reads them
    CONNECTIVITY,
    CONTROLLER_KEYS,
    DISTURBANCE_KEYS,
    DISTURBANCE_KINDS,
    FRICTION_MODELS,
    METHODS,
    PLANNER_KEYS,
    SIMULATION_KEYS,
    STALL_KEYS,
    OptionsReader,
    revalidate,
)
from ltlabs.spec.robot_fields import (
    ELLIPSOIDS_FROM,
    LINK_KEYS,
    ROBOT_BUILTIN_KEYS,
    ROBOT_URDF_KEYS,
    URDF_BASES,
    RobotReader,
    default_links,
)
from ltlabs.spec.soft import apply_soft
from ltlabs.spec.task_fields import TaskReader
from ltlabs.spec.values import (
    MAX_AGENTS,
    MAX_MAGNITUDE,
    MAX_REGIONS,
    MAX_SUFFIX_REPEATS,
    MIN_LENGTH,
    MIN_MASS,
    show,
)
from ltlabs.spec.yamlio import read_yaml

__all__ = [
    "BUILTIN_MODELS",
    "CONNECTIVITY",
    "CONTROLLER_KEYS",
    "DISTURBANCE_KEYS",
    "DISTURBANCE_KINDS",
    "ELLIPSOIDS_FROM",
    "FRICTION_MODELS",
    "LINK_KEYS",
    "MAX_AGENTS",
    "MAX_MAGNITUDE",
    "MAX_REGIONS",
    "MAX_SUFFIX_REPEATS",
    "METHODS",
    "MIN_LENGTH",
    "MIN_MASS",
    "PLANNER_KEYS",
    "ROBOT_BUILTIN_KEYS",
    "ROBOT_URDF_KEYS",
    "SIMULATION_KEYS",
    "STALL_KEYS",
    "TOP_KEYS",
    "URDF_BASES",
    "MissionReader",
    "default_links",
    "load_mission",
    "parse_mission",
    "revalidate",
]

#: The top-level sections of a spec file. A new section: its key here, its reader (a method of
#: :class:`MissionReader` or a function in its own module) called from
#: :meth:`MissionReader.mission`, its field on :class:`~ltlabs.spec.model.Mission`, and its keys
#: in :mod:`ltlabs.spec.schema`.
TOP_KEYS = (
    "name",
    "workspace",
    "regions",
    "agents",
    "team_task",
    "planner",
    "controller",
    "simulation",
    "team_soft_task",
    "environment",
    "actions",
)
WORKSPACE_KEYS = ("radius", "dim")
REGION_KEYS = ("center", "radius", "labels")
AGENT_KEYS = ("robot", "start", "sensing_radius", "connected_to", "task", "soft_task")
START_KEYS = ("base", "joints")


def load_mission(path: str | Path) -> Mission:
    """Read and validate the spec file at ``path``.

    Raises
    ------
    SpecError
        ``file: location: message`` for anything wrong (``file:line:col: …`` for YAML syntax).
    """
    data = read_yaml(path)
    return parse_mission(data, source=str(path))


def parse_mission(data: object, *, source: str) -> Mission:
    """Validate an already parsed spec (``data``, as from ``yaml.safe_load``).

    ``source`` names the file in messages; relative URDF paths are resolved against its folder.
    """
    return MissionReader(source).mission(data)


class MissionReader(RobotReader, TaskReader, OptionsReader):
    """The whole file: its top level, ``workspace``, ``regions`` and ``agents``; the rest is read
    by the section readers it inherits."""

    def mission(self, data: object) -> Mission:
        if data is None:
            raise self.fail(
                "", "the file is empty; expected a mapping with workspace, regions, agents"
            )
        top = self.mapping(
            data,
            "",
            TOP_KEYS,
            ("workspace", "regions", "agents"),
            what="a mapping at the top level",
        )
        name = top.get("name", Path(self.source).stem)
        if not isinstance(name, str) or not name.strip():
            raise self.fail("name", f"expected a non-empty string, got {show(name)}")
        workspace = self.workspace(top["workspace"])
        regions = self.regions(top["regions"], workspace.dim)
        labels = sorted(set().union(*(r.labels for r in regions)))
        # actions (ltlabs.spec.actions): their names are propositions of the tasks too
        labels += action_fields.action_names(self, top.get("actions"), labels)
        environment = self.environment(top.get("environment"), regions, labels, top["agents"])
        self.inputs = environment.inputs if environment else ()
        agents = self.agents(top["agents"], workspace.dim, labels + list(self.inputs))
        team_task = None
        if top.get("team_task") is not None:
            team_task = self.team_task(top["team_task"], agents, labels)
        actions = action_fields.parse_actions(
            self, top.get("actions"), workspace.dim, regions, agents, team_task
        )
        if actions and (environment is not None or _has_soft(top)):
            raise self.fail(
                "actions",
                "actions are planned for closed missions with hard tasks only; this mission "
                + ("is reactive (environment:)" if environment is not None else "has soft tasks"),
            )
        mission = Mission(
            name=name,
            workspace=workspace,
            regions=regions,
            agents=agents,
            team_task=team_task,
            planner=self.planner(top.get("planner", {}), top.get("controller", {})),
            controller=self.controller(top.get("controller", {})),
            simulation=self.simulation(top.get("simulation", {}), [a.name for a in agents]),
            source=self.source,
            environment=environment,
            actions=actions,
        )
        return apply_soft(self, top, mission)  # soft tasks: ltlabs.spec.soft

    def environment(
        self, value: object, regions: tuple[Region, ...], labels: list[str], agents: object
    ) -> EnvironmentSpec | None:
        """The ``environment:`` section of a reactive mission (:mod:`ltlabs.spec.environment`)."""
        if value is None:
            return None
        names = [str(k) for k in agents] if isinstance(agents, Mapping) else []
        return parse_environment(
            value,
            source=self.source,
            region_names=[r.name for r in regions],
            labels=labels,
            agent_names=names,
        )

    def workspace(self, value: object) -> Workspace:
        ws = self.mapping(value, "workspace", WORKSPACE_KEYS, ("radius",))
        radius = self.number(ws["radius"], "workspace.radius", kind="positive")
        dim = ws.get("dim", 2)
        if isinstance(dim, bool) or dim not in (2, 3):
            raise self.fail("workspace.dim", f"expected 2 or 3, got {show(dim)}")
        return Workspace(radius=radius, dim=int(dim))

    def regions(self, value: object, dim: int) -> tuple[Region, ...]:
        if not isinstance(value, Mapping) or not value:
            raise self.fail("regions", f"expected a mapping of region names, got {show(value)}")
        if len(value) > MAX_REGIONS:
            raise self.fail("regions", f"{len(value)} regions; a spec has at most {MAX_REGIONS}")
        out = []
        for key, body in value.items():
            name = self.name(key, "regions", "region name")
            loc = f"regions.{name}"
            r = self.mapping(body, loc, REGION_KEYS, ("center", "radius"))
            center = self.vector(r["center"], f"{loc}.center", dim, "the region's centre")
            radius = self.number(r["radius"], f"{loc}.radius", kind="positive")
            labels = [name]
            if "labels" in r:
                labels = self.string_list(r["labels"], f"{loc}.labels", "labels")
                if not labels:
                    raise self.fail(f"{loc}.labels", "expected at least one label")
                for n, label in enumerate(labels):
                    self.name(label, f"{loc}.labels[{n}]", "label")
            for n, label in enumerate(labels):
                if is_constant(label):
                    where = f"{loc}.labels[{n}]" if "labels" in r else "regions"
                    raise self.fail(where, f"{label!r} is a constant in LTL, not usable as a label")
            out.append(Region(name=name, center=center, radius=radius, labels=frozenset(labels)))
        return tuple(out)

    def agents(self, value: object, dim: int, labels: list[str]) -> tuple[AgentSpec, ...]:
        if not isinstance(value, Mapping) or not value:
            raise self.fail("agents", f"expected a mapping of agent names, got {show(value)}")
        if len(value) > MAX_AGENTS:
            raise self.fail("agents", f"{len(value)} agents; a spec has at most {MAX_AGENTS}")
        names = [self.name(k, "agents", "agent name") for k in value]
        parsed = []
        for name in names:
            loc = f"agents.{name}"
            a = self.mapping(value[name], loc, AGENT_KEYS, ("start", "sensing_radius"))
            robot = self.robot(a.get("robot"), f"{loc}.robot", dim)
            start = self.mapping(a["start"], f"{loc}.start", START_KEYS, ("base",))
            base = self.vector(start["base"], f"{loc}.start.base", dim, "the base position")
            if dim == 3 and abs(base[2] - robot.base_height) > 1e-9:
                raise self.fail(
                    f"{loc}.start.base",
                    f"z = {base[2]:g}, but the base moves in the plane at robot.base_height = "
                    f"{robot.base_height:g}",
                )
            joints = self.joints(start.get("joints"), f"{loc}.start.joints", robot)
            robot = self.held_at_start(robot, joints)  # held joints keep their start angles
            sensing = self.number(a["sensing_radius"], f"{loc}.sensing_radius", kind="positive")
            declared = self.string_list(
                a.get("connected_to", []), f"{loc}.connected_to", "agent names"
            )
            for other in declared:
                if other == name:
                    raise self.fail(
                        f"{loc}.connected_to", f"{name!r} cannot be connected to itself"
                    )
                if other not in names:
                    raise self.fail(
                        f"{loc}.connected_to",
                        f"{other!r} is not an agent{suggest(other, names)} "
                        f"(agents: {', '.join(names)})",
                    )
            task = None
            if a.get("task") is not None:
                task = self.agent_task(a["task"], f"{loc}.task", labels)
            parsed.append((name, robot, base, joints, sensing, tuple(declared), task))
        # Ñ is symmetric: a pair listed by either agent must stay connected for both.
        linked: dict[str, set[str]] = {n: set() for n in names}
        for entry in parsed:
            for other in entry[5]:  # declared connected_to
                linked[entry[0]].add(other)
                linked[other].add(entry[0])
        return tuple(
            AgentSpec(
                name=name,
                robot=robot,
                start_base=base,
                start_joints=joints,
                sensing_radius=sensing,
                connected_to=tuple(n for n in names if n in linked[name]),
                task=task,
                declared_connected_to=declared,
            )
            for name, robot, base, joints, sensing, declared, task in parsed
        )


def _has_soft(top: Mapping[str, object]) -> bool:
    """Whether the file sets a soft task, a team soft task or ``on_infeasible``."""
    agents = top.get("agents")
    planner = top.get("planner")
    return (
        top.get("team_soft_task") is not None
        or (isinstance(planner, Mapping) and planner.get("on_infeasible") not in (None, "error"))
        or (
            isinstance(agents, Mapping)
            and any(
                isinstance(a, Mapping) and a.get("soft_task") is not None for a in agents.values()
            )
        )
    )
