"""Portable robot references: URDFs named by an example-robot-data robot (``robot: {example:
tiago}``) or by a ``package://`` URI, resolved on the machine that reads the spec.

example-robot-data (PyPI, 6.x) installs its robots as plain files under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/<name>_description/{robots,urdf}/``
and has no Python loader; it is found through its installed distribution
(``importlib.metadata``), never through a guessed path. It is ~400 MB, so it is the optional extra
``ltlabs[robots]``; a spec that names one of its robots without it installed gets an error that
says how to install it.

``package://PKG/REST`` is searched, in order, in every folder of ``ROS_PACKAGE_PATH`` (a ROS
workspace), then in example-robot-data's ``share/`` (``package://example-robot-data/robots/...``)
and its ``robots/`` folder (``package://tiago_description/robots/tiago.urdf``, the spelling the
URDFs' own mesh URIs use).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

__all__ = [
    "DISTRIBUTION",
    "INSTALL_HINT",
    "MissingPackageError",
    "UnknownReferenceError",
    "example_robots",
    "resolve_example",
    "resolve_package_uri",
]

DISTRIBUTION = "example-robot-data"
INSTALL_HINT = "pip install 'ltlabs[robots]' (or: pip install example-robot-data)"
_SHARE = "cmeel.prefix/share/example-robot-data"


class MissingPackageError(LookupError):
    """example-robot-data is not installed (the message says how to install it)."""


class UnknownReferenceError(LookupError):
    """A name or URI that resolves to no file (the message says what exists)."""


@lru_cache(maxsize=1)
def _share_dir() -> Path:
    """The installed ``share/example-robot-data`` folder (the one holding ``robots/``)."""
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise MissingPackageError(
            f"the package {DISTRIBUTION} is not installed; install it with {INSTALL_HINT}"
        ) from None
    share = Path(str(dist.locate_file(_SHARE)))
    if (share / "robots").is_dir():
        return share
    # Another layout: find robots/ through the installed file list.
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "robots" in parts and str(f).endswith(".urdf"):
            root = Path(str(dist.locate_file(Path(*parts[: parts.index("robots")]))))
            if (root / "robots").is_dir():
                return root
    raise MissingPackageError(
        f"{DISTRIBUTION} {dist.version} is installed but ships no robots/ folder; reinstall it "
        f"with {INSTALL_HINT}"
    )


@lru_cache(maxsize=1)
def example_robots() -> dict[str, Path]:
    """Every URDF of example-robot-data by name: its file stem (``tiago``, ``tiago_no_hand``,
    ``panda``, ``ur5_robot``…), or ``<description>/<stem>`` where two robots share a stem
    (``anymal_b_simple/anymal``)."""
    robots = _share_dir() / "robots"
    files = sorted(robots.glob("*/*/*.urdf"))
    stems: dict[str, list[Path]] = {}
    for f in files:
        stems.setdefault(f.stem, []).append(f)
    out: dict[str, Path] = {}
    for stem, paths in stems.items():
        if len(paths) == 1:
            out[stem] = paths[0]
        else:
            for p in paths:
                out[f"{p.parent.parent.name.removesuffix('_description')}/{stem}"] = p
    return dict(sorted(out.items()))


def resolve_example(name: str) -> Path:
    """The URDF file of the example-robot-data robot ``name`` (see :func:`example_robots`)."""
    import difflib

    robots = example_robots()
    if name in robots:
        return robots[name]
    close = difflib.get_close_matches(name, list(robots), n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise UnknownReferenceError(
        f"{name!r} is not a robot of {DISTRIBUTION}{hint} (available: {', '.join(robots)})"
    )


def resolve_package_uri(uri: str) -> Path:
    """The file a ``package://PKG/REST`` URI names (search order in the module docstring)."""
    rest = uri.removeprefix("package://")
    pkg, _, sub = rest.partition("/")
    if not pkg or not sub:
        raise UnknownReferenceError(f"expected package://PACKAGE/PATH, got {uri!r}")
    roots = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    missing = None
    try:
        share = _share_dir()
        roots += [share.parent, share / "robots"]
    except MissingPackageError as exc:
        missing = exc
    for root in roots:
        candidate = root / pkg / sub
        if candidate.is_file():
            return candidate
    if missing is not None:
        raise UnknownReferenceError(
            f"no package {pkg!r} found for {uri!r} ({missing}; or add the folder that holds "
            f"{pkg}/ to ROS_PACKAGE_PATH)"
        )
    searched = ", ".join(str(r) for r in roots)
    if any((r / pkg).is_dir() for r in roots):
        raise UnknownReferenceError(f"no file {sub!r} in package {pkg!r} (searched {searched})")
    raise UnknownReferenceError(
        f"no package {pkg!r} (searched {searched}; add its parent folder to ROS_PACKAGE_PATH)"
    )
