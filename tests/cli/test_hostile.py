"""Hostile input: every case ends with a clear message and exit 1, within bounded time and memory.

Each case runs ``python -m ltlabs`` in a subprocess under ``resource.setrlimit``: 1 GiB of address
space (``ltlabs check`` on the paper spec needs < 600 MiB) and 60 s of CPU. Before the limits
were set, the billion-laughs file took 1.7 GB and > 200 s, ``/dev/zero`` 5.2 GB, a FIFO hung.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from ltlabs.sim.trace import Trace
from ltlabs.spec.yamlio import MAX_SPEC_BYTES

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "specs" / "paper_cdc2017.yaml"
TINY = """\
workspace: {radius: 10}
regions: {home: {center: [0, 0], radius: 3}}
agents: {a1: {start: {base: [0.5, 0]}, sensing_radius: 4, task: G home}}
"""
MEMORY = 1 << 30
CPU_SECONDS = 60


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))


def ltlabs(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ltlabs", *args],
        cwd=cwd,
        preexec_fn=_limits,
        capture_output=True,
        text=True,
        timeout=3 * CPU_SECONDS,
    )


def refused(proc: subprocess.CompletedProcess, message: str) -> None:
    assert (proc.returncode, proc.stderr, proc.stdout) == (1, f"ltlabs: {message}\n", "")


def test_billion_laughs(tmp_path):
    # nine levels of nine aliases each, 9⁹ ≈ 3.9·10⁸ strings once expanded; the anchors sit in
    # keys of the spec itself so that no other error comes first
    levels = [f"k{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    spec = tmp_path / "laughs.yaml"
    spec.write_text(
        "workspace: {radius: 10}\n"
        "regions: {p: {center: [0, 0], radius: 3, labels: &a0 [l, l, l, l, l, l, l, l, l]}}\n"
        "agents: {a1: {start: {base: [0, 0]}, sensing_radius: 4}}\n"
        f"planner: {{{', '.join(levels)}}}\n"
        "name: *a9\n"
    )
    assert spec.stat().st_size < 700
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: the YAML holds more than 200,000 values once its aliases (*name) are expanded, "
        "the limit of a spec file (ltlabs.spec.yamlio.MAX_YAML_VALUES)",
    )


def test_dev_zero_is_refused():
    refused(
        ltlabs("check", "/dev/zero"),
        "/dev/zero: is a device or socket, not a regular file; expected a YAML spec file",
    )


def test_fifo_is_refused(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)
    refused(
        ltlabs("plan", str(fifo)),
        f"{fifo}: is a FIFO, not a regular file; expected a YAML spec file",
    )


def test_a_50_mb_spec_is_refused_by_size(tmp_path):
    spec = tmp_path / "big.yaml"
    with spec.open("w") as fh:
        fh.write("workspace: {radius: 1000}\nregions:\n")
        line = "  r{}: {{center: [0, 0], radius: 0.3}}\n"
        n = 0
        while fh.tell() < 50_000_000:
            fh.write(line.format(n) * 1)
            n += 1
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: the file is larger than {MAX_SPEC_BYTES:,} bytes, the limit of a spec file "
        "(ltlabs.spec.yamlio.MAX_SPEC_BYTES)",
    )


def test_a_5000_digit_integer(tmp_path):
    spec = tmp_path / "digits.yaml"
    spec.write_text(PAPER.read_text().replace("radius: 12.0", "radius: " + "9" * 5000, 1))
    proc = ltlabs("check", str(spec))
    line = next(n for n, x in enumerate(spec.read_text().splitlines(), 1) if "9" * 5000 in x)
    col = spec.read_text().splitlines()[line - 1].index("9" * 5000) + 1
    refused(
        proc,
        f"{spec}:{line}:{col}: YAML syntax error: an integer of 5000 digits; a spec's integers "
        "have at most 4000",
    )


def test_tiny_sample_dt(tmp_path):
    spec = tmp_path / "dt.yaml"
    spec.write_text(TINY + "simulation: {sample_dt: 1e-5}\n")
    refused(
        ltlabs("run", str(spec), "--out", str(tmp_path / "o")),
        f"{spec}: simulation.sample_dt: 1e-05 s gives 12,000,000 samples in a round of "
        "max_time_per_round = 120 s; at most 100,000 (sample_dt ≥ 0.0012 s)",
    )
    assert not (tmp_path / "o").exists()


def test_a_million_suffix_repeats(tmp_path):
    spec = tmp_path / "rep.yaml"
    spec.write_text(TINY + "simulation: {suffix_repeats: 1000000}\n")
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: simulation.suffix_repeats: expected an integer of at most 1,000, got 1000000",
    )


@pytest.mark.parametrize(
    ("out", "why"),
    [
        ("/proc/x", "cannot create the directory: No such file or directory"),
        ("README.md/sub", "cannot create the directory: Not a directory"),
    ],
)
def test_bad_out_dirs(out, why):
    refused(
        ltlabs("run", str(PAPER), "--out", out, "--quiet"),
        f"--out {out!r}: {why}",
    )


def test_empty_out():
    refused(
        ltlabs("run", str(PAPER), "--out", ""),
        "--out: expected a directory name, got an empty string",
    )


# ----------------------------------------------------------------------------- issue 21
TWO = """\
workspace: {radius: 12}
regions: {pi1: {center: [-5, 0], radius: 3}, pi2: {center: [5, 0], radius: 3}}
"""


def usage_error(proc: subprocess.CompletedProcess, message: str) -> None:
    """argparse's usage error: usage lines, then ``ltlabs …: error: message``; exit 1 (2 is no
    plan)."""
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.startswith("usage: ltlabs")
    assert proc.stderr.splitlines()[-1].endswith(f": error: {message}")
    assert "Traceback" not in proc.stderr


def spec_file(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def test_name_ending_in_a_newline_is_refused(tmp_path):
    spec = spec_file(
        tmp_path,
        TWO + 'agents: {"a2\\n": {start: {base: [-5, 0]}, sensing_radius: 20, task: F pi2}}\n',
    )
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: agents: agent name 'a2\\n' is not a valid name (letters, digits and '_', not "
        "starting with a digit)",
    )


def test_yaml_merge_keys_with_overrides(tmp_path):
    spec = spec_file(
        tmp_path,
        TWO + "agents:\n"
        "  a1: &a1 {start: {base: [-5, 0]}, sensing_radius: 20, task: F pi2}\n"
        '  a2: {<<: *a1, start: {base: [5, 0]}, task: "F pi1"}\n',
    )
    proc = ltlabs("check", str(spec))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == f"{spec}: all 12 checks passed"
    dup = spec_file(tmp_path, spec.read_text().replace('task: "F pi1"', "start: {base: [4, 0]}"))
    refused(ltlabs("check", str(dup)), f"{dup}:5:40: YAML syntax error: duplicate key 'start'")


def test_operator_agent_names_get_the_quoting_hint(tmp_path):
    agents = (
        "agents:\n  Fa: {start: {base: [-5, 0]}, sensing_radius: 20}\n"
        "  X: {start: {base: [5, 0]}, sensing_radius: 20}\n"
    )
    spec = spec_file(tmp_path, TWO + agents + "team_task: F Fa.pi2\n")
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: team_task: proposition 'a.pi2': 'a' is not an agent; did you mean 'Fa'? "
        "(agents: Fa, X)\n(Spot reads agent 'Fa' as an LTL operator applied to the rest: quote "
        'its propositions, e.g. "Fa.pi2")',
    )
    spec = spec_file(tmp_path, TWO + agents + "team_task: F X.pi1\n")
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: team_task: proposition '.pi1': '' is not an agent (agents: Fa, X)\n(Spot reads "
        "agent 'X' as an LTL operator applied to the rest: quote its propositions, e.g. "
        '"X.pi1")',
    )
    quoted = spec_file(tmp_path, TWO + agents + 'team_task: \'F "Fa.pi2" & F "X.pi1"\'\n')
    proc = ltlabs("check", str(quoted))
    assert proc.returncode == 0, proc.stderr


def test_yaml_boolean_region_name_gets_the_quoting_hint(tmp_path):
    spec = spec_file(
        tmp_path,
        "workspace: {radius: 12}\nregions: {on: {center: [-5, 0], radius: 3}}\n"
        "agents: {a1: {start: {base: [-5, 0]}, sensing_radius: 20}}\n",
    )
    refused(
        ltlabs("check", str(spec)),
        f"{spec}: regions: region name true is not a valid name (letters, digits and '_', not "
        "starting with a digit); YAML reads an unquoted on, off, yes, no, true, false (or null, "
        "~) as that value, not as a name: quote it, e.g. 'on'",
    )


URDF_ARM = """\
<robot name="arm">
  <link name="base_link">
    <inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
    </inertial><collision><geometry><box size="0.4 0.4 0.2"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="arm"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.25 0 0"/><mass value="-5"/>
      <inertia ixx="-0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision>
  </link>
