"""Team planner: optimality against brute force, connectivity, alignment, diagnosis."""

import itertools
import math

import pytest
import spot
from spot import buddy

from ltlabs.abstraction.system import transition_system
from ltlabs.commands.plan import format_plan
from ltlabs.errors import InfeasibleError, UnsatisfiableError
from ltlabs.planning import group_product, plan_mission
from ltlabs.planning.solve import solve as _solve
from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

D = 1.0
CENTRES = {"a": (0.0, 0.0), "b": (7.0, 0.0), "c": (3.0, 9.0)}
LABELS = {"a": {"a"}, "b": {"b", "dock"}, "c": {"c", "dock"}}


def _mission(tasks, *, connected=False, team_task=None, d_con=8.0, w=10.0, stay=0.0, starts=None):
    regions = tuple(Region(n, CENTRES[n], 2.5, frozenset(LABELS[n])) for n in "abc")
    starts = starts or ["a"] * len(tasks)
    agents = tuple(
        AgentSpec(
            f"r{i}",
            RobotSpec(),
            CENTRES[s],
            (0.0,),
            d_con,
            (f"r{i + 1}",) if connected and i + 1 < len(tasks) else (),
            t,
        )
        for i, (t, s) in enumerate(zip(tasks, starts, strict=True))
    )
    return Mission(
        "t",
        Workspace(30.0, 2),
        regions,
        agents,
        team_task=team_task,
        planner=PlannerOptions(suffix_weight=w, stay_cost=stay),
    )


def _step(u, v, stay):
    return stay if u == v else math.dist(CENTRES[u], CENTRES[v])


def _feasible(ri, rj, d_con, eps=0.25, margin=0.1):
    """The existence test written out for these regions (radius 2.5, d̄ = 1)."""
    rho = 2.5 - D - eps
    dist = math.dist(CENTRES[ri], CENTRES[rj])
    return dist - 2 * rho <= d_con - margin and dist + 2 * rho >= 2 * D and 2 * D <= d_con - margin


def _letter(names, regions, aps):
    true = set()
    for n, r in zip(names, regions, strict=True):
        true |= {f"{n}.{lab}" for lab in LABELS[r]} if len(names) > 1 else set(LABELS[r])
    lits = [f'"{p}"' if p in true else f'!"{p}"' for p in aps]
    return " & ".join(lits) or "1"


def _accepts(aut, aps, names, prefix, suffix):
    word = "; ".join(_letter(names, t, aps) for t in prefix)
    cyc = "; ".join(_letter(names, t, aps) for t in suffix)
    w = spot.parse_word(f"{word}; cycle{{{cyc}}}" if word else f"cycle{{{cyc}}}")
    return aut.intersects(w.as_automaton())


def _succ(aut, qs, letter_aps):
    d = aut.get_dict()
    v = buddy.bddtrue
    for ap in aut.ap():
        var = buddy.bdd_ithvar(d.varnum(ap))
        v &= var if str(ap) in letter_aps else buddy.bdd_not(var)
    return {e.dst for q in qs for e in aut.out(q) if (e.cond & v) != buddy.bddfalse}


def _true_aps(names, t):
    if len(names) == 1:
        return set(LABELS[t[0]])
    return {f"{n}.{lab}" for n, r in zip(names, t, strict=True) for lab in LABELS[r]}


def _brute_force(formula, names, start, w, stay, feasible, max_prefix, max_suffix):
    """Over all lassos (prefix of ≤ max_prefix rounds, cycle of ≤ max_suffix rounds) whose every
    round is feasible: (U, R) with U the least cost of a lasso whose cycle closes in the Büchi
    automaton (the word's run is at an accepting state q at the end of the prefix and reading one
    cycle from q can return to q: the planner's notion) and R the least cost of a lasso whose
    ω-word Spot accepts (a lower bound)."""
    aut = spot.translate(formula, "Buchi", "sbacc")
    aps = [str(p) for p in aut.ap()]
    joint = [t for t in itertools.product("abc", repeat=len(names)) if feasible(t)]
    acc = {q for q in range(aut.num_states()) if aut.state_is_accepting(q)}

    def cost(seq):
        return sum(
            sum(_step(u, v, stay) for u, v in zip(x, y, strict=True))
            for x, y in itertools.pairwise(seq)
        )

    best_u = best_r = math.inf
    for n_p in range(max_prefix + 1):
        for mid in itertools.product(joint, repeat=n_p):
            pre = [start, *mid]
            cost_p = cost(pre)
            if cost_p >= max(best_u, best_r):
                continue
            qs = {aut.get_init_state_number()}
            for t in pre:
                qs = _succ(aut, qs, _true_aps(names, t))
            for n_s in range(1, max_suffix + 1):
                for cyc in itertools.product(joint, repeat=n_s - 1):
                    suf = [*cyc, pre[-1]]
                    total = cost_p + w * cost([pre[-1], *suf])
                    if total < best_u - 1e-9:
                        for q in qs & acc:
                            reach = {q}
                            for t in suf:
                                reach = _succ(aut, reach, _true_aps(names, t))
                            if q in reach:
                                best_u = total
                                break
                    if total < best_r - 1e-9 and _accepts(aut, aps, names, pre, suf):
                        best_r = total
    return best_u, best_r


