"""Hostile input: every case ends with a clear message and exit 1, within bounded time and memory.

Each case runs ``python -m ltlabs`` in a subprocess under ``resource.setrlimit``: 1 GiB of address
space (``ltlabs check`` on the paper spec needs < 600 MiB) and 60 s of CPU. Before the limits
were set, the billion-laughs file took 1.7 GB and > 200 s, ``/dev/zero`` 5.2 GB, a FIFO hung.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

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
