"""``ltlabs view RUN_DIR [--out FILE] [--spec SPEC]``: the run's ``view.html`` (one offline page).

Reads ``RUN_DIR/summary.json`` and ``RUN_DIR/trace.npz`` of an ``ltlabs run``; the regions and
robots come from the spec the run was made from (summary ``source``, or ``--spec``). The page is
:func:`ltlabs.report.viewer.write_view`'s. Default output ``RUN_DIR/view.html``; a file there
that is not an ltlabs view is not overwritten (exit 1), nor is any such file at ``--out``. Written
into RUN_DIR, the page is added to the summary's ``files`` (under the run directory's lock), so a
later ``ltlabs run`` into the directory replaces it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlabs.errors import LtlabsError

if TYPE_CHECKING:
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission

__all__ = ["run_view"]


def _is_view(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    return b'<meta name="generator" content="ltlabs view">' in head


def _run_of(run_dir: Path, spec_arg: str | None) -> tuple[Mission, Trace, dict[str, Any]]:
    """The mission, trace and summary of the run in ``run_dir`` (its spec: ``spec_arg`` or the
    summary's source), each refused with what is wrong and what to give instead."""
    from ltlabs.commands.check import load_valid
    from ltlabs.report.writer import SUMMARY, TRACE, read_own_summary
    from ltlabs.sim.trace import Trace

    if not run_dir.is_dir():
        raise LtlabsError(
            f"{run_dir}: not a directory (expected the --out directory of ltlabs run)"
        )
    summary = read_own_summary(run_dir)
    if summary is None:
        raise LtlabsError(f"{run_dir}: holds no {SUMMARY} of an ltlabs run")
    if not (run_dir / TRACE).is_file():
        raise LtlabsError(f"{run_dir}: holds no {TRACE} (the run wrote none)")
    spec = spec_arg or summary.get("source")
    if not spec:
        raise LtlabsError(f"{run_dir / SUMMARY}: names no spec file (source); give --spec SPEC")
    if not os.path.isfile(spec):
        raise LtlabsError(
            f"{run_dir / SUMMARY}: the run's spec {spec!r} is not a file here (run from the "
            "directory ltlabs run was started in, or give --spec SPEC)"
        )
    mission = load_valid(spec)
    try:
        trace = Trace.load(run_dir / TRACE)
    except (OSError, ValueError, KeyError) as exc:
        raise LtlabsError(f"{run_dir / TRACE}: cannot read the trace: {exc}") from None
    if tuple(trace.agents) != tuple(mission.agent_names):
        raise LtlabsError(
            f"{spec}: agents {', '.join(mission.agent_names)} differ from the trace's "
            f"({', '.join(trace.agents)}): not the spec of this run; give --spec SPEC"
        )
    return mission, trace, summary


def run_view(args: argparse.Namespace) -> int:
    from ltlabs.report.viewer import write_view
    from ltlabs.report.writer import SUMMARY, VIEW, locked_out_dir, write_json

    run_dir = Path(args.run_dir)
    mission, trace, summary = _run_of(run_dir, args.spec)
    out = Path(args.out) if args.out else run_dir / VIEW
    if out.is_dir():
        raise LtlabsError(f"--out {str(out)!r}: is a directory; expected a file name")
    own = args.out is None and VIEW in summary.get("files", [])
    if out.exists() and not own and not _is_view(out):
        raise LtlabsError(
            f"--out {str(out)!r}: exists and is not a view ltlabs wrote; refusing to overwrite"
        )
    tmp = out.with_name(f".{out.name}.partial-{os.getpid()}")
    in_run_dir = out.resolve() == (run_dir / VIEW).resolve()
    # in the run directory: under the run's lock, and listed in its summary (else a later
    # ltlabs run into it would refuse the unlisted view.html)
    with locked_out_dir(run_dir) if in_run_dir else contextlib.nullcontext():
        try:
            write_view(mission, trace, summary, tmp)
            os.replace(tmp, out)
        finally:
            tmp.unlink(missing_ok=True)
        if in_run_dir and VIEW not in summary.get("files", []):
            summary["files"] = [*summary.get("files", []), VIEW]
            write_json(run_dir / SUMMARY, summary)
    size = out.stat().st_size
    print(f"wrote {out} ({size / 1e6:.2f} MB): open it in a browser (offline, no server needed)")
    return 0