def _check(plan, formula, names, bf, *, product_lasso=True):
    u, r = bf
    (g,) = plan.groups
    if product_lasso:  # optimal among product lassos (cycles that may need > 3 rounds: skip)
        assert g.product_cost == pytest.approx(u, abs=1e-6)
    # shortened to the cheapest lasso of its word: on these cases, the optimum over all lassos
    assert plan.cost.total == pytest.approx(r, abs=1e-6)
    assert plan.cost.total <= u + 1e-6 or not product_lasso
    assert plan.optimality == "exact" and g.optimality == "exact"
    aut = spot.translate(formula)
    aps = [str(p) for p in aut.ap()]
    states = plan.states()
    n_p = plan.num_prefix_rounds + 1
    pre = [tuple(st[a] for a in names) for st in states[:n_p]]
    suf = [tuple(st[a] for a in names) for st in states[n_p:]]
    assert _accepts(aut, aps, names, pre, suf)


SINGLE = [
    ("F c", 10.0, 0.0),
    ("GF a & GF c", 10.0, 0.0),
    ("G(a -> X b) & GF c", 2.0, 1.0),
    ("!dock U c & GF b", 1.0, 0.0),
    ("F(b & X c) & G F a", 3.0, 0.5),
    ("FG dock & GF c", 10.0, 2.0),
]


@pytest.mark.parametrize("formula,w,stay", SINGLE)
def test_single_agent_optimal_against_brute_force(formula, w, stay):
    m = _mission([formula], w=w, stay=stay)
    plan = plan_mission(m, d_bars={"r0": D})
    ap = plan.agents["r0"]
    assert ap.prefix[0] == "a" and ap.prefix[-1] == ap.suffix[-1]
    bf = _brute_force(formula, ["r0"], ("a",), w, stay, lambda t: True, 3, 3)
    _check(plan, formula, ["r0"], bf)


TEAM = [
    (["GF b", "GF c"], None, 8.0),
    (["F c", "F b"], None, 8.0),
    (["GF a & GF b", "G !c"], None, 9.0),
    (["GF c", None], "G !(r0.dock & r1.dock)", 30.0),
]


@pytest.mark.parametrize("tasks,team_task,d_con", TEAM)
def test_coupled_pair_optimal_against_brute_force(tasks, team_task, d_con):
    m = _mission(tasks, connected=True, team_task=team_task, d_con=d_con, w=3.0)
    plan = plan_mission(m, d_bars={"r0": D, "r1": D})
    parts = []
    for i, t in enumerate(tasks):
        if t:
            f = spot.formula(t)
            parts.append(str(_ren(f, f"r{i}")))
    if team_task:
        parts.append(team_task)
    formula = " & ".join(f"({p})" for p in parts)
    feas = lambda t: _feasible(t[0], t[1], d_con)  # noqa: E731
    bf = _brute_force(formula, ["r0", "r1"], ("a", "a"), 3.0, 0.0, feas, 2, 3)
    _check(plan, formula, ["r0", "r1"], bf)
    for st in plan.states()[1:]:  # every round ends connectable
        assert feas((st["r0"], st["r1"]))


def _ren(f, agent):
    if f.kind() == spot.op_ap:
        return spot.formula.ap(f"{agent}.{f.ap_name()}")
    return f.map(lambda g: _ren(g, agent))


def _abstraction(m):
    d = {a: D for a in m.agent_names}
    return {a: transition_system(m, a, d_bar=D) for a in m.agent_names}, d


def _pair_formula(tasks):
    return " & ".join(f"({_ren(spot.formula(t), f'r{i}')})" for i, t in enumerate(tasks))


