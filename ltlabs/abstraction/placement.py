"""Can a whole round be placed? One constructive test, shared by the planner and goal placement.

A round sends every agent i to a target region k_i. Goal placement (``ltlabs.sim.goals``) needs
base positions b_i with

- b_i in agent i's goal disc D_i = the base plane's cut of B(p_k_i, r_k_i − d̄_B_i − ε)
  (Definition 1 with the ε of the goal condition under paper eq. (gamma_i),
  :func:`ltlabs.abstraction.feasibility.goal_discs`);
- footprints apart: ‖b_i − b_j‖ ≥ d̄_B_i + d̄_B_j + ``controller.goal_clearance`` for every pair.
  Each agent's volume lies within d̄_B of its base (paper Section III), so the link ellipsoids of
  the two agents are then at least ``goal_clearance`` apart, whatever the joints;
- connected: ‖b_i − b_j‖ ≤ d_con_ij − ``planner.connectivity_margin`` for every must-stay pair.

The pairwise test of :mod:`ltlabs.abstraction.feasibility` sees one pair at a time. It cannot
see several agents competing for one region (room for their footprints), nor an agent of a
must-stay chain that must be near two partners in different directions. :func:`place_round`
solves the whole round constructively and deterministically: agents in order along the
must-stay graph (most partners first), each at the best of a fixed candidate set of its disc
(the points nearest its partners, points touching the rim and the footprints already placed,
rings), with a look-ahead that keeps every unplaced partner's disc within reach. It is a
sufficient test (a success is a placement, checked constraint by constraint); it is complete for
one must-stay pair in two regions (the pairwise boundary, tests/abstraction/test_placement.py)
and packs equal footprints in one region to within a few per cent of the known optimal circle
packings (same test file).

The planner keeps only the rounds :func:`place_round` places (the product's joint regions, and
every round of the final team plan, across independent groups), and goal placement falls back
on the same bases when its own search fails: what the planner calls feasible is exactly what
placement places.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ltlabs import rules
from ltlabs.abstraction.feasibility import DBars, d_bar_of, pair_d_con
from ltlabs.spec.model import Mission

__all__ = ["Placement", "place_round"]

#: Rounding allowance of every constraint, in metres (the pairwise test's boundary must place).
ROUNDING = rules.TOL
#: Candidate rings per disc and points per ring at most (keeps one agent's step ≈ 0.1 ms).
MAX_RINGS = 10
MAX_RING_POINTS = 72

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Placement:
    """Result of :func:`place_round`: ``bases`` (agent → (2,) base position in its plane; empty
    when the round cannot be placed) and ``reason`` (what did not fit, empty on success)."""

    bases: Mapping[str, F64] = field(default_factory=dict)
    reason: str = ""
    #: on failure: the agent that could not be placed and its target region
    agent: str = ""
    region: str = ""

    @property
    def ok(self) -> bool:
        return not self.reason


@dataclass(frozen=True)
class _Round:
    names: tuple[str, ...]
    region: tuple[str, ...]  # each agent's target
    centre: F64  # (m, 2) disc centres in the base planes
    rho: F64  # (m,) disc radii (< 0: empty)
    height: F64  # (m,) base heights (0 in 2D)
    sep: F64  # (m, m) minimum base distance
    reach: F64  # (m, m) maximum base distance (inf: not a must-stay pair)
    partners: tuple[tuple[int, ...], ...]


def _round(
    mission: Mission,
    d_bars: DBars,
    targets: Mapping[str, str],
    epsilon: float,
    clearance: float,
    margin: float,
    pairs: Sequence[tuple[str, str]] | None,
) -> _Round:
    names = tuple(a for a in mission.agent_names if a in targets)
    m = len(names)
    centre, rho, height = np.zeros((m, 2)), np.zeros(m), np.zeros(m)
    for n, a in enumerate(names):
        reg = mission.region(targets[a])
        c = np.asarray(reg.center, dtype=float)
        dz = None
        if mission.workspace.dim == 3:
            height[n] = float(mission.agent(a).robot.base_height)
            dz = float(c[2]) - height[n]
        r = rules.goal_disc_radius(reg.radius, d_bar_of(d_bars, a), epsilon, height_offset=dz)
        centre[n], rho[n] = c[:2], r
    dbar = np.array([d_bar_of(d_bars, a) for a in names])
    sep = dbar[:, None] + dbar[None, :] + clearance
    reach = np.full((m, m), np.inf)
    partners: list[list[int]] = [[] for _ in names]
    index = {a: n for n, a in enumerate(names)}
    for i, j in mission.connectivity_pairs if pairs is None else pairs:
        if i in index and j in index:
            u, v = index[i], index[j]
            reach[u, v] = reach[v, u] = pair_d_con(mission, i, j) - margin
            partners[u].append(v)
            partners[v].append(u)
    return _Round(
        names,
        tuple(targets[a] for a in names),
        centre,
        rho,
        height,
        sep,
        reach,
        tuple(tuple(p) for p in partners),
    )


def _toward(c: F64, rho: float, p: F64) -> F64:
    """The point of the disc B(c, rho) nearest to p."""
    e = p - c
    n = float(np.hypot(*e))
    return p.copy() if n <= rho else c + e * (rho / n)


def _circle_meets(c1: F64, r1: float, c2: F64, r2: float) -> list[F64]:
    """The (0–2) intersection points of two circles."""
    e = c2 - c1
    d = float(np.hypot(*e))
    if d <= 1e-12 or d > r1 + r2 or d < abs(r1 - r2):
        return []
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    mid = c1 + e * (a / d)
    off = np.array([-e[1], e[0]]) * (h / d)
    return [mid + off, mid - off]


def _near(rd: _Round, i: int, placed: Mapping[int, F64]) -> list[int]:
    """Placed agents whose footprint can reach agent i's disc (the others cannot constrain it)."""
    c, rho = rd.centre[i], float(rd.rho[i])
    return [j for j in placed if np.hypot(*(placed[j] - c)) < rho + rd.sep[i, j] + 1e-9]


