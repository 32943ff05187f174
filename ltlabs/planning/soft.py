"""Soft tasks: plans that satisfy every hard task and violate the soft ones as little as possible.

**Violation** (the relaxed product of Guo & Dimarogonas, "Multi-agent plan reconfiguration under
local LTL specifications", IJRR 34(2), 2015, whose P_MAS_TG implements it: a Büchi edge with
guard g may be taken on a letter l at the cost of the Hamming distance from l to the nearest
valuation satisfying g). Here it is measured on the plan's lasso. A plan prefix · suffix^ω has
the word u · v^ω, u the letters of ``prefix[0 … n−2]`` and v those of
``suffix[−1], suffix[0 … m−2]`` (one per round: the region a round leaves). Over the soft task's
propositions AP,

    violation(u, v) = min { H(u, u') + w · H(v, v') : u' · v'^ω ⊨ φ_soft, |u'| = |u|, |v'| = |v| },

H the number of (round, proposition) pairs whose truth value differs, w = ``suffix_weight``:
the fewest proposition flips, the prefix's counted once and the cycle's once per lap weighted as
the cycle's cost is, that turn the plan's word into one satisfying the soft task. It is 0 iff the
plan satisfies the soft task (w > 0: a soft task with ``suffix_weight`` 0 is refused, the cycle's
flips would be free), defined for every lasso, and finite for every satisfiable soft task
(a soft task no word satisfies is refused by the loader). :func:`lasso_violation` computes it
with a lap-relation DP independent of the search; the tests check it against the enumeration of
every edited word, decided by Spot.

**Objective** (additive, as P_MAS_TG's relaxed product): cost + ``planner.soft_weight`` ·
Σ violation, one scalar, so the planner's searches (product lasso, re-prefix, the exact pass over
region lassos of :mod:`ltlabs.planning.exact`) and its labels ``exact`` / ``bounded`` with a
lower bound and gap apply to it unchanged. A lexicographic order (violation first) is the limit
of a large weight: a violated plan costs at least C_h + soft_weight · δ (C_h the cheapest hard
plan, δ = min(1, w) the least positive violation), so when soft_weight · δ > C_s − C_h (C_s the
cheapest plan satisfying hard and soft) the soft tasks are satisfied whenever such a plan exists
(default weight 1000).

**Search.** Each soft task j gets a *flip column* in the system: a system state is (joint region,
f_1, …, f_S), f_j ⊆ AP_j the propositions of task j flipped in that state, and the automaton is
the one of (hard tasks) ∧ ⋀_j φ_j with AP_j renamed to its flipped copy (``softj.agent.label``
holds iff ``agent.label`` XOR it is flipped). A round leaving a state costs soft_weight · Σ_j
|f_j| more, so the lasso cost on this system is the objective above, and a cycle repeats its
flips every lap, which is the definition's v'^ω. The states multiply by Π_j 2^|AP_j|, at most
:data:`MAX_EDIT_COMBINATIONS`.

``planner.on_infeasible: min-violation``: when no plan satisfies the hard tasks (unsatisfiable or
infeasible), every hard task (and the team task) is planned as a soft task instead, the plan says
so (:attr:`SoftResult.relaxed`), ``ltlabs plan`` warns on stderr and exits 4.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import spot

from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.system import TransitionSystem, transition_system
from ltlabs.errors import (
    InfeasibleError,
    LtlabsError,
    PlacementError,
    PlanningError,
    UnsatisfiableError,
)
from ltlabs.logic.buchi import Buchi, parse_formula, rename_aps, translate
from ltlabs.logic.groups import groups_of, has_team_task, placeable_rows
from ltlabs.logic.product import Product, System, build_product, group_system
from ltlabs.planning.alignment import stutter_invariant_text, team_plan
from ltlabs.planning.diagnosis import check_placeable
from ltlabs.planning.results import GroupPlan, PlanCost, TeamPlan
from ltlabs.planning.solve import group_plan, solve
from ltlabs.spec.model import Mission

#: Most flip combinations Π_j 2^|AP_j| of one group's soft tasks (the group's product has that
#: many times the states, and its square times the edges).
MAX_EDIT_COMBINATIONS = 64
#: Most lap relations the measure's DP keeps per round of a cycle.
MAX_LAP_RELATIONS = 200_000


@dataclass(frozen=True)
class SoftTask:
    """One soft task: ``subject`` an agent or ``"team"``; ``formula`` over ``agent.label``
    propositions; ``text`` as the spec wrote it; ``kind`` ``"soft"``, or ``"hard"`` for a hard
    task relaxed by ``on_infeasible: min-violation``; ``location`` its key in the spec."""

    subject: str
    text: str
    formula: str
    kind: str
    location: str

    def agents(self, mission: Mission) -> tuple[str, ...]:
        names = {p.ap_name().partition(".")[0] for p in spot.atomic_prop_collect(self.spot())}
        return tuple(a for a in mission.agent_names if a in names)

    def spot(self) -> spot.formula:
        return spot.formula(self.formula)


@dataclass(frozen=True)
class SoftVerdict:
    """The plan's verdict on one soft task: ``violation`` (definition in the module docstring),
    split into its ``prefix`` flips and its ``cycle`` flips per lap."""

    task: SoftTask
    violation: float
    prefix: float
    cycle: float

    @property
    def satisfied(self) -> bool:
        return self.violation == 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "subject": self.task.subject,
            "task": self.task.text,
            "kind": self.task.kind,
            "verdict": "satisfied" if self.satisfied else "violated",
            "violation": round(self.violation, 9),
            "prefix_flips": round(self.prefix, 9),
            "cycle_flips": round(self.cycle, 9),
        }


@dataclass(frozen=True)
class SoftResult:
    """What a plan with soft tasks adds to :class:`~ltlabs.planning.results.TeamPlan`:
    ``plan_cost`` the movement cost (``TeamPlan.cost`` is the objective cost + soft_weight ·
    violation), the verdict of every soft task, and ``relaxed`` (with ``reason``) when the hard
    tasks were planned as soft (``planner.on_infeasible: min-violation``)."""

    weight: float
    plan_cost: PlanCost
    verdicts: tuple[SoftVerdict, ...]
    relaxed: bool = False
    reason: str = ""
    status: str = ""

    @property
    def violation(self) -> float:
        return float(sum(v.violation for v in self.verdicts))

    def verdict_of(self, subject: str, kind: str = "soft") -> SoftVerdict | None:
        for v in self.verdicts:
            if v.task.subject == subject and v.task.kind == kind:
                return v
        return None

    def to_dict(self, objective: PlanCost) -> dict[str, Any]:
        """The ``soft`` entry of ``plan --json``; ``objective``: ``TeamPlan.cost``."""
        c = self.plan_cost
        return {
            "objective": "plan cost + soft_weight * violation (Guo & Dimarogonas 2015 relaxed "
            "product; violation: fewest proposition flips, prefix + suffix_weight * one cycle, "
            "that make the plan's word satisfy the task); optimality, lower_bound, gap and "
            "alignment_cost are the objective's",
            "objective_cost": {
                "prefix": round(objective.prefix, 9),
                "suffix": round(objective.suffix, 9),
                "total": round(objective.total, 9),
            },
            "soft_weight": self.weight,
            "plan_cost": {
                "prefix": round(c.prefix, 9),
                "suffix": round(c.suffix, 9),
                "total": round(c.total, 9),
            },
            "violation": round(self.violation, 9),
            "tasks": [v.to_dict() for v in self.verdicts],
            "hard_tasks_relaxed": self.relaxed,
            **(
                {"relaxed_because": self.reason, "hard_status": self.status} if self.relaxed else {}
            ),
        }


# ------------------------------------------------------------------------------ tasks
def soft_tasks(mission: Mission, *, relax_hard: bool = False) -> list[SoftTask]:
    """The mission's soft tasks (agent ones renamed ``agent.label``), and with ``relax_hard`` its
    hard tasks too, as soft tasks of kind ``"hard"``."""
    out: list[SoftTask] = []
    src = mission.source
    for a in mission.agents:
        if relax_hard and a.task:
            f = rename_aps(
                parse_formula(a.task, location=f"agents.{a.name}.task", source=src), a.name
            )
            out.append(SoftTask(a.name, a.task, str(f), "hard", f"agents.{a.name}.task"))
        if a.soft_task:
            loc = f"agents.{a.name}.soft_task"
            f = rename_aps(parse_formula(a.soft_task, location=loc, source=src), a.name)
            out.append(SoftTask(a.name, a.soft_task, str(f), "soft", loc))
    if relax_hard and mission.team_task:
        f = parse_formula(mission.team_task, location="team_task", source=src)
        out.append(SoftTask("team", mission.team_task, str(f), "hard", "team_task"))
    if mission.team_soft_task:
        f = parse_formula(mission.team_soft_task, location="team_soft_task", source=src)
        out.append(SoftTask("team", mission.team_soft_task, str(f), "soft", "team_soft_task"))
    return out


def has_soft(mission: Mission) -> bool:
    return bool(mission.team_soft_task) or any(a.soft_task for a in mission.agents)


def takes_over(mission: Mission) -> bool:
    """Whether :func:`ltlabs.planning.plan_mission` plans this mission here (its hook)."""
    return has_soft(mission) or mission.planner.on_infeasible == "min-violation"


def hard_only(mission: Mission) -> Mission:
    """The mission without soft tasks, failing with exit 2 when infeasible (today's planner)."""
    return dataclasses.replace(
        mission,
        agents=tuple(dataclasses.replace(a, soft_task=None) for a in mission.agents),
        team_soft_task=None,
        planner=dataclasses.replace(mission.planner, on_infeasible="error"),
    )


def _relaxed(mission: Mission) -> Mission:
    """The hard tasks removed (they are planned as soft tasks of kind "hard")."""
    return dataclasses.replace(
        mission,
        agents=tuple(dataclasses.replace(a, task=None) for a in mission.agents),
        team_task=None,
    )


# ------------------------------------------------------------------------------ the measure
def _closure(r: np.ndarray) -> np.ndarray:
    c: np.ndarray = r | np.eye(r.shape[0], dtype=bool)
    while True:
        n: np.ndarray = (c.astype(np.uint8) @ c.astype(np.uint8)) > 0
        if (n == c).all():
            return c
        c = n


def _valuations(aps: Sequence[str]) -> list[frozenset[str]]:
    return [
        frozenset(p for p, b in zip(aps, bits, strict=True) if b)
        for bits in itertools.product((False, True), repeat=len(aps))
    ]


def lasso_violation(
    buchi: Buchi,
    prefix: Sequence[frozenset[str]],
    cycle: Sequence[frozenset[str]],
    suffix_weight: float,
    *,
    start: np.ndarray | None = None,
) -> tuple[float, float, float]:
    """(violation, prefix flips, cycle flips) of the word prefix · cycle^ω for ``buchi``
    (module docstring), letters over ``buchi.aps``. ``start``: a mask of Büchi states to read
    from instead of q0 (replanning).

    Prefix: min flips to reach each state (one pass per letter over the 2^|AP| edited letters).
    Cycle: lap relations (R, A) of the edited cycle, as in :mod:`ltlabs.planning.exact`, with the
    least flips per relation; v'^ω is accepted from q iff q reaches, in R, a cycle through an
    A pair.
    """
    if not cycle:
        raise ValueError("an ω-word needs a non-empty cycle")
    aps = buchi.aps
    vals = _valuations(aps)
    delta = buchi.delta(vals).astype(np.uint8)  # (Q, V, Q)
    acc = buchi.accepting
    q_n = buchi.num_states
    bits = np.array([[p in v for p in aps] for v in vals], dtype=bool).reshape(len(vals), -1)

    def flips(letter: frozenset[str]) -> np.ndarray:
        own = np.array([p in letter for p in aps], dtype=bool)
        out: np.ndarray = (bits != own[None, :]).sum(axis=1).astype(float)
        return out

    d = np.full(q_n, np.inf)
    if start is None:
        d[buchi.init] = 0.0
    else:
        d[np.asarray(start, dtype=bool)] = 0.0
    for letter in prefix:
        fl = flips(letter)
        nd = np.full(q_n, np.inf)
        for q in np.flatnonzero(np.isfinite(d)).tolist():
            for vi in range(len(vals)):
                tgt = delta[q, vi] > 0
                nd[tgt] = np.minimum(nd[tgt], d[q] + fl[vi])
        d = nd
    eye = np.eye(q_n, dtype=bool)
    layer: dict[tuple[bytes, bytes], tuple[float, np.ndarray, np.ndarray]] = {
        (eye.tobytes(), np.zeros_like(eye).tobytes()): (0.0, eye, np.zeros_like(eye))
    }
    for letter in cycle:
        fl = flips(letter)
        nxt: dict[tuple[bytes, bytes], tuple[float, np.ndarray, np.ndarray]] = {}
        for c, r, a in layer.values():
            ru, au = r.astype(np.uint8), a.astype(np.uint8)
            for vi in range(len(vals)):
                r2 = (ru @ delta[:, vi, :]) > 0
                if not r2.any():
                    continue
                a2 = ((au @ delta[:, vi, :]) > 0) | (r2 & acc[None, :])
                key = (r2.tobytes(), a2.tobytes())
                c2 = c + fl[vi]
                if key not in nxt or nxt[key][0] > c2:
                    nxt[key] = (c2, r2, a2)
        if len(nxt) > MAX_LAP_RELATIONS:
            raise LtlabsError(
                f"measuring the violation of {buchi.formula!r}: {len(nxt):,} lap relations, "
                f"more than {MAX_LAP_RELATIONS:,} (MAX_LAP_RELATIONS); use a smaller soft task"
            )
        layer = nxt
    best = (math.inf, math.inf, math.inf)
    for c, r, a in layer.values():
        star = _closure(r)
        on_acc = (a & star.T).any(axis=1)
        good = (star.astype(np.uint8) @ on_acc.astype(np.uint8)) > 0
        if not (good & np.isfinite(d)).any():
            continue
        pre = float(np.min(np.where(good, d, np.inf)))
        total = pre + suffix_weight * c
        if total < best[0]:
            best = (total, pre, c)
    return best


def plan_letters(
    mission: Mission, plans: Mapping[str, Any], aps: Sequence[str]
) -> tuple[list[frozenset[str]], list[frozenset[str]]]:
    """(u, v) of the module docstring for a plan (``agent -> AgentPlan``), letters over
    ``aps`` (``agent.label``)."""

    def letter(regions: Mapping[str, str]) -> frozenset[str]:
        out = set()
        for p in aps:
            agent, _, lab = p.partition(".")
            if agent in regions and lab in mission.region(regions[agent]).labels:
                out.add(p)
        return frozenset(out)

    names = list(plans)
    pre = {a: list(plans[a].prefix) for a in names}
    suf = {a: list(plans[a].suffix) for a in names}
    n, m = len(pre[names[0]]), len(suf[names[0]])
    u = [letter({a: pre[a][t] for a in names}) for t in range(n - 1)]
    v = [letter({a: suf[a][(t - 1) % m] for a in names}) for t in range(m)]
    return u, v


def measure(
    mission: Mission, plans: Mapping[str, Any], task: SoftTask, *, start: np.ndarray | None = None
) -> SoftVerdict:
    """The verdict of ``task`` on a plan (module docstring)."""
    buchi = translate(task.formula, location=task.location)
    u, v = plan_letters(mission, plans, buchi.aps)
    if start is not None:  # replanning: the current letter was read already
        u, v = (u[1:], v) if u else ([], v[1:] + v[:1])
    w = mission.planner.suffix_weight
    total, pre, cyc = lasso_violation(buchi, u, v, w, start=start)
    return SoftVerdict(task, float(total), float(pre), float(cyc))


# ------------------------------------------------------------------------------ the search
@dataclass(eq=False)
class _SoftSystem(System):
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


def _soft_ap(j: int, p: str) -> str:
    return f"soft{j}.{p}"


def soft_system(
    base: System, tasks_aps: Sequence[tuple[str, ...]], weight: float, buchi_aps: Sequence[str]
) -> _SoftSystem:
    """``base`` (prefixed propositions) with one flip column per soft task (module docstring)."""
    combos = [1 << len(a) for a in tasks_aps]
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
    soft_aps = {_soft_ap(j, p): (j, p) for j, aps in enumerate(tasks_aps) for p in aps}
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
        valuation = inv.reshape(-1).astype(np.int64)
    else:
        vals, valuation = [frozenset()], np.zeros(len(tuples), dtype=np.int64)
    return _SoftSystem(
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


def _start_mask(
    buchi: Buchi,
    mission: Mission,
    agents: Sequence[str],
    hist: Mapping[str, Sequence[str]],
    soft: Sequence[str],
) -> np.ndarray:
    """Büchi states after the executed word, its soft propositions free (past rounds are done:
    replanning minimises the violation of the rest)."""
    from ltlabs.logic.groups import history_letters

    letters = history_letters(mission, agents, hist, prefixed=True)
    free = _valuations(soft)
    free_set = set(soft)
    mask = np.zeros(buchi.num_states, dtype=bool)
    mask[buchi.init] = True
    for letter in letters:
        hard = frozenset(p for p in letter if p in buchi.aps and p not in free_set)
        step: np.ndarray = np.asarray(buchi.delta([hard | f for f in free]).any(axis=1))
        mask = np.asarray(step[mask].any(axis=0))
    return mask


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
    """The product a group with soft tasks plans on (module docstring, "Search")."""
    hard = _hard_formula(mission, agents)
    tasks_aps: list[tuple[str, ...]] = []
    renamed = []
    for j, t in enumerate(tasks):
        f = t.spot()
        aps = tuple(sorted(p.ap_name() for p in spot.atomic_prop_collect(f)))
        tasks_aps.append(aps)

        def ren(g: spot.formula, j: int = j) -> spot.formula:
            if g.kind() == spot.op_ap:
                return spot.formula.ap(_soft_ap(j, g.ap_name()))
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
        start = _start_mask(
            buchi,
            mission,
            agents,
            {a: history[a] for a in agents},
            [_soft_ap(j, p) for j, aps in enumerate(tasks_aps) for p in aps],
        )
    return build_product(system, buchi, start)


def _groups(mission: Mission, tasks: Sequence[SoftTask]) -> list[tuple[str, ...]]:
    """:func:`ltlabs.logic.groups.groups_of`, with the agents of each soft task merged too."""
    parts = [list(g) for g in groups_of(mission)]
    for t in tasks:
        who = set(t.agents(mission))
        if len(who) < 2:
            continue
        meet = [g for g in parts if who & set(g)]
        merged = [a for a in mission.agent_names if any(a in g for g in meet)]
        parts = [g for g in parts if g not in meet] + [merged]
    parts.sort(key=lambda g: mission.agent_names.index(g[0]))
    return [tuple(g) for g in parts]


def _plan_soft(
    mission: Mission,
    tasks: Sequence[SoftTask],
    d_bars: Mapping[str, float],
    tss: Mapping[str, TransitionSystem],
    hist: Mapping[str, Sequence[str]] | None,
    deadline: float,
    t0: float,
) -> TeamPlan | None:
    """The team plan of the objective, or None when the hard tasks allow none."""
    from ltlabs.planning.large import joint_count
    from ltlabs.planning.planner import EXACT_MAX_JOINT

    w = mission.planner.suffix_weight
    parts = _groups(mission, tasks)
    done: dict[tuple[str, ...], tuple[GroupPlan, list[SoftTask]]] = {}
    while True:
        for agents in parts:
            if agents in done:
                continue
            mine = [
                t
                for t in tasks
                if set(t.agents(mission)) <= set(agents)
                and (t.agents(mission) or agents == parts[0])
            ]
            if len(agents) > 1:
                n = joint_count(mission, agents, d_bars)
                if n > EXACT_MAX_JOINT:
                    raise LtlabsError(
                        f"soft tasks are planned on the group's product; the group "
                        f"{', '.join(agents)} has {n:,} feasible joint regions, more than "
                        f"{EXACT_MAX_JOINT:,} (EXACT_MAX_JOINT): split the group or drop its "
                        f"soft tasks"
                    )
            prod = soft_group_product(
                mission,
                agents,
                tss,
                d_bars,
                mine,
                history=None if hist is None else {a: hist[a] for a in agents},
                time_limit=max(1.0, deadline - time.perf_counter()),
            )
            res = solve(prod, w, exact=True, deadline=deadline)
            if res is None:
                return None
            res = dataclasses.replace(res, plans={a: res.plans[a] for a in agents})
            done[agents] = (group_plan(agents, prod, res, "product"), mine)
        groups = [done[g][0] for g in parts]
        pad = []
        for part in parts:
            texts = [mission.agent(a).task for a in part]
            if has_team_task(mission, part):
                texts.append(mission.team_task)
            texts += [t.text for t in done[part][1]]
            pad.append(all(stutter_invariant_text(x) for x in texts if x))
        plan = team_plan(mission, groups, pad, t0)
        try:
            try:
                check_placeable(mission, plan, d_bars)
            except PlacementError:
                if not any(pad):
                    raise
                plan = team_plan(mission, groups, [False] * len(groups), t0)
                check_placeable(mission, plan, d_bars)
        except PlacementError as exc:
            diag = exc.diagnosis
            crowd = {a for a, r in diag["targets"].items() if r == diag["region"]}
            meet = [g for g in parts if crowd & set(g)]
            if len(meet) < 2:
                raise
            merged = tuple(a for a in mission.agent_names if any(a in g for g in meet))
            parts = [g for g in parts if g not in meet] + [merged]
            parts.sort(key=lambda g: mission.agent_names.index(g[0]))
            continue
        return plan


def _with_soft(
    mission: Mission,
    plan: TeamPlan,
    tasks: Sequence[SoftTask],
    hist: Mapping[str, Sequence[str]] | None,
    **extra: Any,
) -> TeamPlan:
    """``plan`` with its objective as ``cost`` and its :class:`SoftResult`."""
    sw = mission.planner.soft_weight
    verdicts = []
    for t in tasks:
        start = None
        if hist is not None:
            b = translate(t.formula, location=t.location)
            who = t.agents(mission) or mission.agent_names[:1]
            start = _start_mask(b, mission, who, {a: hist[a] for a in who}, list(b.aps))
            start = start if start.any() else None
        verdicts.append(measure(mission, plan.agents, t, start=start))
    c = plan.cost
    vp = float(sum(v.prefix for v in verdicts))
    vc = float(sum(v.cycle for v in verdicts))
    cost = PlanCost(c.prefix + sw * vp, c.suffix + sw * vc, 0.0, c.suffix_weight)
    cost = dataclasses.replace(cost, total=cost.prefix + c.suffix_weight * cost.suffix)
    soft = SoftResult(sw, c, tuple(verdicts), **extra)
    return dataclasses.replace(plan, cost=cost, soft=soft)


def _systems(
    mission: Mission,
    d_bars: Mapping[str, float],
    start_regions: Mapping[str, str] | None,
    history: Mapping[str, Sequence[str]] | None,
) -> tuple[dict[str, TransitionSystem], dict[str, tuple[str, ...]] | None]:
    """Every agent's T_i, started in its current region, and the executed words (None without
    ``history``: with ``start_regions`` alone the tasks start afresh, the start letter counts)."""
    from ltlabs.planning.replan import validated_history

    hist = validated_history(mission, start_regions, history)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    if not hist:
        return tss, None
    tss = {a: (ts.starting_in(hist[a][-1]) if a in hist else ts) for a, ts in tss.items()}
    if history is None:
        return tss, None
    n = len(next(iter(hist.values())))
    return tss, {a: hist.get(a, (sorted(tss[a].initial)[0],) * n) for a in mission.agent_names}


def plan_mission_soft(
    mission: Mission,
    *,
    d_bars: Mapping[str, float] | None = None,
    start_regions: Mapping[str, str] | None = None,
    history: Mapping[str, Sequence[str]] | None = None,
    time_limit: float | None = None,
) -> TeamPlan:
    """:func:`ltlabs.planning.plan_mission` for a mission with soft tasks or
    ``on_infeasible: min-violation`` (module docstring); raises as it does otherwise."""
    from ltlabs.planning.planner import d_bars_of, plan_mission

    t0 = time.perf_counter()
    limit = mission.planner.time_limit if time_limit is None else float(time_limit)
    deadline = t0 + limit
    if d_bars is None:
        d_bars = d_bars_of(mission)
    kw: dict[str, Any] = {
        "d_bars": d_bars,
        "start_regions": start_regions,
        "history": history,
        "time_limit": limit,
    }
    try:
        if not has_soft(mission):
            return plan_mission(hard_only(mission), **kw)
        tss, hist = _systems(mission, d_bars, start_regions, history)
        tasks = soft_tasks(mission)
        plan = _plan_soft(mission, tasks, d_bars, tss, hist, deadline, t0)
        if plan is None:  # no plan satisfies the hard tasks: today's planner says why
            plan_mission(hard_only(mission), **kw)
            raise PlanningError(
                "no plan satisfies the hard tasks together with the soft tasks' groups"
            )
        return _with_soft(mission, plan, tasks, hist)
    except (UnsatisfiableError, InfeasibleError) as exc:
        if mission.planner.on_infeasible != "min-violation":
            raise
        relaxed = _relaxed(mission)
        tasks = soft_tasks(mission, relax_hard=True)
        tss, hist = _systems(mission, d_bars, start_regions, history)
        plan = _plan_soft(relaxed, tasks, d_bars, tss, hist, deadline, t0)
        if plan is None:
            raise
        return _with_soft(
            relaxed, plan, tasks, hist, relaxed=True, reason=str(exc), status=exc.status
        )


#: Exit code of ``ltlabs plan`` for a plan that violates hard tasks (``min-violation``).
RELAXED_EXIT = 4


def relaxed_exit(plan: TeamPlan, *, note_exit: bool = True) -> int:
    """0, or :data:`RELAXED_EXIT` (after a warning on stderr, saying the exit code when
    ``note_exit``) when the plan relaxed hard tasks."""
    import sys

    soft = getattr(plan, "soft", None)
    if soft is None or not soft.relaxed:
        return 0
    print(
        f"ltlabs: WARNING: no plan satisfies the hard tasks ({soft.status}); this plan treats "
        "them as soft (planner.on_infeasible: min-violation) and violates "
        + ", ".join(
            f"{v.task.location} by {v.violation:g}"
            for v in soft.verdicts
            if v.task.kind == "hard" and not v.satisfied
        )
        + (f" (exit {RELAXED_EXIT})" if note_exit else ""),
        file=sys.stderr,
    )
    return RELAXED_EXIT


def soft_lines(plan: TeamPlan) -> list[str]:
    """The lines ``ltlabs plan`` and ``ltlabs run`` print for a plan with soft tasks."""
    soft = getattr(plan, "soft", None)
    if soft is None:
        return []
    c = soft.plan_cost
    out = []
    if soft.relaxed:
        out.append(
            f"WARNING: the hard tasks are {soft.status}; planned with them treated as soft "
            f"(planner.on_infeasible: min-violation): {soft.reason}"
        )
    for v in soft.verdicts:
        what = "hard (relaxed)" if v.task.kind == "hard" else "soft"
        if v.satisfied:
            out.append(f"{v.task.subject}: {what}: satisfied  ({v.task.text})")
        else:
            out.append(
                f"{v.task.subject}: {what}: violated, violation {v.violation:g} = "
                f"{v.prefix:g} prefix flips + {c.suffix_weight:g} × {v.cycle:g} cycle flips "
                f"({v.task.text})"
            )
    out.append(
        f"objective: plan cost {c.total:.3f} + soft_weight {soft.weight:g} × violation "
        f"{soft.violation:g} = {plan.cost.total:.3f}"
    )
    return out


__all__ = [
    "MAX_EDIT_COMBINATIONS",
    "SoftResult",
    "SoftTask",
    "SoftVerdict",
    "has_soft",
    "lasso_violation",
    "measure",
    "plan_letters",
    "plan_mission_soft",
    "relaxed_exit",
    "soft_lines",
    "soft_system",
    "soft_tasks",
    "takes_over",
]
