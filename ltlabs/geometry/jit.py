"""numba for ltlabs's compiled modules: one shared on-disk cache and a word while compiling.

Every ``@njit`` of ltlabs (``ltlabs.geometry.compiled``, ``ltlabs.robots.compiled``,
``ltlabs.control.kernel``, ``ltlabs.control.team_kernel``, ``ltlabs.sim.plant``) comes from
:data:`njit` here, so that:

- **One cache for every install and process.** numba's default cache lives in ``__pycache__``
  beside each source file, so a second checkout, ``pip install .`` into a venv or a wheel
  compiles everything again (≈ 45–75 s CPU on a 2-core machine). Here the cache is
  :func:`cache_dir` (``$LTLABS_CACHE_DIR``, else ``$XDG_CACHE_HOME/ltlabs``, else
  ``~/.cache/ltlabs``), under a key hashed from the *content* of all compiled modules: every
  install of the same code, every process and every sweep worker loads the same files, and a
  change to any compiled module (a callee's machine code is linked into its callers' cached
  code) gives a new key instead of stale code. numba writes cache files atomically, so
  concurrent processes are safe. ``NUMBA_CACHE_DIR`` or ``NUMBA_CACHE_LOCATOR_CLASSES``, when
  the user sets them, win.
- **No silent compile.** The first compilation of a process prints one line on stderr (and
  logs it, logger ``ltlabs.compile``) saying that the kernels are being compiled once and where
  they are cached, and each finished top-level compilation says how long it took;
  ``python -m ltlabs.sim.warmup`` (``make demo`` runs it) compiles them ahead of a run.
"""

from __future__ import annotations

import hashlib
import logging
import os
import sys
import time
from pathlib import Path
from types import FunctionType
from typing import Any

import numba
from numba.core import caching
from numba.core import event as numba_event

__all__ = ["COMPILED_MODULES", "cache_dir", "code_key", "njit", "shared_cache_path"]

#: The modules whose ``@njit`` functions share the cache (paths below the ``ltlabs`` package).
COMPILED_MODULES = (
    "geometry/compiled.py",
    "geometry/jit.py",
    "robots/compiled.py",
    "control/kernel.py",
    "control/team_kernel.py",
    "sim/plant.py",
)
_PACKAGE = Path(__file__).resolve().parents[1]
log = logging.getLogger("ltlabs.compile")


def cache_dir() -> Path:
    """The user's ltlabs cache folder (``$LTLABS_CACHE_DIR``, ``$XDG_CACHE_HOME/ltlabs`` or
    ``~/.cache/ltlabs``)."""
    if os.environ.get("LTLABS_CACHE_DIR"):
        return Path(os.environ["LTLABS_CACHE_DIR"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ltlabs"


def code_key() -> str:
    """Hash of the content of every compiled module, numba's version and the Python version."""
    h = hashlib.sha256(f"{numba.__version__} {sys.version_info[:2]}".encode())
    for rel in COMPILED_MODULES:
        p = _PACKAGE / rel
        h.update(rel.encode())
        h.update(p.read_bytes() if p.exists() else b"")
    return h.hexdigest()[:16]


def shared_cache_path() -> Path:
    """Where the compiled kernels of this code are cached."""
    return cache_dir() / "numba" / code_key()


class SharedCacheLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """numba cache locator of ltlabs's modules: :func:`shared_cache_path` / module folder,
    whatever the install path (numba's own locators key the cache by the source's path)."""

    def __init__(self, py_func: FunctionType, py_file: str):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        rel = Path(py_file).resolve().relative_to(_PACKAGE)
        self._cache_path = str(shared_cache_path() / rel.parent)

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        # the content, not the mtime: a fresh copy of the same file is the same source
        return hashlib.sha256(Path(self._py_file).read_bytes()).hexdigest()

    @classmethod
    def from_function(cls, py_func: FunctionType, py_file: str) -> SharedCacheLocator | None:
        try:
            rel = Path(py_file).resolve().relative_to(_PACKAGE)
        except (ValueError, OSError):
            return None
        if rel.as_posix() not in COMPILED_MODULES:
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:  # not writable: numba's own locators (in-tree __pycache__) take over
            return None
        return self


def _install_locator() -> bool:
    if os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES"):
        return False  # the user chose
    classes = caching.CacheImpl._locator_classes
    if SharedCacheLocator not in classes:
        classes.insert(0, SharedCacheLocator)
    return True


class _CompileNotice(numba_event.Listener):
    """Says on stderr when numba starts compiling ltlabs's kernels and how long each top-level
    compilation took (cache loads emit no compile event, so a warm run says nothing)."""

    def __init__(self) -> None:
        self.depth = 0
        self.started = 0.0
        self.announced = False

    @staticmethod
    def _ours(ev: Any) -> bool:
        func = getattr(ev.data.get("dispatcher"), "py_func", None)
        return getattr(func, "__module__", "").startswith("ltlabs.")

    def on_start(self, ev: Any) -> None:
        if not self._ours(ev):
            return
        if self.depth == 0:
            self.started = time.perf_counter()
            if not self.announced:
                self.announced = True
                where = shared_cache_path() if LOCATOR_INSTALLED else "numba's __pycache__"
                _say(
                    "compiling the simulator's numba kernels (once per version of ltlabs: "
                    f"≈ 45–75 s CPU; cached in {where}) ..."
                )
        self.depth += 1

    def on_end(self, ev: Any) -> None:
        if not self._ours(ev):
            return
        self.depth -= 1
        if self.depth == 0:
            name = ev.data["dispatcher"].py_func.__name__
            dt = time.perf_counter() - self.started
            if dt >= 0.5:
                _say(f"compiled {name} in {dt:.1f} s")


def _say(text: str) -> None:
    log.info("%s", text)
    try:
        sys.stderr.write(f"\nltlabs: {text}\n" if sys.stderr.isatty() else f"ltlabs: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed stderr must not stop a compile
        pass


def _load_without_refresh(self: Any, sig: Any, target_context: Any) -> Any:
    """numba's ``Cache.load_overload`` for ltlabs's kernels without its ``refresh()`` of the
    whole target context (importing and installing every lowering registry: 0.21 s CPU of a
    0.6 s warm-cache load); a cached kernel needs only the runtime (NRT). A cache miss compiles,
    and numba's compiler refreshes the context itself."""
    if not isinstance(self._impl.locator, SharedCacheLocator):
        return _numba_load_overload(self, sig, target_context)
    from numba.core.runtime import rtsys

    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


_numba_load_overload = caching.Cache.load_overload
LOCATOR_INSTALLED = _install_locator()
if LOCATOR_INSTALLED:
    caching.Cache.load_overload = _load_without_refresh
numba_event.register("numba:compile", _CompileNotice())

njit = numba.njit
