"""YAML spec → validated, frozen :class:`~ltlabs.spec.model.Mission`.

Every problem is a :class:`~ltlabs.errors.SpecError` whose text is ``file: location: message``,
the location being the dotted path of the offending key (``agents.a2.sensing_radius``). The
format of the file is documented in ``docs/spec.md``. The input is never modified: the loader
reads the file once and builds new objects.

Checks that need the robot models (d̄_B, collisions at the start, joint counts of URDF robots,
initial neighbours in range, …) are in :mod:`ltlabs.abstraction.assumptions`.
"""

from __future__ import annotations

import dataclasses
import math
import re
import reprlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlabs.errors import SpecError

if TYPE_CHECKING:
    import spot
from ltlabs.spec import actions as _actions
from ltlabs.spec.ltl import (
    LtlSyntaxError,
    atomic_propositions,
    is_constant,
    is_identifier,
    parse_ltl,
    reads_as_itself,
    suggest,
)
from ltlabs.spec.model import (
    BUILTIN_MODELS,
    DEFAULT_LINKS,
    URDF_TORQUE_LIMIT,
    AgentSpec,
    ControllerOptions,
    LinkSpec,
    Mission,
    PlannerOptions,
    Region,
    RobotSpec,
    SimulationOptions,
    Workspace,
)
from ltlabs.spec.yamlio import read_yaml

__all__ = ["BUILTIN_MODELS", "default_links", "load_mission", "parse_mission", "revalidate"]

