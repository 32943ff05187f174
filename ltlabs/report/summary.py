"""Per-round figures of an execution, the ``summary.json`` content and the table ``ltlabs run``
prints.

The per-agent numbers (min β_i, max ‖τ_i‖, final c̃_i) are recomputed here from the trace
samples of each round, so the table says exactly what the plots show. The clearance and
connectivity margins need the exact ellipsoid geometry; they are taken from the simulator's
monitors (``RoundRecord.min_clearance``, ``RoundRecord.min_connectivity_margin``), which sample
at least as densely as the trace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.sim.trace import Trace

if TYPE_CHECKING:
    from ltlabs.spec.model import Mission


SUMMARY_FORMAT = "ltlabs-run-summary/1"


#: The status of a run that kept every monitored guarantee but whose executed run Spot does not
#: accept (a task violated, or the word incomplete): exit code 3 like the other failures.
VERIFICATION_FAILED = "verification failed"


def run_status(trace: Trace, verification: dict[str, Any] | None = None) -> str:
    """``"violated"`` if a monitored guarantee failed, ``"timeout"`` if a round ran out of time
    before every agent arrived (Def. agent transition not completed), ``"torque limit"`` /
    ``"torque alarm"`` if a round's torques were clipped by a robot's limit or exceeded
    ``simulation.torque_alarm``; otherwise, with ``verification`` given
    (:func:`ltlabs.verification.verify_trace`), ``"verification failed"`` unless Spot accepts the
    executed run for every task; else ``"ok"``."""
    status = _monitored_status(trace)
    if status == "ok" and verification is not None and verification["status"] != "satisfied":
        return VERIFICATION_FAILED
    return status


def _monitored_status(trace: Trace) -> str:
    v = trace.violation
    if getattr(trace, "partial", False):
        return "interrupted"
    if v is not None and v.guarantee == "time limit":
        return "timeout"
    if v is not None or any(r.status == "violated" for r in trace.rounds):
        return "violated"
    if any(r.status == "timeout" for r in trace.rounds):
        return "timeout"
    # "torque limit" / "torque alarm": arrived, but not under the controller's guarantees
    # a "stalled" round was given up and the rest replanned (an event says so): not a failure
    return next((r.status for r in trace.rounds if r.status not in ("ok", "stalled")), "ok")


def _finite(x: float) -> float | None:
    """JSON has no inf/nan: a monitor value that was never set becomes ``null``."""
    x = float(x)
    return x if math.isfinite(x) else None


def round_summaries(trace: Trace) -> list[dict[str, Any]]:
    """One dict per round of ``trace.rounds``: timing, targets and the table's figures.

    ``min_beta``, ``max_tau`` (peak ‖τ_i‖₂ over every accepted RHS evaluation and the
    samples) and ``c_tilde_final``
    (c̃_i = ĉ_i − c_i at the round's last sample) are per agent, from the samples with
    ``trace.round`` equal to the round's position in ``trace.rounds`` (``index`` is its number
    in the plan, which differs once the simulator has skipped an idle round);
    ``min_clearance`` [m] and ``min_connectivity_margin`` [m] (d_con_i − ‖p_Bi − p_Bj‖ over the
    must-stay pairs) come from the monitors.
    """
    c_tilde = trace.c_tilde
    out = []
    for pos, rec in enumerate(trace.rounds):
        sel = np.flatnonzero(trace.round == pos)
        row: dict[str, Any] = {
            "index": rec.index,
            "phase": rec.phase,
            "sources": dict(rec.sources),
            "targets": dict(rec.targets),
            "status": rec.status,
            "t_start": float(rec.t_start),
            "t_end": float(rec.t_end),
            "duration": float(rec.duration),
            "samples": int(sel.size),
            "min_clearance": _finite(rec.min_clearance),
            "min_connectivity_margin": _finite(rec.min_connectivity_margin),
            "rhs_evaluations": int(rec.rhs_evaluations),
            "method": rec.method,
            "stiffness": rec.stiffness,
            "min_beta": {},
            "max_tau": {},
            # when max_tau was reached [s] (an integration stage between samples, or a sample)
            "max_tau_time": {a: float(x) for a, x in getattr(rec, "max_tau_time", {}).items()},
            "c_tilde_final": {},
            # accepted RHS evaluations whose τ the robot's torque_limit clipped (the simulator's)
            "tau_saturated": {a: int(n) for a, n in rec.tau_saturated.items()},
        }
        if sel.size:
            for i, name in enumerate(trace.agents):
                row["min_beta"][name] = float(np.min(trace.beta[sel, i]))
                sampled = float(np.max(np.linalg.norm(trace.tau[name][sel], axis=1)))
                # the integration's own peak (every accepted RHS evaluation) when recorded
                row["max_tau"][name] = max(sampled, rec.max_tau.get(name, 0.0))
                row["c_tilde_final"][name] = float(c_tilde[sel[-1], i])
        out.append(row)
    return out


def _part(agent_plan: Any, name: str, index: int) -> Any:
    """``AgentPlan.prefix``/``.suffix``, or item 0/1 of a plain ``(prefix, suffix)`` pair."""
    return getattr(agent_plan, name) if hasattr(agent_plan, name) else agent_plan[index]


def plan_cost(plan: Any) -> float:
    """The plan's total cost (``TeamPlan.cost.total``, or a plain number)."""
    cost = plan.cost
    if getattr(plan, "soft", None) is not None:  # soft tasks: cost is the objective
        cost = plan.soft.plan_cost  # the movement cost, as in plan --json
    return float(cost.total) if hasattr(cost, "total") else float(cost)


