"""Cost of the collision barriers (value + analytic gradient), per ellipsoid pair.

Run: ``.venv/bin/python benchmarks/geometry_bench.py``. Pairs are random separated pairs (the
controller's operating regime), vectorised over 1, 100 and 10,000 pairs; each figure is the best
of several repeats (wall clock). coal's signed distance (no gradient, one pair per call) is
timed in the same run for scale. If ``benchmarks/kinematics_bench.py`` exists, its figures are
printed after these.

The second table compares the numpy reference with the compiled rows of
:mod:`ltlabs.geometry.compiled` (numba) at the sizes a controller meets (P = 1, 6, 50, 500):
called from Python (``pair_barriers``, numba's dispatch included) and from compiled code, the way
the team kernel calls ``barrier_row_2d/3d`` (a jitted loop over the rows into preallocated
arrays). numba's compile (or cache load) happens before the clock starts and is timed apart.
"""

from __future__ import annotations

import importlib.util
import pathlib
import time

import coal
import numpy as np

from ltlabs.geometry import pair_barrier, pair_separated

SIZES = (1, 100, 10_000)
COMPILED_SIZES = (1, 6, 50, 500)
CASES = (  # (label, dim, kind); the defaults first
    ("2D auto  (paper Σδ(Δ), gated)", 2, "auto"),
    ("3D auto  (pencil root gap)   ", 3, "auto"),
    ("2D paper (as written)        ", 2, "paper"),
    ("2D pencil                    ", 2, "pencil"),
    ("3D paper (not sound)         ", 3, "paper"),
)


def _rotations(rng, n, d):
    if d == 2:
        t = rng.uniform(0, 2 * np.pi, n)
        return np.stack([np.cos(t), -np.sin(t), np.sin(t), np.cos(t)], -1).reshape(n, 2, 2)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
        ],
        -1,
    ).reshape(n, 3, 3)  # fmt: skip


def separated_pairs(n: int, d: int, *, seed: int = 0):
    """n random separated pairs: semi-axes 0.1–0.6 m, centres 0.5–3 m apart."""
    rng = np.random.default_rng(seed)
    m = 3 * n + 10
    ca = rng.uniform(-5, 5, (m, d))
    u = rng.normal(size=(m, d))
    cb = ca + u / np.linalg.norm(u, axis=1, keepdims=True) * rng.uniform(0.5, 3, (m, 1))
    sa, sb = rng.uniform(0.1, 0.6, (m, d)), rng.uniform(0.1, 0.6, (m, d))
    Ra, Rb = _rotations(rng, m, d), _rotations(rng, m, d)
    keep = np.nonzero(pair_separated(ca, Ra, sa, cb, Rb, sb))[0][:n]
    return tuple(x[keep] for x in (ca, Ra, sa, cb, Rb, sb))


def _best_us_per_pair(fn, P: int, budget: float = 0.3) -> float:
    fn()
    reps = max(1, int(budget / max(1e-6, _once(fn))))
    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t) / reps)
    return best / P * 1e6


def _once(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def bench_geometry() -> list[str]:
    lines = [
        "µs per pair, value + gradient (best of 5)",
        f"{'':32s}" + "".join(f"{f'P={P:,}':>12s}" for P in SIZES),
    ]
    for label, d, kind in CASES:
        row = []
        for P in SIZES:
            pose = separated_pairs(P, d, seed=P + d)
            row.append(
                _best_us_per_pair(lambda pose=pose, kind=kind: pair_barrier(*pose, kind=kind), P)
            )
        lines.append(f"{label:32s}" + "".join(f"{x:12.2f}" for x in row))
    pose = separated_pairs(1000, 3, seed=7)
    shapes = [
        (coal.Ellipsoid(*pose[2][i]), coal.Transform3s(pose[1][i], pose[0][i]),
         coal.Ellipsoid(*pose[5][i]), coal.Transform3s(pose[4][i], pose[3][i]))
        for i in range(1000)
    ]  # fmt: skip
    req = coal.DistanceRequest()

    def run_coal():
        for s1, t1, s2, t2 in shapes:
            coal.distance(s1, t1, s2, t2, req, coal.DistanceResult())

    lines.append(
        f"{'coal.distance 3D (value only)':32s}{'':24s}"
        f"{_best_us_per_pair(run_coal, 1000):12.2f}  (Python loop, 1,000 pairs)"
    )
    return lines


def bench_compiled() -> list[str]:
    """numpy vs compiled µs per pair (value + all four gradients), compile excluded."""
    t0 = time.perf_counter()
    from numba import njit

    from ltlabs.geometry import compiled

    @njit  # not cached: numba's cache would keep old rows after compiled.py changes
    def rows_2d(reps, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb):
        for _ in range(reps):
            for p in range(ca.shape[0]):
                compiled.barrier_row_2d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)

    @njit  # not cached: numba's cache would keep old rows after compiled.py changes
    def rows_3d(reps, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb):
        for _ in range(reps):
            for p in range(ca.shape[0]):
                compiled.barrier_row_3d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)

    t_import = time.perf_counter() - t0  # the loops above are compiled below, with the rows
    t0 = time.perf_counter()
    for d, rows in ((2, rows_2d), (3, rows_3d)):
        pose = [np.ascontiguousarray(x) for x in separated_pairs(2, d, seed=1)]
        rows(1, *pose, *compiled.pair_barriers(*pose))
    t_compile = time.perf_counter() - t0
    lines = [
        "",
        "numpy vs compiled (numba), µs per pair, value + gradients (best of 5); random separated "
        "pairs",
        f"{'':34s}" + "".join(f"{f'P={P:,}':>10s}" for P in COMPILED_SIZES),
    ]
    for d, rows in ((2, rows_2d), (3, rows_3d)):
        table: dict[str, list[float]] = {"numpy pair_barrier": [], "compiled, from Python": []}
        table["compiled, from compiled code"] = []
        for P in COMPILED_SIZES:
            pose = [np.ascontiguousarray(x) for x in separated_pairs(P, d, seed=P + 10 * d)]
            out = compiled.pair_barriers(*pose)
            table["numpy pair_barrier"].append(
                _best_us_per_pair(lambda p=pose: pair_barrier(*p), P)
            )
            table["compiled, from Python"].append(
                _best_us_per_pair(lambda p=pose: compiled.pair_barriers(*p), P)
            )
            # Repeated inside the jitted loop: no Python dispatch in the figure.
            reps = max(1, 2000 // P)
            table["compiled, from compiled code"].append(
                _best_us_per_pair(lambda p=pose, o=out, f=rows, n=reps: f(n, *p, *o), P * reps)
            )
        for label, row in table.items():
            lines.append(f"{f'{d}D {label}':34s}" + "".join(f"{x:10.3f}" for x in row))
    lines.append(
        f"(not timed above: importing numba + ltlabs.geometry.compiled {t_import:.2f} s, "
        f"compiling or loading the cached rows {t_compile:.2f} s)"
    )
    return lines


def _kinematics_lines() -> list[str]:
    path = pathlib.Path(__file__).with_name("kinematics_bench.py")
    if not path.exists():
        return []
    spec = importlib.util.spec_from_file_location("kinematics_bench", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    if hasattr(mod, "bench_kinematics"):
        return ["", *mod.bench_kinematics()]
    print()
    mod.main()
    return []


def main() -> int:
    for line in bench_geometry():
        print(line)
    for line in bench_compiled():
        print(line)
    for line in _kinematics_lines():
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
