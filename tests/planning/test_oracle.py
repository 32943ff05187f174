"""Every planner path against an independent brute force on random small missions (issue 16).

The oracle shares no code with the planner beyond Spot's translator and ``place_round``:

- its own round test: the existence test of Definition 1 written out for these regions
  (:func:`_pair_ok`) for every must-stay pair, plus ``place_round`` on the whole team;
- its own Büchi acceptance: each agent's task and the team task translated separately by
  ``spot.translate`` (no conjunction, no degeneralization), edges evaluated on BDD letters, and
  u · v^ω accepted iff a lap graph over (state, position in v) has a reachable accepting cycle;
- its own search: Dijkstra over (joint region, subset of states of every automaton) for the
  prefix — every prefix length — and every joint cycle of up to :data:`MAX_CYCLE` rounds.

So ``best`` is the cost of a valid team lasso (an upper bound of the optimum). On every mission
and every path (product search; anytime search forced; exact pass starved of budget) the
planner must give 0 bounds above ``best``, 0 "exact" plans costing more than ``best``, 0 invalid
plans (the oracle re-checks words, rounds and cost), and no "no plan" when ``best`` is finite.
Missions: 2–3 agents on 3 regions with random labels; tasks with negations, ``X``, ``U``; team
tasks; stay cost 0 or 0.5; must-stay chains, a must-stay cycle, and several independent groups.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random

import pytest
import spot
from spot import buddy

import ltlabs.planning.exact as exact_mod
import ltlabs.planning.planner as planner
from ltlabs.abstraction.placement import place_round
from ltlabs.errors import PlanningError
from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

D_BAR = 1.0
RADIUS = 2.5
EPS, MARGIN = 0.25, 0.1  # controller.epsilon and planner.connectivity_margin defaults
CENTRES = {"a": (0.0, 0.0), "b": (7.0, 0.0), "c": (3.0, 9.0)}
#: Longest joint cycle the oracle enumerates, by team size.
MAX_CYCLE = {2: 4, 3: 3}
N_MISSIONS = int(__import__("os").environ.get("ORACLE_N", "110"))

TASKS = [
    "GF p",
    "GF p & GF q",
    "F r",
    "G !r & GF q",
    "F(p & X q)",
    "GF(q & X p)",
    "p U q",
    "G(p -> X !p) & GF p",
    "FG r",
    "!p U r",
    "GF p & G(q -> X r)",
    "X X q",
    "GF(p | r) & F !p",
    None,
]
TEAM_TASKS = [
    "F(r0.p & r1.q)",
    "GF(r0.q & r1.q)",
    "G !(r0.r & r1.r) & GF r1.r",
    "GF r0.p & G(r1.p -> X r1.q)",
]


def _pair_ok(ri: str, rj: str, d_con: float) -> bool:
    """Existence test: goal bases (discs of radius ρ = r − d̄ − ε about the centres) exist that
    are at least 2 d̄ apart and within d_con − margin."""
    rho = RADIUS - D_BAR - EPS
    dist = math.dist(CENTRES[ri], CENTRES[rj])
    return (
        dist - 2 * rho <= d_con - MARGIN
        and dist + 2 * rho >= 2 * D_BAR
        and 2 * D_BAR <= d_con - MARGIN
    )


class _Aut:
    """One Spot automaton, read on the oracle's letters (sets of true propositions)."""

    def __init__(self, text: str):
        self.aut = spot.translate(spot.formula(text), "Buchi", "sbacc")
        self.acc = {q for q in range(self.aut.num_states()) if self.aut.state_is_accepting(q)}
        self.init = self.aut.get_init_state_number()
        self._memo: dict[tuple[int, frozenset[str]], frozenset[int]] = {}

    def succ(self, q: int, letter: frozenset[str]) -> frozenset[int]:
        key = (q, letter)
        if key not in self._memo:
            d = self.aut.get_dict()
            v = buddy.bddtrue
            for ap in self.aut.ap():
                var = buddy.bdd_ithvar(d.varnum(ap))
                v &= var if ap.ap_name() in letter else buddy.bdd_not(var)
            self._memo[key] = frozenset(
                e.dst for e in self.aut.out(q) if (e.cond & v) != buddy.bddfalse
            )
        return self._memo[key]

    def step(self, qs: frozenset[int], letter: frozenset[str]) -> frozenset[int]:
        return frozenset(itertools.chain.from_iterable(self.succ(q, letter) for q in qs))

    def cycle_accepted(self, qs: frozenset[int], cycle: tuple[frozenset[str], ...]) -> bool:
        """Whether cycle^ω is accepted from some state of qs: a reachable cycle of the lap graph
        (state, position) through a node entered in an accepting state."""
        n = len(cycle)
        start = [(q, 0) for q in qs]
        seen = set(start)
        stack = list(start)
        edges: dict[tuple[int, int], list[tuple[int, int]]] = {}
        while stack:
            q, i = stack.pop()
            out = [(q2, (i + 1) % n) for q2 in self.succ(q, cycle[i])]
            edges[(q, i)] = out
            for x in out:
                if x not in seen:
                    seen.add(x)
                    stack.append(x)
        for x in seen:
            if x[0] not in self.acc:
                continue
            # does x reach itself?
            todo, got = list(edges.get(x, [])), set()
            while todo:
                y = todo.pop()
                if y == x:
                    return True
                if y not in got:
                    got.add(y)
                    todo.extend(edges.get(y, []))
        return False

    def accepts(self, prefix: list[frozenset[str]], cycle: list[frozenset[str]]) -> bool:
        qs = frozenset({self.init})
        for letter in prefix:
            qs = self.step(qs, letter)
        return self.cycle_accepted(qs, tuple(cycle))


