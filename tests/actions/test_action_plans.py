"""Plans with actions: optimal (an independent brute force over lassos) and valid (Spot).

The brute force knows only the issue's semantics: an action a at region π is a round in which
the agent stays in π (entered from π or from another action at π) at a's cost, labelled
L(π) ∪ {a}; every other round moves between region centres (a stay costs ``stay_cost``). It
enumerates every lasso of at most 4 prefix and 3 cycle rounds, keeps those Spot accepts (the
word as a Spot automaton intersecting the task's, translated here by Spot directly), and takes
the cheapest: the planner's plan must cost exactly that and be accepted itself.
"""

import functools
import itertools
import math

import numpy as np
import pytest
import spot

from ltlabs.abstraction.actions import planning_mission
from ltlabs.abstraction.system import transition_system
from ltlabs.logic.buchi import translate
from ltlabs.logic.product import product
from ltlabs.planning import plan_mission
from ltlabs.spec import parse_mission

REGIONS = {
    "a": {"center": [-5.0, -3.0], "radius": 2.5},
    "b": {"center": [5.0, -3.0], "radius": 2.5},
    "c": {"center": [0.0, 5.0], "radius": 2.5},
}


def mission(task, actions, *, stay=0.0, weight=10.0, start=(-5.0, -3.0)):
    return parse_mission(
        {
            "workspace": {"radius": 12.0},
            "regions": REGIONS,
            "actions": actions,
            "planner": {"stay_cost": stay, "suffix_weight": weight},
            "agents": {
                "r": {"start": {"base": list(start)}, "sensing_radius": 8.0, "task": task},
            },
        },
        source="brute.yaml",
    )


def states_of(m):
    out = [(r.name, None) for r in m.regions]
    for act in m.actions:
        out += [(r, act.name) for r in act.regions if "r" in act.agents]
    return out


def step_cost(m, u, v):
    """The round cost u → v, math.inf when there is no such round (the issue's semantics)."""
    (ru, _), (rv, av) = u, v
    if av is not None:
        return next(a.cost for a in m.actions if a.name == av) if ru == rv else math.inf
    if ru == rv:
        return m.planner.stay_cost
    return float(np.linalg.norm(np.subtract(m.region(ru).center, m.region(rv).center)))


def letter(m, s, aps):
    region, act = s
    true = set(m.region(region).labels) | ({act} if act else set())
    return " & ".join(p if p in true else f"!{p}" for p in aps) or "1"


def accepted(m, task, prefix, cycle):
    """Spot: is the word L(prefix) (L(cycle))^ω accepted by the task?"""
    aut = _translated(task)
    aps = sorted(str(p) for p in aut.ap())
    text = "; ".join(letter(m, s, aps) for s in prefix)
    text += ("; " if text else "") + "cycle{" + "; ".join(letter(m, s, aps) for s in cycle) + "}"
    word = spot.parse_word(text, aut.get_dict())
    return aut.intersects(word.as_automaton())


@functools.cache
def _translated(task):
    return spot.translate(task)


def brute_force(m, task, max_prefix=4, max_cycle=3):
    states = states_of(m)
    start = ("a", None)
    w = m.planner.suffix_weight
    best = math.inf
    for n_p in range(max_prefix + 1):
        for pre in itertools.product(states, repeat=n_p):
            path = [start, *pre]
            c_pre = sum(step_cost(m, u, v) for u, v in itertools.pairwise(path))
            if not math.isfinite(c_pre) or c_pre >= best:
                continue
            for n_c in range(1, max_cycle + 1):
                for cyc in itertools.product(states, repeat=n_c - 1):
                    cycle = [*cyc, path[-1]]
                    loop = [path[-1], *cycle]
                    c_cyc = sum(step_cost(m, u, v) for u, v in itertools.pairwise(loop))
                    cost = c_pre + w * c_cyc
                    if cost < best - 1e-12 and accepted(m, task, path, cycle):
                        best = cost
    return best


PICK_B = {"pick": {"regions": ["b"], "reach": [0.5, 0.0], "cost": 2.0}}
PICK_PLACE = {
    "pick": {"regions": ["b"], "reach": [0.5, 0.0], "cost": 2.0},
    "place": {"regions": ["b", "c"], "reach": [0.0, 0.5], "cost": 0.5},
}