def _candidates(rd: _Round, i: int, placed: Mapping[int, F64], *, rings: bool = True) -> F64:
    """Candidate bases of agent i, (C, 2): anchors toward partners, points touching the rim and
    the placed footprints, then (``rings``) rings."""
    c, rho = rd.centre[i], float(rd.rho[i])
    pts: list[F64] = [c.copy()]
    for j in rd.partners[i]:
        pts.append(_toward(c, rho, placed[j] if j in placed else rd.centre[j]))
    near = _near(rd, i, placed)
    for j in near:
        s = float(rd.sep[i, j])
        pts += _circle_meets(c, rho, placed[j], s)  # on the rim, touching j
        if j in rd.partners[i] and np.isfinite(rd.reach[i, j]):
            pts += _circle_meets(c, rho, placed[j], float(rd.reach[i, j]))
        for k in near:
            if k > j:
                pts += _circle_meets(placed[j], s, placed[k], float(rd.sep[i, k]))
    out: F64 = np.array(pts, dtype=float).reshape(-1, 2)
    if rings:
        step = max(float(rd.sep[i].min()) / 2.0, rho / MAX_RINGS, 1e-6)
        radii = np.arange(rho, 0.0, -step)
        counts = np.clip(np.ceil(2 * np.pi * radii / (step / 2)), 6, MAX_RING_POINTS).astype(int)
        r = np.repeat(radii, counts)
        th = np.concatenate([np.arange(n) * (2 * np.pi / n) for n in counts.tolist()] or [[]])
        out = np.concatenate([out, c + np.stack([r * np.cos(th), r * np.sin(th)], axis=1)])
    inside = np.hypot(*(out - c).T) <= rho + ROUNDING
    kept: F64 = out[inside]
    return kept


