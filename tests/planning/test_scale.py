"""Large coupled groups (issue 9): the anytime search gives valid plans with an admissible bound.

Validity is checked independently of the planner: each agent's ω-word against ``spot.translate``
of its own task (``spot.parse_word``), and every round against
:func:`ltlabs.abstraction.round_feasible` for every must-stay pair. Bounds are checked against
the brute force of ``test_planner.py``.
"""

import pytest
import spot
from test_planner import _brute_force, _feasible, _mission, _ren

import ltlabs.planning.planner as planner
from ltlabs.abstraction import round_feasible
from ltlabs.errors import LtlabsError
from ltlabs.logic import product, translate
from ltlabs.planning import plan_mission
from ltlabs.planning.families import chain_spec, team_spec
from ltlabs.planning.planner import must_stay_pairs
from ltlabs.spec import parse_mission


def _word(mission, plan, agent):
    """The agent's ω-word as Spot text: prefix letters; cycle{…}."""
    aut = spot.translate(mission.agent(agent).task)
    aps = [p.ap_name() for p in aut.ap()]

    def letter(region):
        labs = mission.region(region).labels
        lits = [spot.formula.ap(p) for p in aps]
        f = spot.formula.And([a if a.ap_name() in labs else spot.formula.Not(a) for a in lits])
        return str(f)

    p = plan.agents[agent]
    pre = "; ".join(letter(r) for r in p.prefix)
    cyc = "; ".join(letter(r) for r in p.suffix)
    return aut, spot.parse_word(f"{pre}; cycle{{{cyc}}}")


def _assert_valid(mission, plan, d_bars):
    for a in mission.agent_names:
        if mission.agent(a).task:
            aut, word = _word(mission, plan, a)
            assert aut.intersects(word.as_automaton()), a
    for st in plan.states()[1:]:
        for i, j in must_stay_pairs(mission):
            assert round_feasible(mission, d_bars, i, j, st[i], st[j]), (i, j, st)


@pytest.mark.parametrize("family,n,k", [("chain", 8, 5), ("chain", 10, 6), ("team", 9, 6)], ids=str)
def test_anytime_plans_of_the_benchmark_families_are_valid(family, n, k):
    spec = (chain_spec if family == "chain" else team_spec)(n, k, time_limit=3.0)
    m = parse_mission(spec, source=family)
    d = {a: 1.0 for a in m.agent_names}
    plan = plan_mission(m, d_bars=d)
    (g,) = plan.groups
    assert g.method == "anytime"
    _assert_valid(m, plan, d)
    assert 0 < plan.lower_bound <= plan.cost.total + 1e-9
    assert plan.gap == pytest.approx((g.cost.total - g.lower_bound) / g.cost.total)
    # the admissible bound is at least every agent's own optimum (connectivity relaxed)
    own = sum(plan_mission(_alone(m, a), d_bars={a: 1.0}).cost.total for a in _tasked(m))
    assert plan.lower_bound >= own - 1e-6


def _tasked(m):
    return [a for a in m.agent_names if m.agent(a).task]


def _alone(m, a):
    import dataclasses

    ag = dataclasses.replace(m.agent(a), connected_to=())
    return dataclasses.replace(m, agents=(ag,), team_task=None)


def _room(regions):
    """Independent room check for these regions (goal discs of radius 2.5 − 1 − 0.25 = 1.25,
    footprints 1 + 1 + 0.3 = 2.3 apart): two agents fit in one region (2.3 ≤ 2.5), three do not
    (three points 2.3 apart have a circumradius of at least 2.3 / √3 = 1.33 > 1.25)."""
    return max(regions.count(r) for r in regions) <= 2


@pytest.mark.parametrize(
    "tasks,d_con",
    [
        (["GF b", None, "GF c"], 8.0),
        (["F c", "GF a & GF b", None], 8.0),
        (["GF c & GF b", "GF a", "F b"], 8.0),
    ],
    ids=str,
)
def test_anytime_bound_below_brute_force_on_three_agent_chains(tasks, d_con, monkeypatch):
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)  # force the anytime search
    m = _mission(tasks, connected=True, w=3.0, d_con=d_con)
    d = {a: 1.0 for a in m.agent_names}
    plan = plan_mission(m, d_bars=d)
    assert plan.groups[0].method == "anytime"
    names = list(m.agent_names)
    f = " & ".join(f"({_ren(spot.formula(t), n)})" for t, n in zip(tasks, names, strict=True) if t)
    feas = lambda t: (  # noqa: E731
        _feasible(t[0], t[1], d_con) and _feasible(t[1], t[2], d_con) and _room(t)
    )
    _, best = _brute_force(f, names, ("a", "a", "a"), 3.0, 0.0, feas, 1, 3)
    assert plan.lower_bound <= best + 1e-6
    assert plan.cost.total >= plan.lower_bound - 1e-9
    _assert_valid(m, plan, d)
    assert all(_room(tuple(st.values())) for st in plan.states()[1:])
    own = sum(plan_mission(_alone(m, a), d_bars={a: 1.0}).cost.total for a in _tasked(m))
    assert plan.lower_bound >= own - 1e-6
    # the product search on the same mission (exact here) is no cheaper than the bound either
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 10_000)
    exact = plan_mission(m, d_bars=d)
    assert plan.lower_bound <= exact.cost.total + 1e-6 and exact.cost.total <= best + 1e-6