CASES = [
    ("F (b & pick) & F G a", PICK_B, {}),
    ("F pick & F G b", PICK_B, {"stay": 0.5}),
    ("F (pick & X (b & X pick)) & F G b", PICK_B, {"max_prefix": 5}),
    ("G (pick -> X (!pick U place)) & F pick & F G (a | c)", PICK_PLACE, {"weight": 2.0}),
    ("G F pick & G F place", PICK_PLACE, {"weight": 1.0}),
    ("G F pick & G F (c & place)", PICK_PLACE, {"weight": 3.0, "stay": 0.25, "max_cycle": 4}),
    ("!place U pick & F (c & place)", PICK_PLACE, {"max_prefix": 5}),
    ("G (pick -> X place) & F pick & F G c", PICK_PLACE, {"max_prefix": 5}),
]


@pytest.mark.parametrize(("task", "actions", "options"), CASES, ids=[c[0] for c in CASES])
def test_plan_is_optimal_and_accepted(task, actions, options):
    options = dict(options)
    max_prefix = options.pop("max_prefix", 4)
    max_cycle = options.pop("max_cycle", 3)
    m = mission(task, actions, **options)
    plan = plan_mission(m)
    ap = plan.agents["r"]
    from ltlabs.abstraction.actions import split_site

    # the brute force sees lassos this long
    assert len(ap.prefix) - 1 <= max_prefix and len(ap.suffix) <= max_cycle
    prefix = [split_site(s) for s in ap.prefix]
    cycle = [split_site(s) for s in ap.suffix]
    assert accepted(m, task, prefix, cycle)
    # the cost the planner reports is the plan's cost by the semantics
    path, loop = prefix, [prefix[-1], *cycle]
    own = sum(step_cost(m, u, v) for u, v in itertools.pairwise(path))
    own += m.planner.suffix_weight * sum(step_cost(m, u, v) for u, v in itertools.pairwise(loop))
    assert plan.cost.total == pytest.approx(own, abs=1e-9)
    assert plan.cost.total == pytest.approx(brute_force(m, task, max_prefix, max_cycle), abs=1e-9)
    assert plan.optimality == "exact"


def test_brute_force_finds_what_a_plan_without_actions_cannot():
    # "F pick" needs a pick round: without the action the task is unsatisfiable, and the
    # cheapest plan with it pays the move to b and the pick's cost
    m = mission("F pick & F G b", PICK_B)
    assert brute_force(m, "F pick & F G b") == pytest.approx(10.0 + 2.0)


def test_site_entered_only_from_its_region_and_by_allowed_agents():
    m = parse_mission(
        {
            "workspace": {"radius": 12.0},
            "regions": REGIONS,
            "actions": {"pick": {"regions": ["b"], "agents": ["r"], "reach": [0.5, 0.0]}},
            "agents": {
                "r": {"start": {"base": [-5.0, -3.0]}, "sensing_radius": 20.0},
                "s": {"start": {"base": [0.0, 5.0]}, "sensing_radius": 20.0},
            },
        },
        source="sites.yaml",
    )
    v = planning_mission(m)
    ts_r = transition_system(v, "r", d_bar=1.0)
    ts_s = transition_system(v, "s", d_bar=1.0)
    assert ts_r.states == ("a", "b", "c", "b@pick")
    assert ts_r.initial == frozenset({"a"})
    assert ts_r.cost("b", "b@pick") == 1.0 and ts_r.cost("b@pick", "b@pick") == 1.0
    assert math.isinf(ts_r.cost("a", "b@pick"))
    assert ts_r.cost("b@pick", "b") == 0.0
    assert ts_r.cost("b@pick", "a") == pytest.approx(10.0)
    # the product has no edge into b@pick from a state at a or c, and none at all for s
    p = product(ts_r, translate("F pick"))
    into = {(p.state(a)[0], p.state(b)[0]) for a, b in zip(p.src, p.dst, strict=True)}
    assert {u for u, v in into if v == "b@pick"} == {"b", "b@pick"}
    p_s = product(ts_s, translate("G F c"))
    assert "b@pick" not in {p_s.state(b)[0] for b in p_s.dst}
