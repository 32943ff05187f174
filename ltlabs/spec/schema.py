"""A JSON Schema (draft 2020-12) of the spec format, for editors (``ltlabs schema``).

Built from the loader's own definitions: the key tables of every section (``_TOP``, ``_AGENT``,
…, so a key added to the loader appears here), its choices (``BUILTIN_MODELS``, ``METHODS``, …),
its name pattern and its limits (``MAX_MAGNITUDE``, ``MAX_REGIONS``, …). The schema checks the
structure an editor can check as you type: keys, types, ranges, choices. What needs the whole
spec (an LTL formula's propositions, an agent named in ``connected_to``, coordinates matching
``workspace.dim``, the paper's assumptions) is checked by ``ltlabs check`` only. A key that has no
entry in :data:`_TYPES` accepts any value here (the loader still validates it).

>>> s = spec_schema()
>>> s["required"], sorted(s["properties"]["workspace"]["properties"])
(['workspace', 'regions', 'agents'], ['dim', 'radius'])
"""

from __future__ import annotations

from typing import Any

from ltlabs.spec import loader as L
from ltlabs.spec.actions import ACTION_KEYS, MAX_ACTIONS
from ltlabs.spec.environment import environment_schema
from ltlabs.spec.ltl import IDENTIFIER

__all__ = ["SCHEMA_ID", "spec_schema"]

SCHEMA_ID = "https://ltlabs.invalid/spec.schema.json"

Schema = dict[str, Any]


def _num(kind: str = "any", minimum: float | None = None) -> Schema:
    s: Schema = {"type": "number", "maximum": L.MAX_MAGNITUDE, "minimum": -L.MAX_MAGNITUDE}
    if kind == "positive":
        del s["minimum"]
        s["exclusiveMinimum"] = 0
    elif kind == "non-negative":
        s["minimum"] = 0
    if minimum is not None:
        s["minimum"] = minimum
    return s


def _int(minimum: int, maximum: int | None = None) -> Schema:
    s: Schema = {"type": "integer", "minimum": minimum}
    if maximum is not None:
        s["maximum"] = maximum
    return s


def _enum(choices: tuple[str, ...]) -> Schema:
    return {"enum": list(choices)}


_VECTOR: Schema = {"type": "array", "items": _num(), "minItems": 2, "maxItems": 3}
_NAME = IDENTIFIER.pattern
_NAMES: Schema = {
    "type": "array",
    "items": {"type": "string", "pattern": _NAME},
    "uniqueItems": True,
}
_LTL: Schema = {"type": "string", "minLength": 1, "description": "LTL formula in Spot syntax"}