@pytest.mark.parametrize("tasks", [["GF b & GF c", None, None], ["GF c", None, None]], ids=str)
def test_a_chain_that_must_crowd_one_region_is_refused_by_the_planner(tasks):
    """d_con 6: c is within reach of no other region, so whenever r0 is in c the followers r1,
    r2 must be there too: three agents in a region that holds two (:func:`_room`). The pairwise
    tests accept every such round; the planner refuses the mission as unplaceable (exit 2),
    naming the region and the agents."""
    from ltlabs.errors import PlacementError

    m = _mission(tasks, connected=True, w=3.0, d_con=6.0)
    with pytest.raises(PlacementError, match=r"cannot be placed in c: .*2 agents already there"):
        plan_mission(m, d_bars={a: 1.0 for a in m.agent_names})


def test_translation_time_limit_names_the_formula():
    # 2^40 subsets of pending obligations: Spot would run for hours; the child is stopped
    f = " & ".join(f"F p{i}" for i in range(40))
    with pytest.raises(LtlabsError, match=r"agents\.a1\.task: Spot's translation .* within 1 s"):
        translate(f, location="agents.a1.task", time_limit=1.0)


def test_product_of_a_large_group_is_refused_with_numbers():
    from ltlabs.commands.product import products_of

    m = parse_mission(chain_spec(12, 8), source="chain")
    with pytest.raises(LtlabsError, match=r"more than [\d,]+"):
        products_of(m)


def test_forest_matching_against_all_matchings():
    import itertools
    import random

    from ltlabs.planning.bounds import forest_matching as _forest_matching

    rng = random.Random(3)
    for _ in range(40):
        n = rng.randint(2, 7)
        names = [f"v{i}" for i in range(n)]
        edges = [(names[i], names[rng.randrange(i)]) for i in range(1, n)]  # a random tree
        gains = {}
        for i, j in edges:
            gains[(i, j)] = gains[(j, i)] = rng.uniform(0, 5)
        best = 0.0
        for r in range(len(edges) + 1):
            for sub in itertools.combinations(edges, r):
                ends = [x for e in sub for x in e]
                if len(ends) == len(set(ends)):
                    best = max(best, sum(gains[e] for e in sub))
        assert _forest_matching(names, gains) == pytest.approx(best)


def test_pruned_single_agent_product_keeps_the_optimum():
    """Leaving out moves between distinct regions of one label set (stay cost 0) keeps the
    optimal cost: checked against the full product on random formulas over maps where several
    regions share labels (or have none a task mentions)."""
    import random

    import numpy as np

    from ltlabs.abstraction import transition_system
    from ltlabs.planning.solve import solve as _solve
    from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

    rng = random.Random(5)
    gen = spot.randltl(["a", "b", "c"], seed=3, tree_size=(4, 10), simplify=3)
    checked = fewer = 0
    for f in gen:
        if checked == 12:
            break
        regions = tuple(
            Region(
                f"x{i}",
                (rng.uniform(-20, 20), rng.uniform(-20, 20)),
                1.0,
                frozenset(rng.sample(["a", "b", "c"], rng.choice((0, 0, 1, 2)))),
            )
            for i in range(7)
        )
        ag = AgentSpec("r", RobotSpec(), regions[0].center, (0.0,), 8.0, (), str(f))
        m = Mission("m", Workspace(40.0, 2), regions, (ag,))
        ts = transition_system(m, "r", d_bar=0.5)
        b = translate(f)
        full, pruned = product(ts, b), product(ts, b, prune=True)
        a, z = _solve(full, 3.0, exact=True), _solve(pruned, 3.0, exact=True)
        assert (a is None) == (z is None)
        if a is None:
            continue
        assert pruned.num_edges <= full.num_edges
        fewer += pruned.num_edges < full.num_edges
        assert z.cost.total == pytest.approx(a.cost.total, abs=1e-6), str(f)
        assert np.isfinite(a.cost.total)
        checked += 1
    assert checked == 12 and fewer >= 6  # the pruning is exercised


