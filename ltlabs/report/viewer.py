"""``view.html``: one self-contained, offline page to scrub through a run.

The page holds its data inline (JSON, float arrays as base64 little-endian float32) and its own
renderer (``viewer_page.js``, Canvas 2D): no file or network request is made, so it works from a
``file://`` URL, attached to a mail or on a machine without a GPU. The 3-D scene is an
orthographic view that the user orbits, pans and zooms; an ellipsoid {c + A^{1/2}u : ‖u‖ ≤ 1}
(A = R diag(s²) Rᵀ) projects to the ellipse of the 2×2 block P A Pᵀ on the view plane P — the
shadow the static plots draw, exact for any view direction, so no ellipsoid is tessellated. URDF
robots' visual meshes (:mod:`ltlabs.report.meshes`, decimated) are sent once in their link's
ellipsoid frame and placed per sample by the trace's link centre and rotation. Why Canvas 2D
rather than three.js or WebGL: docs/report.md, "Run viewer".

Samples are decimated in time to :data:`MAX_BYTES` (every agent and link is kept): the first and
last sample of every round and every event's instant are always in.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.abstraction.actions import planning_mission
from ltlabs.sim.trace import Trace

if TYPE_CHECKING:
    from ltlabs.logic.buchi import Buchi
    from ltlabs.report.automata import Lasso
    from ltlabs.robots.team import Team
    from ltlabs.spec.model import Mission


#: Largest view.html written (bytes); the trace is decimated in time to fit.
MAX_BYTES = 9_000_000
#: Most samples kept (a scrubber has about this many pixels).
MAX_SAMPLES = 2_000

EVENT_COLORS = {
    "stall": "#dc143c",
    "retry": "#ff8c00",
    "replan": "#800080",
    "recovered": "#2e8b57",
    "interrupt": "#000000",
    "lyapunov unchecked": "#777777",
    "stay unguaranteed": "#777777",
}


def _hex(rgba: Sequence[float]) -> str:
    return "#" + "".join(f"{round(255 * float(c)):02x}" for c in rgba[:3])


def _b64(a: np.ndarray) -> str:
    a = np.nan_to_num(np.asarray(a, dtype="<f4"), nan=np.nan)
    return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")


def keep_samples(trace: Trace, budget: int) -> np.ndarray:
    """Indices of at most about ``budget`` samples, evenly spaced in time, with the first and last
    sample of each round and the samples at events always kept (sorted, unique)."""
    T = trace.t.size
    if T <= budget:
        return np.arange(T)
    must = {0, T - 1}
    r = np.asarray(trace.round)
    change = np.flatnonzero(r[1:] != r[:-1])
    must |= set(change.tolist()) | set((change + 1).tolist())
    for e in trace.events:
        k = int(np.searchsorted(trace.t, e.time))
        must |= {min(k, T - 1), max(k - 1, 0)}
    n = max(budget - len(must), 2)
    grid = np.linspace(trace.t[0], trace.t[-1], n)
    near = np.clip(np.searchsorted(trace.t, grid), 0, T - 1)
    return np.unique(np.concatenate([near, np.array(sorted(must), dtype=int)]))


def _plan_rows(summary: dict[str, Any]) -> tuple[list[dict[str, Any]], int]:
    """The plan's rounds (``summary["plan"]["rounds"]``) as table rows, and the suffix length."""
    plan = summary.get("plan") or {}
    steps = plan.get("rounds") or []
    agents = plan.get("agents") or {}
    suffix = max((len(a.get("suffix", [])) for a in agents.values()), default=1)
    n_pre = len(steps) - suffix
    rows = []
    for i, step in enumerate(steps):
        rows.append(
            {
                "index": i,
                "phase": "prefix" if i < n_pre else "suffix",
                "cells": {a: f"{s}→{d}" if s != d else s for a, (s, d) in step.items()},
            }
        )
    return rows, max(suffix, 1)


def _row_of(index: int, n_rows: int, suffix: int) -> int:
    """The plan row of executed round number ``index`` (the suffix repeats)."""
    if index < n_rows:
        return index
    start = n_rows - suffix
    return start + (index - start) % suffix


