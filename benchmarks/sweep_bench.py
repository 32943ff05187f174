"""Robustness sweeps (issue 8's done-when targets); prints counts and wall times.

    python benchmarks/sweep_bench.py random [--missions 100] [--engine pool|dask|both]
    python benchmarks/sweep_bench.py friction [--scales 0.2,0.5,1,2,5,10,20] [--engine pool]

``random``: seeded random missions (benchmarks/random_missions.py: 2–4 paper agents, 3–5
regions, random tasks, must-stay trees, friction 0–0.5), every plan executed to the end and
checked by Spot; counts of ok / timeouts / guarantee violations / verified, stalls, retries,
recoveries, replans, and the wall time per engine (``both``: the process pool, then a Dask
LocalCluster on the same runs, and whether they agree run for run).

``friction``: the paper spec with its friction multiplied by each scale, for both friction models
(``dissipative`` c‖q‖Rq̇, ``adversarial`` −c‖q‖q̇) with adaptation (σ = 0.01) and without
(σ = 0); a table of the outcomes and the plot ``docs/img/friction_sweep.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))


def _engines(name):
    return ["pool", "dask"] if name == "both" else [name]


def _run(tasks, engine, workers):
    from ltlabs.sweep import run_dask, run_pool

    t0 = time.perf_counter()
    if engine == "pool":
        res = run_pool(tasks, workers=workers)
    else:
        res = run_dask(tasks, "local", workers=workers)
    return res, time.perf_counter() - t0


COUNTS = (
    "runs",
    "ok",
    "timeouts",
    "violations",
    "verified",
    "stalls",
    "stalls_recovered",
    "retries",
    "replans",
)


def bench_random(args):
    from random_missions import random_mission

    from ltlabs.sweep import RunTask, aggregate, comparable

    t0 = time.perf_counter()
    tasks = []
    for s in range(args.missions):
        _data, m, _draws = random_mission(args.first + s)
        tasks.append(RunTask(s, args.first + s, m, (), True, f"random-{args.first + s}"))
    print(f"{len(tasks)} random missions generated in {time.perf_counter() - t0:.1f} s", flush=True)
    out, summary = {}, {"missions": args.missions, "first_seed": args.first, "engines": {}}
    for engine in _engines(args.engine):
        res, wall = _run(tasks, engine, args.workers)
        agg = aggregate(res)
        out[engine] = res
        row = {k: agg[k] for k in COUNTS}
        row.update(
            status=agg["status"],
            wall_seconds=round(wall, 1),
            cpu_seconds=round(agg["cpu_seconds"], 1),
            workers=args.workers or "all",
            simulated_seconds=round(agg["simulated_seconds"], 1),
            not_ok=[
                {k: r.get(k) for k in ("label", "status", "guarantee", "verification", "error")}
                for r in res
                if r["status"] != "ok" or r["verification"] != "satisfied"
            ],
        )
        summary["engines"][engine] = row
        print(
            f"{engine}: {agg['runs']} runs in {wall:.1f} s wall, {agg['cpu_seconds']:.1f} s CPU "
            f"in the runs ({args.workers or 'all'} workers); ok {agg['ok']}, timeouts "
            f"{agg['timeouts']}, guarantee violations {agg['violations']}, verified by Spot "
            f"{agg['verified']}; stalls {agg['stalls']}, recovered {agg['stalls_recovered']}, "
            f"retries {agg['retries']}, replans {agg['replans']}; "
            f"{agg['simulated_seconds']:.0f} s simulated",
            flush=True,
        )
        for r in row["not_ok"]:
            print(
                f"  not ok: {r['label']}: {r['status']} {r['guarantee'] or ''} "
                f"verification {r['verification']} {r['error'] or ''}"
            )
    if len(out) == 2:
        same = comparable(out["pool"]) == comparable(out["dask"])
        summary["identical_results"] = same
        print(f"pool and LocalCluster results identical run for run: {same}")
    dest = ROOT / "out" / "bench"
    dest.mkdir(parents=True, exist_ok=True)
    for engine, res in out.items():
        for r in res:
            r.pop("trace_npz", None)
        (dest / f"random_{engine}.json").write_text(
            json.dumps(
                {"summary": summary["engines"][engine], "results": res}, indent=1, default=str
            )
        )
    path = dest / "random_summary.json"
    path.write_text(json.dumps(summary, indent=1, default=str) + "\n")
    print(f"counts: {path.relative_to(ROOT)}; per run: out/bench/random_<engine>.json")


def bench_friction(args):
    from ltlabs.spec import load_mission
    from ltlabs.sweep import make_tasks, parse_vary

    m = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
    varies = [
        parse_vary(f"friction-scale={args.scales}"),
        parse_vary("simulation.friction_model=dissipative,adversarial"),
        parse_vary("controller.sigma=0.01,0"),
    ]
    tasks = make_tasks(m, varies, 1, seed=m.simulation.seed)
    # every run with the spec's own seed: the grid differs only in the varied parameters
    tasks = [type(t)(t.run, m.simulation.seed, t.mission, t.params, True, t.label) for t in tasks]
    engine = _engines(args.engine)[0]
    saved = ROOT / "out" / "bench" / "friction.json"
    if args.replot:  # the table and plot again from the last run's results
        res, wall = json.loads(saved.read_text()), 0.0
    else:
        res, wall = _run(tasks, engine, args.workers)
    print(f"{len(res)} runs of the paper spec in {wall:.1f} s wall on {engine}")
    rows = {}
    for r in res:
        p = r["params"]
        key = (p["simulation.friction_model"], float(p["controller.sigma"]))
        cell = r["status"] if r["status"] != "violated" else f"violated ({r['guarantee']})"
        rows.setdefault(key, {})[float(p["friction-scale"])] = (cell, r)
    scales = sorted({float(x) for x in args.scales.split(",")})
    head = "| friction model | σ | " + " | ".join(f"×{s:g}" for s in scales) + " |"
    print(head)
    print("|" + "---|" * (2 + len(scales)))
    for (model, sigma), cells in sorted(rows.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
        print(f"| {model} | {sigma:g} | " + " | ".join(cells[s][0] for s in scales) + " |")
    _plot_friction(rows, scales, ROOT / "docs" / "img" / "friction_sweep.png")
    dest = ROOT / "out" / "bench"
    dest.mkdir(parents=True, exist_ok=True)
    for r in res:
        r.pop("trace_npz", None)
    (dest / "friction.json").write_text(json.dumps(res, indent=1, default=str))


def _plot_friction(rows, scales, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    styles = {
        ("dissipative", 0.01): ("tab:blue", "-o"),
        ("dissipative", 0.0): ("tab:blue", ":x"),
        ("adversarial", 0.01): ("tab:red", "-o"),
        ("adversarial", 0.0): ("tab:red", ":x"),
    }
    for key, cells in rows.items():
        color, ls = styles.get(key, ("k", "-"))
        lab = f"{key[0]}, σ = {key[1]:g}"
        ok = [s for s in scales if cells[s][1]["status"] == "ok"]
        bad = [s for s in scales if cells[s][1]["status"] != "ok"]
        dur = [cells[s][1]["simulated_seconds"] for s in ok]
        axes[0].plot(ok, dur, ls, color=color, label=lab)
        if bad:
            axes[0].scatter(bad, [0.0] * len(bad), marker="v", color=color, s=50)
        cl = [cells[s][1]["min_clearance"] for s in ok]
        axes[1].plot(ok, cl, ls, color=color, label=lab)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("friction × (paper's c_i)")
    axes[0].set_ylabel("simulated time to finish [s]\n(▼ at 0: run failed)")
    axes[1].set_ylabel("min clearance between links [m]")
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        "paper spec under scaled friction: both models, with and without adaptation", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"plot: {path.relative_to(ROOT)}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="which", required=True)
    r = sub.add_parser("random")
    r.add_argument("--missions", type=int, default=100)
    r.add_argument("--first", type=int, default=0, help="first mission seed")
    r.add_argument("--engine", choices=("pool", "dask", "both"), default="both")
    r.add_argument("--workers", type=int)
    f = sub.add_parser("friction")
    f.add_argument("--scales", default="0.2,0.5,1,2,5,10,20")
    f.add_argument("--engine", choices=("pool", "dask"), default="pool")
    f.add_argument("--workers", type=int)
    f.add_argument(
        "--replot", action="store_true", help="table and plot from out/bench/friction.json"
    )
    args = p.parse_args(argv)
    bench_random(args) if args.which == "random" else bench_friction(args)


if __name__ == "__main__":
    main()
