"""Ctrl-C during ``ltlabs run``: exit 130, the trace so far saved and loadable, the summary says
the run is partial."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ltlabs.sim.trace import Trace

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_ctrl_c_during_run_keeps_a_partial_trace(tmp_path):
    out = tmp_path / "out"
    # the relay chain with its suffix executed 4 times: a run that lasts long past the first
    # 10 s progress line of the log, however fast the machine (the spec alone takes 10–20 s)
    spec = tmp_path / "relay_long.yaml"
    text = (ROOT / "specs/relay_chain.yaml").read_text()
    long = "simulation: {friction: 0.4, max_time_per_round: 400, suffix_repeats: 4}"
    spec.write_text(text.replace("simulation: {friction: 0.4, max_time_per_round: 400}", long))
    assert long in spec.read_text()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ltlabs",
            "run",
            str(spec),
            "--out",
            str(out),
            "--no-animation",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a shell's background job inherits SIGINT ignored, and Python then keeps it ignored: give
        # the child the default disposition a terminal's Ctrl-C meets
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # interrupt once run.log shows simulated time past 0 (the first evaluation may compile the
    # numba kernels for many seconds; an interrupt before the first sample leaves an empty trace)
    log = out / "run.log"
    deadline = time.monotonic() + 300.0
    while not re.search(
        r"t = (?!0\.00 )[0-9.]+ s simulated", log.read_text() if log.exists() else ""
    ):
        assert proc.poll() is None and time.monotonic() < deadline, "no simulation progress"
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["partial"] is True
    assert summary["status"] == "interrupted"
    assert summary["events"][-1]["kind"] == "interrupt"
    trace = Trace.load(out / "trace.npz")
    assert trace.partial and trace.t.size > 0
    assert "interrupted" in stderr