def _dist(rd: _Round, i: int, pts: F64, j: int, q: F64) -> F64:
    """Base distances (in 3D with the base heights) from agent i at ``pts`` to agent j at q."""
    plane = np.hypot(*(pts - q).T)
    out: F64 = np.hypot(plane, rd.height[i] - rd.height[j])
    return out


def _choose(rd: _Round, i: int, placed: Mapping[int, F64], pts: F64) -> tuple[int, str, float]:
    """Index of the best valid candidate in ``pts`` and its pull (−1 and "room" or "reach" when
    none)."""
    ok = np.ones(len(pts), dtype=bool)
    for j in _near(rd, i, placed):
        ok &= _dist(rd, i, pts, j, placed[j]) >= rd.sep[i, j] - ROUNDING
    if not ok.any():
        return -1, "room", 0.0
    pull = np.zeros(len(pts))
    for j in rd.partners[i]:
        if j in placed:
            d = _dist(rd, i, pts, j, placed[j])
        else:  # look ahead: j's disc must stay within reach
            gap = np.maximum(np.hypot(*(pts - rd.centre[j]).T) - rd.rho[j], 0.0)
            d = np.hypot(gap, rd.height[i] - rd.height[j])
        ok &= d <= rd.reach[i, j] + ROUNDING
        pull += d
    if not ok.any():
        return -1, "reach", 0.0
    # nearest to the partners; without partners, hug the rim (leaves the middle free)
    hug = -np.round(np.hypot(*(pts - rd.centre[i]).T), 6)  # ties: the first candidate
    score = np.where(ok, np.round(pull, 9) * 1e3 + hug, np.inf)
    k = int(np.argmin(score))
    return k, "", float(pull[k])


def _place(rd: _Round, order: Sequence[int]) -> tuple[dict[int, F64], str]:
    """Greedy placement in ``order``; (bases, "") or (partial bases, why the next one failed).
    An agent whose partners pull it (they are not all in reach from anywhere) first tries the
    anchors alone: the points nearest its partners, which the score prefers anyway; otherwise
    (or when no anchor is valid) the rings too, where hugging the rim decides."""
    placed: dict[int, F64] = {}
    for i in order:
        k, why, pull = -1, "", 0.0
        if rd.partners[i]:
            pts = _candidates(rd, i, placed, rings=False)
            k, why, pull = _choose(rd, i, placed, pts)
        if k < 0 or pull <= ROUNDING:
            pts = _candidates(rd, i, placed)
            k, why, _ = _choose(rd, i, placed, pts)
        if k < 0:
            return placed, why
        placed[i] = pts[k]
    return placed, ""


def _orders(rd: _Round) -> Iterator[list[int]]:
    """Placement orders tried: breadth first along the must-stay graph from the agent with most
    partners; the same from the most crowded region; spec order."""
    m = len(rd.names)

    def bfs(rank: Sequence[int]) -> list[int]:
        out: list[int] = []
        seen: set[int] = set()
        for root in rank:
            queue = [root]
            while queue:
                a = queue.pop(0)
                if a not in seen:
                    seen.add(a)
                    out.append(a)
                    queue.extend(sorted(rd.partners[a], key=rank.index))
        return out

    by_degree = sorted(range(m), key=lambda a: (-len(rd.partners[a]), a))
    yield bfs(by_degree)
    same = [rd.region.count(rd.region[a]) for a in range(m)]  # agents sharing a's region
    by_crowd = sorted(range(m), key=lambda a: (-same[a], float(rd.rho[a]), a))
    yield bfs(by_crowd)
    yield list(range(m))


