"""The executed run checked against the spec: words read from traces whose paths are known, and
Spot's verdicts compared with an independent LTL semantics on lassos (ltl_oracle) and with the
geometry of the paths (which sample first enters a forbidden region)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pytest
import spot
from ltl_oracle import holds

from ltlabs.sim.trace import RoundRecord, Trace
from ltlabs.spec.loader import parse_mission
from ltlabs.verification import TRANSIT, executed_letters, executed_word, verify_trace

# three regions on the x axis, radius 2.5; the paper agent has d̄_B = 1.0, so Definition 1
# holds within 1.5 m of a centre
CENTERS = {"A": (-7.0, 0.0), "B": (0.0, 0.0), "C": (7.0, 0.0)}
INSIDE = 2.5 - 1.0


def mission(tasks: dict[str, str | None], team_task=None, starts=None):
    starts = starts or {a: "A" for a in tasks}
    data = {
        "name": "line",
        "workspace": {"radius": 12.0, "dim": 2},
        "regions": {k: {"center": list(c), "radius": 2.5} for k, c in CENTERS.items()},
        "agents": {
            a: {
                "start": {"base": list(CENTERS[starts[a]]), "joints": [0.0]},
                "sensing_radius": 30.0,
                **({"task": t} if t else {}),
            }
            for a, t in tasks.items()
        },
    }
    if team_task:
        data["team_task"] = team_task
    return parse_mission(data, source="test")


@dataclass
class Plan:
    steps: list[dict[str, tuple[str, str]]]
    num_prefix_rounds: int

    def rounds(self):
        return self.steps


def trace_of(m, paths: list[dict[str, np.ndarray]], schedule_index=None, status="ok"):
    """A trace whose round k moves each agent along ``paths[k][agent]`` ((S, 2) base points)."""
    agents = m.agent_names
    q = {a: [] for a in agents}
    rnd, recs, t = [], [], []
    t0 = 0.0
    for k, step in enumerate(paths):
        S = len(next(iter(step.values())))
        for a in agents:
            base = step[a]
            q[a].append(np.column_stack([base, np.zeros(len(base))]))
        ts = t0 + np.arange(S) * 0.1
        t.append(ts)
        rnd.append(np.full(S, k))
        idx = schedule_index[k] if schedule_index else k
        recs.append(RoundRecord(idx, "prefix", {}, {}, float(ts[0]), float(ts[-1]), status))
        t0 = float(ts[-1]) + 0.1
    T = sum(len(x) for x in t)
    N = len(agents)
    qq = {a: np.concatenate(q[a]) for a in agents}
    return Trace(
        agents=agents,
        t=np.concatenate(t),
        round=np.concatenate(rnd),
        q=qq,
        dq={a: np.zeros_like(qq[a]) for a in agents},
        tau={a: np.zeros_like(qq[a]) for a in agents},
        c_hat=np.zeros((T, N)),
        c_true=np.zeros(N),
        beta=np.ones((T, N)),
        gamma=np.zeros((T, N)),
        V=np.zeros(T),
        link_center=np.zeros((T, 0, 2)),
        link_rotation=np.zeros((T, 0, 2, 2)),
        link_semi_axes=np.zeros((0, 2)),
        link_agent=np.zeros(0, int),
        link_name=(),
        rounds=recs,
    )


def segment(p, r, n=40):
    p, r = np.asarray(p, float), np.asarray(r, float)
    return p + np.linspace(0.0, 1.0, n)[:, None] * (r - p)


def via(*points, n=40):
    return np.concatenate([segment(a, b, n) for a, b in itertools.pairwise(points)])


def test_crossing_a_region_in_transit_breaks_G_not_b_at_the_first_sample_inside():
    m = mission({"a1": "F C & G !B"})
    path = via(CENTERS["A"], CENTERS["C"], n=71)  # straight through B
    plan = Plan([{"a1": ("A", "C")}, {"a1": ("C", "C")}], 1)
    tr = trace_of(m, [{"a1": path}])
    # ground truth from the path: the first sample within 1.5 m of B's centre
    first = int(np.flatnonzero(np.linalg.norm(path - CENTERS["B"], axis=1) <= INSIDE)[0])
    v = verify_trace(m, plan, tr)["agents"]["a1"]
    assert v["status"] == "violated"
    assert v["first_sample"] == first
    assert v["first_time"] == pytest.approx(tr.t[first])
    assert "a1 in B" in v["reason"]


def test_going_around_the_region_satisfies_G_not_b():
    m = mission({"a1": "F C & G !B"})
    path = via(CENTERS["A"], (-3.0, 6.0), (3.0, 6.0), CENTERS["C"])
    plan = Plan([{"a1": ("A", "C")}, {"a1": ("C", "C")}], 1)
    res = verify_trace(m, plan, trace_of(m, [{"a1": path}]))
    assert res["agents"]["a1"]["status"] == "satisfied"
    assert res["satisfied"]


def test_letters_are_definition_1_membership_with_a_transit_letter():
    m = mission({"a1": None})
    path = np.array([CENTERS["A"], (-5.6, 0.0), (-5.4, 0.0), (0.0, 1.4), (0.0, 1.6)])
    letters = executed_letters(m, trace_of(m, [{"a1": path}]))["a1"]
    # ‖p − p_A‖ = 0, 1.4, 1.6: in, in, transit; B at 1.4: in, at 1.6: transit
    assert letters == ["A", "A", TRANSIT, "B", TRANSIT]


def test_a_liveness_task_broken_only_by_the_cycle_has_no_first_sample():
    m = mission({"a1": "GF A & GF C"})
    plan = Plan([{"a1": ("A", "C")}, {"a1": ("C", "C")}], 1)  # goes to C, stays for ever
    tr = trace_of(m, [{"a1": via(CENTERS["A"], (0.0, 6.0), CENTERS["C"])}])
    v = verify_trace(m, plan, tr)["agents"]["a1"]
    assert v["status"] == "violated"
    assert v["first_sample"] is None
    assert "cycle" in v["reason"]


def _around(a, b):
    """A path from region a to region b avoiding the regions in between (above them)."""
    pa, pb = np.array(CENTERS[a]), np.array(CENTERS[b])
    if a == b:
        return segment(pa, pa, 5)
    up = 6.0 if abs(pa[0] - pb[0]) > 7.5 else 0.0
    return via(pa, (pa[0], up), (pb[0], up), pb, n=15)


FORMULAS = [
    "GF A & GF C",
    "G (A -> F C)",
    "F G C",
    "!B U C",
    "G !B",
    "F (A & F C)",
    "G (C -> G C)",
    "F B & G(B -> F A)",
    "A & X (C & X G A)",  # not stutter-invariant: judged on the round word
    "X X B",
]


@pytest.mark.parametrize("seed", range(12))
def test_verdicts_agree_with_an_independent_ltl_semantics(seed):
    """Random lasso plans over A, B, C, executed along paths that avoid the regions in between;
    every verdict equals the lasso semantics evaluated on the letters read from the path."""
    rng = np.random.default_rng(seed)
    regions = list(CENTERS)
    n_pre, n_suf = int(rng.integers(1, 4)), int(rng.integers(1, 3))
    seq = ["A"] + [regions[int(rng.integers(3))] for _ in range(n_pre + n_suf)]
    seq[-1] = seq[n_pre]  # the suffix cycle closes
    steps = [{"a1": (seq[k], seq[k + 1])} for k in range(n_pre + n_suf)]
    plan = Plan(steps, n_pre)
    moving = [k for k, s in enumerate(steps) if s["a1"][0] != s["a1"][1]]
    paths = [{"a1": _around(*steps[k]["a1"])} for k in moving]
    for f in FORMULAS:
        m = mission({"a1": f})
        tr = trace_of(m, paths, schedule_index=moving) if paths else None
        if tr is None:
            continue
        v = verify_trace(m, plan, tr)["agents"]["a1"]
        g = spot.formula(f)
        if spot.is_stutter_invariant(g):
            # every sample a letter; the cycle is the last suffix repetition's samples
            letters = executed_letters(m, tr)["a1"]
            last_pre = [p for p, k in enumerate(moving) if k < n_pre]
            cut = int(np.flatnonzero(tr.round == last_pre[-1])[-1]) + 1 if last_pre else 1
            lab = [{x} if x else set() for x in letters]
            pre, cyc = lab[:cut], lab[cut:] or [lab[-1]]
        else:
            pre = [{s} for s in seq[: n_pre + 1]]
            cyc = [{s} for s in seq[n_pre + 1 :]]
        expect = holds(g, pre, cyc)
        assert v["satisfied"] == expect, (f, seq, n_pre, v)


def test_stopped_run_is_incomplete_unless_its_prefix_is_already_bad():
    m = mission({"a1": "F C & G !B"})
    plan = Plan([{"a1": ("A", "C")}, {"a1": ("C", "C")}], 1)
    half = via(CENTERS["A"], (-3.0, 6.0), n=30)
    tr = trace_of(m, [{"a1": half}], status="timeout")
    assert verify_trace(m, plan, tr)["agents"]["a1"]["status"] == "incomplete"
    into_b = via(CENTERS["A"], CENTERS["B"], n=30)
    tr = trace_of(m, [{"a1": into_b}], status="timeout")
    assert verify_trace(m, plan, tr)["agents"]["a1"]["status"] == "violated"


def test_team_verdict_reads_the_joint_word():
    """Two agents swap A and C along different heights; a team task forbidding both in transit at
    once is broken at the first sample where both are outside every region (path geometry)."""
    m = mission(
        {"a1": "F C", "a2": "F A"},
        team_task="G !(a1.A & a2.A)",
        starts={"a1": "A", "a2": "C"},
    )
    plan = Plan([{"a1": ("A", "C"), "a2": ("C", "A")}, {"a1": ("C", "C"), "a2": ("A", "A")}], 1)
    p1 = via(CENTERS["A"], (-7.0, 6.0), (7.0, 6.0), CENTERS["C"], n=20)
    p2 = via(CENTERS["C"], (7.0, -6.0), (-7.0, -6.0), CENTERS["A"], n=20)
    res = verify_trace(m, plan, trace_of(m, [{"a1": p1, "a2": p2}]))
    assert res["team"]["status"] == "satisfied"
    assert res["agents"]["a1"]["satisfied"] and res["agents"]["a2"]["satisfied"]
    # a2 arrives in A before a1 leaves it: both in A at once
    p1_late = np.concatenate([np.repeat(p1[:1], 60, axis=0), p1])
    p2_early = np.concatenate([p2, np.repeat(p2[-1:], 60, axis=0)])
    res = verify_trace(m, plan, trace_of(m, [{"a1": p1_late, "a2": p2_early}]))
    both = np.flatnonzero(
        (np.linalg.norm(p1_late - CENTERS["A"], axis=1) <= INSIDE)
        & (np.linalg.norm(p2_early - CENTERS["A"], axis=1) <= INSIDE)
    )
    assert res["team"]["status"] == "violated"
    assert res["team"]["first_sample"] == int(both[0])


def test_executed_word_cycle_is_the_last_suffix_repetition():
    m = mission({"a1": None})
    # prefix A→C, then the cycle C→A, A→C executed twice: the cycle is the second repetition
    m = mission({"a1": None})
    m = type(m)(**{**m.__dict__, "simulation": type(m.simulation)(suffix_repeats=2)})
    plan = Plan([{"a1": ("A", "C")}, {"a1": ("C", "A")}, {"a1": ("A", "C")}], 1)
    legs = [("A", "C"), ("C", "A"), ("A", "C"), ("C", "A"), ("A", "C")]
    tr = trace_of(m, [{"a1": _around(*leg)} for leg in legs])
    w = executed_word(m, plan, tr, agents=["a1"])
    assert w.complete
    assert [x[0] for x in w.prefix] == ["A", TRANSIT, "C", TRANSIT, "A", TRANSIT, "C"]
    assert [x[0] for x in w.cycle] == [TRANSIT, "A", TRANSIT, "C"]
    r3 = np.flatnonzero(tr.round == 3)
    leaves_c = np.linalg.norm(tr.q["a1"][r3, :2] - CENTERS["C"], axis=1) > INSIDE
    assert w.cycle_samples[0] == int(r3[np.argmax(leaves_c)])
