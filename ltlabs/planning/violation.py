"""The violation of a soft task by a plan's lasso (definition in :mod:`ltlabs.planning.soft`):
the fewest proposition flips, prefix once and cycle once per lap weighted by ``suffix_weight``,
that make the plan's word satisfy the task, computed by a lap-relation DP independent of the
search.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ltlabs.errors import LtlabsError
from ltlabs.logic.buchi import Buchi, translate
from ltlabs.logic.groups import history_letters
from ltlabs.planning.soft_tasks import SoftTask, SoftVerdict
from ltlabs.spec.model import Mission

#: Most lap relations the measure's DP keeps per round of a cycle.
MAX_LAP_RELATIONS = 200_000

#: A lap relation (R, A) of an edited cycle, by its bytes: (least flips, R, A).
_Layer = dict[tuple[bytes, bytes], tuple[float, np.ndarray, np.ndarray]]


def _closure(r: np.ndarray) -> np.ndarray:
    c: np.ndarray = r | np.eye(r.shape[0], dtype=bool)
    while True:
        n: np.ndarray = (c.astype(np.uint8) @ c.astype(np.uint8)) > 0
        if (n == c).all():
            return c
        c = n


def valuations(aps: Sequence[str]) -> list[frozenset[str]]:
    """Every subset of ``aps``, in the order of :func:`itertools.product` over (False, True)."""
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
    (:mod:`ltlabs.planning.soft`), letters over ``buchi.aps``. ``start``: a mask of Büchi states
    to read from instead of q0 (replanning).

    Prefix: min flips to reach each state (one pass per letter over the 2^|AP| edited letters).
    Cycle: lap relations (R, A) of the edited cycle, as in :mod:`ltlabs.planning.exact`, with the
    least flips per relation; v'^ω is accepted from q iff q reaches, in R, a cycle through an
    A pair.
    """
    if not cycle:
        raise ValueError("an ω-word needs a non-empty cycle")
    aps = buchi.aps
    vals = valuations(aps)
    delta = buchi.delta(vals).astype(np.uint8)  # (Q, V, Q)
    bits = np.array([[p in v for p in aps] for v in vals], dtype=bool).reshape(len(vals), -1)

    def flips(letter: frozenset[str]) -> np.ndarray:
        own = np.array([p in letter for p in aps], dtype=bool)
        out: np.ndarray = (bits != own[None, :]).sum(axis=1).astype(float)
        return out

    d = np.full(buchi.num_states, np.inf)
    if start is None:
        d[buchi.init] = 0.0
    else:
        d[np.asarray(start, dtype=bool)] = 0.0
    for letter in prefix:
        d = _prefix_step(d, delta, flips(letter))
    eye = np.eye(buchi.num_states, dtype=bool)
    layer: _Layer = {(eye.tobytes(), np.zeros_like(eye).tobytes()): (0.0, eye, np.zeros_like(eye))}
    for letter in cycle:
        layer = _lap_step(layer, delta, buchi.accepting, flips(letter), buchi.formula)
    return _best_lasso(layer, d, suffix_weight)


def _prefix_step(d: np.ndarray, delta: np.ndarray, fl: np.ndarray) -> np.ndarray:
    """Least flips to each state after one more letter (``fl``: flips of each edited letter)."""
    nd = np.full(len(d), np.inf)
    for q in np.flatnonzero(np.isfinite(d)).tolist():
        for vi in range(delta.shape[1]):
            tgt = delta[q, vi] > 0
            nd[tgt] = np.minimum(nd[tgt], d[q] + fl[vi])
    return nd


def _lap_step(
    layer: _Layer, delta: np.ndarray, acc: np.ndarray, fl: np.ndarray, formula: str
) -> _Layer:
    """The lap relations after one more letter of the cycle, each with its least flips."""
    nxt: _Layer = {}
    for c, r, a in layer.values():
        ru, au = r.astype(np.uint8), a.astype(np.uint8)
        for vi in range(delta.shape[1]):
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
            f"measuring the violation of {formula!r}: {len(nxt):,} lap relations, "
            f"more than {MAX_LAP_RELATIONS:,} (MAX_LAP_RELATIONS); use a smaller soft task"
        )
    return nxt


def _best_lasso(layer: _Layer, d: np.ndarray, suffix_weight: float) -> tuple[float, float, float]:
    """(violation, prefix flips, cycle flips) of the cheapest accepted edit: prefix flips to a
    state from which the lap relation's cycle is accepted, plus the weighted cycle flips."""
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
    """(u, v) of :mod:`ltlabs.planning.soft` for a plan (``agent -> AgentPlan``), letters over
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
    """The verdict of ``task`` on a plan (:mod:`ltlabs.planning.soft`)."""
    buchi = translate(task.formula, location=task.location)
    u, v = plan_letters(mission, plans, buchi.aps)
    if start is not None:  # replanning: the current letter was read already
        u, v = (u[1:], v) if u else ([], v[1:] + v[:1])
    w = mission.planner.suffix_weight
    total, pre, cyc = lasso_violation(buchi, u, v, w, start=start)
    return SoftVerdict(task, float(total), float(pre), float(cyc))


def start_mask(
    buchi: Buchi,
    mission: Mission,
    agents: Sequence[str],
    hist: Mapping[str, Sequence[str]],
    soft: Sequence[str],
) -> np.ndarray:
    """Büchi states after the executed word, its soft propositions free (past rounds are done:
    replanning minimises the violation of the rest)."""
    letters = history_letters(mission, agents, hist, prefixed=True)
    free = valuations(soft)
    free_set = set(soft)
    mask = np.zeros(buchi.num_states, dtype=bool)
    mask[buchi.init] = True
    for letter in letters:
        hard = frozenset(p for p in letter if p in buchi.aps and p not in free_set)
        step: np.ndarray = np.asarray(buchi.delta([hard | f for f in free]).any(axis=1))
        mask = np.asarray(step[mask].any(axis=0))
    return mask


__all__ = [
    "MAX_LAP_RELATIONS",
    "lasso_violation",
    "measure",
    "plan_letters",
    "start_mask",
    "valuations",
]