def test_multi_lap_cycle_is_found():
    # the region cycle (b,a) (c,c) (a,a) closes in the degeneralized product only after two laps,
    # so the product-lasso optimum (45.671) misses it; the exact pass finds 45.309
    tasks = ["GF c & GF b", "GF a & GF c"]
    m = _mission(tasks, connected=True, w=1.0)
    plan = plan_mission(m, d_bars={"r0": D, "r1": D})
    feas = lambda t: _feasible(t[0], t[1], 8.0)  # noqa: E731
    f = _pair_formula(tasks)
    _, r = _brute_force(f, ["r0", "r1"], ("a", "a"), 1.0, 0.0, feas, 2, 3)
    assert r == pytest.approx(45.309357, abs=1e-6)
    assert plan.cost.total == pytest.approx(r, abs=1e-6)
    # the fast product-lasso plan alone is dearer: the case is a real multi-lap gap
    prod = group_product(m, ("r0", "r1"), *_abstraction(m))
    assert _solve(prod, 1.0).cost.total > r + 0.3
    assert plan.optimality == "exact" and plan.to_dict()["optimality"] == "exact"
    states = plan.states()
    n_p = plan.num_prefix_rounds + 1
    pre = [(st["r0"], st["r1"]) for st in states[:n_p]]
    suf = [(st["r0"], st["r1"]) for st in states[n_p:]]
    aut = spot.translate(f)
    assert _accepts(aut, [str(p) for p in aut.ap()], ["r0", "r1"], pre, suf)
    assert "optimality: exact" in format_plan(m, plan)


def test_exact_pass_over_budget_keeps_the_fast_plan(monkeypatch):
    import ltlabs.planning.exact as exact

    monkeypatch.setattr(exact, "MAX_EXPANDED", 1)
    m = _mission(["GF c & GF b", "GF a & GF c"], connected=True, w=1.0)
    plan = plan_mission(m, d_bars={"r0": D, "r1": D})
    assert plan.optimality == "bounded" and plan.groups[0].optimality == "bounded"
    d = plan.to_dict()
    assert d["optimality"] == "bounded"
    assert plan.cost.total > 45.309357 + 0.3  # the fast plan, not the brute-force optimum
    # the bound is admissible: at most the brute-force optimum, and the gap says how far
    assert d["lower_bound"] <= 45.309357 + 1e-6
    assert d["gap"] == pytest.approx((plan.cost.total - d["lower_bound"]) / plan.cost.total)
    assert "optimality: bounded" in format_plan(m, plan)


def test_random_gf_pairs_exact_against_brute_force():
    """30 random coupled pairs with GF-conjunction tasks, the family of the multi-lap gap (5 of
    these 30 cost 0.36–0.72 more with the product-lasso plan alone)."""
    import random

    rng = random.Random(7)
    feas = lambda t: _feasible(t[0], t[1], 8.0)  # noqa: E731
    for _ in range(30):
        tasks = [" & ".join(f"GF {x}" for x in rng.sample("abc", rng.choice((1, 2)))) for _ in "01"]
        w = rng.choice((1.0, 3.0))
        plan = plan_mission(_mission(tasks, connected=True, w=w), d_bars={"r0": D, "r1": D})
        f = _pair_formula(tasks)
        bf = _brute_force(f, ["r0", "r1"], ("a", "a"), w, 0.0, feas, 2, 3)
        _check(plan, f, ["r0", "r1"], bf, product_lasso=False)


def test_connectivity_changes_the_plan():
    # alone, r0 ends in b and r1 in c; with d_con 6 the pair cannot end a round in (b, c):
    # 9.85 − 2·1.25 = 7.35 > 5.9
    tasks = ["F G b", "F G c"]
    free = plan_mission(_mission(tasks, d_con=6.0), d_bars={"r0": D, "r1": D})
    assert free.agents["r0"].suffix == ("b",) and free.agents["r1"].suffix == ("c",)
    with pytest.raises(InfeasibleError) as exc:
        plan_mission(_mission(tasks, connected=True, d_con=6.0), d_bars={"r0": D, "r1": D})
    diag = exc.value.diagnosis
    assert diag["kind"] == "connectivity" and diag["pairs"] == [["r0", "r1"]]
    assert {"agents": ["r0", "r1"], "regions": ["b", "c"]} in diag["blocking"]
    assert "r0–r1" in str(exc.value)