def _mission(rng: random.Random) -> tuple[Mission, dict]:
    n = rng.choice((2, 2, 3, 3))
    names = [f"r{i}" for i in range(n)]
    props = ["p", "q", "r"]
    # every proposition holds in one or two regions, so most tasks can be met
    where = {p: rng.sample(sorted(CENTRES), rng.choice((1, 1, 2))) for p in props}
    labels = {k: frozenset(p for p in props if k in where[p]) for k in CENTRES}
    regions = tuple(Region(k, c, RADIUS, labels[k]) for k, c in CENTRES.items())
    shape = rng.choice(("none", "chain", "chain", "pair+one", "cycle"))
    if shape == "cycle" and n < 3:
        shape = "chain"
    conn: dict[str, tuple[str, ...]] = {a: () for a in names}
    if shape == "chain":
        conn = {a: ((names[i + 1],) if i + 1 < n else ()) for i, a in enumerate(names)}
    elif shape == "pair+one":
        conn["r0"] = ("r1",)
    elif shape == "cycle":
        conn = {a: (names[(i + 1) % n],) for i, a in enumerate(names)}
    d_con = rng.choice((6.0, 8.0, 12.0))
    tasks = [rng.choice(TASKS) for _ in names]
    if all(t is None for t in tasks):
        tasks[0] = "GF p"
    team = rng.choice(TEAM_TASKS) if rng.random() < 0.25 else None
    stay = rng.choice((0.0, 0.0, 0.5))
    w = rng.choice((1.0, 3.0))
    starts = [rng.choice("abc") for _ in names]
    agents = tuple(
        AgentSpec(a, RobotSpec(), CENTRES[s], (0.0,), d_con, conn[a], t)
        for a, s, t in zip(names, starts, tasks, strict=True)
    )
    m = Mission(
        "oracle",
        Workspace(30.0, 2),
        regions,
        agents,
        team_task=team,
        planner=PlannerOptions(suffix_weight=w, stay_cost=stay, time_limit=60.0),
    )
    info = {"names": names, "labels": labels, "starts": tuple(starts), "d_con": d_con}
    info.update(tasks=tasks, team=team, stay=stay, w=w, shape=shape)
    return m, info