#: The type of every key, by section (the section's key table is the loader's).
_TYPES: dict[str, dict[str, Schema]] = {
    "top": {
        "name": {"type": "string", "minLength": 1},
        "team_task": {"anyOf": [_LTL, {"type": "null"}]},
        "team_soft_task": {"anyOf": [_LTL, {"type": "null"}]},
    },
    "workspace": {"radius": _num("positive"), "dim": {"enum": [2, 3]}},
    "region": {
        "center": _VECTOR,
        "radius": _num("positive"),
        "labels": {**_NAMES, "minItems": 1},
    },
    "agent": {
        "sensing_radius": _num("positive"),
        "connected_to": _NAMES,
        "task": {"anyOf": [_LTL, {"type": "null"}]},
        "soft_task": {"anyOf": [_LTL, {"type": "null"}]},
    },
    "start": {"base": _VECTOR, "joints": {"type": "array", "items": _num()}},
    "action": {  # ltlabs.spec.actions
        "regions": {**_NAMES, "minItems": 1},
        "agents": {**_NAMES, "minItems": 1},
        "reach": _VECTOR,
        "tolerance": _num("positive"),
        "duration": _num("non-negative"),
        "cost": _num("non-negative"),
        "end_effector": {"type": "string", "minLength": 1},
    },
    "link": {
        "length": _num("positive", L.MIN_LENGTH),
        "mass": _num("positive", L.MIN_MASS),
        "width": _num("positive", L.MIN_LENGTH),
        "pad": _num("non-negative"),
    },
    "robot": {
        "model": _enum(L.BUILTIN_MODELS),
        "urdf": {"type": "string", "minLength": 1},
        "base": _enum(L.URDF_BASES),
        "ellipsoids_from": _enum(L.ELLIPSOIDS_FROM),
        "base_semi_axes": {
            "anyOf": [
                _num("positive", L.MIN_LENGTH),
                {
                    "type": "array",
                    "items": _num("positive", L.MIN_LENGTH),
                    "minItems": 2,
                    "maxItems": 3,
                },
            ]
        },
        "base_mass": _num("positive", L.MIN_MASS),
        "base_height": _num("non-negative"),
        "example": {"type": "string", "minLength": 1, "description": "example-robot-data name"},
        "hold_joints": {
            "type": "array",
            "items": {"type": "string", "minLength": 1},
            "description": "URDF joints (names, glob patterns) held at their start angles; "
            "default: the hand's",
        },
        "torque_limit": {
            "anyOf": [
                _num("positive"),
                {"type": "array", "items": _num("positive")},
                {"const": "urdf", "description": "URDF robots: the joints' effort limits"},
            ]
        },
    },
    "planner": {
        "suffix_weight": _num("non-negative"),
        "stay_cost": _num("non-negative"),
        "connectivity": _enum(L.CONNECTIVITY),
        "connectivity_margin": _num("non-negative"),
        "time_limit": _num("positive"),
        "soft_weight": _num("positive"),
        "on_infeasible": _enum(("error", "min-violation")),
    },
    "controller": {
        "k": _num("positive"),
        "lambda": _num("positive"),
        "rho": _num("positive"),
        "sigma": _num("positive"),
        "c_hat0": _num("non-negative"),
        "epsilon": _num("positive"),
        "length": {"anyOf": [_num("positive"), {"type": "null"}]},
        "length_factor": _num("positive"),
        "E0": _num("positive"),
        "stiff_length": _num("positive"),
        "activation": _num("positive"),
        "damping_rate_cap": _num("positive"),
        "goal_clearance": _num("non-negative"),
        "goal_connect_margin": {
            **_num("non-negative"),
            "deprecated": True,
            "description": "deprecated alias of planner.connectivity_margin",
        },
        "goal_min_manipulability": _num("positive"),
    },
    "simulation": {
        "friction": {
            "anyOf": [
                _num("non-negative"),
                {
                    "type": "object",
                    "propertyNames": {"pattern": _NAME},
                    "additionalProperties": _num("non-negative"),
                },
            ]
        },
        "suffix_repeats": _int(1, L.MAX_SUFFIX_REPEATS),
        "max_time_per_round": _num("positive"),
        "method": _enum(L.METHODS),
        "rtol": _num("positive"),
        "atol": _num("positive"),
        "sample_dt": _num("positive"),
        "seed": _int(0),
        "torque_alarm": _num("positive"),
        "friction_model": _enum(L.FRICTION_MODELS),
        "initial_velocity": _num("non-negative"),
        "sensing_noise": _num("non-negative"),
    },
    "disturbance": {
        "kind": _enum(L.DISTURBANCE_KINDS),
        "bound": _num("non-negative"),
        "frequency": _num("positive"),
    },
    "stall": {
        "window": _num("positive"),
        "progress": _num("positive"),
        "speed": _num("positive"),
        "replan": {"type": "boolean"},
    },
}


def _section(
    name: str, keys: tuple[str, ...], required: tuple[str, ...] = (), **extra: Schema
) -> Schema:
    types = _TYPES.get(name, {})
    props = {k: extra.pop(k) if k in extra else types.get(k, {}) for k in keys}
    s: Schema = {"type": "object", "properties": props, "additionalProperties": False}
    if required:
        s["required"] = list(required)
    s.update(extra)
    return s


def _named(item: Schema, limit: int) -> Schema:
    return {
        "type": "object",
        "minProperties": 1,
        "maxProperties": limit,
        "propertyNames": {"pattern": _NAME},
        "additionalProperties": item,
    }


def spec_schema() -> Schema:
    """The JSON Schema of a spec file (a dict, ready for ``json.dumps``)."""
    link = _section("link", L.LINK_KEYS, ("length",))
    builtin = _section(
        "robot",
        L.ROBOT_BUILTIN_KEYS,
        links={"type": "array", "minItems": 1, "items": link},
    )
    urdf = _section("robot", L.ROBOT_URDF_KEYS)
    urdf["anyOf"] = [{"required": ["urdf"]}, {"required": ["example"]}]
    robot = {"anyOf": [{"type": "null"}, _enum(L.BUILTIN_MODELS), builtin, urdf]}
    start = _section("start", L.START_KEYS, ("base",))
    agent = _section("agent", L.AGENT_KEYS, ("start", "sensing_radius"), robot=robot, start=start)
    region = _section("region", L.REGION_KEYS, ("center", "radius"))
    schema = _section(
        "top",
        L.TOP_KEYS,
        ("workspace", "regions", "agents"),
        workspace=_section("workspace", L.WORKSPACE_KEYS, ("radius",)),
        regions=_named(region, L.MAX_REGIONS),
        agents=_named(agent, L.MAX_AGENTS),
        planner=_section("planner", L.PLANNER_KEYS),
        actions=_named(_section("action", ACTION_KEYS, ("regions", "reach")), MAX_ACTIONS),
        controller=_section("controller", L.CONTROLLER_KEYS),
        simulation=_section(
            "simulation",
            L.SIMULATION_KEYS,
            disturbance=_section("disturbance", L.DISTURBANCE_KEYS),
            stall=_section("stall", L.STALL_KEYS),
        ),
        environment=environment_schema(_LTL, _NAMES),  # issue 18, ltlabs.spec.environment
    )
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "ltlabs mission spec",
        "description": "LTL missions for teams of mobile manipulators (docs/spec.md).",
        **schema,
    }
