"""The actions of a run in the report: ``summary.json``'s ``actions`` and ``ee_error.png``.

``ee_error.png``: for every action performed (``trace.actions``,
:class:`ltlabs.sim.actions.ActionRecord`), the end-effector error ‖p_ee(q(t)) − target‖ over its
round, recomputed here from the trace's q by Pinocchio forward kinematics (not copied from the
monitor), with the tolerance and the hold window [t_reach, t_reach + duration] in which the
guarantee ``end effector held`` is checked.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission

__all__ = [
    "EE_PLOT",
    "MAX_PANELS",
    "action_summary",
    "ee_errors",
    "format_actions",
    "plot_ee_error",
]

EE_PLOT = "ee_error.png"
#: Most actions drawn (one panel each); the figure says how many more there were.
MAX_PANELS = 12


def _records(trace: Trace) -> list[dict[str, Any]]:
    out = []
    for r in getattr(trace, "actions", None) or []:
        out.append(r if isinstance(r, dict) else r.to_dict())
    return out


def action_summary(trace: Trace) -> dict[str, Any]:
    """``{"actions": [...]}`` for ``summary.json`` (empty when the run performed none)."""
    recs = _records(trace)
    if not recs:
        return {}
    return {
        "actions": recs,
        "actions_held": all(r["held"] for r in recs),
    }


def format_actions(summary: dict[str, Any]) -> str:
    """One line per action performed (what ``ltlabs run`` prints under the round table), or ""."""
    recs = summary.get("actions") or []
    if not recs:
        return ""
    lines = ["actions (guarantee: end effector held):"]
    for r in recs:
        verdict = "held" if r["held"] else "NOT held"
        lines.append(
            f"  round {r['round']}: {r['agent']} {r['action']} at {r['region']}: {verdict} "
            f"{r['duration']:g} s within {r['tolerance']:g} m (max error "
            f"{r['max_error'] * 1e3:.1f} mm, t = {r['t_reach']:.2f}–{r['t_end']:.2f} s)"
        )
    return "\n".join(lines) + "\n"


def ee_errors(
    mission: Mission, trace: Trace, record: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray]:
    """(t, error) of the end effector of ``record``'s agent over the samples of its round."""
    from ltlabs.robots.ik import end_effector_frame, end_effector_position
    from ltlabs.robots.team import build_team

    team = build_team(mission)
    i = team.names.index(record["agent"])
    robot = team.robots[i]
    spec = next(a for a in mission.actions if a.name == record["action"])
    frame = end_effector_frame(robot, spec.end_effector)
    sel = np.flatnonzero(np.asarray(trace.round) == record["round"])
    q = trace.q[record["agent"]][sel]
    target = np.asarray(record["target"], float)
    err = np.array([np.linalg.norm(end_effector_position(robot, x, frame) - target) for x in q])
    return np.asarray(trace.t)[sel], err


def plot_ee_error(mission: Mission, trace: Trace, path: str | Path) -> None:
    """``ee_error.png`` (module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    recs = _records(trace)
    shown = recs[:MAX_PANELS]
    n = len(shown)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 3.4 * rows), squeeze=False)
    for ax, rec in zip(axes.ravel(), shown, strict=False):
        t, err = ee_errors(mission, trace, rec)
        ax.semilogy(t, np.maximum(err, 1e-6), color="C0", lw=1.4, label="‖p_ee − target‖")
        ax.axhline(rec["tolerance"], color="C3", ls="--", lw=1.0, label="tolerance")
        ax.axvspan(rec["t_reach"], rec["t_end"], color="C2", alpha=0.2, label="hold")
        verdict = "held" if rec["held"] else "NOT held"
        ax.set_title(
            f"{rec['agent']}: {rec['action']} at {rec['region']} (round {rec['round']}), "
            f"{verdict}\nmax error in hold {rec['max_error'] * 1e3:.1f} mm, "
            f"{rec['duration']:g} s, frame {rec['frame']}",
            fontsize=9,
        )
        ax.set_xlabel("t [s]")
        ax.set_ylabel("end-effector error [m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    more = len(recs) - n
    fig.suptitle(
        "end-effector error of each action (forward kinematics of the trace's q)"
        + (f"; {more} more not drawn" if more > 0 else ""),
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
