"""Visual meshes of URDF robots for ``view.html``, decimated and placed in the link frames.

Each visual geometry object of the URDF (``pinocchio.buildGeomFromUrdf(..., VISUAL)``: meshes
loaded by Pinocchio through assimp into coal's ``BVHModel``, their URDF scale applied; boxes and
cylinders tessellated here) is expressed in the frame of the link ellipsoid of the Pinocchio body
that carries it, in the model ``ltlabs.robots.urdf.build_urdf`` built (planar base, locked joints
welded): the trace's link centres and rotations then place it at every sample, so the page needs
no forward kinematics. The URDF link frame of the object (kept by ``buildReducedModel`` and
``appendModel``) and the ellipsoid frame hang on the same joint, so
``vertex_link = E⁻¹ · F · P⁻¹ · o.placement · v`` with F the link frame's placement in the
mounted model, P the same frame's placement in the raw URDF model and E the ellipsoid frame's.

Decimation is vertex clustering (Rossignac & Borrel 1993): vertices snapped to a grid of cell h
and merged at their cluster's mean, triangles that collapse dropped; h is bisected until the
object has at most its share of :data:`TRIANGLES_PER_ROBOT` (shares by surface area).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

#: Triangles kept per robot, shared among its visual objects by surface area.
TRIANGLES_PER_ROBOT = 2000
#: Fewest triangles an object keeps (a small part stays recognisable).
MIN_TRIANGLES = 12


def _row_keys(rows: np.ndarray) -> np.ndarray:
    """One int64 per row of a non-negative int64 array (n, 3) that sorts as the rows sort
    lexicographically: ``np.unique`` of these is the ``np.unique(rows, axis=0)`` order, ≈ 10×
    faster (axis=0 sorts a structured view). Rows with a value ≥ 2**21 get their exact
    lexicographic rank instead."""
    if rows.size and int(rows.max()) >= 1 << 21:
        _, rank = np.unique(rows, axis=0, return_inverse=True)
        return rank.reshape(-1).astype(np.int64)
    keys: np.ndarray = (rows[:, 0] << 42) | (rows[:, 1] << 21) | rows[:, 2]
    return keys


def cluster_decimate(V: np.ndarray, F: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering of the triangle mesh (V (n, 3), F (m, 3)) to at most ``target``
    triangles (when the grid can reach it; the coarsest grid tried is one cell per axis of the
    bounding box's longest side / 2). Returns (vertices, faces), faces with three distinct
    vertices, no duplicates (orientation kept)."""
    V = np.asarray(V, dtype=float)
    F = np.asarray(F, dtype=np.int64)
    if F.shape[0] <= target:
        return V, F
    span = float(np.max(V.max(0) - V.min(0))) or 1.0
    lo, hi = span * 1e-4, span / 2

    def run(h: float) -> tuple[np.ndarray, np.ndarray]:
        cells = np.floor((V - V.min(0)) / h).astype(np.int64)
        _, inv = np.unique(_row_keys(cells), return_inverse=True)
        inv = inv.reshape(-1)
        n = int(inv.max()) + 1
        W = np.zeros((n, 3))
        np.add.at(W, inv, V)
        W /= np.bincount(inv, minlength=n)[:, None]
        G = inv[F]
        ok = (G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])
        G = G[ok]
        if G.size:
            # drop duplicates (same vertex set), keeping the first orientation
            _, first = np.unique(_row_keys(np.sort(G, axis=1)), return_index=True)
            G = G[np.sort(first)]
        used = np.unique(G)
        remap = np.full(n, -1, dtype=np.int64)
        remap[used] = np.arange(used.size)
        return W[used], remap[G]

    best = run(hi)
    for _ in range(24):
        mid = float(np.sqrt(lo * hi))
        W, G = run(mid)
        if G.shape[0] <= target:
            hi, best = mid, (W, G)
        else:
            lo = mid
        if hi / lo < 1.05:
            break
    return best


