"""µs per agent per control step for all of an agent's kinematics and dynamics terms.

One control step of an agent evaluates: link ellipsoid poses and frame Jacobians
(``Robot.kinematics``), det(J Jᵀ) and its gradient (``Robot.manipulability``), M(q), N(q, q̇) and
g(q). Target (issue 3 §3): ≤ 20 µs per agent per control step.

Run: ``.venv/bin/python benchmarks/kinematics_bench.py``
"""

from __future__ import annotations

import time

import numpy as np

from ltlabs.robots import build_robot
from ltlabs.spec.model import RobotSpec

MODELS = (("paper", 2), ("planar_arm", 2), ("spatial_arm", 3))


def _per_call_us(fn, qs, vs, batch=20, repeat=200):
    # Minimum over many short batches: robust to other processes sharing the cores.
    best = np.inf
    for r in range(repeat):
        lo = (r * batch) % (len(qs) - batch + 1)
        pairs = list(zip(qs[lo : lo + batch], vs[lo : lo + batch], strict=True))
        t0 = time.perf_counter()
        for q, v in pairs:
            fn(q, v)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / batch


def measure(kind: str, dim: int, n: int = 200, seed: int = 0) -> dict:
    """µs per call of each term, and per control step, for one built-in model."""
    robot = build_robot(RobotSpec(model=kind), dim)
    rng = np.random.default_rng(seed)
    qs = list(rng.uniform(-np.pi, np.pi, (n, robot.nq)))
    vs = list(rng.normal(size=(n, robot.nq)))

    def step(q, v):
        robot.kinematics(q)
        robot.manipulability(q)
        robot.mass_matrix(q)
        robot.coriolis_matrix(q, v)
        robot.gravity(q)

    return {
        "model": kind,
        "dim": dim,
        "nq": robot.nq,
        "links": len(robot.link_names),
        "kinematics": _per_call_us(lambda q, v: robot.kinematics(q), qs, vs),
        "manipulability": _per_call_us(lambda q, v: robot.manipulability(q), qs, vs),
        "M": _per_call_us(lambda q, v: robot.mass_matrix(q), qs, vs),
        "N": _per_call_us(robot.coriolis_matrix, qs, vs),
        "g": _per_call_us(lambda q, v: robot.gravity(q), qs, vs),
        "step": _per_call_us(step, qs, vs),
    }


def main(argv=None) -> int:
    print("µs per agent per control step: kin = link poses + frame Jacobians; manip = det(J Jᵀ)")
    print("and its exact gradient; kin+manip = all its kinematics (target ≤ 20 µs); step = kin +")
    print("manip + M + N + g measured together")
    print(
        f"{'model':<12}{'dim':>4}{'nq':>4}{'L':>3}{'kin':>8}{'manip':>8}{'kin+manip':>11}"
        f"{'M':>7}{'N':>7}{'g':>7}{'step':>8}"
    )
    for kind, dim in MODELS:
        r = measure(kind, dim)
        print(
            f"{r['model']:<12}{r['dim']:>4}{r['nq']:>4}{r['links']:>3}{r['kinematics']:>8.2f}"
            f"{r['manipulability']:>8.2f}{r['kinematics'] + r['manipulability']:>11.2f}"
            f"{r['M']:>7.2f}{r['N']:>7.2f}{r['g']:>7.2f}{r['step']:>8.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
