"""One run of a sweep: a mission with sampled perturbations, planned, executed, verified.

A :class:`RunTask` holds everything a worker needs (the frozen ``Mission`` is picklable, so it
travels to process-pool and Dask workers as it is); :func:`run_one` returns a plain dict of
results (and the trace as ``trace.npz`` bytes when the run failed, so the parent keeps it for
inspection even when the worker is on another machine). A run depends only on its task: same
task, same result, on any engine.
"""

from __future__ import annotations

import dataclasses
import io
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import IO, TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ltlabs import rules
from ltlabs.errors import SpecError
from ltlabs.spec.options import with_options

if TYPE_CHECKING:
    from ltlabs.planning import TeamPlan
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission, Region

#: One run's results (RESULT_KEYS and more), a plain dict that pickles across engines.
Result = dict[str, Any]

# figures compared across engines (wall times are not)
RESULT_KEYS = (
    "run",
    "seed",
    "status",
    "verification",
    "guarantee",
    "rounds",
    "stalls",
    "retries",
    "replans",
    "recovered",
    "min_clearance",
    "min_connectivity_margin",
    "peak_tau",
    "max_abs_c_tilde",
    "simulated_seconds",
    "plan_cost",
)


@dataclass(frozen=True)
class RunTask:
    """Run ``run`` of a sweep: ``mission`` with ``params`` applied (see :func:`apply_params`),
    ``seed`` as ``simulation.seed``."""

    run: int
    seed: int
    mission: Mission
    params: tuple[tuple[str, object], ...] = ()
    keep_trace: bool = True  # return the trace bytes of a failed run
    label: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def _option(mission: Mission, key: str, value: object) -> dict[str, object]:
    """The spec-file override(s) of ``--vary key=value``: the key itself, but for the shorthand
    ``simulation.disturbance=B`` (the bound, sinusoidal unless the spec names a kind)."""
    if key == "simulation.disturbance":
        kind = mission.simulation.disturbance_kind
        return {
            "simulation.disturbance.bound": value,
            "simulation.disturbance.kind": kind if kind != "none" else "sinusoidal",
        }
    return {key: value}


def apply_params(
    mission: Mission,
    params: Sequence[tuple[str, Any]],
    rng: np.random.Generator | None,
) -> Mission:
    """``mission`` with each ``(key, value)`` of ``params`` applied in order:

    - ``simulation.<key>`` / ``controller.<key>`` (the spec file's dotted keys, e.g.
      ``controller.lambda``, ``simulation.disturbance.kind``): set as the file would set it and
      read by the loader (:func:`ltlabs.spec.options.with_options`: a value the file could not
      hold raises its :class:`~ltlabs.errors.SpecError`); ``simulation.friction``: the same c_i
      for every agent; ``simulation.disturbance``: the bound, sinusoidal unless the spec says;
    - ``friction-scale``: every agent's c_i of the spec multiplied by the value;
    - ``start-jitter``: every start base moved by a random vector of norm ≤ the value (uniform in
      the disc/ball), kept inside its start region's Definition-1 disc.
    """
    from ltlabs.robots import build_robot

    for key, value in params:
        if key == "friction-scale":
            sim = mission.simulation
            fr = tuple((a, sim.friction_of(a) * float(value)) for a in mission.agent_names)
            mission = dataclasses.replace(mission, simulation=dataclasses.replace(sim, friction=fr))
        elif key == "start-jitter":
            assert rng is not None, "start-jitter samples: a run's rng"
            agents = []
            for a in mission.agents:
                p = np.asarray(a.start_base, float)
                d = rng.normal(size=p.size)
                d *= float(value) * rng.uniform() ** (1.0 / p.size) / max(np.linalg.norm(d), 1e-12)
                robot = build_robot(a.robot, mission.workspace.dim)
                reg = _start_region(mission, p, robot.d_B_bar)
                new = p + d
                if reg is not None:
                    c = np.asarray(reg.center, float)
                    lim = rules.definition1_radius(reg.radius, robot.d_B_bar) - rules.TOL
                    off = new - c
                    if np.linalg.norm(off) > lim:
                        new = c + off * (lim / np.linalg.norm(off))
                agents.append(dataclasses.replace(a, start_base=tuple(float(x) for x in new)))
            mission = dataclasses.replace(mission, agents=tuple(agents))
        elif key == "environment.seed":  # reactive missions (issue 18)
            from ltlabs.planning.strategy import environment_seed

            mission = environment_seed(mission, value, rng)
        else:
            if key.partition(".")[0] not in ("simulation", "controller"):
                raise SpecError(key, "unknown key", source=mission.source)
            mission = with_options(mission, _option(mission, key, value))
    return mission