def plan_dict(plan: Any) -> dict[str, Any]:
    """The plan as JSON: ``TeamPlan.to_dict()`` where the plan has it (cost breakdown, product
    size, groups), else per-agent prefix/suffix and the cost; plus the executed ``rounds``."""
    if hasattr(plan, "to_dict"):
        out = dict(plan.to_dict())
    else:
        out = {
            "cost": plan_cost(plan),
            "agents": {
                name: {
                    "prefix": list(_part(ap, "prefix", 0)),
                    "suffix": list(_part(ap, "suffix", 1)),
                }
                for name, ap in plan.agents.items()
            },
        }
    out["rounds"] = [
        {agent: [src, dst] for agent, (src, dst) in step.items()} for step in plan.rounds()
    ]
    return out


def dependency_versions() -> dict[str, Any]:
    """Versions of the libraries that decide the results (Spot, Pinocchio, numpy, scipy)."""
    from importlib.metadata import version

    import numpy
    import pinocchio
    import scipy
    import spot

    return {
        "ltlabs": version("ltlabs"),
        "spot": spot.version(),
        "pinocchio": pinocchio.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
    }


def summary_dict(mission: Mission, plan: Any, trace: Trace) -> dict[str, Any]:
    """The content of ``summary.json`` (without the ``files`` list, which the writer adds).

    ``verification``: Spot's verdict on the executed run, per agent task and for the team
    (:func:`ltlabs.verification.verify_trace`); ``events``: stalls, retries, replans, interrupts
    (:class:`ltlabs.sim.trace.Event`); ``partial``: the run was interrupted."""
    from ltlabs.verification import verify_trace

    t = trace.t
    verification = verify_trace(mission, plan, trace)
    return {
        "format": SUMMARY_FORMAT,
        "mission": mission.name,
        "source": mission.source,
        "status": run_status(trace, verification),
        "agents": list(trace.agents),
        "c_true": {a: float(c) for a, c in zip(trace.agents, trace.c_true, strict=True)},
        "plan": plan_dict(plan),
        "cost": plan_cost(plan),
        "rounds": round_summaries(trace),
        "violation": asdict(trace.violation) if trace.violation is not None else None,
        "partial": bool(getattr(trace, "partial", False)),
        "verification": verification,
        "events": [asdict(e) for e in getattr(trace, "events", [])],
        # the controller's ‖τ_i‖ at each round's start, with its driver (ltlabs.sim.start_torque)
        "start_torques": list(getattr(trace, "start_torques", [])),
        "simulated_seconds": float(t[-1] - t[0]) if t.size else 0.0,
        "samples": int(t.size),
        "wall_seconds": float(trace.wall_seconds),
        "versions": dependency_versions(),
        "files": [],
    }


def _transition(row: dict[str, Any], agent: str) -> str:
    return f"{row['sources'].get(agent, '?')}→{row['targets'].get(agent, '?')}"


def _num(x: float | None, fmt: str) -> str:
    return "—" if x is None else format(x, fmt)


#: The columns of :func:`format_table` before the optional ones.
TABLE_HEAD = (
    "round",
    "phase",
    "status",
    "dur[s]",
    "clear[m]",
    "conn[m]",
    "agent",
    "move",
    "min β_i",
    "max‖τ_i‖",
    "c̃_i end",
)


