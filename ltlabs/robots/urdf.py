"""URDF robots mounted on the chained planar base, one ellipsoid fitted per rigid body.

Loading (``RobotSpec(model="urdf", urdf=path, urdf_base="planar", ellipsoids_from=...)``):

1. ``pinocchio.buildModelFromUrdf`` (fixed root) and ``buildGeomFromUrdf`` for the collision and
   visual geometry, meshes resolved with ``package_dirs`` (default: every ancestor directory of
   the URDF file, which is where ``package://`` roots live in ROS-style trees such as
   example-robot-data's ``share/``).
2. Joints are locked at their neutral value with ``buildReducedModel``: continuous joints
   (nq = 2, not Euclidean; on a mobile base these are the wheels, replaced by the planar base),
   prismatic joints (a prismatic joint makes d̄_B unbounded over q ∈ ℝⁿ, paper Section III;
   TIAGo's torso lift stays at 0), and any joint named in ``lock_joints``. The joints of
   ``robot.hold_joints`` (default: the hand's, :data:`HAND_JOINTS`) are held rigid the same way,
   at their start angles (``RobotSpec.hold_at``): a hand is driven by its own servos, not by the
   base and arm controller (TIAGo's Hey5 hand: 3 motors for its 36 URDF joints), and its 10-g
   finger links made the closed loop stiff (docs/control.md, "The full TIAGo"). Their collision
   geometry stays, welded to the link that carries the hand.
3. The reduced model is appended (``appendModel``) on the base's y joint at (x, y, base_height):
   p_B is where the URDF root frame sits (TIAGo: ``base_footprint``, on the floor).
4. Links: URDF links welded by fixed joints form one Pinocchio body; each body with geometry gets
   one ellipsoid enclosing all of it (link 0: everything fixed to the base). Meshes contribute their
   vertices, boxes their corners, cylinders two circumscribed 16-gons, spheres and capsules their
   balls (enclosed exactly); the ellipsoid is Khachiyan's minimum-volume ellipsoid of the hull,
   scaled so that all of it is inside. ``ellipsoids_from="collision"`` falls back to the visual
   geometry for bodies without collision geometry, then to the body's length (its joint and its
   child joints' origins, with a 0.05 m radius); bodies with none of these have no ellipsoid.
   The link frame sits at the ellipsoid's centre, aligned with its axes (for URDF robots this is
   not the body's centre of mass).
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import coal
import numpy as np
import pinocchio as pin

from ltlabs.errors import SpecError
from ltlabs.geometry import pair_separated
from ltlabs.robots.builtin import base_model
from ltlabs.robots.fitting import circumscribed_polygon, enclosing_ellipsoid
from ltlabs.robots.robot import LinkInfo, Robot, is_prismatic
from ltlabs.spec.model import RobotSpec


class UrdfRobot(Robot):
    """A :class:`Robot` built from a URDF, with what it was built from: the collision object
    names per link (``()`` for a link fitted from visual meshes or joint offsets), the joints
    locked at 0, the joints held at their start angles (``held_joints``; ``start_joint_names``:
    the joints ``start.joints`` lists, held ones included) and the resolved file path."""

    link_geometries: tuple[tuple[str, ...], ...] = ()
    locked_joints: tuple[str, ...] = ()
    held_joints: tuple[str, ...] = ()
    start_joint_names: tuple[str, ...] = ()
    #: whether ``held_joints`` come from the default (:data:`HAND_JOINTS`), not the spec
    held_by_default: bool = False
    urdf_path: str = ""


LENGTH_RADIUS = 0.05

#: ``robot.hold_joints`` when the spec names none: the joints of a hand or gripper, by the names
#: URDFs give them (TIAGo's ``hand_*``; ``*finger*``, ``*gripper*`` elsewhere). Prismatic ones
#: (Panda's fingers) are locked anyway.
HAND_JOINTS = ("hand_*", "*_hand_*", "*finger*", "*gripper*")


def default_package_dirs(urdf_path: str | os.PathLike[str]) -> list[str]:
    """Every ancestor directory of the URDF file (``package://name/...`` is searched in each)."""
    return [str(p) for p in Path(urdf_path).resolve().parents]


def geometry_points(
    obj: pin.GeometryObject,
) -> tuple[np.ndarray, list[tuple[np.ndarray, float]]]:
    """Points and balls, in the parent joint's frame, whose convex hull contains ``obj``."""
    g = obj.geometry
    M = obj.placement
    R, t = M.rotation, M.translation
    pts, balls = [], []
    if isinstance(g, coal.Box):
        h = np.asarray(g.halfSide)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts.append(corners * h)
    elif isinstance(g, coal.Cylinder):
        for z in (-g.halfLength, g.halfLength):
            pts.append(circumscribed_polygon([0, 0, z], [0, 0, 1], g.radius))
    elif isinstance(g, coal.Sphere):
        balls.append((np.zeros(3), float(g.radius)))
    elif isinstance(g, coal.Capsule):
        balls += [(np.array([0, 0, z]), float(g.radius)) for z in (-g.halfLength, g.halfLength)]
    elif hasattr(g, "vertices"):
        # Pinocchio applies the URDF mesh scale when it loads the mesh (vertices are scaled).
        pts.append(np.asarray(g.vertices(), dtype=float).reshape(-1, 3))
    elif hasattr(g, "points"):
        pts.append(np.asarray(g.points(), dtype=float).reshape(-1, 3))
    else:
        # Anything else: the corners of its local bounding box enclose it.
        g.computeLocalAABB()
        lo, hi = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
        pts.append(
            np.array(
                [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
            )
        )
    P = (np.vstack(pts) @ R.T + t) if pts else np.zeros((0, 3))
    balls = [(R @ c + t, r) for c, r in balls]
    return P, balls


def _lock_list(model: pin.Model, names: set[str]) -> list[int]:
    lock = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq != jm.nv or is_prismatic(jm) or model.names[j] in names:
            lock.append(j)
    missing = set(names) - {model.names[j] for j in range(1, model.njoints)}
    if missing:
        raise SpecError("robot.lock_joints", f"no such joints in the URDF: {sorted(missing)}")
    return lock


def _hold_list(model: pin.Model, lock: list[int], spec: RobotSpec, path: str) -> list[int]:
    """The joints of ``spec.hold_joints`` (names or glob patterns; None: :data:`HAND_JOINTS`)
    among those not locked already, in model order. A pattern the spec names that matches no
    joint of the URDF is refused with the URDF's joints."""
    patterns = HAND_JOINTS if spec.hold_joints is None else spec.hold_joints
    names = [model.names[j] for j in range(1, model.njoints)]
    if spec.hold_joints is not None:
        for n, pat in enumerate(patterns):
            if not fnmatch.filter(names, pat):
                raise SpecError(
                    f"robot.hold_joints[{n}]",
                    f"no joint of {path} matches {pat!r}; its joints: {', '.join(names)}",
                )
    return [
        j
        for j in range(1, model.njoints)
        if j not in lock and any(fnmatch.fnmatchcase(model.names[j], p) for p in patterns)
    ]


def _held_configuration(
    model: pin.Model, lock: list[int], hold: list[int], hold_at: Sequence[float]
) -> np.ndarray:
    """The configuration the reduced model is built at: neutral, the held joints at their
    start angles (``hold_at``: one per joint not in ``lock``, in model order; any other length
    is the spec's start.joints count error, reported by the start check: the held joints then
    sit at neutral)."""
    q = pin.neutral(model)
    free = [j for j in range(1, model.njoints) if j not in lock]
    if len(hold_at) == len(free):
        for j, value in zip(free, hold_at, strict=True):
            if j in hold:
                q[model.joints[j].idx_q] = float(value)
    return np.asarray(q, dtype=float)


def build_urdf(
    spec: RobotSpec,
    dim: int,
    *,
    package_dirs: Sequence[str] | None = None,
    lock_joints: Sequence[str] = (),
    end_effector: str | None = None,
) -> Robot:
    """A URDF robot on the chained planar base (see the module docstring for every step).

    Parameters
    ----------
    spec : RobotSpec
        ``urdf`` (path), ``urdf_base`` (``"planar"``), ``ellipsoids_from`` (``"collision"``,
        ``"visual"`` or ``"length"``), ``base_height``.
    dim : int
        Must be 3.
    package_dirs : list of str, optional
        Where ``package://`` URIs resolve; default :func:`default_package_dirs`.
    lock_joints : sequence of str
        Joints to lock at 0 in addition to the default ones.
    end_effector : str, optional
        Frame whose Jacobian :meth:`Robot.manipulability` uses; default: the last body frame on
        the deepest joint (most joints between it and the base).
    """
    path = _checked_path(spec, dim)
    pkg = list(package_dirs) if package_dirs is not None else default_package_dirs(path)
    urdf_model, geoms = _read_urdf(path, pkg, spec.ellipsoids_from)
    check_inertias(path)
    lock = _lock_list(urdf_model, set(lock_joints))
    hold = _hold_list(urdf_model, lock, spec, path)
    q_ref = _held_configuration(urdf_model, lock, hold, spec.hold_at)
    model, col, vis, jy, mount, locked = _mount_on_planar_base(
        urdf_model, geoms, (lock, hold, q_ref), dim, spec.base_height, path
    )
    order = {"collision": (col, vis), "visual": (vis, col), "length": ()}[spec.ellipsoids_from]
    infos, link_joint, link_geoms = _fit_link_ellipsoids(model, order, col, jy, mount, path)
    robot = UrdfRobot(
        model,
        infos,
        dim=dim,
        n_base=2,
        base_height=spec.base_height,
        ee_frame=_end_effector(model, end_effector),
        adjacent_pairs=_adjacent_links(model, link_joint, jy),
        kind="urdf",
        collision_model=col,
        d_B_bar_exact=False,
    )
    robot.link_geometries = tuple(link_geoms)
    robot.urdf_path = path
    robot.locked_joints = locked
    _record_held(robot, urdf_model, lock, hold, q_ref)
    robot.held_by_default = spec.hold_joints is None
    return robot


def _record_held(
    robot: UrdfRobot, urdf_model: pin.Model, lock: list[int], hold: list[int], q_ref: np.ndarray
) -> None:
    """The held joints on ``robot``: their names, the joints ``start.joints`` lists (all but
    the locked ones, in the URDF model's order) and each held one's place there and angle."""
    start = [j for j in range(1, urdf_model.njoints) if j not in lock]
    robot.start_joint_names = tuple(urdf_model.names[j] for j in start)
    robot.held_joints = tuple(urdf_model.names[j] for j in hold)
    robot.held_start = tuple(
        (k, float(q_ref[urdf_model.joints[j].idx_q])) for k, j in enumerate(start) if j in hold
    )


def _checked_path(spec: RobotSpec, dim: int) -> str:
    """The URDF's resolved path, after the spec fields a URDF robot needs are checked."""
    if dim != 3:
        raise SpecError("robot.model", "urdf robots need workspace.dim: 3")
    if spec.urdf_base != "planar":
        raise SpecError("robot.base", f"expected 'planar', got {spec.urdf_base!r}")
    if spec.ellipsoids_from not in ("collision", "visual", "length"):
        raise SpecError(
            "robot.ellipsoids_from",
            f"expected 'collision', 'visual' or 'length', got {spec.ellipsoids_from!r}",
        )
    if not spec.urdf or not Path(spec.urdf).is_file():
        raise SpecError("robot.urdf", f"no such file: {spec.urdf!r}")
    return str(Path(spec.urdf).resolve())


def _read_urdf(
    path: str, pkg: list[str], ellipsoids_from: str
) -> tuple[pin.Model, list[pin.GeometryModel]]:
    """The URDF's kinematic model and its [collision, visual] geometry (the visual one empty
    unless the ellipsoids need it); the parser's own complaint in the error when it fails."""
    with _stderr_captured() as parser_said:
        try:
            urdf_model = pin.buildModelFromUrdf(path)
            col0 = pin.buildGeomFromUrdf(
                urdf_model, path, pin.GeometryType.COLLISION, package_dirs=pkg
            )
            # Visual meshes are large: load them only where they are used.
            with_col = {o.parentJoint for o in col0.geometryObjects}
            need_vis = ellipsoids_from == "visual" or (
                ellipsoids_from == "collision" and len(with_col) < urdf_model.njoints
            )
            vis0 = (
                pin.buildGeomFromUrdf(urdf_model, path, pin.GeometryType.VISUAL, package_dirs=pkg)
                if need_vis
                else pin.GeometryModel()
            )
        except (RuntimeError, ValueError) as exc:
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        said = _parser_message(parser_said())
        raise SpecError("robot.urdf", f"{path}: {failure}{said}") from None
    return urdf_model, [col0, vis0]


def _mount_on_planar_base(
    urdf_model: pin.Model,
    geoms: list[pin.GeometryModel],
    reduction: tuple[list[int], list[int], np.ndarray],
    dim: int,
    base_height: float,
    path: str,
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel, int, int, tuple[str, ...]]:
    """The robot with its locked and held joints removed (``reduction``: locked, held, the
    configuration they are fixed at), mounted on the chained planar base: (model, collision and
    visual geometry, the base's last joint jy, the mount frame, locked names)."""
    lock, hold, q_ref = reduction
    locked_names = tuple(urdf_model.names[j] for j in lock)
    root_inertia = urdf_model.inertias[0].copy()
    if lock or hold:
        urdf_model, geoms = pin.buildReducedModel(urdf_model, geoms, sorted(lock + hold), q_ref)
        geoms = list(geoms)
    base, jy = base_model(dim, base_height)
    mount = base.addFrame(pin.Frame("base_mount", jy, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    merged = []
    model: pin.Model | None = None
    for g in geoms:
        try:
            model, gm = pin.appendModel(
                base, urdf_model, pin.GeometryModel(), g, mount, pin.SE3.Identity()
            )
        except (RuntimeError, ValueError) as exc:  # e.g. a link and a joint of one name (z1)
            raise SpecError(
                "robot.urdf", f"{path}: Pinocchio cannot mount it on the planar base: {exc}"
            ) from None
        merged.append(gm)
    assert model is not None  # geoms holds the collision and the visual model
    col, vis = merged
    if model.inertias[jy].mass <= 0.0 and root_inertia.mass > 0.0:
        model.appendBodyToJoint(jy, root_inertia, pin.SE3.Identity())
    _check_moving_bodies(model, jy, mount, path)
    return model, col, vis, jy, mount, locked_names


def _fit_link_ellipsoids(
    model: pin.Model,
    order: tuple[pin.GeometryModel, ...],
    col: pin.GeometryModel,
    jy: int,
    mount: int,
    path: str,
) -> tuple[list[LinkInfo], list[int], list[tuple[str, ...]]]:
    """One ellipsoid frame per joint from the base's on (``order``: the geometry models tried in
    turn; none or no geometry: the segment to its children), added to ``model``; the links, their
    joints and the collision objects each encloses."""
    by_joint: dict[int, dict[int, list[Any]]] = {}
    for gm in order:
        groups = by_joint[id(gm)] = {}
        for o in gm.geometryObjects:
            groups.setdefault(o.parentJoint, []).append(o)
    infos, link_joint, link_geoms = [], [], []
    for j in range(jy, model.njoints):
        fitted = None
        for gm in order:
            objs = by_joint[id(gm)].get(j, [])
            if objs:
                parts = [geometry_points(o) for o in objs]
                P = np.vstack([p for p, _ in parts])
                balls = [b for _, bs in parts for b in bs]
                fitted = enclosing_ellipsoid(P, balls)
                link_geoms.append(tuple(o.name for o in objs) if gm is col else ())
                break
        if fitted is None:
            children = [k for k in range(j + 1, model.njoints) if model.parents[k] == j]
            if not children:
                if j == jy:
                    raise SpecError("robot.urdf", f"{path}: the base has no geometry")
                continue
            P = np.vstack([np.zeros(3)] + [model.jointPlacements[k].translation for k in children])
            fitted = enclosing_ellipsoid(P, [(p, LENGTH_RADIUS) for p in P])
            link_geoms.append(())
        c, R, s = fitted
        name = _body_name(model, j) if j != jy else _body_name(model, jy, after=mount)
        fid = model.addFrame(
            pin.Frame(f"{name}_ellipsoid", j, pin.SE3(R, c), pin.FrameType.OP_FRAME)
        )
        infos.append(LinkInfo(name, fid, (float(s[0]), float(s[1]), float(s[2]))))
        link_joint.append(j)
    return infos, link_joint, link_geoms


def _adjacent_links(model: pin.Model, link_joint: list[int], jy: int) -> list[tuple[int, int]]:
    """(parent link, link) for every link but the base: the nearest ancestor joint with a link."""
    joint_link = {j: m for m, j in enumerate(link_joint)}
    adjacent = []
    for m, j in enumerate(link_joint[1:], start=1):
        p = model.parents[j]
        while p not in joint_link and p > jy:
            p = model.parents[p]
        adjacent.append((joint_link.get(p, 0), m))
    return adjacent


#: Relative rounding allowed in the inertia checks (CAD exports print 4–6 digits).
INERTIA_RTOL = 1e-6


def check_inertias(path: str) -> None:
    """Refuse a URDF link whose ``<inertial>`` no body can have: a negative mass, or a negative
    principal moment typed in (``ixx``, ``iyy`` or ``izz`` < 0). Massless links (frames, sensors:
    mass 0) are common and allowed here; what the dynamics needs of the bodies they make up is
    :func:`_check_moving_bodies`'s. (TIAGo's 1 mg antenna links have slightly indefinite tensors
    from rounding; welded to the base they change nothing, so link tensors are not refused for
    that.)"""
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError):
        return  # Pinocchio parsed it; its own checks stand
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name", "?")
        mass = inertial.find("mass")
        if mass is not None and _number(mass.get("value")) < 0:
            raise SpecError(
                "robot.urdf",
                f"{path}: link {name!r}: mass {mass.get('value')} kg; a link's mass must be ≥ 0",
            )
        tensor = inertial.find("inertia")
        if tensor is not None:
            for key in ("ixx", "iyy", "izz"):
                if _number(tensor.get(key, "0")) < 0:
                    raise SpecError(
                        "robot.urdf",
                        f"{path}: link {name!r}: inertia {key} = {tensor.get(key)}; a principal "
                        "moment of inertia is never negative",
                    )


def _number(text: str | None) -> float:
    try:
        return float(text) if text is not None else 0.0
    except ValueError:
        return 0.0  # not a number: Pinocchio's parser says so


def _check_moving_bodies(model: pin.Model, jy: int, mount: int, path: str) -> None:
    """Every body the dynamics moves (the base's, and each unlocked joint's: URDF links welded
    by fixed joints merged, as Pinocchio merges them) must be physical: a mass ≥ 0, and > 0 for
    it and the bodies it carries together (else that coordinate has no inertia and M(q) is
    singular: the run reached ‖τ‖ = 10²⁰ at t = 0.9 s on a URDF with mass −5); a body with mass
    needs its inertia about the centre of mass positive definite and its principal moments
    I1 ≤ I2 ≤ I3 with I1 + I2 ≥ I3 (the triangle inequality every rigid body satisfies), to
    :data:`INERTIA_RTOL`. (A massless body carried along by its children, as an intermediate
    link between two joints, is fine.)"""
    carried = [float(model.inertias[j].mass) for j in range(model.njoints)]
    for j in range(model.njoints - 1, 0, -1):  # parents come before their children
        carried[model.parents[j]] += carried[j]
    for j in range(jy, model.njoints):
        inertia = model.inertias[j]
        name = _body_name(model, j) if j != jy else _body_name(model, jy, after=mount)
        where = f"{path}: link {name!r} (the body moved by joint {model.names[j]!r})"
        mass = float(inertia.mass)
        if mass < 0 or not carried[j] > 0:
            raise SpecError(
                "robot.urdf",
                f"{where}: mass {mass:g} kg, {carried[j]:g} kg with the bodies it carries; a "
                "moving body needs a positive mass (the mass matrix M(q) would be singular)",
            )
        if mass == 0:
            continue
        moments = np.linalg.eigvalsh(np.asarray(inertia.inertia, dtype=float))
        scale = max(float(np.max(np.abs(moments))), 1e-300)
        if not moments[0] > 1e-12 * scale:  # 0 or negative, beyond rounding
            raise SpecError(
                "robot.urdf",
                f"{where}: inertia about the centre of mass not positive definite (principal "
                f"moments {', '.join(f'{x:.3g}' for x in moments)} kg·m²)",
            )
        if moments[0] + moments[1] < moments[2] * (1 - INERTIA_RTOL):
            raise SpecError(
                "robot.urdf",
                f"{where}: principal moments of inertia {', '.join(f'{x:.3g}' for x in moments)} "
                "kg·m² break the triangle inequality I1 + I2 ≥ I3 that every rigid body keeps",
            )


@contextlib.contextmanager
def _stderr_captured() -> Iterator[Callable[[], str]]:
    """File descriptor 2 redirected into a temporary file while the block runs (urdfdom, inside
    Pinocchio, prints its own "Error: … at line 103 in /project/urdfdom/…" there before
    Pinocchio raises); yields a function that returns what was written."""
    import tempfile

    sys.stderr.flush()
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            text: list[str] = []
            yield lambda: "".join(text)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text.append(sink.read(20_000).decode("utf-8", "replace"))


def _parser_message(text: str) -> str:
    """urdfdom's words, without its source location: ' (Error=XML_ERROR_… Line number=2: …)'."""
    lines = [
        line.strip().removeprefix("Error:").strip()
        for line in text.splitlines()
        if line.strip() and not re.match(r"\s*at line \d+ in ", line)
    ]
    return f" ({'; '.join(lines)[:500]})" if lines else ""


def effort_limits(robot: Robot) -> np.ndarray:
    """``robot.torque_limit: urdf``: one |τ_k| bound per coordinate of q from the URDF joints'
    ``<limit effort=...>`` (Pinocchio's ``model.effortLimit``; joints locked by the build are
    gone with their limits). The planar base the URDF is mounted on is not in the URDF: its
    coordinates are unlimited (inf). A joint without a positive, finite effort (no ``<limit>``,
    or ``effort="0"``) cannot be bounded this way: :class:`SpecError` names it."""
    model = robot.model
    out = np.array(model.effortLimit, dtype=float)
    n_base = 2
    out[:n_base] = np.inf
    missing = []
    for j in range(1, model.njoints):
        k = model.joints[j].idx_v
        if k < n_base:
            continue
        if not (0.0 < out[k] < _NO_EFFORT):
            missing.append(f"{model.names[j]} ({'none' if out[k] >= _NO_EFFORT else out[k]:g})")
    if missing:
        where = getattr(robot, "urdf_path", "the URDF")
        raise SpecError(
            "robot.torque_limit",
            f"'urdf' needs a positive <limit effort=...> on every joint of {where}; missing or "
            f"not positive: {', '.join(missing)}; give the limits as numbers instead "
            f"({robot.nq}: base x, base y, then one per joint)",
        )
    return out


# Pinocchio's effortLimit of a joint whose URDF gives none (the largest double).
_NO_EFFORT = 1e300


def _body_name(model: pin.Model, joint: int, after: int | None = None) -> str:
    """Name of the first URDF link (BODY frame) carried by ``joint`` (after frame ``after``)."""
    for f, fr in enumerate(model.frames):
        if (
            fr.parentJoint == joint
            and fr.type == pin.FrameType.BODY
            and (after is None or f > after)
        ):
            return str(fr.name)
    return str(model.names[joint])


def _end_effector(model: pin.Model, name: str | None) -> int:
    if name is not None:
        if not model.existFrame(name):
            raise SpecError("robot.end_effector", f"no frame named {name!r}")
        return int(model.getFrameId(name))
    depth = [len(model.supports[j]) for j in range(model.njoints)]
    deepest = max(range(model.njoints), key=lambda j: (depth[j], j))
    bodies = [
        f
        for f, fr in enumerate(model.frames)
        if fr.parentJoint == deepest and fr.type == pin.FrameType.BODY
    ]
    return (
        bodies[-1]
        if bodies
        else model.addFrame(pin.Frame("ee", deepest, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    )


def ellipsoids_separated(a: tuple[Any, Any, Any], b: tuple[Any, Any, Any]) -> bool:
    """Whether two ellipsoids ``(center, rotation, semi_axes)`` are disjoint: the exact pencil
    test of :func:`ltlabs.geometry.pair_separated` (Wang, Wang & Kim 2001)."""
    return bool(pair_separated(*a, *b)[0])