def _automata(
    mission: Mission, summary: dict[str, Any], rows: list[dict[str, Any]], team: Team | None = None
) -> list[dict[str, Any]]:
    """Each agent's Büchi automaton B_i and product T_i ⊗ B_i as SVG with their lasso states
    per plan row (and the team task's Büchi automaton)."""
    from ltlabs.errors import LtlabsError
    from ltlabs.logic import translate
    from ltlabs.report.automata import agent_lasso, buchi_svg, team_lasso

    plan = summary.get("plan") or {}
    out = []
    d_bars = None
    for a in mission.agent_names:
        task = mission.agent(a).task
        if not task or a not in plan.get("agents", {}):
            continue
        entry: dict[str, Any] = {"subject": a, "formula": task}
        try:
            b = translate(task, location=f"agents.{a}.task")
            lasso = agent_lasso(mission, a, plan["agents"][a], b)
            entry["svg"] = buchi_svg(b, lasso=lasso, prefix=f"b-{a}")
            # during plan row i the agent has read positions 0..i (its source region)
            entry["states"] = [lasso.states_at(i) for i in range(len(rows) + 1)]
        except LtlabsError as exc:
            entry["note"] = str(exc)
            out.append(entry)
            continue
        if d_bars is None:
            d_bars = _d_bars(mission, team)
        entry.update(_product_entry(mission, a, b, lasso, d_bars, len(rows) + 1))
        out.append(entry)
    if mission.team_task and plan.get("agents"):
        entry = {"subject": "team", "formula": mission.team_task}
        try:
            b = translate(mission.team_task, location="team_task")
            lasso = team_lasso(mission, plan, b)
            entry["svg"] = buchi_svg(b, lasso=lasso, prefix="b-team")
            entry["states"] = [lasso.states_at(i) for i in range(len(rows) + 1)]
        except LtlabsError as exc:
            entry["note"] = str(exc)
        out.append(entry)
    return out


def _d_bars(mission: Mission, team: Team | None) -> dict[str, Any]:
    if team is not None:
        return dict(team.d_bar)
    from ltlabs.planning import d_bars_of

    return d_bars_of(mission)


def _product_entry(
    mission: Mission, agent: str, buchi: Buchi, lasso: Lasso, d_bars: dict[str, Any], n_rows: int
) -> dict[str, Any]:
    """``product_svg``: T_i ⊗ B_i drawn with the lasso (the plan word's accepting runs), and per
    plan row the ids of the product states (region read at that position, Büchi state) the
    agent is in; or ``product_note`` naming the size when it is above the drawable limit
    (:data:`ltlabs.report.automata.MAX_STATES` / ``MAX_EDGES``, as ``product --format html``)."""
    from ltlabs.abstraction import transition_system
    from ltlabs.errors import LtlabsError
    from ltlabs.logic import product
    from ltlabs.report.automata import product_svg

    try:
        ts = transition_system(planning_mission(mission), agent, d_bar=d_bars[agent])  # actions
        p = product(ts, buchi)
        svg = product_svg(p, lasso=lasso, prefix=f"p-{agent}")
    except (LtlabsError, KeyError) as exc:
        return {"product_note": f"product T_{agent} ⊗ B_{agent}: {exc}"}
    ids = []
    for i in range(n_rows):
        region = lasso.regions[lasso.position(i)]
        ids.append([f"p-{agent}-{region}-q{q}" for q in lasso.states_at(i)])
    return {
        "product_svg": svg,
        "product_size": [int(p.num_states), int(p.num_edges)],
        "product_states": ids,
    }


