"""Compile (or load) the simulator's numba kernels ahead of a run: ``python -m ltlabs.sim.warmup``.

``make demo`` runs it before ``ltlabs run``, and ``ltlabs sweep`` calls :func:`warm_up` in the
parent before it starts its workers, so that the one-time compilation happens once, with a word
on the terminal (:mod:`ltlabs.geometry.jit`), into the cache every later process and every
worker loads, instead of in each worker at once. A warm cache makes this a load of the cached
kernels (≈ 1 s).

The kernels are compiled by what a run does: one right-hand side of a two-agent team of the
paper's agent and (``spatial=True``, the default; ``--planar`` skips it) of two spatial arms in
3-D, whose light links add the capped damping kernel; and the monitors' pair barrier.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, Any, cast

import numpy as np

if TYPE_CHECKING:
    from ltlabs.spec.model import Mission

__all__ = ["warm_up"]


def _mission(dim: int) -> Mission:
    from ltlabs.spec import parse_mission

    z = [0.0] if dim == 3 else []
    robot = {"model": "spatial_arm"} if dim == 3 else {"model": "paper"}
    return parse_mission(
        {
            "name": "warm-up",
            "workspace": {"radius": 12.0, "dim": dim},
            "regions": {
                "west": {"center": [-5.0, 0.0, *z], "radius": 3.5},
                "east": {"center": [5.0, 0.0, *z], "radius": 3.5},
            },
            "agents": {
                "a1": {"robot": robot, "start": {"base": [-5.0, 0.0, *z]}, "sensing_radius": 12},
                "a2": {"robot": robot, "start": {"base": [5.0, 0.0, *z]}, "sensing_radius": 12},
            },
        },
        source="<warm-up>",
    )


def _one_rhs(dim: int) -> None:
    from ltlabs.sim.dynamics import TeamODE
    from ltlabs.sim.execute import Execution

    run = cast(Any, Execution)(_mission(dim))  # Execution is not annotated yet (issue 20)
    run.start_round({"a1": "west", "a2": "east"}, {"a1": "east", "a2": "west"})
    ode = TeamODE(run.ctrl, run.c_true, perturbation=run.pert)
    ode(0.0, np.concatenate([*run.q, *run.dq, run.c_hat]))


def warm_up(*, spatial: bool = True) -> float:
    """Compile or load the kernels a run uses; returns the wall seconds it took."""
    t0 = time.perf_counter()
    _one_rhs(2)
    if spatial:
        _one_rhs(3)
    _monitor_barrier()
    return time.perf_counter() - t0


def _monitor_barrier() -> None:
    """The compiled pair barrier the monitors call (``geometry.compiled.pair_barriers``; a run
    without it compiled it on its first checked sample: 3.5 s at load 7)."""
    from ltlabs.geometry.compiled import pair_barriers

    eye = np.eye(2)[None]
    one = np.ones((1, 2))
    pair_barriers(np.zeros((1, 2)), eye, one, np.array([[3.0, 0.0]]), eye, one)


def main() -> int:
    from ltlabs.geometry.jit import shared_cache_path

    print(f"ltlabs: numba kernels: checking the cache ({shared_cache_path()}) ...", flush=True)
    dt = warm_up(spatial="--planar" not in sys.argv[1:])
    print(f"ltlabs: numba kernels ready in {dt:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
