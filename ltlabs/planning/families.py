"""Spec generators of the planning benchmark families (issue 9), shared by
``benchmarks/plan_bench.py`` and the tests.

**chain** N × K: K regions of radius 4 on a line, 12 m apart; N agents a1 … aN, each must stay
connected to the next (sensing radius 14 m). Under the existence test two agents can end a round
in the same or in neighbouring regions (12 − 2 · 2.75 = 6.5 m ≤ 13.9 m), not two apart
(24 − 5.5 = 18.5 m > 13.9 m), so the chain must stretch and fold. The tip a1 patrols both ends
(``GF r1 & GF rK``); every other agent visits one region once (``F r_j``, the mirror image of its
start region). Agents start spread along the line, in order, up to three to a region.

**team** N × K: the same line and chain, but several agents carry recurring tasks: every third
agent patrols its start region and the region two further along (``GF r_s & GF r_s+2``, wrapping
back from the end), the others have no task (followers).
"""

from __future__ import annotations

import math
from typing import Any

#: Distance between neighbouring region centres, region radius, sensing radius (metres).
SPACING = 12.0
RADIUS = 4.0
SENSING = 14.0
#: Offsets (along y) of up to three agents in one region: 2.5 m apart, within r − d̄ = 3 m.
_OFFSETS = {1: (0.0,), 2: (-1.25, 1.25), 3: (-2.5, 0.0, 2.5)}


def _line(k: int) -> dict[str, dict[str, Any]]:
    x0 = -SPACING * (k - 1) / 2
    return {f"r{i + 1}": {"center": [x0 + SPACING * i, 0.0], "radius": RADIUS} for i in range(k)}


def _starts(n: int, k: int) -> list[int]:
    """Start region of each agent: spread in order along the line, at most three a region."""
    if n > 3 * k:
        raise ValueError(f"{n} agents do not fit on {k} regions (3 a region at most)")
    if n <= k:
        return [round(i * (k - 1) / max(1, n - 1)) for i in range(n)]
    base, extra = divmod(n, k)
    out: list[int] = []
    for r in range(k):
        out += [r] * (base + (1 if r < extra else 0))
    return out


def _agents(
    n: int,
    k: int,
    tasks: list[str | None],
    links: dict[int, int] | None = None,
    starts: list[int] | None = None,
) -> dict[str, dict[str, Any]]:
    """The agents; agent i must stay connected to agent ``links[i]`` (default: the chain
    i → i + 1), starting in region ``starts[i]`` (default :func:`_starts`)."""
    regions = _line(k)
    names = list(regions)
    starts = _starts(n, k) if starts is None else starts
    per = {r: starts.count(r) for r in set(starts)}
    seen: dict[int, int] = {}
    agents: dict[str, dict[str, Any]] = {}
    for i, (r, task) in enumerate(zip(starts, tasks, strict=True)):
        j = seen.get(r, 0)
        seen[r] = j + 1
        dy = _OFFSETS[per[r]][j]
        cx = regions[names[r]]["center"][0]
        a = {
            "start": {"base": [cx, dy], "joints": [math.copysign(math.pi / 2, dy) if dy else 0.0]},
            "sensing_radius": SENSING,
        }
        if links is None and i + 1 < n:
            a["connected_to"] = [f"a{i + 2}"]
        elif links is not None and i in links:
            a["connected_to"] = [f"a{links[i] + 1}"]
        if task:
            a["task"] = task
        agents[f"a{i + 1}"] = a
    return agents


def _spec(
    name: str,
    n: int,
    k: int,
    tasks: list[str | None],
    time_limit: float | None,
    links: dict[int, int] | None = None,
    starts: list[int] | None = None,
) -> dict[str, Any]:
    """The spec dict shared by both families: K regions on a line, N agents in a chain."""
    spec: dict[str, Any] = {
        "name": name,
        "workspace": {"radius": SPACING * (k - 1) / 2 + 2 * RADIUS + 2, "dim": 2},
        "regions": _line(k),
        "agents": _agents(n, k, tasks, links, starts),
    }
    if time_limit is not None:
        spec["planner"] = {"time_limit": time_limit}
    return spec


def chain_spec(n: int, k: int, *, time_limit: float | None = None) -> dict[str, Any]:
    """The chain family N × K (module docstring), as a spec dict."""
    starts = _starts(n, k)
    tasks: list[str | None] = [f"GF r1 & GF r{k}"]
    tasks += [f"F r{k - s}" for s in starts[1:]]
    return _spec(f"chain-{n}x{k}", n, k, tasks, time_limit)


def team_spec(n: int, k: int, *, time_limit: float | None = None) -> dict[str, Any]:
    """The multi-task team family N × K (module docstring), as a spec dict."""
    starts = _starts(n, k)
    tasks: list[str | None] = []
    for i, s in enumerate(starts):
        if i % 3 == 0:
            far = s + 2 if s + 2 < k else s - 2
            tasks.append(f"GF r{s + 1} & GF r{far + 1}")
        else:
            tasks.append(None)
    return _spec(f"team-{n}x{k}", n, k, tasks, time_limit)


def multipatrol_spec(n: int, k: int, *, time_limit: float | None = None) -> dict[str, Any]:
    """The multi-patrol chain N × K: the chain of the other families, every third agent patrols
    its start region and its mirror image (``GF r_s & GF r_(K+1−s)``; the next region when the
    mirror is its own), the others have no task. Patrols across the line pull the whole chain
    along with them, several at once (issue 16's 24 × 10: gap 64 % at 15 s)."""
    starts = _starts(n, k)
    tasks: list[str | None] = []
    for i, s in enumerate(starts):
        if i % 3 == 0:
            far = k - 1 - s if k - 1 - s != s else (s + 1) % k
            tasks.append(f"GF r{s + 1} & GF r{far + 1}")
        else:
            tasks.append(None)
    return _spec(f"multipatrol-{n}x{k}", n, k, tasks, time_limit)


def tree_spec(n: int, k: int, *, time_limit: float | None = None) -> dict[str, Any]:
    """The must-stay tree N × K (N ≤ 3K): a spine a1 … aK along the line, one agent a region and
    each connected to the next, and the other agents as leaves, leaf t (t = 0, 1, …) connected
    to spine agent t mod K and starting in its region (a comb; every spine agent has up to two
    leaves). Every third agent patrols its start region and the region two further along, as in
    the team family; the others visit the mirror image of their start region once."""
    if n > 3 * k:
        raise ValueError(f"{n} agents do not fit on {k} regions (3 a region at most)")
    spine = min(n, k)
    starts = [round(i * (k - 1) / max(1, spine - 1)) for i in range(spine)]
    links = {i: i + 1 for i in range(spine - 1)}
    for t in range(n - spine):
        links[spine + t] = t % spine
        starts.append(starts[t % spine])
    tasks: list[str | None] = []
    for i, s in enumerate(starts):
        if i % 3 == 0:
            far = s + 2 if s + 2 < k else s - 2
            tasks.append(f"GF r{s + 1} & GF r{far + 1}")
        else:
            tasks.append(f"F r{k - s}")
    return _spec(f"tree-{n}x{k}", n, k, tasks, time_limit, links, starts)


#: The families by name.
FAMILIES = {
    "chain": chain_spec,
    "team": team_spec,
    "multipatrol": multipatrol_spec,
    "tree": tree_spec,
}

__all__ = ["FAMILIES", "chain_spec", "multipatrol_spec", "team_spec", "tree_spec"]
