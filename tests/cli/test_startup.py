"""``ltlabs check``, ``plan``, ``product`` and ``schema`` import only what they use (their CPU
time is shown by ``benchmarks/startup_bench.py``; tests never assert times).

Each command runs in a fresh interpreter and its ``sys.modules`` is read afterwards: the
execution path's compiled kernels (numba), plotting (matplotlib, Pillow) and the integrator
(scipy.integrate) must not be loaded by a command that does not simulate or draw.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = "specs/paper_cdc2017.yaml"
HEAVY = ("numba", "llvmlite", "matplotlib", "scipy.integrate", "PIL")


def modules_after(args: list[str]) -> set[str]:
    code = (
        "import contextlib, io, sys\n"
        "from ltlabs.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    rc = main({args!r})\n"
        "print(rc, *sorted(sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    rc, *names = out.split("\n")[-2].split()
    assert rc == "0"
    return set(names)


def loaded_of(loaded: set[str], packages) -> set[str]:
    return {m for m in loaded if m in packages or m.startswith(tuple(p + "." for p in packages))}


@pytest.mark.parametrize(
    ("args", "unused"),
    [
        # check predicts the start torques (issue 15) with the controller's one law, the compiled
        # kernel (issue 20), so it loads numba, never the integrator, the simulator or the plots
        (
            ["check", SPEC],
            ("matplotlib", "scipy.integrate", "PIL", "ltlabs.sim.execute", "ltlabs.report"),
        ),
        # plan predicts them only with --torques; its small products are searched without
        # scipy (issue 16: ≈ 0.2 s CPU of imports)
        (
            ["plan", SPEC],
            (*HEAVY, "scipy", "ltlabs.sim.execute", "ltlabs.control.kernel", "ltlabs.report"),
        ),
        # nor for a 3-D arm's start check (det J Jᵀ without scipy.linalg's Cholesky)
        (["plan", "specs/spatial_arms_3d.yaml"], (*HEAVY, "scipy", "ltlabs.control.kernel")),
        (["product", SPEC], (*HEAVY, "ltlabs.sim", "ltlabs.control", "ltlabs.report")),
        # schema loads ltlabs.spec, whose LTL parser imports spot (not the robots: no pinocchio)
        (["schema"], (*HEAVY, "scipy", "networkx", "pinocchio", "ltlabs.robots")),
    ],
    ids=lambda v: v[0] if isinstance(v, list) else None,
)
def test_commands_import_only_what_they_use(args, unused):
    assert not loaded_of(modules_after(args), unused)


def modules_of(imports: str) -> set[str]:
    """``sys.modules`` of a fresh interpreter after ``import <imports>``."""
    code = f"import sys\nimport {imports}\nprint(0, *sorted(sys.modules))\n"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    return set(out.split("\n")[-2].split()[1:])


def test_the_check_sees_a_heavy_import():
    """The assertion above can fail: the simulator and the plots (what ``run`` imports once it
    executes and draws) load scipy.integrate and matplotlib, and ``modules_after`` sees them."""
    loaded = modules_of("ltlabs.commands.run, ltlabs.report.plots, ltlabs.sim.execute")
    assert {"matplotlib", "scipy.integrate"} <= loaded_of(loaded, HEAVY)


def test_the_packages_import_their_names_on_first_use():
    """``ltlabs.sim``, ``ltlabs.report`` and the modules ``run`` needs before it has a trace
    (output directory, summary, trace format) load neither the integrator, numba nor
    matplotlib; the names are still there when asked for."""
    loaded = modules_of(
        "ltlabs.commands.run, ltlabs.report, ltlabs.report.writer, ltlabs.sim, ltlabs.sim.trace"
    )
    assert not loaded_of(loaded, (*HEAVY, "ltlabs.sim.execute", "ltlabs.report.plots"))
    import ltlabs.report
    import ltlabs.sim
    from ltlabs.sim.execute import execute

    assert ltlabs.sim.execute is execute  # the function, also once the submodule is loaded
    assert callable(ltlabs.report.write_report) and callable(ltlabs.report.plot_V)
    with pytest.raises(AttributeError):
        _ = ltlabs.sim.no_such_name


def test_import_ltlabs_and_the_cli_load_no_dependency():
    """``import ltlabs`` and the CLI's parser (``ltlabs --help``) load none of numpy, Spot,
    Pinocchio, scipy, YAML or the heavy modules: each command imports what it needs."""
    loaded = modules_of("ltlabs, ltlabs.cli")
    assert not loaded_of(loaded, (*HEAVY, "numpy", "spot", "pinocchio", "scipy", "yaml"))
    assert "ltlabs.cli" in loaded  # the check sees what was imported


def test_the_viewer_and_the_drawing_processes_need_no_matplotlib():
    """view.html is written in the run's own process while the figures are drawn in forked ones
    (ltlabs.report.parallel): its modules load neither matplotlib, Pillow nor networkx."""
    loaded = modules_of("ltlabs.report.viewer, ltlabs.report.parallel, ltlabs.report.style")
    assert not loaded_of(loaded, ("matplotlib", "PIL", "networkx"))