def test_unsatisfiable_agent_task_is_named():
    with pytest.raises(UnsatisfiableError) as exc:
        plan_mission(_mission(["GF c", "F (a & b)"]), d_bars={"r0": D, "r1": D})
    assert exc.value.diagnosis == {"kind": "agent-task", "agent": "r1", "task": "F (a & b)"}


def test_team_task_unsatisfiable_and_conflict():
    d = {"r0": D, "r1": D}
    with pytest.raises(UnsatisfiableError) as exc:
        plan_mission(_mission(["GF c", None], team_task="F r0.a & G !r0.a"), d_bars=d)
    assert exc.value.diagnosis["kind"] == "team-task"
    with pytest.raises(UnsatisfiableError) as exc:
        plan_mission(_mission(["FG c", "FG c"], team_task="G !(r0.c & r1.c)"), d_bars=d)
    assert exc.value.diagnosis["kind"] == "team-conflict"


def _stutter_free(word):
    return [x for k, x in enumerate(word) if k == 0 or x != word[k - 1]]


def test_uncoupled_groups_are_aligned():
    # r0 cycles a → b (2 rounds), r1 cycles a → b → c (3 rounds). Stay cost 0 and stutter-
    # invariant tasks: r0 idles one round, the team suffix has 3 rounds and costs what the
    # groups cost (lcm = 6 rounds would repeat both cycles: 1177.359 against 488.680 in issue 16)
    m = _mission(["GF a & GF b & G !c", "GF a & GF b & GF c"])
    plan = plan_mission(m, d_bars={"r0": D, "r1": D})
    assert {len(p.suffix) for p in plan.agents.values()} == {3}
    assert len({len(p.prefix) for p in plan.agents.values()}) == 1
    for a, p in plan.agents.items():
        assert p.prefix[-1] == p.suffix[-1]
        g = next(g for g in plan.groups if a in g.agents).plans[a]
        # the same ω-word as the group's own plan, up to stuttering
        word = lambda x, n: [*x.prefix, *(x.suffix * n)][:n]  # noqa: E731
        assert _stutter_free(word(p, 60))[:20] == _stutter_free(word(g, 60))[:20]
    assert [len(g.plans[g.agents[0]].suffix) for g in plan.groups] == [2, 3]
    assert plan.cost.total == pytest.approx(sum(g.cost.total for g in plan.groups))
    assert plan.optimality == "exact" and plan.gap == 0.0
    assert plan.cost.total == pytest.approx(plan.lower_bound)


def test_aligned_team_plan_labels_describe_the_printed_plan():
    """With X (not stutter invariant) the cycles cannot be padded and are repeated to lcm = 2·3;
    with a stay cost an idle round costs. Either way the team plan costs more than its groups,
    so it must not say "exact": its gap is that of the printed cost, and its bound, the groups'
    bounds summed, is below the brute-force optimum of the team (independent lassos over both
    agents' joint regions, acceptance by Spot)."""
    cases = [
        (["GF a & GF b & G(b -> X a)", "GF a & GF b & GF c & G(b -> X c)"], 0.0),
        (["GF a & GF b & G !c", "GF a & GF b & GF c"], 0.5),
    ]
    for tasks, stay in cases:
        m = _mission(tasks, stay=stay)
        plan = plan_mission(m, d_bars={"r0": D, "r1": D})
        groups = sum(g.cost.total for g in plan.groups)
        assert plan.cost.total > groups + 1e-6 and plan.alignment_cost > 0
        assert plan.optimality == "bounded"
        assert plan.gap == pytest.approx((plan.cost.total - plan.lower_bound) / plan.cost.total)
        assert plan.to_dict()["optimality"] == "bounded"
        f = " & ".join(
            f"({_ren(spot.formula(t), n)})" for t, n in zip(tasks, ("r0", "r1"), strict=True)
        )
        _, best = _brute_force(f, ["r0", "r1"], ("a", "a"), 10.0, stay, lambda t: True, 1, 4)
        assert plan.lower_bound <= best + 1e-6
        for a in ("r0", "r1"):
            aut = spot.translate(m.agent(a).task)
            aps = [p.ap_name() for p in aut.ap()]
            p = plan.agents[a]
            assert _accepts(aut, aps, [a], [(r,) for r in p.prefix], [(r,) for r in p.suffix])