def _start_region(mission: Mission, p: npt.NDArray[np.float64], d_bar: float) -> Region | None:
    for r in mission.regions:
        if rules.in_region(p, r.center, r.radius, d_bar):
            return r
    return None


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def run_one(task: RunTask) -> Result:
    """Plan, execute and verify one run; never raises for a failed run (``status`` says)."""
    from ltlabs.abstraction.assumptions import require_valid
    from ltlabs.errors import LtlabsError
    from ltlabs.planning import plan_mission
    from ltlabs.sim import execute
    from ltlabs.verification import verify_trace

    wall0, cpu0 = time.perf_counter(), time.thread_time()
    rng = np.random.default_rng(task.seed)
    out: dict[str, Any] = {k: None for k in RESULT_KEYS}
    out.update(run=task.run, seed=task.seed, label=task.label, params=dict(task.params))
    out.update(task.extra)
    try:
        m = apply_params(task.mission, task.params, rng)
        m = dataclasses.replace(m, simulation=dataclasses.replace(m.simulation, seed=task.seed))
        require_valid(m)
        plan = plan_mission(m)
    except LtlabsError as exc:
        out.update(status="no plan", error=str(exc), wall_seconds=time.perf_counter() - wall0)
        out["cpu_seconds"] = time.thread_time() - cpu0
        return out
    try:
        trace = execute(m, plan)
        ver = verify_trace(m, plan, trace)
    except Exception as exc:  # a bug in one run must not end the sweep: recorded as an error
        import traceback

        out.update(
            status="error",
            error=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(),
            wall_seconds=time.perf_counter() - wall0,
            cpu_seconds=time.thread_time() - cpu0,
        )
        return out
    out.update(_figures(plan, trace, ver))
    out.update(
        wall_seconds=time.perf_counter() - wall0,
        # CPU time of the thread that ran it: unlike the wall time, independent of the load
        # and of the engine (engines are compared on it)
        cpu_seconds=time.thread_time() - cpu0,
    )
    failed = out["status"] != "ok" or out["verification"] != "satisfied"
    if failed and task.keep_trace:
        buf = io.BytesIO()
        _save_trace(trace, buf)
        out["trace_npz"] = buf.getvalue()
    return out


def _figures(plan: TeamPlan, trace: Trace, ver: dict[str, Any]) -> Result:
    """The outcome of an executed run: its status, events and extreme values (RESULT_KEYS)."""
    from ltlabs.report.summary import run_status

    kinds = [e.kind for e in trace.events]
    recs = trace.rounds
    return dict(
        status=run_status(trace, ver),  # "verification failed" as ltlabs run says
        verification=ver["status"],
        guarantee=trace.violation.guarantee if trace.violation else None,
        rounds=len(recs),
        stalls=kinds.count("stall"),
        retries=kinds.count("retry"),
        replans=kinds.count("replan"),
        recovered=kinds.count("recovered"),
        min_clearance=_finite(min((r.min_clearance for r in recs), default=math.inf)),
        min_connectivity_margin=_finite(
            min((r.min_connectivity_margin for r in recs), default=math.inf)
        ),
        peak_tau=_finite(max((max(r.max_tau.values(), default=0.0) for r in recs), default=0.0)),
        max_abs_c_tilde=_finite(np.max(np.abs(trace.c_tilde))) if trace.t.size else None,
        simulated_seconds=float(trace.t[-1]) if trace.t.size else 0.0,
        plan_cost=_plan_cost(plan),
    )


def _plan_cost(plan: TeamPlan) -> float:
    cost: Any = plan.cost
    return float(cost.total) if hasattr(cost, "total") else float(cost)


def _save_trace(trace: Trace, fileobj: IO[bytes]) -> None:
    """``Trace.save`` into a file object (the bytes of ``trace.npz``)."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "trace.npz"
        trace.save(p)
        fileobj.write(p.read_bytes())
