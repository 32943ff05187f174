"""The ``robot:`` of an agent in a spec (a built-in model with its links, or a URDF file or an
example-robot-data name) and the agent's start joints, read into a
:class:`~ltlabs.spec.model.RobotSpec`. The built-in kinds, their default links, link counts and
dimensions are the rows of :data:`~ltlabs.spec.model.ROBOT_KINDS`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from ltlabs.spec.model import (
    ROBOT_KINDS,
    URDF_TORQUE_LIMIT,
    LinkSpec,
    RobotSpec,
)
from ltlabs.spec.values import MIN_LENGTH, MIN_MASS, ValueReader, is_number, show

__all__ = ["ROBOT_BUILTIN_KEYS", "ROBOT_URDF_KEYS", "RobotReader", "default_links"]

URDF_BASES = ("planar",)
ELLIPSOIDS_FROM = ("collision", "visual", "length")
LINK_KEYS = ("length", "mass", "width", "pad")
ROBOT_BUILTIN_KEYS = (
    "model",
    "links",
    "base_semi_axes",
    "base_mass",
    "base_height",
    "torque_limit",
)
ROBOT_URDF_KEYS = (
    "urdf",
    "example",
    "base",
    "ellipsoids_from",
    "base_semi_axes",
    "base_mass",
    "base_height",
    "torque_limit",
    "hold_joints",
)


def default_links(model: str) -> tuple[LinkSpec, ...]:
    """The links a built-in ``model`` gets when the spec gives none
    (:data:`~ltlabs.spec.model.ROBOT_KINDS`, written into the Mission so it is explicit).

    ``paper``: one link of 1.0 m (d̄_B = 1.0 m); ``planar_arm``: three links of 0.5 m;
    ``spatial_arm``: links of 0.4, 0.5 and 0.4 m.

    >>> [link.length for link in default_links("spatial_arm")]
    [0.4, 0.5, 0.4]
    """
    if model not in ROBOT_KINDS:
        raise ValueError(model)
    return ROBOT_KINDS[model].default_links


class RobotReader(ValueReader):
    """``agents.<name>.robot`` and ``agents.<name>.start.joints``."""

    def robot(self, value: object, loc: str, dim: int) -> RobotSpec:
        if value is None:
            return RobotSpec(model="paper", links=default_links("paper"))
        if isinstance(value, str):  # shorthand: robot: planar_arm
            value = {"model": value}
        if isinstance(value, Mapping) and ("urdf" in value or "example" in value):
            return self.urdf_robot(value, loc, dim)
        if isinstance(value, Mapping):
            for key in value:
                if key in ROBOT_URDF_KEYS and key not in ROBOT_BUILTIN_KEYS:
                    raise self.fail(loc, f"key {key!r} applies to URDF robots only (robot.urdf)")
        r = self.mapping(value, loc, ROBOT_BUILTIN_KEYS, what="a mapping or a model name")
        model = self.choice(r.get("model", "paper"), f"{loc}.model", tuple(ROBOT_KINDS))
        problem = ROBOT_KINDS[model].dim_problem(dim)
        if problem:
            raise self.fail(f"{loc}.model", problem)
        links = default_links(model)
        if "links" in r:
            links = self.links(r["links"], f"{loc}.links", model)
        fields = self.base_fields(r, loc, dim, n_coordinates=2 + len(links))
        return RobotSpec(model=model, links=links, **fields)

    def urdf_robot(self, value: Mapping[str, Any], loc: str, dim: int) -> RobotSpec:
        r = self.mapping(value, loc, ROBOT_URDF_KEYS)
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
            raise self.fail(f"{loc}.urdf", f"expected a path to a URDF file, got {show(urdf)}")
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
            hold_joints=self.hold_joints(r, loc),
            **self.base_fields(r, loc, dim),
        )

    def hold_joints(self, r: Mapping[str, Any], loc: str) -> tuple[str, ...] | None:
        """``robot.hold_joints``: joint names or glob patterns (``[]``: none; absent: None, the
        hand's joints, :data:`ltlabs.robots.urdf.HAND_JOINTS`). Checked against the URDF's
        joints when the model is built."""
        if "hold_joints" not in r:
            return None
        names = self.string_list(r["hold_joints"], f"{loc}.hold_joints", "joint names")
        for n, name in enumerate(names):
            if not name.strip():
                raise self.fail(f"{loc}.hold_joints[{n}]", "expected a joint name, got ''")
        return tuple(names)

    @staticmethod
    def held_at_start(robot: RobotSpec, joints: tuple[float, ...]) -> RobotSpec:
        """A URDF robot's spec with the agent's start joints, where its held joints take their
        angles from (``RobotSpec.hold_at``)."""
        return replace(robot, hold_at=joints) if robot.model == "urdf" else robot

    def example_urdf(self, name: object, loc: str) -> Path:
        from ltlabs.spec.packages import resolve_example

        if not isinstance(name, str) or not name:
            raise self.fail(
                loc, f"expected the name of an example-robot-data robot, got {show(name)}"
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
            if is_number(axes):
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
                    sub, f"expected a positive number or a list of {n} numbers, got {show(axes)}"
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
        if is_number(value):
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
                loc, f"expected a positive number or a list of {what}{also}, got {show(value)}"
            )
        if count is not None and len(value) != count:
            raise self.fail(loc, f"expected {what}, got {len(value)}")
        return tuple(self.number(v, f"{loc}[{n}]", kind="positive") for n, v in enumerate(value))

    def links(self, value: object, loc: str, model: str) -> tuple[LinkSpec, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            raise self.fail(loc, f"expected a non-empty list of links, got {show(value)}")
        problem = ROBOT_KINDS[model].links_problem(len(value))
        if problem:
            raise self.fail(loc, problem)
        out = []
        for n, item in enumerate(value):
            sub = f"{loc}[{n}]"
            link = self.mapping(item, sub, LINK_KEYS, ("length",))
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

    def joints(self, value: object, loc: str, robot: RobotSpec) -> tuple[float, ...]:
        count = len(robot.links) if robot.model != "urdf" else None
        if value is None:
            if count is None:
                raise self.fail(loc, "a URDF robot needs its start joint angles (a list)")
            return (0.0,) * count
        if not isinstance(value, (list, tuple)) or not all(is_number(v) for v in value):
            raise self.fail(loc, f"expected a list of joint angles (numbers), got {show(value)}")
        if count is not None and len(value) != count:
            raise self.fail(
                loc,
                f"expected {count} joint angle{'s' * (count != 1)} (one per link), "
                f"got {len(value)}",
            )
        return tuple(self.number(v, f"{loc}[{n}]") for n, v in enumerate(value))