def _table_row(r: dict[str, Any], agent: str, first: bool) -> tuple[str, ...]:
    """One line of :func:`format_table`: the round-wide cells on its ``first`` line only."""
    tau = r["max_tau"].get(agent)
    return (
        str(r["index"]) if first else "",
        r["phase"] if first else "",
        r["status"] if first else "",
        f"{r['duration']:.2f}" if first else "",
        _num(r["min_clearance"], ".3f") if first else "",
        _num(r["min_connectivity_margin"], ".3f") if first else "",
        agent,
        _transition(r, agent),
        _num(r["min_beta"].get(agent), ".3e"),
        _num(tau, ".2f" if r["max_tau"].get(agent, 0) < 1e6 else ".3e"),
        _num(r["c_tilde_final"].get(agent), "+.4f"),
    )


def format_table(summary: dict[str, Any]) -> str:
    """The per-round table ``ltlabs run`` prints: one line per round and agent; the round-wide
    columns on the round's first line: duration ``dur``, min signed clearance ``clear`` and min
    connectivity margin ``conn`` over the round. Per agent: ``move`` (source→target), min β_i,
    max ‖τ_i‖ and c̃_i at the end of the round; when some robot's ``torque_limit`` clipped τ, a
    last column ``τ clipped`` (accepted RHS evaluations clipped, per agent and round)."""
    head: tuple[str, ...] = TABLE_HEAD
    clipped = any(sum(r.get("tau_saturated", {}).values()) for r in summary["rounds"])
    if clipped:
        head = (*head, "τ clipped")
    events = round_events(summary)
    if any(events):
        head = (*head, "events [t s]")
    rows: list[tuple[str, ...]] = []
    for pos, r in enumerate(summary["rounds"]):
        for k, agent in enumerate(summary["agents"]):
            first = k == 0
            rows.append(_table_row(r, agent, first))
            if clipped:
                rows[-1] = (*rows[-1], str(r.get("tau_saturated", {}).get(agent, 0)))
            if any(events):
                rows[-1] = (*rows[-1], events[pos] if first else "")
    widths = [
        max(len(h), *(len(row[c]) for row in rows)) if rows else len(h) for c, h in enumerate(head)
    ]
    numeric = {3, 4, 5, 8, 9, 10, *([11] if clipped else [])}

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            c.rjust(w) if j in numeric else c.ljust(w)
            for j, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    return "\n".join([line(head), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def round_events(summary: dict[str, Any]) -> list[str]:
    """Per row of ``summary["rounds"]``, its events as ``stall 14.52, retry 14.52`` (kind and
    time [s]), or ''. An event's ``round`` is its round's position in the list; one before any
    round (-1, e.g. "lyapunov unchecked") goes with the first, one after the last with the last."""
    rounds = summary.get("rounds", [])
    out: list[list[str]] = [[] for _ in rounds]
    for e in summary.get("events", []) if rounds else ():
        pos = min(max(int(e.get("round", 0)), 0), len(rounds) - 1)
        out[pos].append(f"{e['kind']} {e['time']:.2f}")
    return [", ".join(x) for x in out]


def format_verification(summary: dict[str, Any]) -> str:
    """``verification (Spot): …``: one line when every task holds, else one per verdict that does
    not, with what broke it first; then the soft tasks' verdicts (not counted)."""
    from ltlabs.verification.soft import soft_verification_lines

    return "\n".join([_format_hard(summary), *soft_verification_lines(summary.get("verification"))])


def _format_hard(summary: dict[str, Any]) -> str:
    ver = summary.get("verification")
    items = [*ver["agents"].values(), *([ver["team"]] if ver.get("team") else [])] if ver else []
    if not items:
        return "verification (Spot): no task to check"
    if all(v["status"] == "satisfied" for v in items):
        who = ", ".join(v["subject"] for v in items)
        return f"verification (Spot): the executed run satisfies every task ({who})"
    lines = []
    for v in items:
        if v["status"] == "satisfied":
            continue
        text = f"verification (Spot): {v['subject']} {v['status']}"
        if v.get("reason"):
            text += f": {v['reason']}"
        if v.get("first_sample") is not None:
            text += f" (sample {v['first_sample']})"
        lines.append(text)
    return "\n".join(lines)


def format_events(summary: dict[str, Any]) -> str:
    """One line per event of the run (stall, retry, replan, interrupt, …), or ''."""
    return "\n".join(
        f"event: {e['kind']} at t = {e['time']:.2f} s: {e['message']}"
        for e in summary.get("events", [])
    )
