"""A Monte Carlo robustness study of one spec: parameters to vary, the runs they make, and the
results as CSV, JSON and plots.

``--vary KEY=VALUE`` forms (KEY as in :func:`ltlabs.sweep.runs.apply_params`):

- ``KEY=LO:HI``: sampled uniformly in [LO, HI] for every run (seeded);
- ``KEY=A,B,C``: a grid axis; the study runs ``--runs`` runs at every point of the Cartesian
  product of the grid axes;
- ``KEY=V``: the same value for every run.

Run r has seed ``seed + r`` (its ``simulation.seed``: goal placement and perturbations) and its
sampled values come from ``numpy.random.default_rng([seed, r])``: every run is reproducible
alone from its seed and the study's options.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.errors import LtlabsError
from ltlabs.spec.loader import MAX_MAGNITUDE
from ltlabs.spec.ltl import suggest
from ltlabs.sweep.runs import RESULT_KEYS, Result, RunTask

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ltlabs.spec.model import Mission

SWEEP_FORMAT = "ltlabs-sweep/1"
MAX_RUNS = 100_000
NUMERIC_SPECIAL = ("friction-scale", "start-jitter")


@dataclass(frozen=True)
class Vary:
    key: str
    kind: str  # "range", "grid" or "const"
    values: tuple[Any, ...]


def _value(text: str) -> Any:
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    try:
        x = float(t)
    except ValueError:
        return t
    return int(x) if x.is_integer() and "." not in t and "e" not in t.lower() else x


def parse_vary(text: str) -> Vary:
    """``KEY=LO:HI`` | ``KEY=A,B,C`` | ``KEY=V`` (see the module docstring)."""
    key, eq, rest = text.partition("=")
    key = key.strip()
    if not eq or not key or not rest.strip():
        raise LtlabsError(f"--vary {text!r}: expected KEY=LO:HI, KEY=A,B,C or KEY=VALUE")
    if key not in NUMERIC_SPECIAL and key not in _variable_keys():
        section = key.partition(".")[0]
        known = sorted(k for k in _variable_keys() if k.startswith(section + "."))
        hint = suggest(key, known) if known else ""
        raise LtlabsError(
            f"--vary {text!r}: unknown key {key!r}{hint} (expected simulation.<key>, "
            "controller.<key>, friction-scale or start-jitter)"
        )
    if ":" in rest:
        lo, _, hi = rest.partition(":")
        a, b = _value(lo), _value(hi)
        if not all(_finite(x) for x in (a, b)):
            raise LtlabsError(f"--vary {text!r}: a range LO:HI needs two finite numbers")
        if b < a:
            raise LtlabsError(f"--vary {text!r}: empty range ({b} < {a})")
        vary = Vary(key, "range", (float(a), float(b)))
    elif "," in rest:
        vary = Vary(key, "grid", tuple(_value(x) for x in rest.split(",")))
    else:
        vary = Vary(key, "const", (_value(rest),))
    if key in NUMERIC_SPECIAL:
        for x in vary.values:
            if not (_finite(x) and 0 <= x <= MAX_MAGNITUDE):
                raise LtlabsError(
                    f"--vary {text!r}: {key} takes numbers from 0 to {MAX_MAGNITUDE:g}, got {x!r}"
                )
    return vary


def _finite(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _variable_keys() -> set[str]:
    """``simulation.<key>`` / ``controller.<key>`` that ``--vary`` can set: the spec file's
    dotted keys of one value in those sections (:func:`ltlabs.spec.options.option_keys`), and
    the shorthand ``simulation.disturbance`` (:func:`ltlabs.sweep.runs.apply_params`)."""
    from ltlabs.spec.options import option_keys

    reactive = {"environment.seed"}  # issue 18: ltlabs.planning.strategy.environment_seed
    return {
        *option_keys("simulation"),
        *option_keys("controller"),
        "simulation.disturbance",
        *reactive,
    }


def make_tasks(
    mission: Mission, varies: Sequence[Vary], runs: int, seed: int, *, keep_traces: bool = True
) -> list[RunTask]:
    """The runs of the study: ``runs`` at every grid point, run numbers 0, 1, …"""
    grid = [v for v in varies if v.kind == "grid"]
    points = list(itertools.product(*(v.values for v in grid))) or [()]
    total = runs * len(points)
    if total > MAX_RUNS:
        raise LtlabsError(
            f"{total} runs ({runs} × {len(points)} grid points) exceed the limit of {MAX_RUNS}"
        )
    tasks = []
    r = 0
    text = {v.key: _vary_text(v) for v in varies}
    for v in varies:
        if v.kind == "range" and v.key not in NUMERIC_SPECIAL:
            # the loader's checks of a number are bounds: both ends pass, so does every sample
            for end, x in zip(("LO", "HI"), v.values, strict=True):
                _check_params(mission, [(v.key, x)], f"the range's {end}", text)
    for point in points:
        for _ in range(runs):
            rng = np.random.default_rng([seed, r])
            params = []
            for v in varies:
                if v.kind == "range":
                    params.append((v.key, float(rng.uniform(*v.values))))
                elif v.kind == "const":
                    params.append((v.key, v.values[0]))
            params.extend((g.key, x) for g, x in zip(grid, point, strict=True))
            label = " ".join(f"{g.key}={x}" for g, x in zip(grid, point, strict=True))
            _check_params(mission, params, f"run {r}", text)
            tasks.append(RunTask(r, seed + r, mission, tuple(params), keep_traces, label))
            r += 1
    return tasks


def _vary_text(v: Vary) -> str:
    if v.kind == "range":
        return f"{v.key}={v.values[0]:g}:{v.values[1]:g}"
    return f"{v.key}={','.join(str(x) for x in v.values)}"


def _check_params(
    mission: Mission, params: Sequence[tuple[str, object]], where: str, text: dict[str, str]
) -> None:
    """The varied values ``params`` (of a run, or a range's end: ``where``) through the loader's
    checks of the spec file, before any run starts (start-jitter moves the bases inside their
    start regions: checked in the run)."""
    from ltlabs.errors import SpecError
    from ltlabs.sweep.runs import apply_params

    options = [(k, x) for k, x in params if k != "start-jitter"]
    if not options:
        return
    try:
        apply_params(mission, options, None)
    except SpecError as exc:
        loc = exc.location
        keys = [k for k, _ in options if loc == k or loc.startswith(k + ".")]
        if not keys and loc.startswith("simulation.friction") and "friction-scale" in text:
            keys = ["friction-scale"]
        key = keys[0] if keys else options[0][0]
        raise LtlabsError(
            f"--vary {text.get(key, key)!r}: {loc}: {exc.message} ({where}; the check the "
            "spec file gets)"
        ) from None


def _quantiles(xs: Iterable[float | None]) -> dict[str, float] | None:
    xs = np.array([x for x in xs if x is not None and math.isfinite(x)], float)
    if not xs.size:
        return None
    q = np.quantile(xs, [0.0, 0.05, 0.5, 0.95, 1.0])
    return dict(zip(("min", "p5", "median", "p95", "max"), (float(x) for x in q), strict=True))


def aggregate(results: list[Result]) -> Result:
    """Counts and rates of a list of run results, and the distributions of the margins."""
    n = len(results)
    status: dict[str, int] = {}
    for r in results:
        status[r["status"]] = status.get(r["status"], 0) + 1
    guarantees: dict[str, int] = {}
    for r in results:
        if r.get("guarantee"):
            guarantees[r["guarantee"]] = guarantees.get(r["guarantee"], 0) + 1
    ok = status.get("ok", 0)
    verified = sum(r.get("verification") == "satisfied" for r in results)
    return {
        "runs": n,
        "ok": ok,
        "success_rate": ok / n if n else None,
        "verified": verified,
        "verification_rate": verified / n if n else None,
        "status": status,
        "guarantees": guarantees,
        "timeouts": status.get("timeout", 0),
        # runs that broke a monitored guarantee (a timeout is counted above, not here)
        "violations": sum(k != "time limit" for r in results if (k := r.get("guarantee"))),
        "stalls": sum(r.get("stalls") or 0 for r in results),
        "stalls_recovered": sum(r.get("recovered") or 0 for r in results),
        "retries": sum(r.get("retries") or 0 for r in results),
        "replans": sum(r.get("replans") or 0 for r in results),
        "min_clearance": _quantiles(r.get("min_clearance") for r in results),
        "min_connectivity_margin": _quantiles(r.get("min_connectivity_margin") for r in results),
        "peak_tau": _quantiles(r.get("peak_tau") for r in results),
        "simulated_seconds": sum(r.get("simulated_seconds") or 0.0 for r in results),
        "cpu_seconds": sum(r.get("cpu_seconds") or 0.0 for r in results),
    }


def by_label(results: list[Result]) -> dict[str, Result]:
    """:func:`aggregate` per grid point (its label), in run order."""
    groups: dict[str, list[Result]] = {}
    for r in results:
        groups.setdefault(r.get("label", ""), []).append(r)
    return {k: aggregate(v) for k, v in groups.items()}


def comparable(results: list[Result]) -> list[tuple[Any, ...]]:
    """The engine-independent part of the results (no wall times, no trace bytes)."""
    return [(*(r.get(k) for k in RESULT_KEYS), r.get("label")) for r in results]


def prepare_sweep_dir(out: Path) -> Path:
    """Create ``out``; refuse a non-empty directory that holds no previous sweep."""
    from ltlabs.report.writer import check_out_path, make_out_dir

    check_out_path(out)
    if out.exists() and not out.is_dir():
        raise LtlabsError(f"{out}: exists and is not a directory; choose another --out")
    # sweep.log alone: a sweep that ended before writing its results (commands/sweep.py)
    if out.is_dir() and any(p.name != "sweep.log" for p in out.iterdir()):
        f = out / "sweep.json"
        try:
            own = json.loads(f.read_text(encoding="utf-8")).get("format") == SWEEP_FORMAT
        except (OSError, ValueError, AttributeError):
            own = False
        if not own:
            raise LtlabsError(
                f"{out}: directory is not empty and holds no sweep.json of a previous ltlabs "
                "sweep; refusing to write into it (choose another --out, or empty it)"
            )
    make_out_dir(out)
    return out


def write_results(out: Path, header: dict[str, Any], results: list[Result]) -> list[str]:
    """``sweep.csv``, ``sweep.json``, ``failed/run_NNNN.npz`` (traces of failed runs) and
    ``sweep.png``; returns the file names written."""
    files = []
    failed = out / "failed"
    for r in results:
        data = r.pop("trace_npz", None)
        if data:
            failed.mkdir(exist_ok=True)
            name = f"failed/run_{r['run']:04d}.npz"
            (out / name).write_bytes(data)
            r["trace"] = name
            files.append(name)
    params = sorted({k for r in results for k in r.get("params", {})})
    cols = [
        "run",
        "seed",
        "label",
        *params,
        *RESULT_KEYS[2:],
        "wall_seconds",
        "cpu_seconds",
        "trace",
        "error",
    ]
    with open(out / "sweep.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in results:
            row = {**r, **r.get("params", {})}
            w.writerow(["" if row.get(c) is None else row.get(c) for c in cols])
    files.insert(0, "sweep.csv")
    doc = {
        "format": SWEEP_FORMAT,
        **header,
        "aggregate": aggregate(results),
        "groups": by_label(results),
        "results": results,
    }
    (out / "sweep.json").write_text(
        json.dumps(doc, indent=1, ensure_ascii=False, default=str) + "\n", encoding="utf-8"
    )
    files.insert(1, "sweep.json")
    if results:
        plot_sweep(results, out / "sweep.png")
        files.insert(2, "sweep.png")
    return files


def plot_sweep(results: list[Result], path: Path) -> None:
    """Write :func:`sweep_figure` to ``path``."""
    import matplotlib.pyplot as plt

    fig = sweep_figure(results)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sweep_figure(results: list[Result]) -> Figure:
    """Histograms of min clearance, min connectivity margin and peak ‖τ‖, ok runs and failed
    runs stacked; and, when a number was varied, each run's outcome against it (a jittered strip
    plot: one dot per run)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    numeric = _varied_numbers(results)
    panels = [
        ("min_clearance", "min clearance [m]"),
        ("min_connectivity_margin", "min connectivity margin [m]"),
        ("peak_tau", "peak ‖τ_i‖"),
    ]
    ncol = len(panels) + (1 if numeric else 0)
    fig, axes = plt.subplots(1, ncol, figsize=(4.2 * ncol, 3.4), squeeze=False)
    for ax, (key, title) in zip(axes[0], panels, strict=False):
        good = [r[key] for r in results if r["status"] == "ok" and r.get(key) is not None]
        bad = [r[key] for r in results if r["status"] != "ok" and r.get(key) is not None]
        ax.hist(
            [good, bad],
            bins=20,
            stacked=True,
            color=["tab:green", "tab:red"],
            label=["ok", "failed"],
        )
        ax.set_xlabel(title)
        ax.set_ylabel("runs")
    # above the axes, not over the bars
    axes[0][0].legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.01), ncols=2)
    if numeric:
        _outcome_strip(axes[0][-1], results, numeric[0])
    n = len(results)
    ok = sum(r["status"] == "ok" for r in results)
    fig.suptitle(f"{n} runs: {ok} ok ({100.0 * ok / n:.0f} %)", fontsize=10)
    fig.tight_layout()
    return fig


