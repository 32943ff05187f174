"""The shared numba cache of ``ltlabs.geometry.jit`` (issue 15: ``pip install .`` and every sweep
worker compiled again, silently).

Checked from outside: the cache files appear under ``$LTLABS_CACHE_DIR`` (not in ``__pycache__``
beside the sources); a first process says on stderr that it compiles; a second process running a
*copy* of the package from another path (another install of the same code) loads those files
(numba's own cache debug lines name them) and compiles nothing.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import ltlabs

PKG = Path(ltlabs.__file__).resolve().parent
CALL = (
    "import numpy as np\n"
    "from ltlabs.geometry.compiled import pair_barriers\n"
    "I = np.eye(2)[None]\n"
    "v = pair_barriers(np.zeros((1, 2)), I.copy(), np.ones((1, 2)),\n"
    "                  np.array([[3.0, 0.0]]), I.copy(), np.ones((1, 2)))[0]\n"
    "assert v[0] > 0\n"
)


def _run(code, env, cwd):
    return subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True, timeout=900
    )


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    from ltlabs.geometry import jit

    monkeypatch.setenv("LTLABS_CACHE_DIR", str(tmp_path / "c"))
    assert jit.cache_dir() == tmp_path / "c"
    monkeypatch.delenv("LTLABS_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert jit.cache_dir() == tmp_path / "xdg" / "ltlabs"
    assert jit.shared_cache_path().parent == tmp_path / "xdg" / "ltlabs" / "numba"


def test_locator_takes_ltlabs_modules_only():
    from ltlabs.geometry import jit

    assert jit.LOCATOR_INSTALLED  # no NUMBA_CACHE_DIR / NUMBA_CACHE_LOCATOR_CLASSES in the tests
    from ltlabs.sim import plant

    loc = jit.SharedCacheLocator.from_function(
        plant.plant_into.py_func, plant.plant_into.py_func.__code__.co_filename
    )
    assert loc is not None
    assert Path(loc.get_cache_path()) == jit.shared_cache_path() / "sim"

    def elsewhere():
        return 1

    assert jit.SharedCacheLocator.from_function(elsewhere, __file__) is None


@pytest.mark.slow
def test_compile_is_announced_once_and_shared_by_another_install(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env["LTLABS_CACHE_DIR"] = str(tmp_path / "cache")
    env["PYTHONPATH"] = str(PKG.parent)
    first = _run(CALL, env, tmp_path)
    assert first.returncode == 0, first.stderr
    assert "compiling the simulator's numba kernels" in first.stderr
    files = sorted((tmp_path / "cache" / "numba").rglob("*.nbc"))
    assert any("geometry" in str(f) for f in files), files

    # another install of the same code: a copy of the package at another path
    other = tmp_path / "other"
    shutil.copytree(PKG, other / "ltlabs", ignore=shutil.ignore_patterns("__pycache__"))
    env2 = dict(env, PYTHONPATH=str(other), NUMBA_DEBUG_CACHE="1")
    second = _run(CALL + "import ltlabs; print(ltlabs.__file__)\n", env2, tmp_path)
    assert second.returncode == 0, second.stderr
    assert str(other) in second.stdout  # the copy ran, not the original
    assert "compiling" not in second.stderr
    out = second.stdout + second.stderr
    assert "data loaded from" in out and str(tmp_path / "cache") in out
    assert sorted((tmp_path / "cache" / "numba").rglob("*.nbc")) == files  # nothing new


@pytest.mark.slow
def test_a_kernel_loaded_without_the_registry_refresh_runs_and_numba_still_compiles(tmp_path):
    """jit.py loads ltlabs's cached kernels without numba's target-context refresh: the loaded
    kernel gives the same value as compiled, and a function compiled afterwards in the same
    process (numpy operations: the lowering registries the load skipped) is still right."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env["LTLABS_CACHE_DIR"] = str(tmp_path / "cache")
    env["PYTHONPATH"] = str(PKG.parent)
    value = CALL.replace("assert v[0] > 0\n", "print(repr(float(v[0])))\n")
    first = _run(value, env, tmp_path)
    assert first.returncode == 0, first.stderr
    later = (
        "from numba import njit\n"
        "f = njit(lambda x: np.linalg.norm(x @ x.T) + np.sort(x[0])[1])\n"
        "x = np.arange(6.0).reshape(2, 3)\n"
        "print(repr(float(f(x))), repr(float(np.linalg.norm(x @ x.T) + np.sort(x[0])[1])))\n"
    )
    second = _run(value + later, dict(env, NUMBA_DEBUG_CACHE="1"), tmp_path)
    assert second.returncode == 0, second.stderr
    lines = second.stdout.strip().splitlines()
    assert "data loaded from" in second.stdout + second.stderr  # from the cache, not compiled
    assert lines[-2] == first.stdout.strip().splitlines()[-1]  # the cached kernel's value
    got, want = lines[-1].split()
    assert float(got) == pytest.approx(float(want), rel=1e-15)


@pytest.mark.slow
def test_a_run_after_the_warm_up_compiles_nothing(tmp_path):
    """``python -m ltlabs.sim.warmup`` (``make demo``'s first step) leaves nothing for the run to
    compile: the run's stderr has no compile notice (the cache is the user's, as for make demo)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    warm = subprocess.run(
        [sys.executable, "-m", "ltlabs.sim.warmup"], env=env, capture_output=True, text=True
    )
    assert warm.returncode == 0, warm.stderr
    assert "numba kernels ready in" in warm.stdout
    spec = PKG.parent / "specs" / "paper_cdc2017.yaml"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "ltlabs",
            "run",
            str(spec),
            "--no-animation",
            "--quiet",
            "--out",
            str(tmp_path / "out"),
        ],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert "compiling" not in run.stderr and "compiled" not in run.stderr