def test_stay_forever_plan_format():
    plan = plan_mission(_mission(["F G b"]), d_bars={"r0": D})
    assert plan.agents["r0"] == type(plan.agents["r0"])(("a", "b"), ("b",))
    assert plan.cost.prefix == pytest.approx(7.0) and plan.cost.suffix == 0.0
    assert plan.rounds() == [{"r0": ("a", "b")}, {"r0": ("b", "b")}]


def test_jointly_infeasible_chain_names_all_pairs():
    # d_con 6: c is within reach of no other region, so r1 cannot stay with r0 (ending in a)
    # and with r2 (ending in c) at once, though each pair alone can stay together
    m = _mission(["F G a", None, "F G c"], connected=True, d_con=6.0)
    d = {"r0": D, "r1": D, "r2": D}
    assert not _feasible("a", "c", 6.0) and not _feasible("b", "c", 6.0)
    with pytest.raises(InfeasibleError) as exc:
        plan_mission(m, d_bars=d)
    diag = exc.value.diagnosis
    assert diag["pairs"] == [["r0", "r1"], ["r1", "r2"]]
    assert "jointly" in str(exc.value)
    for b in diag["blocking"]:
        assert not _feasible(*b["regions"], 6.0)


def test_random_formulas_optimal_against_brute_force():
    """Random LTL formulas (Spot's randltl, fixed seed) on one agent and on a coupled pair."""
    gen = spot.randltl(["a", "b", "c", "dock"], seed=5, tree_size=(5, 12), simplify=3)
    done = 0
    for f in gen:
        if done == 15:
            break
        f = str(f)
        m = _mission([f], w=3.0, stay=0.5)
        try:
            plan = plan_mission(m, d_bars={"r0": D})
        except UnsatisfiableError:
            assert _brute_force(f, ["r0"], ("a",), 3.0, 0.5, lambda t: True, 3, 3)[1] == math.inf
            continue
        _check(plan, f, ["r0"], _brute_force(f, ["r0"], ("a",), 3.0, 0.5, lambda t: True, 3, 3))
        done += 1
    gen = spot.randltl(["a", "b", "c"], seed=11, tree_size=(4, 9), simplify=3)
    done = 0
    for f1, f2 in zip(gen, gen, strict=False):
        if done == 4:
            break
        m = _mission([str(f1), str(f2)], connected=True, d_con=8.0, w=3.0)
        try:
            plan = plan_mission(m, d_bars={"r0": D, "r1": D})
        except (UnsatisfiableError, InfeasibleError):
            continue
        f = f"({_ren(f1, 'r0')}) & ({_ren(f2, 'r1')})"
        feas = lambda t: _feasible(t[0], t[1], 8.0)  # noqa: E731
        _check(
            plan, f, ["r0", "r1"], _brute_force(f, ["r0", "r1"], ("a", "a"), 3.0, 0.0, feas, 2, 3)
        )
        done += 1


def test_team_task_over_no_agent_binds_uncoupled_agents():
    # "false" names no agent; the agents are uncoupled and each task is satisfiable alone. The
    # team task still holds for the whole team: no plan (it used to be ignored).
    d = {"r0": D, "r1": D}
    with pytest.raises(UnsatisfiableError) as exc:
        plan_mission(_mission(["F c", "F b"], team_task="false"), d_bars=d)
    assert exc.value.diagnosis["kind"] == "team-task"
    plan = plan_mission(_mission(["F c", "F b"], team_task="true"), d_bars=d)
    assert plan.agents["r0"].suffix == ("c",) and plan.agents["r1"].suffix == ("b",)


def test_diagnosis_names_the_second_pair_of_a_chain():
    # r0–r1–r2 chained, d_con 6: r1 ends in b and r2 in c forever, 9.85 − 2·1.25 = 7.35 > 5.9;
    # r0 (no task) can always follow r1, so only the pair r1–r2 blocks
    assert not _feasible("b", "c", 6.0) and _feasible("b", "b", 6.0)
    m = _mission([None, "F G b", "F G c"], connected=True, d_con=6.0)
    with pytest.raises(InfeasibleError) as exc:
        plan_mission(m, d_bars={"r0": D, "r1": D, "r2": D})
    assert exc.value.diagnosis == {
        "kind": "connectivity",
        "mode": "exists",
        "pairs": [["r1", "r2"]],
        "blocking": [{"agents": ["r1", "r2"], "regions": ["b", "c"]}],
    }
    assert "pair r1–r2 blocks" in str(exc.value) and "7.35 apart" in str(exc.value)
