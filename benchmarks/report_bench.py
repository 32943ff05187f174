"""Time of the report: the five PNGs and the GIF, per figure, in CPU and wall seconds.

Run: ``.venv/bin/python benchmarks/report_bench.py [TRACE.npz SPEC.yaml]``. Without arguments it
first executes the paper spec (``specs/paper_cdc2017.yaml``, the trace of ``make demo``; about
15 s) and then times the report on its trace; then on the synthetic traces of the report tests: a
3-D team (5 spatial agents, 4 rounds) and 24 agents (4 rounds, 150 samples each). Issue 7's
target: the paper spec's PNGs in ≤ 1.5 s. Each figure is the best of ``REPEATS`` (the machine is
shared; the minimum is the least disturbed). First, as ``ltlabs run`` meets them, the same figures
drawn once each in a fresh process (fonts and caches cold), after the import of ``ltlabs.report``
(matplotlib), which is shown on its own line.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "report"))  # report_synthetic.make_team

REPEATS = 3


def _timed(fn):
    best_cpu = best_wall = float("inf")
    for _ in range(REPEATS):
        c, w = time.process_time(), time.perf_counter()
        fn()
        best_cpu = min(best_cpu, time.process_time() - c)
        best_wall = min(best_wall, time.perf_counter() - w)
    return best_cpu, best_wall


def bench(label, mission, trace, out: Path) -> None:
    from ltlabs.report import animation, plots

    jobs = {
        "workspace": lambda: plots.plot_workspace(mission, trace, out / "workspace.png"),
        "beta": lambda: plots.plot_beta(trace, out / "beta.png"),
        "tau": lambda: plots.plot_tau(trace, out / "tau.png", mission=mission),
        "c_tilde": lambda: plots.plot_c_tilde(trace, out / "c_tilde.png"),
        "V": lambda: plots.plot_V(trace, out / "V.png"),
    }
    print(
        f"\n{label}: {len(trace.agents)} agents, {len(trace.link_name)} links, "
        f"{trace.t.size} samples, dim {mission.workspace.dim}"
    )
    cpu = wall = 0.0
    for name, fn in jobs.items():
        c, w = _timed(fn)
        cpu, wall = cpu + c, wall + w
        print(f"  {name:10s} {c:6.3f} s CPU  {w:6.3f} s wall")
    print(f"  {'five PNGs':10s} {cpu:6.3f} s CPU  {wall:6.3f} s wall")
    c, w = _timed(lambda: animation.write_animation(mission, trace, out / "animation.gif"))
    print(f"  {'GIF':10s} {c:6.3f} s CPU  {w:6.3f} s wall (120 frames)")


COLD = """
import sys, time
from pathlib import Path
from ltlabs.sim.trace import Trace
from ltlabs.spec import load_mission
trace, mission, out = Trace.load(sys.argv[1]), load_mission(sys.argv[2]), Path(sys.argv[3])
c = time.process_time()
from ltlabs.report import animation, plots
print(f"  {'import':10s} {time.process_time() - c:6.3f} s CPU  (ltlabs.report: matplotlib, Pillow)")
c = time.process_time()
plots.plot_workspace(mission, trace, out / "workspace.png")
plots.plot_beta(trace, out / "beta.png")
plots.plot_tau(trace, out / "tau.png", mission=mission)
plots.plot_c_tilde(trace, out / "c_tilde.png")
plots.plot_V(trace, out / "V.png")
print(f"  {'five PNGs':10s} {time.process_time() - c:6.3f} s CPU  (each drawn once)")
c = time.process_time()
animation.write_animation(mission, trace, out / "animation.gif")
print(f"  {'GIF':10s} {time.process_time() - c:6.3f} s CPU")
"""


def cold(trace_path: Path, spec: Path, out: Path) -> None:
    """The report as ``ltlabs run`` draws it: each figure once, in a fresh interpreter."""
    import subprocess

    print("\npaper spec, fresh process (as in ltlabs run):", flush=True)
    subprocess.run(
        [sys.executable, "-c", COLD, str(trace_path), str(spec), str(out)], cwd=ROOT, check=True
    )


def main(argv) -> None:
    from report_synthetic import make_team

    from ltlabs.sim.trace import Trace
    from ltlabs.spec import load_mission

    tmp = Path(tempfile.mkdtemp(prefix="ltlabs_report_bench_"))
    if len(argv) == 2:
        trace, mission = Trace.load(argv[0]), load_mission(argv[1])
    else:
        from ltlabs.planning import plan_mission
        from ltlabs.sim import execute

        mission = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
        print("executing specs/paper_cdc2017.yaml for its trace …", flush=True)
        trace = execute(mission, plan_mission(mission))
    if len(argv) == 2:
        cold(Path(argv[0]), Path(argv[1]), tmp)
    else:
        trace.save(tmp / "trace.npz")
        cold(tmp / "trace.npz", ROOT / "specs" / "paper_cdc2017.yaml", tmp)
    bench("paper spec", mission, trace, tmp)
    bench("3-D team (synthetic)", *make_team(5, dim=3, rounds=4, per_round=150), tmp)
    bench("24 agents (synthetic)", *make_team(24, rounds=4, per_round=150), tmp)
    print(f"\nfiles in {tmp}")


if __name__ == "__main__":
    main(sys.argv[1:])
