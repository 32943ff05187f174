"""``ltlabs sweep SPEC --runs N [--vary KEY=…]… [--dask ADDRESS|local] [--workers W]``: Monte
Carlo robustness of one spec (see :mod:`ltlabs.sweep.study` for the ``--vary`` forms).

Steps: load and validate the spec, check the output directory, build the runs (seeded), run them
on a process pool (all cores by default) or on Dask, with a progress bar on stderr, then write
``sweep.csv``, ``sweep.json``, ``sweep.png`` and the traces of failed runs under ``failed/``,
and print the rates. ``sweep.log`` in the output directory logs every finished run (status,
verification, wall time, how many are done and ok) and the result, for sweeps followed off a
terminal. Exit codes: 0 the sweep ran (failed runs are results, not errors); 1 bad
input; 130 interrupted (the runs finished so far are written).
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlabs.abstraction.assumptions import require_valid
from ltlabs.spec import load_mission

if TYPE_CHECKING:
    from ltlabs.spec.model import Mission
    from ltlabs.sweep import RunTask
    from ltlabs.sweep.study import Vary

SWEEP_LOG = "sweep.log"
log = logging.getLogger("ltlabs.sweep")


def _fmt_q(q: dict[str, float] | None, fmt: str) -> str:
    if not q:
        return "—"
    return f"min {q['min']:{fmt}}, median {q['median']:{fmt}}, max {q['max']:{fmt}}"


def format_aggregate(agg: dict[str, Any]) -> str:
    n = agg["runs"]
    lines = [
        f"runs: {n}; ok {agg['ok']} ({100 * (agg['success_rate'] or 0):.1f} %), verified by Spot "
        f"{agg['verified']} ({100 * (agg['verification_rate'] or 0):.1f} %); status "
        + ", ".join(f"{k} {v}" for k, v in sorted(agg["status"].items())),
        f"stalls {agg['stalls']} (recovered {agg['stalls_recovered']}), retries {agg['retries']}, "
        f"replans {agg['replans']}",
        f"min clearance [m]: {_fmt_q(agg['min_clearance'], '.3f')}",
        f"min connectivity margin [m]: {_fmt_q(agg['min_connectivity_margin'], '.3f')}",
        f"peak ‖τ_i‖: {_fmt_q(agg['peak_tau'], '.1f')}",
    ]
    if agg["guarantees"]:
        lines.append(
            "failed guarantees: " + ", ".join(f"{k} {v}" for k, v in agg["guarantees"].items())
        )
    return "\n".join(lines)


def run_sweep(args: argparse.Namespace) -> int:
    from ltlabs.commands.run import default_out_dir, run_log
    from ltlabs.sweep import make_tasks, parse_vary
    from ltlabs.sweep.study import prepare_sweep_dir

    mission = load_mission(args.spec)
    require_valid(mission)
    varies = [parse_vary(v) for v in args.vary or []]
    seed = mission.simulation.seed if args.seed is None else args.seed
    planned = args.runs * math.prod(len(v.values) for v in varies if v.kind == "grid")
    if planned >= 5000:  # the loader's checks take ~0.5 ms a run
        print(f"sweep: checking the varied values of {planned:,} runs ...", file=sys.stderr)
    tasks = make_tasks(mission, varies, args.runs, seed)  # every varied value checked first
    out = prepare_sweep_dir(
        Path(args.out) if args.out is not None else default_out_dir(mission.name, "-sweep")
    )
    engine = f"dask {args.dask}" if args.dask else "process pool"
    print(f"sweep: {len(tasks)} runs of {mission.name} on {engine}", flush=True)
    with run_log(out / SWEEP_LOG):
        log.info(
            "ltlabs sweep %s: %d runs of %s on %s", args.spec, len(tasks), mission.name, engine
        )
        return _sweep(args, mission, varies, seed, out, tasks, engine)


def _log_run(r: dict[str, Any], done: list[dict[str, Any]], total: int) -> None:
    """One line of ``sweep.log`` per finished run."""
    log.info(
        "run %d done (%d of %d, %d ok): %s, verification %s, %.1f s wall%s",
        r["run"],
        len(done),
        total,
        sum(x["status"] == "ok" for x in done),
        r["status"],
        r.get("verification"),
        r.get("wall_seconds") or 0.0,
        f", {r['label']}" if r.get("label") else "",
    )


def _print_results(results: list[dict[str, Any]], wall: float, out: Path, files: list[str]) -> None:
    """The aggregate table, the per-grid-point lines and where the files are."""
    from ltlabs.sweep import aggregate, by_label

    text = format_aggregate(aggregate(results))
    log.info("%d runs in %.1f s wall\n%s", len(results), wall, text)
    print(text)
    groups = by_label(results)
    if len(groups) > 1:
        print("per grid point:")
        for label, agg in groups.items():
            print(
                f"  {label}: ok {agg['ok']}/{agg['runs']}, verified {agg['verified']}, "
                f"timeouts {agg['timeouts']}, stalls {agg['stalls']}"
            )
    print(
        f"{len(results)} runs in {wall:.1f} s wall; files in {out}/: "
        f"{', '.join([*files[:3], SWEEP_LOG])}"
        + (f" and {len(files) - 3} failed traces under failed/" if len(files) > 3 else "")
    )


def _sweep(
    args: argparse.Namespace,
    mission: Mission,
    varies: list[Vary],
    seed: int,
    out: Path,
    tasks: list[RunTask],
    engine: str,
) -> int:
    from ltlabs.sweep import run_dask, run_pool, write_results

    wall0 = time.perf_counter()
    done: list[dict[str, Any]] = []

    def finished(r: dict[str, Any]) -> None:
        done.append(r)
        _log_run(r, done, len(tasks))

    interrupted = False
    try:
        # compile (or load) the kernels once here, into the cache the workers load, instead of
        # in every worker at once (ltlabs.geometry.jit says so while it compiles)
        from ltlabs.sim.warmup import warm_up

        warm_up()
        if args.dask:
            results = run_dask(
                tasks, args.dask, workers=args.workers, quiet=args.quiet, on_result=finished
            )
        else:
            results = run_pool(tasks, workers=args.workers, quiet=args.quiet, on_result=finished)
    except KeyboardInterrupt:
        interrupted = True
        results = sorted(done, key=lambda r: r["run"])
    wall = time.perf_counter() - wall0
    header = {
        "spec": str(args.spec),
        "mission": mission.name,
        "engine": engine,
        "workers": args.workers,
        "seed": seed,
        "runs_requested": len(tasks),
        "interrupted": interrupted,
        "varies": [{"key": v.key, "kind": v.kind, "values": list(v.values)} for v in varies],
        "wall_seconds": round(wall, 3),
    }
    files = write_results(out, header, results)
    _print_results(results, wall, out, files)
    if interrupted:
        log.warning("interrupted after %d of %d runs", len(results), len(tasks))
        print(f"ltlabs: interrupted after {len(results)} of {len(tasks)} runs", file=sys.stderr)
        return 130
    return 0