def _varied_numbers(results: list[Result]) -> list[str]:
    """The numeric parameters that take more than one value over the runs, sorted."""
    numeric = sorted(
        {
            k
            for r in results
            for k, v in r.get("params", {}).items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)
        }
    )
    return [k for k in numeric if len({r["params"].get(k) for r in results}) > 1]


def _outcome_strip(ax: Axes, results: list[Result], k: str) -> None:
    """A strip plot: every run one dot, its outcome row jittered vertically and its value ``k``
    sideways (by a fifth of the smallest grid step), so the runs of one grid point spread out
    instead of collapsing into one dot."""
    rng = np.random.default_rng(0)
    values = sorted({float(r["params"][k]) for r in results})
    steps = np.diff(values)
    dx = 0.2 * float(steps.min()) if steps.size else 0.0
    rows = (("ok", "tab:green"), ("timeout", "tab:orange"), ("failed", "tab:red"))
    for y, (status, color) in enumerate(rows):
        sel = [
            r
            for r in results
            if (r["status"] == status)
            or (status == "failed" and r["status"] not in ("ok", "timeout"))
        ]
        xs = np.array([float(r["params"][k]) for r in sel])
        if not xs.size:
            continue
        ax.scatter(
            xs + rng.uniform(-dx, dx, xs.size),
            y + rng.uniform(-0.3, 0.3, xs.size),
            color=color,
            s=12,
            alpha=0.8,
        )
    ax.set_yticks(range(len(rows)), [s for s, _ in rows])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel(k)
    ax.set_title("outcome per run (jittered: one dot per run)", fontsize=9)