def place_round(
    mission: Mission,
    d_bars: DBars,
    targets: Mapping[str, str],
    *,
    epsilon: float | None = None,
    clearance: float | None = None,
    margin: float | None = None,
    pairs: Sequence[tuple[str, str]] | None = None,
) -> Placement:
    """Base positions for every agent of ``targets`` (agent → region) satisfying the round's
    constraints (module docstring), or the reason none was found. Deterministic. ``epsilon``,
    ``clearance`` and ``margin`` default to ``controller.epsilon``, ``controller.goal_clearance``
    and ``planner.connectivity_margin``; ``pairs`` (default: the mission's must-stay pairs) are the
    pairs kept connected.

    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> rs = (Region("A", (0.0, 0.0), 4.0, frozenset({"A"})),)
    >>> ag = lambda n: AgentSpec(n, RobotSpec(), (0.0, 0.0), (0.0,), 8.0)
    >>> m = Mission("m", Workspace(12.0, 2), rs, tuple(ag(f"a{i}") for i in range(9)))
    >>> d = {f"a{i}": 1.0 for i in range(9)}   # discs of radius 2.75, footprints 2.3 apart
    >>> place_round(m, d, {f"a{i}": "A" for i in range(8)}).ok   # 2·2.75/2.3 + 1 ≥ 3.305
    True
    >>> why = place_round(m, d, {f"a{i}": "A" for i in range(9)}).reason  # 9 need 3.613
    >>> print(why)  # doctest: +ELLIPSIS
    a... cannot be placed in A: its goal disc has radius 2.750 m; 8 agents already there ...
    """
    g = mission.controller
    eps = g.epsilon if epsilon is None else epsilon
    clr = g.goal_clearance if clearance is None else clearance
    mrg = mission.planner.connectivity_margin if margin is None else margin
    rd = _round(mission, d_bars, targets, eps, clr, mrg, pairs)
    for n, a in enumerate(rd.names):
        if rd.rho[n] < 0:
            reg = mission.region(targets[a])
            return Placement(
                {},
                f"{a} does not fit in {reg.name}: r_k − d̄_B − ε = "
                f"{rules.goal_disc_radius(reg.radius, d_bar_of(d_bars, a), eps):.3f} m < 0"
                + (" in its base plane" if mission.workspace.dim == 3 else ""),
                a,
                reg.name,
            )
    best: tuple[dict[int, F64], str] | None = None
    for order in _orders(rd):
        placed, why = _place(rd, order)
        if not why:
            return Placement({rd.names[i]: placed[i] for i in range(len(rd.names))})
        if best is None or len(placed) > len(best[0]):  # the attempt that got furthest
            best = (placed, why)
    assert best is not None
    who = rd.names[next(n for n in range(len(rd.names)) if n not in best[0])]
    why = _explain(mission, rd, targets, *best, margin=mrg, clearance=clr)
    return Placement({}, why, who, targets[who])


def _explain(
    mission: Mission,
    rd: _Round,
    targets: Mapping[str, str],
    placed: Mapping[int, F64],
    why: str,
    *,
    margin: float,
    clearance: float,
) -> str:
    """Which agent could not be placed where, and against what."""
    i = next(n for n in range(len(rd.names)) if n not in placed)
    a, region = rd.names[i], targets[rd.names[i]]
    there = [rd.names[j] for j in placed if targets[rd.names[j]] == region]
    head = f"{a} cannot be placed in {region}: its goal disc has radius {rd.rho[i]:.3f} m"
    room = (
        f"{len(there)} agent{'s' * (len(there) != 1)} already there ({', '.join(there)}) "
        f"need bases ≥ d̄_B + d̄_B' + controller.goal_clearance ({clearance:g} m) apart"
    )
    if why == "room":
        return f"{head}; {room}"
    near = ", ".join(
        f"{rd.names[j]} in {targets[rd.names[j]]} within {rd.reach[i, j]:.3f} m"
        for j in rd.partners[i]
    )
    text = f"{head}; no point of it keeps the must-stay partners ({near}) within d_con − "
    text += f"planner.connectivity_margin ({margin:g} m)"
    return text + (f" while {room}" if there else "")
