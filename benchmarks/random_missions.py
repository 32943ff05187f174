"""Seeded random missions of the kind the robustness study asks for: 2–4 paper agents, 3–5
regions, random tasks, a random must-stay tree, friction 0–0.5.

Each mission is drawn, then kept only if every assumption check of ``ltlabs check`` passes, every
must-stay pair starts at least ``controller.goal_connect_margin`` inside its d_con (the margin the
goal placement keeps at every round's end: the start is where round 0 begins, as a goal is where
the next round begins; closer starts make the first input ≈ 1e5, see docs/robustness.md) and
the planner finds a plan (rejection sampling; the draw number that produced it is recorded, so
``random_mission(seed)`` is reproducible alone).

    python benchmarks/random_missions.py 5      # print 5 missions as YAML
"""

from __future__ import annotations

import sys

import numpy as np

R0 = 14.0  # workspace radius (the paper's 12 fits three regions, not five)
D_BAR = 1.0  # d̄_B of the paper agent
GOAL_CONNECT_MARGIN = 0.5  # controller.goal_connect_margin of every mission [m]
TEMPLATES = (
    "F {a}",
    "F ({a} & F {b})",
    "GF {a} & GF {b}",
    "F {a} & G !{c}",
    "G F {a}",
    "F G {a}",
    "!{c} U {a}",
)


def _regions(rng, k):
    for _ in range(2000):
        out = []
        for _ in range(k):
            r = float(rng.uniform(3.0, 3.8))
            for _ in range(200):
                p = rng.uniform(-R0, R0, 2)
                if R0 - np.linalg.norm(p) - r < 0.3:
                    continue
                if all(np.linalg.norm(p - q) - (2 * D_BAR + r + s) >= 0.5 for q, s in out):
                    out.append((p, r))
                    break
        if len(out) == k:
            return out
    raise RuntimeError("cannot place the regions")


def draw(rng) -> dict:
    """One random spec (as ``yaml.safe_load`` would return it), not yet checked."""
    k = int(rng.integers(3, 6))
    n = int(rng.integers(2, 5))
    regs = _regions(rng, k)
    names = [f"r{i}" for i in range(k)]
    agents = {}
    placed = []
    for i in range(n):
        a = f"a{i + 1}"
        home = int(rng.integers(k))
        c, r = regs[home]
        for _ in range(200):
            rad = (r - D_BAR - 0.05) * np.sqrt(rng.uniform())
            th = rng.uniform(0, 2 * np.pi)
            p = c + rad * np.array([np.cos(th), np.sin(th)])
            if all(np.linalg.norm(p - q) >= 2.6 for q in placed):
                break
        placed.append(p)
        # the link points away from the region's centre (away from neighbours placed there)
        joint = float(np.arctan2(*(p - c)[::-1])) if np.linalg.norm(p - c) > 0.1 else 0.0
        others = [x for x in range(k) if x != home]
        ia, ib = rng.choice(others, 2, replace=len(others) < 2)
        ic = [x for x in others if x not in (ia,)]
        tpl = TEMPLATES[int(rng.integers(len(TEMPLATES)))]
        task = tpl.format(a=names[ia], b=names[ib], c=names[ic[0]] if ic else names[ib])
        agents[a] = {
            "start": {"base": [float(x) for x in p], "joints": [joint]},
            "sensing_radius": float(rng.uniform(10.0, 16.0)),
            "task": task,
        }
        if i:  # a random must-stay tree: each agent tied to one agent before it
            agents[a]["connected_to"] = [f"a{int(rng.integers(i)) + 1}"]
    return {
        "name": "random",
        "workspace": {"radius": R0, "dim": 2},
        "regions": {
            nm: {"center": [float(x) for x in c], "radius": r}
            for nm, (c, r) in zip(names, regs, strict=True)
        },
        "agents": agents,
        # goals 0.5 m inside d_con rather than the default 0.2 m: with d_con of 10–16 m, 0.2 m
        # leaves the next round starting at a connectivity factor ≈ 1e-4, β ≈ 1e-5 and a first
        # input ≈ 2e5 (random-4 of the first 16: a torque alarm; docs/robustness.md)
        "controller": {"goal_connect_margin": GOAL_CONNECT_MARGIN},
        "simulation": {
            "friction": {a: float(rng.uniform(0.0, 0.5)) for a in agents},
            "max_time_per_round": 200.0,
        },
    }


def start_connect_margin(m) -> float:
    """min over must-stay pairs of d_con_ij − ‖p_Bi − p_Bj‖ at the start (d_con_ij the smaller
    sensing radius, as the controller's connectivity factor uses)."""
    out = np.inf
    for a, b in m.connectivity_pairs:
        pa, pb = (np.asarray(m.agent(x).start_base, float) for x in (a, b))
        d_con = min(m.agent(a).sensing_radius, m.agent(b).sensing_radius)
        out = min(out, d_con - float(np.linalg.norm(pa - pb)))
    return float(out)


def random_mission(seed: int, *, max_draws: int = 200):
    """(spec dict, Mission, draws) for ``seed``: the first draw that passes every assumption
    check and has a plan."""
    from ltlabs.abstraction.assumptions import check_assumptions
    from ltlabs.errors import LtlabsError
    from ltlabs.planning import plan_mission
    from ltlabs.spec import parse_mission

    rng = np.random.default_rng([20261216, seed])
    for d in range(1, max_draws + 1):
        data = draw(rng)
        data["name"] = f"random-{seed}"
        try:
            m = parse_mission(data, source=f"random-{seed}")
            if not all(c.passed for c in check_assumptions(m)):
                continue
            if start_connect_margin(m) < m.controller.goal_connect_margin:
                continue
            plan_mission(m)
        except LtlabsError:
            continue
        return data, m, d
    raise RuntimeError(f"seed {seed}: no valid mission in {max_draws} draws")


if __name__ == "__main__":
    import yaml

    for s in range(int(sys.argv[1]) if len(sys.argv) > 1 else 3):
        data, _m, draws = random_mission(s)
        print(f"# seed {s} (draw {draws})")
        print(yaml.safe_dump(data, sort_keys=False))
