"""Soft tasks (ltlabs.planning.soft) against an independent brute force.

The oracle shares no code with the planner: it enumerates every region lasso up to a length,
decides the hard tasks with ``spot.translate`` + ``parse_word`` + ``intersects``, and measures a
soft task's violation by enumerating the edited words (sets of (position, proposition) flips, in
order of their count) until Spot accepts one: the definition of the module docstring, prefix
flips once, cycle flips per lap × suffix_weight.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import spot

from ltlabs.abstraction.placement import place_round
from ltlabs.errors import InfeasibleError, LtlabsError, SpecError, UnsatisfiableError
from ltlabs.logic.buchi import translate
from ltlabs.planning import d_bars_of, plan_mission
from ltlabs.planning.soft import lasso_violation
from ltlabs.spec import parse_mission

# ------------------------------------------------------------------------------ the oracle
_AUT: dict[str, spot.twa_graph] = {}


def _aut(text: str) -> spot.twa_graph:
    if text not in _AUT:
        _AUT[text] = spot.translate(spot.formula(text), "Buchi", "sbacc")
    return _AUT[text]


def spot_accepts(text: str, u: list[frozenset], v: list[frozenset]) -> bool:
    aut = _aut(text)
    aps = [p.ap_name() for p in aut.ap()]

    def letter(x: frozenset) -> str:
        if not aps:
            return "1"
        return " & ".join(f'"{p}"' if p in x else f'!"{p}"' for p in aps)

    pre = "; ".join(letter(x) for x in u)
    cyc = "cycle{" + "; ".join(letter(x) for x in v) + "}"
    word = spot.parse_word(f"{pre}; {cyc}" if pre else cyc, aut.get_dict())
    return bool(aut.intersects(word.as_automaton()))


def brute_violation(text: str, u: list[frozenset], v: list[frozenset], w: float) -> float:
    """min H(u, u') + w · H(v, v') over edited words accepted by Spot (flip sets by size)."""
    aps = sorted(p.ap_name() for p in spot.atomic_prop_collect(spot.formula(text)))
    slots = [(t, p) for t in range(len(u) + len(v)) for p in aps]
    best = math.inf
    for k in range(len(slots) + 1):
        if k * min(1.0, w) >= best:
            break
        for flips in itertools.combinations(slots, k):
            cost = sum(1.0 if t < len(u) else w for t, _ in flips)
            if cost >= best:
                continue
            word = [set(x) for x in [*u, *v]]
            for t, p in flips:
                word[t] ^= {p}
            fz = [frozenset(x) for x in word]
            if spot_accepts(text, fz[: len(u)], fz[len(u) :]):
                best = cost
    return best


def lasso_words(mission, seq_pre, seq_cyc, props_of):
    """(u, v): the letters of prefix[0 … n−2] and of one lap (cycle[−1], cycle[0 … m−2])."""
    u = [props_of(x) for x in seq_pre[:-1]]
    v = [props_of(x) for x in [seq_cyc[-1], *seq_cyc[:-1]]]
    return u, v


def dist(mission, a: str, b: str) -> float:
    if a == b:
        return mission.planner.stay_cost
    return float(np.linalg.norm(np.subtract(mission.region(a).center, mission.region(b).center)))


# ------------------------------------------------------------------------------ one agent
def one_agent(task: str, soft: str, *, w: float = 1.0, sw: float = 1000.0):
    return parse_mission(
        {
            "workspace": {"radius": 20.0},
            "regions": {
                "ra": {"center": [0, 0], "radius": 2, "labels": ["a"]},
                "rb": {"center": [6, 0], "radius": 2, "labels": ["b"]},
                "rab": {"center": [0, 7], "radius": 2, "labels": ["a", "b"]},
                "rn": {"center": [6, 7], "radius": 2},
            },
            "agents": {
                "r": {
                    "start": {"base": [0, 0], "joints": [0.0]},
                    "sensing_radius": 4,
                    "task": task,
                    "soft_task": soft,
                }
            },
            "planner": {"suffix_weight": w, "soft_weight": sw},
        },
        source="t.yaml",
    )


def oracle_one(m, max_pre: int = 2, max_cyc: int = 3):
    a = m.agents[0]
    names = m.region_names
    w, sw = m.planner.suffix_weight, m.planner.soft_weight

    def props(r):
        return frozenset(m.region(r).labels)

    memo: dict = {}
    best_obj, best_viol, sat = math.inf, math.inf, False
    for p in range(max_pre + 1):
        for mid in itertools.product(names, repeat=p):
            pre = ["ra", *mid]
            for n in range(1, max_cyc + 1):
                for cyc in itertools.product(names, repeat=n):
                    if cyc[-1] != pre[-1]:
                        continue
                    u, v = lasso_words(m, pre, cyc, props)
                    if not spot_accepts(a.task, u, v):
                        continue
                    key = (tuple(u), tuple(v))
                    if key not in memo:
                        memo[key] = brute_violation(a.soft_task, u, v, w)
                    viol = memo[key]
                    cost = sum(dist(m, x, y) for x, y in itertools.pairwise(pre))
                    cost += w * sum(dist(m, x, y) for x, y in itertools.pairwise([pre[-1], *cyc]))
                    best_obj = min(best_obj, cost + sw * viol)
                    best_viol = min(best_viol, viol)
                    sat |= viol == 0
    return best_obj, best_viol, sat


def check_plan_one(m, plan):
    """The plan against the oracle: hard task by Spot, its violation and objective measured
    independently; returns (objective, violation) of the plan."""
    a = m.agents[0]
    ap = plan.agents[a.name]
    w, sw = m.planner.suffix_weight, m.planner.soft_weight
    u, v = lasso_words(m, list(ap.prefix), list(ap.suffix), lambda r: frozenset(m.region(r).labels))
    assert spot_accepts(a.task, u, v), "the plan violates the hard task"
    viol = brute_violation(a.soft_task, u, v, w)
    (verdict,) = plan.soft.verdicts
    assert verdict.violation == pytest.approx(viol, abs=1e-9)
    assert verdict.satisfied == (viol == 0) == spot_accepts(a.soft_task, u, v)
    cost = sum(dist(m, x, y) for x, y in itertools.pairwise(ap.prefix))
    cost += w * sum(dist(m, x, y) for x, y in itertools.pairwise([ap.prefix[-1], *ap.suffix]))
    assert plan.soft.plan_cost.total == pytest.approx(cost, abs=1e-6)
    assert plan.cost.total == pytest.approx(cost + sw * viol, abs=1e-6)
    return plan.cost.total, viol


CASES = [
    ("GF a", "G !b"),  # satisfiable together: stay in ra
    ("GF b", "G !b"),  # violated once per lap
    ("GF a & GF b", "G !(a & b)"),  # ra, rb alternate: satisfied
    ("F (a & b)", "G a"),  # rab has a: satisfied (ra → rab)
    ("GF rn", "G a"),  # every visit of rn breaks G a: one flip per lap
    ("F G b", "GF a"),  # rab has both: satisfied in rab
    ("GF b & GF rn", "G (b -> X !b)"),
    ("F b", "X X a"),  # the prefix: one flip, or wait in place
    pytest.param("GF rn", "F G b & GF a", marks=pytest.mark.slow),  # several flips per lap
]


@pytest.mark.parametrize(("task", "soft"), CASES)
def test_one_agent_matches_the_brute_force(task, soft):
    m = one_agent(task, soft)
    plan = plan_mission(m)
    obj, viol = check_plan_one(m, plan)
    best_obj, best_viol, sat = oracle_one(m, max_pre=3 if "X" in soft else 2)
    assert plan.optimality == "exact"
    assert obj == pytest.approx(best_obj, abs=1e-6)  # no enumerated lasso is better
    assert viol == best_viol  # soft_weight 1000 ≫ every cost here: minimum violation
    assert (viol == 0) == sat  # satisfied whenever a plan satisfying both exists


def test_weight_trades_violation_for_cost():
    """With a small soft_weight a cheap violation beats an expensive satisfying plan, and the
    objective is still the brute-force optimum."""
    for sw, expect_sat in ((1000.0, True), (0.5, False)):
        m = one_agent("GF b", "G (b -> F rn)", sw=sw)  # satisfying costs a trip to rn
        plan = plan_mission(m)
        obj, viol = check_plan_one(m, plan)
        best_obj, _, _ = oracle_one(m)
        assert obj == pytest.approx(best_obj, abs=1e-6)
        assert (viol == 0) == expect_sat


@pytest.mark.slow
def test_random_formulas_match_the_brute_force():
    """spot.randltl hard and soft tasks over a, b, rn: 12 pairs with a plan, soft tasks over one
    or two propositions that are not valid (some are then violated, some satisfied)."""
    gen = spot.randltl(["a", "b", "rn"], seed=17, tree_size=9, output="ltl")
    done, violated = 0, 0
    for f in gen:
        if done == 12:
            break
        g = next(gen)
        task, soft = str(f), str(g)
        n_aps = len(spot.atomic_prop_collect(g))
        if _aut(soft).is_empty() or _aut(f"!({soft})").is_empty() or not 1 <= n_aps <= 2:
            continue
        m = one_agent(task, soft)
        best_obj, best_viol, sat = oracle_one(m, max_pre=2, max_cyc=2)
        try:
            plan = plan_mission(m)
        except UnsatisfiableError:
            assert best_obj == math.inf, (task, soft)
            continue
        obj, viol = check_plan_one(m, plan)
        assert obj <= best_obj + 1e-6, (task, soft)
        assert viol <= best_viol, (task, soft)
        if sat:
            assert viol == 0, (task, soft)
        done += 1
        violated += viol > 0
    assert done == 12 and violated >= 2, (done, violated)


# ------------------------------------------------------------------------------ the measure
def test_measure_dp_matches_edit_enumeration():
    """lasso_violation (lap-relation DP) against the enumeration of edited words, random words
    and formulas, suffix_weight 1 and 2.5."""
    rng = np.random.default_rng(3)
    gen = spot.randltl(["p", "q"], seed=5, tree_size=7, output="ltl")
    letters = [frozenset(), frozenset({"p"}), frozenset({"q"}), frozenset({"p", "q"})]
    n = 0
    for f in gen:
        if n == 25:
            break
        text = str(f)
        if _aut(text).is_empty():
            continue
        b = translate(text)
        for w in (1.0, 2.5):
            u = [letters[i] for i in rng.integers(0, 4, rng.integers(0, 3))]
            v = [letters[i] for i in rng.integers(0, 4, rng.integers(1, 3))]
            uu = [frozenset(x & set(b.aps)) for x in u]
            vv = [frozenset(x & set(b.aps)) for x in v]
            got = lasso_violation(b, uu, vv, w)[0]
            assert got == pytest.approx(brute_violation(text, uu, vv, w)), (text, u, v, w)
        n += 1
    assert n == 25


# ------------------------------------------------------------------------------ two agents
def two_agents(t1, t2, s1, s2, team_soft, *, connected=False, sensing=30.0):
    agents = {
        "r1": {
            "start": {"base": [0, 0], "joints": [3.14159]},
            "sensing_radius": sensing,
            "task": t1,
            "soft_task": s1,
        },
        "r2": {
            "start": {"base": [7, 0], "joints": [0.0]},
            "sensing_radius": sensing,
            "task": t2,
            "soft_task": s2,
        },
    }
    if connected:
        agents["r1"]["connected_to"] = ["r2"]
    return parse_mission(
        {
            "workspace": {"radius": 30.0},
            "regions": {
                "x": {"center": [0, 0], "radius": 3},
                "y": {"center": [7, 0], "radius": 3},
                "z": {"center": [0, 8], "radius": 3},
            },
            "agents": agents,
            "team_soft_task": team_soft,
            "planner": {"suffix_weight": 1.0, "soft_weight": 1000.0},
        },
        source="t2.yaml",
    )


def oracle_two(m, max_pre: int = 1, max_cyc: int = 2):
    d = d_bars_of(m)
    names = m.region_names
    agents = m.agent_names
    w, sw = m.planner.suffix_weight, m.planner.soft_weight
    pairs = list(m.connectivity_pairs)
    ok = {
        j: place_round(m, d, dict(zip(agents, j, strict=True)), pairs=pairs).ok
        for j in itertools.product(names, repeat=2)
    }
    joints = [j for j in ok if ok[j]]
    start = ("x", "y")
    soft = [(f"{a.name}.", a.soft_task, a.name) for a in m.agents] + [("", m.team_soft_task, None)]

    def props(j, prefix_agent):
        if prefix_agent is None:  # team vocabulary agent.label
            return frozenset(
                f"{a}.{lab}" for a, r in zip(agents, j, strict=True) for lab in m.region(r).labels
            )
        return frozenset(m.region(j[agents.index(prefix_agent)]).labels)

    best = math.inf
    for p in range(max_pre + 1):
        for mid in itertools.product(joints, repeat=p):
            pre = [start, *mid]
            for n in range(1, max_cyc + 1):
                for cyc in itertools.product(joints, repeat=n):
                    if cyc[-1] != pre[-1]:
                        continue
                    good = True
                    for a in m.agents:
                        u, v = lasso_words(m, pre, cyc, lambda j, a=a: props(j, a.name))
                        good &= spot_accepts(a.task, u, v)
                    if not good:
                        continue
                    viol = 0.0
                    for _, text, who in soft:
                        u, v = lasso_words(m, pre, cyc, lambda j, who=who: props(j, who))
                        viol += brute_violation(text, u, v, w)
                    cost = sum(
                        dist(m, x[i], y[i]) for x, y in itertools.pairwise(pre) for i in range(2)
                    )
                    cost += w * sum(
                        dist(m, x[i], y[i])
                        for x, y in itertools.pairwise([pre[-1], *cyc])
                        for i in range(2)
                    )
                    best = min(best, cost + sw * viol)
    return best


@pytest.mark.slow
@pytest.mark.parametrize(
    ("t1", "t2", "s1", "s2", "team", "connected"),
    [
        ("GF z", "GF x", "G !y", "G !z", "G !(r1.z & r2.x)", False),
        ("GF y", "GF x", "G !z", "GF z", "GF (r1.x & r2.x)", True),
        ("GF x & GF y", "GF x", "G !y", "G !z", "G !(r1.x & r2.x)", True),  # r1's is forced
    ],
)
def test_two_agents_with_team_soft_task(t1, t2, s1, s2, team, connected):
    m = two_agents(t1, t2, s1, s2, team, connected=connected, sensing=12.0 if connected else 30.0)
    plan = plan_mission(m)
    agents = m.agent_names
    st = plan.states()
    n_pre = plan.num_prefix_rounds
    pre = [tuple(s[a] for a in agents) for s in st[: n_pre + 1]]
    cyc = [tuple(s[a] for a in agents) for s in st[n_pre + 1 :]] or [pre[-1]]
    for a in m.agents:
        u, v = lasso_words(
            m, pre, cyc, lambda j, a=a: frozenset(m.region(j[agents.index(a.name)]).labels)
        )
        assert spot_accepts(a.task, u, v)
    w, sw = m.planner.suffix_weight, m.planner.soft_weight
    viol = {}
    for loc, text, who in [
        ("agents.r1.soft_task", s1, "r1"),
        ("agents.r2.soft_task", s2, "r2"),
        ("team_soft_task", team, None),
    ]:
        if who is None:
            props = lambda j: frozenset(  # noqa: E731
                f"{a}.{lab}" for a, r in zip(agents, j, strict=True) for lab in m.region(r).labels
            )
        else:
            props = lambda j, who=who: frozenset(m.region(j[agents.index(who)]).labels)  # noqa: E731
        u, v = lasso_words(m, pre, cyc, props)
        viol[loc] = brute_violation(text, u, v, w)
    cost = sum(dist(m, x[i], y[i]) for x, y in itertools.pairwise(pre) for i in range(2))
    cost += w * sum(
        dist(m, x[i], y[i]) for x, y in itertools.pairwise([pre[-1], *cyc]) for i in range(2)
    )
    assert plan.cost.total == pytest.approx(cost + sw * sum(viol.values()), abs=1e-6)
    assert {v.task.location: v.violation for v in plan.soft.verdicts} == viol
    best = oracle_two(m)
    assert plan.cost.total <= best + 1e-6
    if len(pre) <= 2 and len(cyc) <= 2:
        assert plan.cost.total == pytest.approx(best, abs=1e-6)
    by = {v.task.location: v for v in plan.soft.verdicts}
    assert set(by) == {"agents.r1.soft_task", "agents.r2.soft_task", "team_soft_task"}


# ------------------------------------------------------------------------------ min-violation
def test_min_violation_relaxes_infeasible_hard_tasks():
    base = two_agents("F G x", "F G y", None, None, None, connected=True, sensing=3.0)
    with pytest.raises(InfeasibleError):
        plan_mission(base)
    import dataclasses

    m = dataclasses.replace(
        base, planner=dataclasses.replace(base.planner, on_infeasible="min-violation")
    )
    plan = plan_mission(m)
    assert plan.soft.relaxed and plan.soft.status == "infeasible"
    hard = {v.task.location: v for v in plan.soft.verdicts}
    assert set(hard) == {"agents.r1.task", "agents.r2.task"}
    # x and y are 7 m apart, out of range together: one of the two must give up one letter per lap
    assert sorted(v.violation for v in hard.values()) == [0.0, 1.0]
    assert plan.cost.total == pytest.approx(plan.soft.plan_cost.total + 1000.0 * 1.0)


def test_min_violation_cannot_relax_a_contradiction():
    import dataclasses

    m = one_agent("F b & G !b", "GF a")
    m = dataclasses.replace(
        m, planner=dataclasses.replace(m.planner, on_infeasible="min-violation")
    )
    with pytest.raises(UnsatisfiableError):  # no edit satisfies an empty language: today's error
        plan_mission(m)


def test_min_violation_with_soft_tasks_reports_both_kinds():
    import dataclasses

    base = two_agents("F G x", "F G y", "G !z", None, None, connected=True, sensing=3.0)
    m = dataclasses.replace(
        base, planner=dataclasses.replace(base.planner, on_infeasible="min-violation")
    )
    plan = plan_mission(m)
    kinds = {(v.task.location, v.task.kind): v.violation for v in plan.soft.verdicts}
    assert set(kinds) == {
        ("agents.r1.task", "hard"),
        ("agents.r1.soft_task", "soft"),
        ("agents.r2.task", "hard"),
    }
    assert kinds[("agents.r1.soft_task", "soft")] == 0.0  # nobody needs z
    assert sorted([kinds[("agents.r1.task", "hard")], kinds[("agents.r2.task", "hard")]]) == [
        0.0,
        1.0,
    ]


def test_replanning_keeps_the_soft_tasks():
    """From the executed word (a1 already in the hazard zone) the rest is planned with the least
    violation: the past letters are not charged, the cycle still enters the zone once per lap;
    the measure is that of the word read after the current letter (brute force)."""
    from pathlib import Path

    from ltlabs.spec import load_mission

    m = load_mission(Path(__file__).resolve().parents[2] / "specs" / "soft_violated.yaml")
    hist = {"a1": ["dock", "shelf", "lab"], "a2": ["dock", "shelf", "dock"]}
    plan = plan_mission(m, history=hist)
    assert plan.agents["a1"].prefix[0] == "lab" and plan.agents["a2"].prefix[0] == "dock"
    by = {v.task.subject: v for v in plan.soft.verdicts}
    assert by["a2"].satisfied and by["a1"].violation == 10.0
    # the search's objective (the groups') is the measured one: nothing lost to alignment
    assert plan.optimality == "exact" and plan.alignment_cost == 0.0
    assert plan.cost.total == pytest.approx(plan.soft.plan_cost.total + 1000.0 * 10.0)
    st = plan.states()
    a1 = [s["a1"] for s in st]
    n = plan.num_prefix_rounds
    word = [frozenset(m.region(r).labels) for r in a1]
    # the lasso's letters after the current one (already read): u = prefix[1 … n−1], one lap
    # (suffix[-1], suffix[0 … m−2]); with no prefix round the lap starts at suffix[0]
    u, v = (word[1:n], [word[n], *word[n + 1 : -1]]) if n else ([], word[1:])
    assert brute_violation("G !hazard", u, v, m.planner.suffix_weight) == 10.0


def test_revalidate_keeps_the_soft_options():
    from pathlib import Path

    from ltlabs.spec import load_mission
    from ltlabs.spec.loader import revalidate

    m = load_mission(Path(__file__).resolve().parents[2] / "specs" / "soft_violated.yaml")
    import dataclasses

    m2 = dataclasses.replace(
        m, planner=dataclasses.replace(m.planner, soft_weight=7.0, on_infeasible="min-violation")
    )
    assert revalidate(m2) == m2
    bad = dataclasses.replace(m, planner=dataclasses.replace(m.planner, soft_weight=-1.0))
    with pytest.raises(SpecError, match=r"planner\.soft_weight: expected a positive number"):
        revalidate(bad)


def test_too_many_soft_propositions_is_refused_with_the_numbers():
    regions = {f"r{k}": {"center": [7.0 * k - 21, 0], "radius": 2} for k in range(7)}
    m = parse_mission(
        {
            "workspace": {"radius": 30.0},
            "regions": regions,
            "agents": {
                "a": {
                    "start": {"base": [-21, 0]},
                    "sensing_radius": 4,
                    "soft_task": " & ".join(f"GF r{k}" for k in range(7)),
                }
            },
        },
        source="big.yaml",
    )
    with pytest.raises(LtlabsError) as exc:
        plan_mission(m)
    assert "mention 7 propositions: 128 flip combinations per state, more than 64" in str(exc.value)


def test_labels_with_the_exact_pass_starved(monkeypatch):
    """With no budget for the exact pass the label is "bounded" unless the cost meets its lower
    bound; either way it is true of the objective: "exact" plans are at the brute-force optimum,
    "bounded" ones have a lower bound at most the optimum."""
    import ltlabs.planning.exact as exact

    monkeypatch.setattr(exact, "MAX_EXPANDED", 0)
    labels = []
    for task, soft in CASES[:8]:
        m = one_agent(task, soft)
        plan = plan_mission(m)
        obj, _ = check_plan_one(m, plan)
        best, _, _ = oracle_one(m, max_pre=3 if "X" in soft else 2)
        labels.append(plan.optimality)
        assert plan.lower_bound <= best + 1e-6
        if plan.optimality == "exact":
            assert obj == pytest.approx(best, abs=1e-6)
        else:
            assert plan.gap > 0 and obj >= best - 1e-6
    assert "bounded" in labels


def test_start_regions_start_the_soft_tasks_afresh():
    """Planning from given regions (no executed word) counts the start letter: from rb the soft
    task G !b is violated at position 0 (one prefix flip) even though the plan leaves at once."""
    m = one_agent("GF a", "G !b")
    plan = plan_mission(m, start_regions={"r": "rb"})
    (v,) = plan.soft.verdicts
    ap = plan.agents["r"]
    assert ap.prefix[0] == "rb"
    u, w = lasso_words(m, list(ap.prefix), list(ap.suffix), lambda r: frozenset(m.region(r).labels))
    assert v.violation == brute_violation("G !b", u, w, 1.0) == 1.0
    # after an executed word ending in rb, that letter is past: the rest satisfies G !b
    again = plan_mission(m, history={"r": ["rb"]})
    assert again.soft.verdicts[0].violation == 0.0 and again.optimality == "exact"
    assert again.cost.total == pytest.approx(again.soft.plan_cost.total)