</robot>
"""
URDF_SPEC = """\
workspace: {radius: 12, dim: 3}
regions: {pi1: {center: [-5, 0, 0], radius: 3}, pi2: {center: [5, 0, 0], radius: 3}}
agents:
  a1: {robot: {urdf: arm.urdf}, start: {base: [-5, 0, 0], joints: [0.3]}, sensing_radius: 20}
"""


def test_negative_urdf_mass_is_refused_with_the_link(tmp_path):
    (tmp_path / "arm.urdf").write_text(URDF_ARM)
    spec = spec_file(tmp_path, URDF_SPEC)
    proc = ltlabs("check", str(spec))
    assert proc.returncode == 1 and proc.stderr == ""
    assert (
        f"✗ robot models and start joints: a1: cannot build the robot model: "
        f"{tmp_path / 'arm.urdf'}: link 'arm': mass -5 kg; a link's mass must be ≥ 0"
    ) in proc.stdout.splitlines()
    refused(
        ltlabs("plan", str(spec)),
        f"{spec}: agents.a1.robot: a1: cannot build the robot model: {tmp_path / 'arm.urdf'}: "
        "link 'arm': mass -5 kg; a link's mass must be ≥ 0 (robot models and start joints)",
    )


def test_urdfdom_prints_nothing_of_its_own(tmp_path):
    (tmp_path / "arm.urdf").write_text('<robot name="x">\n  <link name="a">\n</robot>\n')
    spec = spec_file(tmp_path, URDF_SPEC)
    proc = ltlabs("plan", str(spec))
    assert proc.returncode == 1 and proc.stdout == ""
    (line,) = proc.stderr.splitlines()  # ours alone: no "Error: … at line 103 in /project/…"
    assert line.startswith(f"ltlabs: {spec}: agents.a1.robot: a1: cannot build the robot model: ")
    assert "does not contain a valid URDF model. (Error=XML_ERROR_MISMATCHED_ELEMENT" in line
    assert "/project/urdfdom" not in line


def test_usage_errors_exit_1_not_2():
    usage_error(ltlabs("plan"), "the following arguments are required: spec")
    usage_error(
        ltlabs("frobnicate"),
        "argument COMMAND: invalid choice: 'frobnicate' (choose "
        "from 'check', 'plan', 'product', 'schema', 'run', 'view', 'sweep')",
    )
    usage_error(
        ltlabs("plan", str(PAPER), "--time-limit", "-1"),
        "argument --time-limit: expected a positive number of seconds, got '-1'",
    )


@pytest.mark.parametrize(
    ("option", "value", "rule"),
    [
        ("--runs", "0", "from 1 to 100,000"),
        ("--runs", "-3", "from 1 to 100,000"),
        ("--runs", "1e9", "from 1 to 100,000"),
        ("--workers", "0", "from 1 to 1,024"),
        ("--workers", "-2", "from 1 to 1,024"),
        ("--seed", "-5", "from 0 to 2,147,483,647"),
    ],
)
def test_sweep_numbers_are_checked_with_the_rule(tmp_path, option, value, rule):
    proc = ltlabs("sweep", str(PAPER), option, value, "--out", str(tmp_path / "o"))
    usage_error(proc, f"argument {option}: expected an integer {rule}, got {value!r}")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("vary", "message"),
    [
        ("controller.k=nan", "controller.k: expected a positive number, got nan (run 0"),
        ("simulation.rtol=-1", "simulation.rtol: expected a positive number, got -1 (run 0"),
        (
            "simulation.sample_dt=1e-6",
            "simulation.sample_dt: 1e-06 s gives 120,000,000 samples in a round of "
            "max_time_per_round = 120 s; at most 100,000 (sample_dt ≥ 0.0012 s) (run 0",
        ),
    ],
)
def test_sweep_varied_values_get_the_spec_checks(tmp_path, vary, message):
    proc = ltlabs("sweep", str(PAPER), "--runs", "2", "--vary", vary, "--out", str(tmp_path / "o"))
    shown = vary.replace("1e-6", "1e-06")
    refused(proc, f"--vary {shown!r}: {message}; the check the spec file gets)")
    assert not (tmp_path / "o").exists()


def test_out_component_of_300_bytes(tmp_path):
    long = "d" * 300
    proc = ltlabs("run", str(PAPER), "--out", str(tmp_path / long), "--quiet")
    assert proc.returncode == 1 and proc.stdout == "" and "Traceback" not in proc.stderr
    assert proc.stderr.endswith(
        "…': a path component of 300 bytes; a file name has at most 255 bytes on this file "
        "system (choose a shorter --out)\n"
    )


def test_dangling_out_symlink(tmp_path):
    link = tmp_path / "results"
    link.symlink_to(tmp_path / "gone")
    for command in ("run", "sweep"):
        refused(
            ltlabs(command, str(PAPER), "--out", str(link)),
            f"--out {str(link)!r}: {str(link)!r} is a symbolic link to {str(tmp_path / 'gone')!r}, "
            "which does not exist (create its target or choose another --out)",
        )


def test_check_of_500_agents_and_1000_regions(tmp_path):
    # within MAX_AGENTS and MAX_REGIONS: 321 s before issue 21's pre-filters; here within the
    # 60 s CPU limit (benchmarks/check_bench.py times it: about 1 s of CPU)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from check_bench import big_spec

    spec = spec_file(tmp_path, big_spec(500, 1000))
    proc = ltlabs("check", str(spec))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == f"{spec}: all 12 checks passed"


RUN_CPU_SECONDS = 300  # a run may compile the numba kernels first (45–75 s of CPU)


def run_limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (4 * MEMORY, 4 * MEMORY))
    resource.setrlimit(resource.RLIMIT_CPU, (RUN_CPU_SECONDS, RUN_CPU_SECONDS))


SHORT_RUN = """\
workspace: {radius: 10}
regions: {home: {center: [-3, 0], radius: 2.5}, dock: {center: [3, 0], radius: 2.5}}
agents: {a1: {start: {base: [-3, 0]}, sensing_radius: 10, task: F dock}}
"""


@pytest.mark.slow
def test_hostile_mission_names_reach_plots_and_folders_as_plain_short_text(tmp_path):
    # a realistic name with mathtext dollars, then 8 kB more: exit 0, every plot written, a
    # workspace.png of normal size, and a default folder name shortened (./out exists)
    name = "swap of $a_1_2$ arms " + "long " * 1600
    spec = spec_file(tmp_path, f"name: '{name}'\n" + SHORT_RUN)
    (tmp_path / "out").mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "ltlabs", "run", str(spec), "--quiet"],
        cwd=tmp_path,
        preexec_fn=run_limits,
        capture_output=True,
        text=True,
        timeout=3 * RUN_CPU_SECONDS,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (folder,) = (tmp_path / "out").iterdir()
    assert len(folder.name) == 64 and folder.name.startswith("swap_of_a_1_2_arms_long_long")
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["complete"] and summary["mission"] == name
    assert set(summary["files"]) >= {"workspace.png", "beta.png", "animation.gif"}
    with Image.open(folder / "workspace.png") as im:
        assert im.size[1] < 1200  # the 8 kB name made it 2,968 px tall


@pytest.mark.slow
def test_sigterm_saves_the_run_like_ctrl_c(tmp_path):
    # batch schedulers and CI timeouts send SIGTERM: the trace so far is saved, exit 143
    spec = spec_file(
        tmp_path,
        (ROOT / "specs/relay_chain.yaml")
        .read_text()
        .replace(
            "simulation: {friction: 0.4, max_time_per_round: 400}",
            # long in wall time: with 400 s a round round 3 times out (exit 3, relay_chain's
            # crawl, issue 15), which the faster simulator reached in < 10 s on a quiet machine
            "simulation: {friction: 0.4, max_time_per_round: 1200, suffix_repeats: 8}",
        ),
    )
    assert "suffix_repeats: 8" in spec.read_text()
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ltlabs", "run", str(spec), "--out", str(out), "--no-animation"],
        cwd=ROOT,
        preexec_fn=run_limits,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    log = out / "run.log"
    deadline = time.monotonic() + 600.0
    while "t = 0.00 s simulated" not in (log.read_text() if log.exists() else ""):
        assert proc.poll() is None and time.monotonic() < deadline, "the run did not start"
        time.sleep(0.2)
    time.sleep(4.0)  # into round 0's integration (it takes ≈ 10 s of wall time here)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGTERM)
    _stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 143, stderr
    assert stderr.splitlines()[-2:] == [
        "ltlabs: interrupted; the trace so far is saved (summary says partial)",
        "ltlabs: stopped by SIGTERM",
    ]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["partial"] is True and summary["complete"] is True
    assert Trace.load(out / "trace.npz").t.size > 0
    assert log.read_text().splitlines()[-1].endswith("INFO exit code 143")  # not cut off


@pytest.mark.slow
def test_sigterm_ends_a_sweep_with_its_finished_runs(tmp_path):
    out = tmp_path / "sw"
    cmd = ["sweep", str(PAPER), "--runs", "40", "--workers", "2", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ltlabs", *cmd],
        cwd=ROOT,
        preexec_fn=run_limits,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    log = out / "sweep.log"
    deadline = time.monotonic() + 600.0
    while "run " not in (log.read_text() if log.exists() else ""):
        assert proc.poll() is None and time.monotonic() < deadline, "no run finished"
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    stopped = time.monotonic()
    _stdout, stderr = proc.communicate(timeout=300)
    # the runs in progress are ended, not waited for (40 runs take minutes)
    assert time.monotonic() - stopped < 120
    assert proc.returncode == 143, stderr
    done = json.loads((out / "sweep.json").read_text())
    n = len(done["results"])
    assert done["interrupted"] is True and 1 <= n < 40
    assert stderr.splitlines()[-2:] == [
        f"ltlabs: interrupted after {n} of 40 runs",
        "ltlabs: stopped by SIGTERM",
    ]