def _box(half: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    h = np.asarray(half, dtype=float)
    V = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * h
    F = np.array(
        [
            [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
            [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5],
        ]
    )  # fmt: skip
    return V, F


def _cylinder(radius: float, half: float, n: int = 16) -> tuple[np.ndarray, np.ndarray]:
    a = 2 * np.pi * np.arange(n) / n
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    V = np.vstack(
        [
            np.c_[ring, np.full(n, -half)],
            np.c_[ring, np.full(n, half)],
            [[0, 0, -half]],
            [[0, 0, half]],
        ]
    )
    F = []
    for i in range(n):
        j = (i + 1) % n
        F += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return V, np.array(F)


def object_triangles(obj: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices, faces) of a visual geometry object in its own frame; None for a shape drawn
    nowhere else either (planes, octrees)."""
    import coal

    g = obj.geometry
    if isinstance(g, coal.Box):
        return _box(g.halfSide)
    if isinstance(g, coal.Cylinder):
        return _cylinder(float(g.radius), float(g.halfLength))
    if isinstance(g, coal.Capsule):  # a cylinder with its ends' balls as caps is close enough
        return _cylinder(float(g.radius), float(g.halfLength) + float(g.radius))
    if isinstance(g, coal.Sphere):
        V, F = _cylinder(float(g.radius), float(g.radius) * 0.7, 12)
        return V, F
    if hasattr(g, "tri_indices") and g.num_tris > 0:
        V = np.asarray(g.vertices(), dtype=float).reshape(-1, 3)
        F = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))])
        return V, F
    return None


def _area(V: np.ndarray, F: np.ndarray) -> float:
    return float(
        0.5
        * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    )


#: A visual object of :func:`robot_meshes` before decimation: (object, link, V, F, area).
Part = tuple[Any, int, np.ndarray, np.ndarray, float]


def robot_meshes(robot: Robot, *, budget: int = TRIANGLES_PER_ROBOT) -> list[dict[str, Any]]:
    """The visual meshes of a URDF robot (``ltlabs.robots.urdf.UrdfRobot``) per visual object:
    ``{"name", "link" (the robot's link index), "vertices" (n, 3) in that link's ellipsoid
    frame, "faces" (m, 3), "color" (RGBA of the URDF material), "triangles_source"}``.
    Empty for robots that are not URDF robots or whose meshes do not load."""
    import pinocchio as pin

    from ltlabs.robots.urdf import default_package_dirs

    path = getattr(robot, "urdf_path", "")
    if not path:
        return []
    raw = pin.buildModelFromUrdf(path)
    try:
        vis = pin.buildGeomFromUrdf(
            raw, path, pin.GeometryType.VISUAL, package_dirs=default_package_dirs(path)
        )
    except (RuntimeError, ValueError):
        return []
    model = robot.model
    mount = model.getFrameId("base_mount")
    # the URDF's link frames in the mounted model come after the mount frame
    frame_of = {
        model.frames[f].name: f
        for f in range(mount + 1, model.nframes)
        if model.frames[f].type == pin.FrameType.BODY
    }
    link_of_joint = {model.frames[li.frame_id].parentJoint: m for m, li in enumerate(robot.links)}
    parts: list[Part] = []
    for o in vis.geometryObjects:
        tri = object_triangles(o)
        raw_frame = raw.frames[o.parentFrame]
        f = frame_of.get(raw_frame.name)
        if tri is None or f is None:
            continue
        joint = model.frames[f].parentJoint
        link = link_of_joint.get(joint)
        if link is None:
            continue
        E = model.frames[robot.links[link].frame_id].placement
        M = E.inverse() * model.frames[f].placement * raw_frame.placement.inverse() * o.placement
        V, F = tri
        V = V @ M.rotation.T + M.translation
        parts.append((o, link, V, F, _area(V, F)))
    return _decimated(parts, budget)


def _decimated(parts: list[Part], budget: int) -> list[dict[str, Any]]:
    """:func:`robot_meshes`'s entries: each (object, link, V, F, area) decimated to its share
    of ``budget`` by area."""
    total = sum(p[4] for p in parts) or 1.0
    out = []
    for o, link, V, F, area in parts:
        target = max(MIN_TRIANGLES, int(budget * area / total))
        n0 = int(F.shape[0])
        V2, F2 = cluster_decimate(V, F, target)
        if not F2.size:
            continue
        out.append(
            {
                "name": o.name,
                "link": link,
                "vertices": V2,
                "faces": F2,
                "color": [float(c) for c in o.meshColor],
                "triangles_source": n0,
            }
        )
    return out