def _shapes(trace: Trace, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Link centres (S, L, 3) and shape matrices A = R diag(s²) Rᵀ as (S, L, 6): xx yy zz xy xz
    yz. 2-D links get a z semi-axis equal to their smaller one (drawn as flat ellipsoids)."""
    return shapes_of(trace.link_center[idx], trace.link_rotation[idx], trace.link_semi_axes)


def shapes_of(
    centers: np.ndarray, rotations: np.ndarray, semi_axes: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_shapes` of link centres (S, L, d), rotations (S, L, d, d), semi-axes (L, d)."""
    c = np.asarray(centers, dtype=float)
    R = np.asarray(rotations, dtype=float)
    s = np.asarray(semi_axes, dtype=float)
    S, L, d = c.shape
    A = np.einsum("tlij,lj,tlkj->tlik", R, s**2, R)
    if d == 2:
        c3 = np.zeros((S, L, 3))
        c3[..., :2] = c
        A3 = np.zeros((S, L, 3, 3))
        A3[..., :2, :2] = A
        A3[..., 2, 2] = np.min(s, axis=1)[None, :] ** 2
        c, A = c3, A3
    six = np.stack(
        [A[..., 0, 0], A[..., 1, 1], A[..., 2, 2], A[..., 0, 1], A[..., 0, 2], A[..., 1, 2]],
        axis=-1,
    )
    return c, six


#: Teams up to this size get their goal configurations recomputed for the page (the sampler of
#: ltlabs.sim.goals runs once per round; beyond, the round-end configuration stands in).
GOALS_MAX_AGENTS = 24


def _team(mission: Mission, trace: Trace) -> Team | None:
    """The team the trace was run with (None when it cannot be built here)."""
    from ltlabs.robots.team import build_team

    try:
        return build_team(mission)
    except Exception:  # a robot that cannot be built here (e.g. example-robot-data missing)
        return None


def mesh_data(team: Team | None, trace: Trace) -> list[dict[str, Any]]:
    """The URDF robots' decimated visual meshes (:func:`ltlabs.report.meshes.robot_meshes`) with
    the trace's global link index: ``{"name", "link", "vertices" (n, 3) in the link's ellipsoid
    frame, "faces" (m, 3), "color"}``; empty for a team without URDF robots."""
    from ltlabs.report.meshes import robot_meshes

    if team is None:
        return []
    out: list[dict[str, Any]] = []
    offset = 0
    cache: dict[tuple[str, tuple[tuple[float, float, float], ...]], list[dict[str, Any]]] = {}
    for robot in team.robots:
        n = len(robot.links)
        urdf_path = str(getattr(robot, "urdf_path", ""))
        if urdf_path:
            key = (urdf_path, tuple(li.semi_axes for li in robot.links))
            if key not in cache:  # the same URDF twice (two TIAGos): load its meshes once
                cache[key] = robot_meshes(robot)
            out += [{**m, "link": m["link"] + offset} for m in cache[key]]
        offset += n
    if offset != trace.link_center.shape[1]:  # not the team of this trace
        return []
    return out


def _u16(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<u2").tobytes()).decode("ascii")


def goal_links(
    mission: Mission, trace: Trace, team: Team | None = None
) -> list[dict[str, Any] | None]:
    """Per executed round, the link ellipsoids (centres (L, 3), shapes (L, 6) as in
    :func:`_shapes`) at the goal configurations of the round's *first attempt*: what
    :func:`ltlabs.sim.goals.goal_configurations` returns from the round's first sample with the
    mission's gains and seed, as the simulator's ``start_round`` calls it without a retry.
    None for a round whose goals cannot be recomputed so (a retry or replan changed them within
    it, or the sampler fails); all None for teams above :data:`GOALS_MAX_AGENTS`."""
    rounds = trace.rounds
    if not rounds or len(trace.agents) > GOALS_MAX_AGENTS:
        return [None] * len(rounds)
    from ltlabs.sim.goals import goal_configurations

    team = team if team is not None else _team(mission, trace)
    if team is None:
        return [None] * len(rounds)
    r = np.asarray(trace.round)
    changed = {e.round for e in trace.events if e.kind in ("retry", "replan")}
    out: list[dict[str, Any] | None] = []
    d = trace.link_center.shape[2]
    for k, rec in enumerate(rounds):
        idx = np.flatnonzero(r == k)
        if not idx.size or k in changed or k >= trace.replan_offset > 0:
            out.append(None)
            continue
        q_now = {a: np.asarray(trace.q[a][idx[0]], dtype=float) for a in trace.agents}
        try:
            goals = goal_configurations(team, q_now, dict(rec.targets))
        except Exception:  # GoalError, or a round given by hand
            out.append(None)
            continue
        centers, rotations = [], []
        for a, robot in zip(trace.agents, team.robots, strict=True):
            c, R = robot.link_poses(goals[a])
            centers.append(c)
            rotations.append(R)
        c3, six = shapes_of(
            np.concatenate(centers)[None], np.concatenate(rotations)[None], trace.link_semi_axes
        )
        out.append({"centers": _b64(c3[0]), "shapes": _b64(six[0]), "dim": d})
    return out


def _bytes_per_sample(trace: Trace, mesh_links: int = 0) -> float:
    L, N = trace.link_center.shape[1], len(trace.agents)
    return float((L * 9 + mesh_links * 9 + N * 4 + 3) * 4 * 4 / 3 + 40)


def view_data(
    mission: Mission, trace: Trace, summary: dict[str, Any], *, max_bytes: int = MAX_BYTES
) -> dict[str, Any]:
    """Everything the page shows, as one JSON-able dict (see the module docstring)."""
    from ltlabs.report.style import agent_colors, base_link_indices

    team = _team(mission, trace)
    meshes = mesh_data(team, trace)
    mesh_links = sorted({m["link"] for m in meshes})
    idx = keep_samples(trace, _sample_budget(trace, meshes, len(mesh_links), max_bytes))
    centers, shapes = _shapes(trace, idx)
    rows, suffix = _plan_rows(summary)
    colors = [_hex(c) for c in agent_colors(len(trace.agents))]
    data = {
        "format": "ltlabs-view/1",
        "mission": mission.name,
        "dim": mission.workspace.dim,
        "r0": float(mission.workspace.radius),
        "status": summary.get("status"),
        "verification": _verification(summary),
        "violation": summary.get("violation"),
        "regions": _regions(mission),
        "agents": [
            {
                "name": a,
                "color": colors[i],
                "base": int(base_link_indices(trace)[i]),
                "c_true": float(trace.c_true[i]),
            }
            for i, a in enumerate(trace.agents)
        ],
        "link_agent": [int(x) for x in trace.link_agent],
        "link_name": list(trace.link_name),
        "samples": int(idx.size),
        "samples_total": int(trace.t.size),
        "t": [round(float(x), 4) for x in trace.t[idx]],
        "round": [int(x) for x in np.asarray(trace.round)[idx]],
        "centers": _b64(centers),
        "shapes": _b64(shapes),
        "series": _series(trace, idx),
        "rounds": _rounds(trace, idx, rows, suffix),
        "events": [
            {"kind": e.kind, "time": e.time, "message": e.message, "round": e.round}
            for e in trace.events
        ],
        "plan_rows": rows,
        "plan_agents": list((summary.get("plan") or {}).get("agents", {}) or trace.agents),
        "cost": summary.get("cost"),
        "automata": _automata(mission, summary, rows, team),
        "goals": goal_links(mission, trace, team),
        # URDF visual meshes in their link's ellipsoid frame; the page places them with the
        # link's centre and rotation at each sample (rows of R, mesh_links order)
        "meshes": _mesh_entries(meshes),
        "mesh_links": mesh_links,
        "rotations": _b64(trace.link_rotation[idx][:, mesh_links]) if mesh_links else "",
        "event_colors": EVENT_COLORS,
    }
    return data


def _sample_budget(
    trace: Trace, meshes: list[dict[str, Any]], mesh_links: int, max_bytes: int
) -> int:
    """How many samples the page can hold within ``max_bytes`` beside its fixed part and the
    meshes (at most :data:`MAX_SAMPLES`, at least 20)."""
    mesh_bytes = sum(m["vertices"].size * 16 / 3 + m["faces"].size * 8 / 3 + 80 for m in meshes)
    fixed = 400_000 + 2_000 * len(trace.agents) + mesh_bytes
    per = _bytes_per_sample(trace, mesh_links)
    return int(min(MAX_SAMPLES, max(20, (max_bytes - fixed) // per)))


def _mesh_entries(meshes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The meshes of :func:`mesh_data` as the page reads them (base64 vertices and faces)."""
    return [
        {
            "name": m["name"],
            "link": int(m["link"]),
            "v": _b64(m["vertices"]),
            "f": _u16(m["faces"]),
            "color": _hex(m["color"]),
        }
        for m in meshes
    ]


def _regions(mission: Mission) -> list[dict[str, Any]]:
    out = []
    for name in mission.region_names:
        reg = mission.region(name)
        c = [float(x) for x in reg.center] + [0.0] * (3 - len(reg.center))
        out.append({"name": name, "c": c, "r": float(reg.radius), "labels": sorted(reg.labels)})
    return out


def _verification(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary's Spot verdicts, as the page shows them."""
    from ltlabs.report.summary import format_verification

    ver = summary.get("verification") or {}
    verdicts = [*(ver.get("agents") or {}).values(), *([ver["team"]] if ver.get("team") else [])]
    return {
        "status": ver.get("status", "none"),
        "text": format_verification(summary),
        "verdicts": [
            {
                "subject": v["subject"],
                "formula": v["formula"],
                "status": v["status"],
                "first_time": v.get("first_time"),
                "reason": v.get("reason", ""),
            }
            for v in verdicts
        ],
    }


def _series(trace: Trace, idx: np.ndarray) -> dict[str, str]:
    """β_i, ‖τ_i‖, c̃_i and V at the kept samples ``idx``, base64 float32."""
    tau_norm = (
        np.stack(
            [np.linalg.norm(np.asarray(trace.tau[a], float), axis=1) for a in trace.agents], axis=1
        )
        if trace.agents
        else np.zeros((trace.t.size, 0))
    )
    return {
        "beta": _b64(trace.beta[idx]),
        "tau": _b64(tau_norm[idx]),
        "ctilde": _b64(trace.c_tilde[idx]),
        "V": _b64(trace.V[idx]),
    }


def _rounds(
    trace: Trace, idx: np.ndarray, rows: list[dict[str, Any]], suffix: int
) -> list[dict[str, Any]]:
    """Per executed round: its times, status, plan row, moves, peak ‖τ_i‖ and last kept sample."""
    out = []
    for k, rec in enumerate(trace.rounds):
        samples = np.flatnonzero(np.asarray(trace.round)[idx] == k)
        out.append(
            {
                "index": rec.index,
                "phase": rec.phase,
                "t0": rec.t_start,
                "t1": rec.t_end,
                "status": rec.status,
                "row": _row_of(rec.index, len(rows), suffix) if rows else -1,
                "sources": rec.sources,
                "targets": rec.targets,
                # the peak over every RHS evaluation of the accepted steps (RoundRecord.max_tau):
                # the samples alone can miss it
                "peak_tau": [_finite(rec.max_tau.get(a)) for a in trace.agents],
                "end": int(samples[-1]) if samples.size else -1,
            }
        )
    return out


def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _resource(name: str) -> str:
    return resources.files("ltlabs.report").joinpath(name).read_text(encoding="utf-8")


def view_html(
    mission: Mission, trace: Trace, summary: dict[str, Any], *, max_bytes: int = MAX_BYTES
) -> str:
    """The page as text (see :func:`write_view`)."""
    data = view_data(mission, trace, summary, max_bytes=max_bytes)
    # "</" never appears inside the script element: JSON escapes it as "<\/"
    blob = json.dumps(data, ensure_ascii=False, separators=(",", ":")).replace("</", "<\\/")
    page = _resource("viewer_page.html")
    return (
        page.replace("%%TITLE%%", html.escape(f"{mission.name}: ltlabs run"))
        .replace("%%CSS%%", _resource("viewer_page.css"))
        .replace("%%DATA%%", blob)
        .replace("%%JS%%", _resource("viewer_page.js"))
    )


def write_view(
    mission: Mission, trace: Trace, summary: dict[str, Any], path: str | Path, **kw: Any
) -> Path:
    """Write ``view.html`` for a run to ``path`` and return it."""
    path = Path(path)
    path.write_text(view_html(mission, trace, summary, **kw), encoding="utf-8")
    return path