def test_random_chains_anytime_valid_and_bound_below_the_optimum(monkeypatch):
    """Random chains of 3–4 agents (random labels, random LTL tasks, sometimes a must-stay
    cycle): the anytime plan is valid, and its lower bound is at most the optimum that the
    product search proves on the same mission."""
    import random

    from ltlabs.errors import PlanningError
    from ltlabs.spec.model import AgentSpec, Mission, PlannerOptions, Region, RobotSpec, Workspace

    rng = random.Random(7)
    gen = spot.randltl(["a", "b", "c"], seed=rng.randrange(1000), tree_size=(3, 8), simplify=3)
    compared = 0
    # 24 missions: regions of radius 2.5 hold two agents, so the whole-round placement test
    # leaves some missions without a plan
    for _ in range(24):
        regions = tuple(
            Region(
                f"x{i}",
                (8.0 * i + rng.uniform(-1, 1), rng.uniform(-3, 3)),
                2.5,
                frozenset(rng.sample(["a", "b", "c"], rng.choice((0, 1, 1, 2)))),
            )
            for i in range(5)
        )
        n = rng.choice((3, 4))
        agents = []
        for i in range(n):
            task = str(next(gen)) if rng.random() < 0.7 else None
            conn = (f"r{i + 1}",) if i + 1 < n else ()
            if i + 1 == n and n == 4 and rng.random() < 0.3:
                conn = ("r0",)
            start = regions[rng.randrange(5)].center if i == 0 else agents[-1].start_base
            agents.append(
                AgentSpec(f"r{i}", RobotSpec(), start, (0.0,), rng.choice((10.0, 12.0)), conn, task)
            )
        m = Mission(
            "m",
            Workspace(60.0, 2),
            regions,
            tuple(agents),
            planner=PlannerOptions(suffix_weight=3.0, time_limit=5.0),
        )
        d = {a: 1.0 for a in m.agent_names}
        monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 10**9)
        try:
            # the reference is bounded by the exact pass's node budget, not by the clock, so
            # how many missions it certifies does not depend on the machine's load
            exact = plan_mission(m, d_bars=d, time_limit=3600.0)
        except PlanningError:
            continue
        monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)
        try:
            # the rollout and the descent are bounded by their round and rollout counts; a
            # generous clock keeps a loaded machine from cutting them short
            plan = plan_mission(m, d_bars=d, time_limit=600.0)
        except PlanningError as exc:  # the rollout is not complete: it may find nothing
            assert exc.diagnosis["kind"] == "search-limit"
            continue
        _assert_valid(m, plan, d)
        if exact.optimality == "exact":
            assert plan.lower_bound <= exact.cost.total + 1e-6
            assert plan.cost.total >= exact.cost.total - 1e-6
            compared += 1
    assert compared >= 4


def test_dilated_bound_sees_two_patrols_at_once(monkeypatch):
    """a1 patrols r1, a3 patrols r4, a2 between them on a line where only neighbouring regions
    can be connected: a2 can stay near either patrol alone at no cost, not near both. The joint
    dilated bound (GF near r1 ∧ GF near r4 for a2) sees it, the single ones do not; the bound
    stays below the product search's optimum."""
    from ltlabs.abstraction.system import transition_system
    from ltlabs.planning.bounds import dilated_bounds

    regions = {f"r{i + 1}": {"center": [12.0 * i, 0.0], "radius": 4.0} for i in range(4)}
    agents = {
        "a1": {
            "start": {"base": [0.0, 0.0]},
            "sensing_radius": 14.0,
            "task": "GF r1",
            "connected_to": ["a2"],
        },
        "a2": {"start": {"base": [12.0, 0.0]}, "sensing_radius": 14.0, "connected_to": ["a3"]},
        "a3": {"start": {"base": [24.0, 0.0]}, "sensing_radius": 14.0, "task": "GF r4"},
    }
    spec = {
        "name": "two-patrols",
        "workspace": {"radius": 50.0, "dim": 2},
        "regions": regions,
        "agents": agents,
        "planner": {"suffix_weight": 1.0},
    }
    m = parse_mission(spec, source="two-patrols")
    d = dict.fromkeys(m.agent_names, 1.0)
    tss = {a: transition_system(m, a, d_bar=1.0) for a in m.agent_names}
    w = m.planner.suffix_weight
    joint = dilated_bounds(m, m.agent_names, tss, d, None, w, float("inf"))
    assert joint["a2"] >= 24.0 - 1e-6  # r2 → r3 → r2 at least, once a cycle
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 0)
    plan = plan_mission(m, d_bars=d)
    assert plan.groups[0].method == "anytime"
    _assert_valid(m, plan, d)
    monkeypatch.setattr(planner, "EXACT_MAX_JOINT", 10_000)
    exact = plan_mission(m, d_bars=d)
    assert exact.optimality == "exact"
    assert plan.lower_bound <= exact.cost.total + 1e-6
    assert plan.lower_bound >= 24.0 + 24.0 + 24.0 - 1e-6  # a1 and a3 pulled too, and a2
