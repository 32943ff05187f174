"""Shared helpers of the robot tests (oracles written independently of ltlabs.robots)."""

from __future__ import annotations

import importlib.metadata

import numpy as np


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def sphere_directions(n, dim, seed=0):
    """n unit vectors spread over the sphere (plus the coordinate axes, both signs)."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, dim))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.vstack([u, np.eye(dim), -np.eye(dim)])


def surface_points(center, rotation, semi_axes, dirs):
    """Points center + R diag(s) u on the ellipsoid surface."""
    return center + (dirs * semi_axes) @ rotation.T


def inside(points, center, rotation, semi_axes):
    """Value of the ellipsoid's quadric form at points (≤ 1 inside)."""
    loc = (points - center) @ rotation / semi_axes
    return np.sum(loc * loc, axis=-1)


def tiago_urdf(name="tiago.urdf") -> str:
    """Path of TIAGo's URDF ``name`` in the installed example-robot-data (found through the
    package's file list, not through ltlabs's reference resolver)."""
    dist = importlib.metadata.distribution("example-robot-data")
    files = [f for f in dist.files if str(f).endswith(f"tiago_description/robots/{name}")]
    assert files, f"example-robot-data does not ship {name}"
    return str(dist.locate_file(files[0]))
