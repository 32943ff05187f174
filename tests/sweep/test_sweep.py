"""``ltlabs sweep``: the same seeded runs give identical results on the process pool, on a Dask
LocalCluster and alone; failed runs keep their trace; outputs and bad input."""

from __future__ import annotations

import csv
import json

import pytest

from ltlabs.cli import main
from ltlabs.sim.trace import Trace
from ltlabs.spec import load_mission
from ltlabs.sweep import comparable, make_tasks, parse_vary, run_dask, run_one, run_pool

SHORT = """\
name: short
workspace: {radius: 10}
regions:
  home: {center: [-4, 0], radius: 2.5}
  dock: {center: [4, 0], radius: 2.5}
agents:
  a1:
    start: {base: [-4, 0]}
    sensing_radius: 10
    task: F dock
simulation: {friction: 0.3}
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    p = tmp_path_factory.mktemp("sweep") / "short.yaml"
    p.write_text(SHORT)
    return p


def tasks_of(spec, runs=2):
    m = load_mission(spec)
    varies = [
        parse_vary("friction-scale=0.5:3"),
        parse_vary("start-jitter=0.5"),
        parse_vary("simulation.friction_model=dissipative,adversarial"),
    ]
    return make_tasks(m, varies, runs, seed=11)


def test_pool_and_local_cluster_give_identical_results(spec):
    tasks = tasks_of(spec)
    pool = run_pool(tasks, workers=2, quiet=True)
    dask = run_dask(tasks, "local", workers=2, quiet=True)
    assert [r["run"] for r in pool] == [0, 1, 2, 3]
    assert comparable(pool) == comparable(dask)
    assert all(r["status"] == "ok" and r["verification"] == "satisfied" for r in pool)
    # each run alone, from its task, reproduces its result
    assert comparable([run_one(tasks[2])]) == comparable(pool[2:3])
    # the seeds matter: sampled friction scales and hence the runs differ
    scales = [dict(t.params)["friction-scale"] for t in tasks]
    assert len(set(scales)) == 4
    assert len({r["simulated_seconds"] for r in pool}) == 4


def test_make_tasks_grid_seeds_and_ranges(spec):
    tasks = tasks_of(spec, runs=3)
    assert [t.seed for t in tasks] == list(range(11, 17))
    assert [dict(t.params)["simulation.friction_model"] for t in tasks] == ["dissipative"] * 3 + [
        "adversarial"
    ] * 3
    assert all(0.5 <= dict(t.params)["friction-scale"] <= 3 for t in tasks)
    again = tasks_of(spec, runs=3)
    assert [t.params for t in tasks] == [t.params for t in again]


def test_cli_sweep_writes_csv_json_plot_and_failed_traces(spec, tmp_path, capsys):
    out = tmp_path / "sw"
    rc = main(
        [
            "sweep",
            str(spec),
            "--runs",
            "1",
            "--workers",
            "2",
            "--quiet",
            "--out",
            str(out),
            "--vary",
            "simulation.max_time_per_round=0.5,60",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "runs: 2; ok 1 (50.0 %)" in text
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["format"] == "ltlabs-sweep/1"
    assert doc["aggregate"]["status"] == {"ok": 1, "timeout": 1}
    assert doc["aggregate"]["timeouts"] == 1
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [r["status"] for r in rows] == ["timeout", "ok"]
    assert rows[0]["trace"] == "failed/run_0000.npz"
    trace = Trace.load(out / rows[0]["trace"])
    assert trace.violation.guarantee == "time limit"
    assert 0.4 < trace.t[-1] <= 0.5  # stopped by the 0.5 s round limit
    assert (out / "sweep.png").stat().st_size > 0
    assert not (out / "failed" / "run_0001.npz").exists()
    log = (out / "sweep.log").read_text()
    assert "INFO ltlabs sweep " in log and ": 2 runs of short on process pool" in log
    assert "run 0 done (" in log and "): timeout, verification " in log
    assert "run 1 done (" in log and "): ok, verification satisfied" in log
    assert "2 of 2" in log and "runs: 2; ok 1 (50.0 %)" in log


@pytest.mark.parametrize(
    ("vary", "msg"),
    [
        ("friction", "--vary 'friction': expected KEY=LO:HI, KEY=A,B,C or KEY=VALUE"),
        (
            "speed=3",
            "--vary 'speed=3': unknown key 'speed' (expected simulation.<key>, "
            "controller.<key>, friction-scale or start-jitter)",
        ),
        ("friction-scale=5:1", "--vary 'friction-scale=5:1': empty range (1 < 5)"),
        # issue 21: every varied value passes the loader's checks of the spec file
        (
            "controller.k=nan",
            "--vary 'controller.k=nan': controller.k: expected a positive number, got nan "
            "(run 0; the check the spec file gets)",
        ),
        (
            "simulation.rtol=-1",
            "--vary 'simulation.rtol=-1': simulation.rtol: expected a positive number, got -1 "
            "(run 0; the check the spec file gets)",
        ),
        (
            "simulation.sample_dt=1e-6",
            "--vary 'simulation.sample_dt=1e-06': simulation.sample_dt: 1e-06 s gives "
            "120,000,000 samples in a round of max_time_per_round = 120 s; at most 100,000 "
            "(sample_dt ≥ 0.0012 s) (run 0; the check the spec file gets)",
        ),
        (  # a range: both ends checked, whatever the samples
            "simulation.sample_dt=1e-6:0.1",
            "--vary 'simulation.sample_dt=1e-06:0.1': simulation.sample_dt: 1e-06 s gives "
            "120,000,000 samples in a round of max_time_per_round = 120 s; at most 100,000 "
            "(sample_dt ≥ 0.0012 s) (the range's LO; the check the spec file gets)",
        ),
        (
            "simulation.method=RK45,Euler",
            "--vary 'simulation.method=RK45,Euler': simulation.method: expected one of 'auto', "
            "'RK45', 'RK23', 'DOP853', 'Radau', 'BDF', 'LSODA', got 'Euler' (run 2; the check "
            "the spec file gets)",
        ),
        (
            "simulation.rtl=1",
            "--vary 'simulation.rtl=1': unknown key 'simulation.rtl'; did you mean "
            "'simulation.rtol'? (expected simulation.<key>, controller.<key>, friction-scale or "
            "start-jitter)",
        ),
        (
            "start-jitter=-1",
            "--vary 'start-jitter=-1': start-jitter takes numbers from 0 to 1e+06, got -1",
        ),
        (
            "friction-scale=nan:1",
            "--vary 'friction-scale=nan:1': a range LO:HI needs two finite numbers",
        ),
    ],
)
def test_bad_vary_is_refused_with_its_text(spec, tmp_path, capsys, vary, msg):
    rc = main(["sweep", str(spec), "--runs", "2", "--out", str(tmp_path / "o"), "--vary", vary])
    assert rc == 1
    assert capsys.readouterr().err.strip() == f"ltlabs: {msg}"
    assert not (tmp_path / "o").exists()  # refused before the output directory is made


def test_overrides_are_the_spec_files_keys_read_by_the_loader(spec):
    """``--vary`` sets what the spec file would set, by its key (no re-mapped names), and the
    loader reads it: its checks and messages, its conversions (an int becomes a float)."""
    from ltlabs.errors import SpecError
    from ltlabs.sweep import apply_params

    m = load_mission(spec)
    varied = apply_params(
        m,
        [
            ("controller.lambda", 2),
            ("simulation.disturbance.kind", "random"),
            ("simulation.disturbance.bound", 1),
            ("simulation.friction", 0.25),
        ],
        None,
    )
    assert varied.controller.lambda_ == 2.0 and isinstance(varied.controller.lambda_, float)
    sim = varied.simulation
    assert (sim.disturbance_kind, sim.disturbance_bound) == ("random", 1.0)
    assert dict(sim.friction) == dict.fromkeys(m.agent_names, 0.25)
    shorthand = apply_params(m, [("simulation.disturbance", 0.5)], None).simulation
    assert (shorthand.disturbance_kind, shorthand.disturbance_bound) == ("sinusoidal", 0.5)
    with pytest.raises(SpecError, match=r"simulation\.disturbance\.kind: expected one of"):
        apply_params(m, [("simulation.disturbance.kind", "gusty")], None)
    with pytest.raises(SpecError, match=r"controller\.lambda: expected a positive number"):
        apply_params(m, [("controller.lambda", 0)], None)
    with pytest.raises(SpecError, match="unknown key 'lambda_'"):  # the dataclass name is not a key
        apply_params(m, [("controller.lambda_", 1.0)], None)