URDF_BASES = ("planar",)
ELLIPSOIDS_FROM = ("collision", "visual", "length")
CONNECTIVITY = ("exists", "strict")
FRICTION_MODELS = ("dissipative", "adversarial")  # ltlabs.sim.perturbation
DISTURBANCE_KINDS = ("none", "sinusoidal", "random")
METHODS = ("auto", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")

_TOP = (
    "name",
    "workspace",
    "regions",
    "agents",
    "team_task",
    "planner",
    "controller",
    "simulation",
    "actions",
)
_WORKSPACE = ("radius", "dim")
_REGION = ("center", "radius", "labels")
_AGENT = ("robot", "start", "sensing_radius", "connected_to", "task")
_START = ("base", "joints")
_LINK = ("length", "mass", "width", "pad")
_ROBOT_BUILTIN = ("model", "links", "base_semi_axes", "base_mass", "base_height", "torque_limit")
_ROBOT_URDF = (
    "urdf",
    "example",
    "base",
    "ellipsoids_from",
    "base_semi_axes",
    "base_mass",
    "base_height",
    "torque_limit",
)
_PLANNER = ("suffix_weight", "stay_cost", "connectivity", "connectivity_margin", "time_limit")
_CONTROLLER = (
    "k",
    "lambda",
    "rho",
    "sigma",
    "c_hat0",
    "epsilon",
    "length",
    "length_factor",
    "E0",
    "stiff_length",
    "activation",
    "damping_rate_cap",
    "goal_clearance",
    "goal_connect_margin",
    "goal_min_manipulability",
)
_SIMULATION = (
    "friction",
    "suffix_repeats",
    "max_time_per_round",
    "method",
    "rtol",
    "atol",
    "sample_dt",
    "seed",
    "friction_model",
    "initial_velocity",
    "disturbance",
    "sensing_noise",
    "stall",
    "torque_alarm",
)
_DISTURBANCE = ("kind", "bound", "frequency")
_STALL = ("window", "progress", "speed", "replan")


def default_links(model: str) -> tuple[LinkSpec, ...]:
    """The links a built-in ``model`` gets when the spec gives none
    (:data:`~ltlabs.spec.model.DEFAULT_LINKS`, written into the Mission so it is explicit).

    ``paper``: one link of 1.0 m (d̄_B = 1.0 m); ``planar_arm``: three links of 0.5 m;
    ``spatial_arm``: links of 0.4, 0.5 and 0.4 m.

    >>> [link.length for link in default_links("spatial_arm")]
    [0.4, 0.5, 0.4]
    """
    if model not in DEFAULT_LINKS:
        raise ValueError(model)
    return DEFAULT_LINKS[model]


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
    return _Parser(source).mission(data)


def _show(value: object) -> str:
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
    text = _SHORT.repr(value)
    return text if len(text) <= 80 else text[:77] + "…"


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 2, 6, 6, 4
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 78, 78, 40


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


def _is_number(value: object) -> bool:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:  # an int beyond float range (10**400)
        return False


class _Parser:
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
            raise self.fail(loc, f"expected {what}, got {_show(value)}")
        for key in value:
            if key not in allowed:
                hint = suggest(str(key), allowed) or f" (expected one of: {', '.join(allowed)})"
                raise self.fail(loc, f"unknown key {_show(key)}{hint}")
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
        if not _is_number(value):
            raise self.fail(loc, f"expected {text}, got {_show(value)}")
        x = float(value)  # type: ignore[arg-type]  # _is_number: an int or a float
        if (kind == "positive" and x <= 0) or (kind == "non-negative" and x < 0):
            raise self.fail(loc, f"expected {text}, got {_show(value)}")
        if abs(x) > MAX_MAGNITUDE:
            raise self.fail(
                loc, f"expected {text} of at most {MAX_MAGNITUDE:g}, got {_show(value)}"
            )
        if minimum is not None and x < minimum:
            raise self.fail(loc, f"expected {text} of at least {minimum:g}, got {_show(value)}")
        return x

    def integer(self, value: object, loc: str, *, minimum: int, maximum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(loc, f"expected an integer ≥ {minimum}, got {_show(value)}")
        if maximum is not None and value > maximum:
            raise self.fail(loc, f"expected an integer of at most {maximum:,}, got {_show(value)}")
        return int(value)

    def choice(self, value: object, loc: str, choices: tuple[str, ...]) -> str:
        if value not in choices:
            hint = suggest(str(value), choices) if isinstance(value, str) else ""
            listed = " or ".join(f"{c!r}" for c in choices)
            if len(choices) > 2:
                listed = "one of " + ", ".join(f"{c!r}" for c in choices)
            raise self.fail(loc, f"expected {listed}, got {_show(value)}{hint}")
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
                f"{what} {_show(value)} is not a valid name (letters, digits and '_', "
                f"not starting with a digit){hint}",
            )
        return value

    def vector(self, value: object, loc: str, dim: int, what: str) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or not all(_is_number(v) for v in value):
            raise self.fail(loc, f"expected a list of {dim} numbers, got {_show(value)}")
        if len(value) != dim:
            raise self.fail(
                loc,
                f"expected {dim} coordinates ({what}; workspace.dim is {dim}), got {len(value)}",
            )
        return tuple(self.number(v, f"{loc}[{n}]") for n, v in enumerate(value))

    def string_list(self, value: object, loc: str, what: str) -> list[str]:
        if not isinstance(value, (list, tuple)):
            raise self.fail(loc, f"expected a list of {what}, got {_show(value)}")
        out: list[str] = []
        for n, item in enumerate(value):
            if not isinstance(item, str):
                raise self.fail(f"{loc}[{n}]", f"expected a name, got {_show(item)}")
            if item in out:
                raise self.fail(loc, f"{item!r} is listed twice")
            out.append(item)
        return out

    # ----------------------------------------------------------------- sections
    def mission(self, data: object) -> Mission:
        if data is None:
            raise self.fail(
                "", "the file is empty; expected a mapping with workspace, regions, agents"
            )
        top = self.mapping(
            data, "", _TOP, ("workspace", "regions", "agents"), what="a mapping at the top level"
        )
        name = top.get("name", Path(self.source).stem)
        if not isinstance(name, str) or not name.strip():
            raise self.fail("name", f"expected a non-empty string, got {_show(name)}")
        workspace = self.workspace(top["workspace"])
        regions = self.regions(top["regions"], workspace.dim)
        labels = sorted(set().union(*(r.labels for r in regions)))
        # actions (ltlabs.spec.actions): their names are propositions of the tasks too
        labels += _actions.action_names(self, top.get("actions"), labels)
        agents = self.agents(top["agents"], workspace.dim, labels)
        team_task = None
        if top.get("team_task") is not None:
            team_task = self.team_task(top["team_task"], agents, labels)
        actions = _actions.parse_actions(
            self, top.get("actions"), workspace.dim, regions, agents, team_task
        )
        return Mission(
            name=name,
            workspace=workspace,
            regions=regions,
            agents=agents,
            team_task=team_task,
            planner=self.planner(top.get("planner", {}), top.get("controller", {})),
            controller=self.controller(top.get("controller", {})),
            simulation=self.simulation(top.get("simulation", {}), [a.name for a in agents]),
            source=self.source,
            actions=actions,
        )

    def workspace(self, value: object) -> Workspace:
        ws = self.mapping(value, "workspace", _WORKSPACE, ("radius",))
        radius = self.number(ws["radius"], "workspace.radius", kind="positive")
        dim = ws.get("dim", 2)
        if isinstance(dim, bool) or dim not in (2, 3):
            raise self.fail("workspace.dim", f"expected 2 or 3, got {_show(dim)}")
        return Workspace(radius=radius, dim=int(dim))

    def regions(self, value: object, dim: int) -> tuple[Region, ...]:
        if not isinstance(value, Mapping) or not value:
            raise self.fail("regions", f"expected a mapping of region names, got {_show(value)}")
        if len(value) > MAX_REGIONS:
            raise self.fail("regions", f"{len(value)} regions; a spec has at most {MAX_REGIONS}")
        out = []
        for key, body in value.items():
            name = self.name(key, "regions", "region name")
            loc = f"regions.{name}"
            r = self.mapping(body, loc, _REGION, ("center", "radius"))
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

    def robot(self, value: object, loc: str, dim: int) -> RobotSpec:
        if value is None:
            return RobotSpec(model="paper", links=default_links("paper"))
        if isinstance(value, str):  # shorthand: robot: planar_arm
            value = {"model": value}
        if isinstance(value, Mapping) and ("urdf" in value or "example" in value):
            return self.urdf_robot(value, loc, dim)
        if isinstance(value, Mapping):
            for key in value:
                if key in _ROBOT_URDF and key not in _ROBOT_BUILTIN:
                    raise self.fail(loc, f"key {key!r} applies to URDF robots only (robot.urdf)")
        r = self.mapping(value, loc, _ROBOT_BUILTIN, what="a mapping or a model name")
        model = self.choice(r.get("model", "paper"), f"{loc}.model", BUILTIN_MODELS)
        if model == "spatial_arm" and dim != 3:
            raise self.fail(f"{loc}.model", f"'spatial_arm' needs workspace.dim 3, got {dim}")
        links = default_links(model)
        if "links" in r:
            links = self.links(r["links"], f"{loc}.links", model)
        fields = self.base_fields(r, loc, dim, n_coordinates=2 + len(links))
        return RobotSpec(model=model, links=links, **fields)

    def urdf_robot(self, value: Mapping[str, Any], loc: str, dim: int) -> RobotSpec:
        r = self.mapping(value, loc, _ROBOT_URDF)
        if "urdf" in r and "example" in r:
            raise self.fail(
                loc, "give either 'urdf' (a file) or 'example' (a robot name), not both"
            )
        key = "urdf" if "urdf" in r else "example"
        urdf = r[key]
        if dim != 3:
            raise self.fail(f"{loc}.{key}", f"a URDF robot needs workspace.dim 3, got {dim}")
        if key == "example":
            path = self.example_urdf(urdf, f"{loc}.example")
        elif not isinstance(urdf, str) or not urdf:
            raise self.fail(f"{loc}.urdf", f"expected a path to a URDF file, got {_show(urdf)}")
        elif urdf.startswith("package://"):
            path = self.package_urdf(urdf, f"{loc}.urdf")
        else:
            path = Path(urdf).expanduser()
            if not path.is_absolute():
                path = Path(self.source).resolve().parent / path
        if path.is_dir():
            raise self.fail(f"{loc}.urdf", f"is a directory, expected a URDF file: {str(path)!r}")
        if not path.is_file():
            raise self.fail(f"{loc}.urdf", f"no such file: {str(path)!r}")
        return RobotSpec(
            model="urdf",
            links=(),
            urdf=str(path),
            urdf_base=self.choice(r.get("base", "planar"), f"{loc}.base", URDF_BASES),
            ellipsoids_from=self.choice(
                r.get("ellipsoids_from", "collision"), f"{loc}.ellipsoids_from", ELLIPSOIDS_FROM
            ),
            **self.base_fields(r, loc, dim),
        )

    def example_urdf(self, name: object, loc: str) -> Path:
        from ltlabs.spec.packages import resolve_example

        if not isinstance(name, str) or not name:
            raise self.fail(
                loc, f"expected the name of an example-robot-data robot, got {_show(name)}"
            )
        try:
            return resolve_example(name)
        except LookupError as exc:
            raise self.fail(loc, str(exc)) from None

    def package_urdf(self, uri: str, loc: str) -> Path:
        from ltlabs.spec.packages import resolve_package_uri

        try:
            return resolve_package_uri(uri)
        except LookupError as exc:
            raise self.fail(loc, str(exc)) from None

    def base_fields(
        self, r: dict[str, Any], loc: str, dim: int, n_coordinates: int | None = None
    ) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if "torque_limit" in r:
            out["torque_limit"] = self.torque_limit(
                r["torque_limit"], f"{loc}.torque_limit", n_coordinates
            )
        if "base_semi_axes" in r:
            axes = r["base_semi_axes"]
            sub = f"{loc}.base_semi_axes"
            if _is_number(axes):
                out["base_semi_axes"] = (
                    self.number(axes, sub, kind="positive", minimum=MIN_LENGTH),
                ) * 3
            elif isinstance(axes, (list, tuple)) and len(axes) in (dim, 3):
                vals = [
                    self.number(a, f"{sub}[{n}]", kind="positive", minimum=MIN_LENGTH)
                    for n, a in enumerate(axes)
                ]
                # Stored with 3 axes; in a planar workspace the vertical one is never used.
                out["base_semi_axes"] = tuple(vals) if len(vals) == 3 else (*vals, min(vals))
            else:
                n = "2 or 3" if dim == 2 else "3"
                raise self.fail(
                    sub, f"expected a positive number or a list of {n} numbers, got {_show(axes)}"
                )
        if "base_mass" in r:
            out["base_mass"] = self.number(
                r["base_mass"], f"{loc}.base_mass", kind="positive", minimum=MIN_MASS
            )
        if "base_height" in r:
            out["base_height"] = self.number(
                r["base_height"], f"{loc}.base_height", kind="non-negative"
            )
        return out

    def torque_limit(
        self, value: object, loc: str, count: int | None
    ) -> float | tuple[float, ...] | str:
        """One positive number, or one per coordinate of q (``count``; None: a URDF robot, whose
        count is checked when the model is built), or ``"urdf"`` (a URDF robot only: the joints'
        ``effort`` attributes, read when the model is built)."""
        if _is_number(value):
            return self.number(value, loc, kind="positive")
        if value == URDF_TORQUE_LIMIT:
            if count is not None:
                raise self.fail(
                    loc,
                    "'urdf' takes the limits from a URDF's <limit effort=...> attributes; this "
                    f"robot is a built-in model, not a URDF (robot.urdf or robot.example): give "
                    f"a positive number or a list of {count} numbers",
                )
            return URDF_TORQUE_LIMIT
        what = f"{count} numbers (base x, base y, then one per joint)" if count else "numbers"
        if not isinstance(value, (list, tuple)) or not value:
            also = "" if count else f", or {URDF_TORQUE_LIMIT!r} (the URDF's effort limits)"
            raise self.fail(
                loc, f"expected a positive number or a list of {what}{also}, got {_show(value)}"
            )
        if count is not None and len(value) != count:
            raise self.fail(loc, f"expected {what}, got {len(value)}")
        return tuple(self.number(v, f"{loc}[{n}]", kind="positive") for n, v in enumerate(value))

    def links(self, value: object, loc: str, model: str) -> tuple[LinkSpec, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            raise self.fail(loc, f"expected a non-empty list of links, got {_show(value)}")
        if model == "paper" and len(value) != 1:
            raise self.fail(loc, f"the 'paper' model has exactly one link, got {len(value)}")
        if model == "spatial_arm" and len(value) < 3:
            raise self.fail(
                loc, f"the 'spatial_arm' model needs at least 3 links, got {len(value)}"
            )
        out = []
        for n, item in enumerate(value):
            sub = f"{loc}[{n}]"
            link = self.mapping(item, sub, _LINK, ("length",))
            out.append(
                LinkSpec(
                    length=self.number(
                        link["length"], f"{sub}.length", kind="positive", minimum=MIN_LENGTH
                    ),
                    mass=self.number(
                        link.get("mass", 1.0), f"{sub}.mass", kind="positive", minimum=MIN_MASS
                    ),
                    width=self.number(
                        link.get("width", 0.1), f"{sub}.width", kind="positive", minimum=MIN_LENGTH
                    ),
                    pad=self.number(link.get("pad", 0.0), f"{sub}.pad", kind="non-negative"),
                )
            )
        return tuple(out)

    def agents(self, value: object, dim: int, labels: list[str]) -> tuple[AgentSpec, ...]:
        if not isinstance(value, Mapping) or not value:
            raise self.fail("agents", f"expected a mapping of agent names, got {_show(value)}")
        if len(value) > MAX_AGENTS:
            raise self.fail("agents", f"{len(value)} agents; a spec has at most {MAX_AGENTS}")
        names = [self.name(k, "agents", "agent name") for k in value]
        parsed = []
        for name in names:
            loc = f"agents.{name}"
            a = self.mapping(value[name], loc, _AGENT, ("start", "sensing_radius"))
            robot = self.robot(a.get("robot"), f"{loc}.robot", dim)
            start = self.mapping(a["start"], f"{loc}.start", _START, ("base",))
            base = self.vector(start["base"], f"{loc}.start.base", dim, "the base position")
            if dim == 3 and abs(base[2] - robot.base_height) > 1e-9:
                raise self.fail(
                    f"{loc}.start.base",
                    f"z = {base[2]:g}, but the base moves in the plane at robot.base_height = "
                    f"{robot.base_height:g}",
                )
            joints = self.joints(start.get("joints"), f"{loc}.start.joints", robot)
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

    def joints(self, value: object, loc: str, robot: RobotSpec) -> tuple[float, ...]:
        count = len(robot.links) if robot.model != "urdf" else None
        if value is None:
            if count is None:
                raise self.fail(loc, "a URDF robot needs its start joint angles (a list)")
            return (0.0,) * count
        if not isinstance(value, (list, tuple)) or not all(_is_number(v) for v in value):
            raise self.fail(loc, f"expected a list of joint angles (numbers), got {_show(value)}")
        if count is not None and len(value) != count:
            raise self.fail(
                loc,
                f"expected {count} joint angle{'s' * (count != 1)} (one per link), "
                f"got {len(value)}",
            )
        return tuple(self.number(v, f"{loc}[{n}]") for n, v in enumerate(value))

    def formula(self, value: object, loc: str, labels: Sequence[str] = ()) -> spot.formula:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(loc, f"expected an LTL formula (a string), got {_show(value)}")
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

    def planner(self, value: object, controller: object = None) -> PlannerOptions:
        p = self.mapping(value, "planner", _PLANNER)
        d = PlannerOptions()
        margin = p.get("connectivity_margin", d.connectivity_margin)
        # deprecated alias: controller.goal_connect_margin was a second source for the margin
        old = controller.get("goal_connect_margin") if isinstance(controller, Mapping) else None
        if old is not None:
            old = self.number(old, "controller.goal_connect_margin", kind="non-negative")
            if (
                "connectivity_margin" in p
                and self.number(margin, "planner.connectivity_margin", kind="non-negative") != old
            ):
                raise self.fail(
                    "controller.goal_connect_margin",
                    f"{old:g} differs from planner.connectivity_margin = {margin}: they are one "
                    "setting (the margin inside d_con of must-stay goal bases, for the planner "
                    "and goal placement alike); keep planner.connectivity_margin only "
                    "(goal_connect_margin is a deprecated alias)",
                )
            margin = old
        return PlannerOptions(
            suffix_weight=self.number(
                p.get("suffix_weight", d.suffix_weight),
                "planner.suffix_weight",
                kind="non-negative",
            ),
            stay_cost=self.number(
                p.get("stay_cost", d.stay_cost), "planner.stay_cost", kind="non-negative"
            ),
            connectivity=self.choice(
                p.get("connectivity", d.connectivity), "planner.connectivity", CONNECTIVITY
            ),
            connectivity_margin=self.number(
                margin,
                "planner.connectivity_margin",
                kind="non-negative",
            ),
            time_limit=self.number(
                p.get("time_limit", d.time_limit), "planner.time_limit", kind="positive"
            ),
        )

    def controller(self, value: object) -> ControllerOptions:
        c = self.mapping(value, "controller", _CONTROLLER)
        d = ControllerOptions()

        def get(key: str, default: float | None, kind: str) -> float:
            return self.number(c.get(key, default), f"controller.{key}", kind=kind)

        return ControllerOptions(
            k=get("k", d.k, "positive"),
            lambda_=get("lambda", d.lambda_, "positive"),
            rho=get("rho", d.rho, "positive"),
            sigma=get("sigma", d.sigma, "non-negative"),  # 0: no adaptation, for comparison
            c_hat0=get("c_hat0", d.c_hat0, "non-negative"),
            epsilon=get("epsilon", d.epsilon, "positive"),
            length=None if c.get("length") is None else get("length", d.length, "positive"),
            length_factor=get("length_factor", d.length_factor, "positive"),
            E0=get("E0", d.E0, "positive"),
            stiff_length=get("stiff_length", d.stiff_length, "positive"),
            activation=get("activation", d.activation, "positive"),
            damping_rate_cap=get("damping_rate_cap", d.damping_rate_cap, "positive"),
            goal_clearance=get("goal_clearance", d.goal_clearance, "non-negative"),
            goal_min_manipulability=get(
                "goal_min_manipulability", d.goal_min_manipulability, "positive"
            ),
        )

    def simulation(self, value: object, agents: list[str]) -> SimulationOptions:
        s = self.mapping(value, "simulation", _SIMULATION)
        d = SimulationOptions()
        friction: tuple[tuple[str, float], ...] = ()
        raw = s.get("friction")
        if raw is not None:
            if _is_number(raw) or not isinstance(raw, Mapping):
                c = self.number(raw, "simulation.friction", kind="non-negative")
                friction = tuple((a, c) for a in agents)
            else:
                for key in raw:
                    if key not in agents:
                        raise self.fail(
                            "simulation.friction",
                            f"{_show(key)} is not an agent{suggest(str(key), agents)} "
                            f"(agents: {', '.join(agents)})",
                        )
                friction = tuple(
                    (a, self.number(raw[a], f"simulation.friction.{a}", kind="non-negative"))
                    for a in agents
                    if a in raw
                )
        max_time = self.number(
            s.get("max_time_per_round", d.max_time_per_round),
            "simulation.max_time_per_round",
            kind="positive",
        )
        sample_dt = self.number(
            s.get("sample_dt", d.sample_dt), "simulation.sample_dt", kind="positive"
        )
        if max_time / sample_dt > MAX_SAMPLES_PER_ROUND:
            raise self.fail(
                "simulation.sample_dt",
                f"{sample_dt:g} s gives {max_time / sample_dt:,.0f} samples in a round of "
                f"max_time_per_round = {max_time:g} s; at most {MAX_SAMPLES_PER_ROUND:,} "
                f"(sample_dt ≥ {max_time / MAX_SAMPLES_PER_ROUND:g} s)",
            )
        return SimulationOptions(
            friction=friction,
            suffix_repeats=self.integer(
                s.get("suffix_repeats", d.suffix_repeats),
                "simulation.suffix_repeats",
                minimum=1,
                maximum=MAX_SUFFIX_REPEATS,
            ),
            max_time_per_round=max_time,
            method=self.choice(s.get("method", d.method), "simulation.method", METHODS),
            rtol=self.number(s.get("rtol", d.rtol), "simulation.rtol", kind="positive"),
            atol=self.number(s.get("atol", d.atol), "simulation.atol", kind="positive"),
            sample_dt=sample_dt,
            seed=self.integer(s.get("seed", d.seed), "simulation.seed", minimum=0),
            friction_model=self.choice(
                s.get("friction_model", d.friction_model),
                "simulation.friction_model",
                FRICTION_MODELS,
            ),
            initial_velocity=self.number(
                s.get("initial_velocity", d.initial_velocity),
                "simulation.initial_velocity",
                kind="non-negative",
            ),
            **self.disturbance(s.get("disturbance", {}), d),
            sensing_noise=self.number(
                s.get("sensing_noise", d.sensing_noise),
                "simulation.sensing_noise",
                kind="non-negative",
            ),
            **self.stall(s.get("stall", {}), d),
            torque_alarm=self.number(
                s.get("torque_alarm", d.torque_alarm), "simulation.torque_alarm", kind="positive"
            ),
        )

    def disturbance(self, value: object, d: SimulationOptions) -> dict[str, Any]:
        """``simulation.disturbance: {kind: none|sinusoidal|random, bound, frequency}``."""
        m = self.mapping(value, "simulation.disturbance", _DISTURBANCE)
        kind = self.choice(
            m.get("kind", "sinusoidal" if m else "none"),
            "simulation.disturbance.kind",
            DISTURBANCE_KINDS,
        )
        return {
            "disturbance_kind": kind,
            "disturbance_bound": self.number(
                m.get("bound", d.disturbance_bound),
                "simulation.disturbance.bound",
                kind="non-negative",
            ),
            "disturbance_frequency": self.number(
                m.get("frequency", d.disturbance_frequency),
                "simulation.disturbance.frequency",
                kind="positive",
            ),
        }

    def stall(self, value: object, d: SimulationOptions) -> dict[str, Any]:
        """``simulation.stall: {window, progress, speed, replan}`` (stall detection/recovery)."""
        m = self.mapping(value, "simulation.stall", _STALL)
        replan = m.get("replan", d.replan)
        if not isinstance(replan, bool):
            raise self.fail(
                "simulation.stall.replan", f"expected true or false, got {_show(replan)}"
            )
        return {
            "stall_window": self.number(
                m.get("window", d.stall_window), "simulation.stall.window", kind="positive"
            ),
            "stall_progress": self.number(
                m.get("progress", d.stall_progress),
                "simulation.stall.progress",
                kind="positive",
            ),
            "stall_speed": self.number(
                m.get("speed", d.stall_speed), "simulation.stall.speed", kind="positive"
            ),
            "replan": replan,
        }


def revalidate(mission: Mission) -> Mission:
    """``mission`` with its ``planner``, ``controller`` and ``simulation`` sections read again by
    the loader, from their values written back as the file's keys: what ``ltlabs sweep`` varies
    (``--vary controller.k=nan``, ``simulation.sample_dt=1e-6``) passes the same checks, with
    the same messages, as the file. Raises :class:`SpecError` (location ``controller.k``, …).

    >>> from ltlabs.spec import load_mission
    >>> import dataclasses
    >>> m = load_mission("specs/paper_cdc2017.yaml")
    >>> revalidate(m) == m
    True
    >>> bad = dataclasses.replace(m, controller=dataclasses.replace(m.controller, k=-1.0))
    >>> try:
    ...     revalidate(bad)
    ... except SpecError as exc:
    ...     print(exc.location, "|", exc.message)
    controller.k | expected a positive number, got -1.0
    """
    p, c, s = mission.planner, mission.controller, mission.simulation
    planner = {
        "suffix_weight": p.suffix_weight,
        "stay_cost": p.stay_cost,
        "connectivity": p.connectivity,
        "connectivity_margin": p.connectivity_margin,
        "time_limit": p.time_limit,
    }
    controller: dict[str, Any] = {
        ("lambda" if f.name == "lambda_" else f.name): getattr(c, f.name)
        for f in dataclasses.fields(c)
        if not (f.name == "length" and c.length is None)
    }
    simulation: dict[str, Any] = {
        f.name: getattr(s, f.name)
        for f in dataclasses.fields(s)
        if not f.name.startswith(("disturbance_", "stall_"))
        and f.name not in ("friction", "replan")
    }
    simulation["friction"] = dict(s.friction)
    simulation["disturbance"] = {
        "kind": s.disturbance_kind,
        "bound": s.disturbance_bound,
        "frequency": s.disturbance_frequency,
    }
    simulation["stall"] = {
        "window": s.stall_window,
        "progress": s.stall_progress,
        "speed": s.stall_speed,
        "replan": s.replan,
    }
    parser = _Parser(mission.source or "")
    return dataclasses.replace(
        mission,
        planner=parser.planner(planner),
        controller=parser.controller(controller),
        simulation=parser.simulation(simulation, list(mission.agent_names)),
    )
