"""The soft product system (definition in :mod:`ltlabs.planning.soft`, "Search"): a group's
system with one flip column per soft task, whose rounds cost soft_weight · |flips| more, and the
product a group with soft tasks plans on.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import spot

from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.system import TransitionSystem
from ltlabs.errors import LtlabsError
from ltlabs.logic.buchi import parse_formula, rename_aps, translate
from ltlabs.logic.groups import has_team_task, placeable_rows
from ltlabs.logic.product import Product, System, build_product, group_system
from ltlabs.planning.soft_tasks import SoftTask
from ltlabs.planning.violation import start_mask
from ltlabs.spec.model import Mission

#: Most flip combinations Π_j 2^|AP_j| of one group's soft tasks (the group's product has that
#: many times the states, and its square times the edges).
MAX_EDIT_COMBINATIONS = 64


@dataclass(eq=False)
class SoftSystem(System):
    """A :class:`System` whose last columns are flip columns: region names ``softj:mask``."""

    flip_of: dict[str, tuple[int, int]] = dataclasses.field(default_factory=dict)
    soft_aps: dict[str, tuple[int, str]] = dataclasses.field(default_factory=dict)
    n_agents: int = 0

    def label_of(self, regions: Sequence[str], aps: Sequence[str]) -> frozenset[str]:
        idx = {r: k for k, r in enumerate(self.region_names)}
        real = self.agents[: self.n_agents]
        out = set()
        for p in aps:
            if p in self.soft_aps:
                j, orig = self.soft_aps[p]
                col, bit = self.n_agents + j, self._bit(j, orig)
                mask = self.flip_of[regions[col]][1]
                holds = self._holds(orig, regions, idx, real)
                if holds != bool(mask >> bit & 1):
                    out.add(p)
            elif self._holds(p, regions, idx, real):
                out.add(p)
        return frozenset(out)

    def _holds(
        self, p: str, regions: Sequence[str], idx: dict[str, int], real: Sequence[str]
    ) -> bool:
        agent, _, lab = p.partition(".")
        return agent in real and lab in self.labels[idx[regions[list(real).index(agent)]]]

    def _bit(self, j: int, orig: str) -> int:
        return self.task_aps[j].index(orig)

    task_aps: list[tuple[str, ...]] = dataclasses.field(default_factory=list)


def soft_ap(j: int, p: str) -> str:
    """The flipped copy of proposition ``p`` in soft task ``j``."""
    return f"soft{j}.{p}"


def soft_system(
    base: System, tasks_aps: Sequence[tuple[str, ...]], weight: float, buchi_aps: Sequence[str]
) -> SoftSystem:
    """``base`` (prefixed propositions) with one flip column per soft task
    (:mod:`ltlabs.planning.soft`)."""
    combos = [1 << len(a) for a in tasks_aps]
    names, flip_of, offsets, C = _flip_columns(base, combos, weight)
    grids = [np.arange(n, dtype=np.int64) + offsets[j] for j, n in enumerate(combos)]
    flips = (
        np.array(list(itertools.product(*grids)), dtype=np.int64).reshape(-1, len(combos))
        if combos
        else np.zeros((1, 0), dtype=np.int64)
    )
    nb, nf = len(base.tuples), len(flips)
    tuples = np.concatenate([np.repeat(base.tuples, nf, axis=0), np.tile(flips, (nb, 1))], axis=1)

    def ext(ids: np.ndarray) -> np.ndarray:
        return (np.asarray(ids, dtype=np.int64)[:, None] * nf + np.arange(nf)[None, :]).ravel()

    agents = base.agents
    soft_aps = {soft_ap(j, p): (j, p) for j, aps in enumerate(tasks_aps) for p in aps}
    vals, valuation = _valuations_of(base, tuples, tasks_aps, offsets, soft_aps, buchi_aps)
    return SoftSystem(
        agents=(*agents, *(f"soft{j}" for j in range(len(combos)))),
        region_names=tuple(names),
        tuples=tuples,
        initial=ext(base.initial),
        targets=np.repeat(base.targets, nf),
        valuation=valuation,
        valuations=vals,
        C=C,
        labels=base.labels,
        prefixed=True,
        flip_of=flip_of,
        soft_aps=soft_aps,
        n_agents=len(agents),
        task_aps=[tuple(a) for a in tasks_aps],
    )


def _flip_columns(
    base: System, combos: Sequence[int], weight: float
) -> tuple[list[str], dict[str, tuple[int, int]], list[int], np.ndarray]:
    """Region names with the flip states ``softj:mask`` appended, each one's (j, mask), the
    first index of each task's flip states, and the round costs (a round leaving a flip state
    costs ``weight`` per flipped proposition)."""
    k = len(base.region_names)
    names = list(base.region_names)
    flip_of: dict[str, tuple[int, int]] = {}
    offsets = []
    for j, n in enumerate(combos):
        offsets.append(len(names))
        for mask in range(n):
            name = f"soft{j}:{mask}"
            names.append(name)
            flip_of[name] = (j, mask)
    size = len(names)
    C = np.zeros((size, size))
    C[:k, :k] = base.C
    for j, n in enumerate(combos):
        for mask in range(n):
            C[offsets[j] + mask, :] = weight * bin(mask).count("1")
    return names, flip_of, offsets, C


def _valuations_of(
    base: System,
    tuples: np.ndarray,
    tasks_aps: Sequence[tuple[str, ...]],
    offsets: Sequence[int],
    soft_aps: Mapping[str, tuple[int, str]],
    buchi_aps: Sequence[str],
) -> tuple[list[frozenset[str]], np.ndarray]:
    """The distinct valuations of the Büchi propositions and each extended state's index among
    them (a flipped copy holds iff its proposition XOR its flip bit)."""
    agents = base.agents
    # truth of every Büchi proposition in every extended state
    region_holds: dict[str, np.ndarray] = {}

    def holds(p: str) -> np.ndarray:
        if p not in region_holds:
            agent, _, lab = p.partition(".")
            if agent in agents:
                has = np.array([lab in ls for ls in base.labels], dtype=bool)
                region_holds[p] = has[tuples[:, agents.index(agent)]]
            else:
                region_holds[p] = np.zeros(len(tuples), dtype=bool)
        return region_holds[p]

    bits = np.zeros((len(tuples), len(buchi_aps)), dtype=bool)
    for c, p in enumerate(buchi_aps):
        if p in soft_aps:
            j, orig = soft_aps[p]
            bit = tasks_aps[j].index(orig)
            mask = tuples[:, len(agents) + j] - offsets[j]
            bits[:, c] = holds(orig) ^ ((mask >> bit) & 1).astype(bool)
        else:
            bits[:, c] = holds(p)
    if len(buchi_aps):
        uniq, inv = np.unique(bits, axis=0, return_inverse=True)
        vals = [frozenset(p for p, b in zip(buchi_aps, row, strict=True) if b) for row in uniq]
        return vals, inv.reshape(-1).astype(np.int64)
    return [frozenset()], np.zeros(len(tuples), dtype=np.int64)


def _hard_formula(mission: Mission, agents: Sequence[str]) -> spot.formula:
    parts = [
        rename_aps(parse_formula(mission.agent(a).task or "1", location=f"agents.{a}.task"), a)
        for a in agents
        if mission.agent(a).task
    ]
    if has_team_task(mission, agents) and mission.team_task:
        parts.append(parse_formula(mission.team_task, location="team_task"))
    return spot.formula.And(parts) if parts else spot.formula.tt()


def soft_group_product(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
    tasks: Sequence[SoftTask],
    *,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
) -> Product:
    """The product a group with soft tasks plans on (:mod:`ltlabs.planning.soft`, "Search")."""
    hard = _hard_formula(mission, agents)
    tasks_aps: list[tuple[str, ...]] = []
    renamed = []
    for j, t in enumerate(tasks):
        f = t.spot()
        aps = tuple(sorted(p.ap_name() for p in spot.atomic_prop_collect(f)))
        tasks_aps.append(aps)

        def ren(g: spot.formula, j: int = j) -> spot.formula:
            if g.kind() == spot.op_ap:
                return spot.formula.ap(soft_ap(j, g.ap_name()))
            return g.map(ren)

        renamed.append(ren(f))
    combos = math.prod(1 << len(a) for a in tasks_aps)
    if combos > MAX_EDIT_COMBINATIONS:
        raise LtlabsError(
            f"the soft tasks of {', '.join(agents)} ({', '.join(t.location for t in tasks)}) "
            f"mention {sum(len(a) for a in tasks_aps)} propositions: {combos:,} flip "
            f"combinations per state, more than {MAX_EDIT_COMBINATIONS} "
            f"(MAX_EDIT_COMBINATIONS); use soft tasks over fewer propositions"
        )
    f = spot.formula.And([hard, *renamed])
    kw: dict[str, Any] = {"time_limit": time_limit} if time_limit is not None else {}
    buchi = translate(f, location=f"the group {', '.join(agents)} with its soft tasks", **kw)
    pairs = [p for p in mission.connectivity_pairs if p[0] in agents and p[1] in agents]
    feas = {(i, j): feasibility_matrix(mission, d_bars, i, j, None) for i, j in pairs}
    joint = placeable_rows(mission, agents, d_bars, pairs) if len(agents) > 1 else None
    base = group_system([tss[a] for a in agents], buchi, feas, joint)
    system = soft_system(base, tasks_aps, mission.planner.soft_weight, buchi.aps)
    start = None
    if history:
        start = start_mask(
            buchi,
            mission,
            agents,
            {a: history[a] for a in agents},
            [soft_ap(j, p) for j, aps in enumerate(tasks_aps) for p in aps],
        )
    return build_product(system, buchi, start)


__all__ = [
    "MAX_EDIT_COMBINATIONS",
    "SoftSystem",
    "soft_ap",
    "soft_group_product",
    "soft_system",
]