class _Oracle:
    def __init__(self, m: Mission, info: dict):
        self.m, self.info = m, info
        self.names = info["names"]
        self.pairs = list(m.connectivity_pairs)
        self.auts: list[tuple[int | None, _Aut]] = []  # (agent index or None = team, automaton)
        for i, t in enumerate(info["tasks"]):
            if t:
                self.auts.append((i, _Aut(t)))
        if info["team"]:
            self.auts.append((None, _Aut(info["team"])))
        self._placed: dict[tuple[str, ...], bool] = {}

    def round_end_ok(self, t: tuple[str, ...]) -> bool:
        if t not in self._placed:
            idx = {a: k for k, a in enumerate(self.names)}
            ok = all(_pair_ok(t[idx[i]], t[idx[j]], self.info["d_con"]) for i, j in self.pairs)
            if ok:
                targets = dict(zip(self.names, t, strict=True))
                ok = place_round(self.m, dict.fromkeys(self.names, D_BAR), targets).ok
            self._placed[t] = ok
        return self._placed[t]

    def step_cost(self, x: tuple[str, ...], y: tuple[str, ...]) -> float:
        return sum(
            self.info["stay"] if u == v else math.dist(CENTRES[u], CENTRES[v])
            for u, v in zip(x, y, strict=True)
        )

    def letter(self, comp: int | None, t: tuple[str, ...]) -> frozenset[str]:
        lab = self.info["labels"]
        if comp is not None:
            return lab[t[comp]]
        return frozenset(f"{a}.{p}" for a, r in zip(self.names, t, strict=True) for p in lab[r])

    def best(self) -> float:
        """Least cost of a valid team lasso with a cycle of ≤ MAX_CYCLE rounds, any prefix."""
        joint = [
            t for t in itertools.product("abc", repeat=len(self.names)) if self.round_end_ok(t)
        ]
        w = self.info["w"]
        s0 = self.info["starts"]
        first = tuple(a.step(frozenset({a.init}), self.letter(c, s0)) for c, a in self.auts)
        dist: dict[tuple[tuple[str, ...], tuple[frozenset[int], ...]], float] = {}
        heap = [(0.0, s0, first)]
        while heap:
            d, t, qs = heapq.heappop(heap)
            if (t, qs) in dist:
                continue
            dist[(t, qs)] = d
            for u in joint:
                nq = tuple(
                    a.step(q, self.letter(c, u)) for (c, a), q in zip(self.auts, qs, strict=True)
                )
                if any(not q for q in nq) or (u, nq) in dist:
                    continue
                heapq.heappush(heap, (d + self.step_cost(t, u), u, nq))
        best = math.inf
        by_end: dict[tuple[str, ...], list[tuple[float, tuple[frozenset[int], ...]]]] = {}
        for (t, qs), d in dist.items():
            if t in joint or t == s0:
                by_end.setdefault(t, []).append((d, qs))
        memo: dict[tuple[int, tuple[frozenset[str], ...], frozenset[int]], bool] = {}
        for n_c in range(1, MAX_CYCLE[len(self.names)] + 1):
            for mid in itertools.product(joint, repeat=n_c - 1):
                for end, entries in by_end.items():
                    if end not in joint:
                        continue  # the cycle's last round ends there
                    cyc = [*mid, end]
                    c_cost = sum(self.step_cost(x, y) for x, y in itertools.pairwise([end, *cyc]))
                    for d, qs in entries:
                        total = d + w * c_cost
                        if total >= best - 1e-9:
                            continue
                        ok = True
                        for k, ((c, a), q) in enumerate(zip(self.auts, qs, strict=True)):
                            word = tuple(self.letter(c, x) for x in cyc)
                            key = (k, word, q)
                            if key not in memo:
                                memo[key] = a.cycle_accepted(q, word)
                            if not memo[key]:
                                ok = False
                                break
                        if ok:
                            best = total
        return best

    def check_plan(self, plan) -> None:
        """The plan is a valid team lasso and its cost is what it says."""
        states = plan.states()
        n_p = plan.num_prefix_rounds
        rows = [tuple(st[a] for a in self.names) for st in states]
        assert rows[0] == self.info["starts"], "the plan starts elsewhere"
        for t in rows[1:]:
            assert self.round_end_ok(t), f"round ending in {t} is not feasible or placeable"
        pre, cyc = rows[: n_p + 1], rows[n_p + 1 :]
        assert cyc[-1] == pre[-1], "the lasso does not close"
        for c, a in self.auts:
            wp = [self.letter(c, t) for t in pre]
            wc = [self.letter(c, t) for t in cyc]
            assert a.accepts(wp, wc), f"word of {'the team' if c is None else self.names[c]}"
        cost_p = sum(self.step_cost(x, y) for x, y in itertools.pairwise(pre))
        cost_s = sum(self.step_cost(x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
        total = cost_p + self.info["w"] * cost_s
        assert plan.cost.total == pytest.approx(total, abs=1e-6), (
            "the stated cost is not the plan's"
        )


PATHS = ("product", "anytime", "budget")


def _plan(m: Mission, path: str, monkeypatch):
    with monkeypatch.context() as mp:
        if path == "anytime":
            mp.setattr(planner, "EXACT_MAX_JOINT", 0)  # coupled groups without a team task
        if path == "budget":
            mp.setattr(exact_mod, "MAX_EXPANDED", 3)
            mp.setattr(exact_mod, "MAX_SCANNED", 10)
        return planner.plan_mission(m, d_bars=dict.fromkeys(m.agent_names, D_BAR))


@pytest.mark.slow
def test_every_planner_path_against_the_brute_force(monkeypatch):
    rng = random.Random(16)
    tally = dict.fromkeys(
        ["missions", "satisfiable", "plans", "exact", "anytime", "bounded", "aligned", "no plan"],
        0,
    )
    features = dict.fromkeys(["team", "X", "negation", "stay", "cycle", "groups"], 0)
    for _ in range(N_MISSIONS):
        m, info = _mission(rng)
        oracle = _Oracle(m, info)
        best = oracle.best()
        tally["missions"] += 1
        tally["satisfiable"] += math.isfinite(best)
        texts = [t for t in [*info["tasks"], info["team"]] if t]
        features["team"] += info["team"] is not None
        features["X"] += any("X" in t for t in texts)
        features["negation"] += any("!" in t for t in texts)
        features["stay"] += info["stay"] > 0
        features["cycle"] += info["shape"] == "cycle"
        features["groups"] += len(planner.groups_of(m)) > 1
        for path in PATHS:
            where = f"{path} path on {info}"
            try:
                plan = _plan(m, path, monkeypatch)
            except PlanningError as exc:
                assert not math.isfinite(best), f"'no plan' ({exc}) but {best:.3f}: {where}"
                tally["no plan"] += 1
                continue
            tally["plans"] += 1
            oracle.check_plan(plan)
            assert plan.lower_bound <= best + 1e-6, f"bound {plan.lower_bound} > {best}: {where}"
            assert plan.lower_bound <= plan.cost.total + 1e-6
            if plan.optimality == "exact":
                tally["exact"] += 1
                assert plan.cost.total <= best + 1e-6, (
                    f"'exact' {plan.cost.total} > {best}: {where}"
                )
                assert plan.gap == 0
            else:
                tally["bounded"] += 1
            tally["anytime"] += any(g.method == "anytime" for g in plan.groups)
            tally["aligned"] += plan.alignment_cost > 0
    print(tally, features)
    # the sample exercises what it claims to
    assert tally["satisfiable"] >= 60 and tally["exact"] >= 100 and tally["bounded"] >= 20, tally
    assert tally["anytime"] >= 15, tally
    assert min(features.values()) >= 5, features
