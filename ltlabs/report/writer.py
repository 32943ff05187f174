"""``write_report``: everything ``ltlabs run`` leaves in its output directory.

An output directory belongs to ltlabs once it holds a ``summary.json`` whose ``format`` is
:data:`~ltlabs.report.summary.SUMMARY_FORMAT`. ltlabs writes only into an empty (or new)
directory or into one of its own, and there it replaces only its own file names: a user's
``notes.txt`` beside the plots is never touched.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ltlabs.errors import LtlabsError
from ltlabs.report.animation import MAX_FRAMES, animation_suffix, write_animation
from ltlabs.report.plots import plot_beta, plot_c_tilde, plot_tau, plot_V, plot_workspace
from ltlabs.report.summary import SUMMARY_FORMAT, summary_dict
from ltlabs.sim.trace import Trace

SUMMARY = "summary.json"
TRACE = "trace.npz"
PLOTS = {
    "workspace.png": plot_workspace,
    "beta.png": plot_beta,
    "tau.png": plot_tau,
    "c_tilde.png": plot_c_tilde,
    "V.png": plot_V,
}
OUTPUT_NAMES = frozenset({SUMMARY, TRACE, *PLOTS, "animation.gif", "animation.mp4"})


def read_own_summary(out_dir: Path) -> dict | None:
    """The ``summary.json`` of a previous ltlabs run in ``out_dir``, or None if there is none."""
    f = out_dir / SUMMARY
    if not f.is_file():
        return None
    try:
        data = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if isinstance(data, dict) and data.get("format") == SUMMARY_FORMAT:
        return data
    return None


def prepare_out_dir(out_dir: str | Path) -> Path:
    """Create ``out_dir`` if needed and check that ltlabs may write there.

    Raises
    ------
    LtlabsError
        (exit code 1) if ``out_dir`` is a file, or a non-empty directory without a previous
        ltlabs ``summary.json``.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise LtlabsError(f"{out}: exists and is not a directory; choose another --out")
    if out.is_dir() and any(out.iterdir()) and read_own_summary(out) is None:
        raise LtlabsError(
            f"{out}: directory is not empty and holds no summary.json of a previous ltlabs run; "
            "refusing to write into it (choose another --out, or empty it)"
        )
    out.mkdir(parents=True, exist_ok=True)
    return out


def _write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")


def write_report(
    mission,
    plan,
    trace: Trace,
    out_dir: str | Path,
    *,
    animation: bool = True,
    max_frames: int = MAX_FRAMES,
) -> dict:
    """Write ``summary.json``, ``trace.npz``, the plots and (unless ``animation=False``) the
    animation into ``out_dir``; return the summary dict (the content of ``summary.json``).

    ``summary.json`` is written first with ``"complete": false`` (so an interrupted report still
    marks the directory as ltlabs's) and rewritten at the end with the list of files. Files of a
    previous ltlabs run in the same directory that this run does not write again (e.g. the
    animation after ``--no-animation``) are removed, so the directory never mixes two runs.
    """
    start = time.perf_counter()
    out = prepare_out_dir(out_dir)
    previous = read_own_summary(out)
    summary = summary_dict(mission, plan, trace)
    summary["complete"] = False
    _write_json(out / SUMMARY, summary)

    trace.save(out / TRACE)
    files = [SUMMARY, TRACE]
    if trace.t.size:
        for name, plot in PLOTS.items():
            if plot is plot_workspace:
                plot(mission, trace, out / name)
            elif plot is plot_tau:
                plot(trace, out / name, mission=mission)  # draws robot.torque_limit
            else:
                plot(trace, out / name)
            files.append(name)
        if animation:
            name = "animation" + animation_suffix()
            write_animation(mission, trace, out / name, max_frames=max_frames)
            files.append(name)

    if previous is not None:
        for name in previous.get("files", []):
            stale = out / str(name)
            if name in OUTPUT_NAMES and name not in files and stale.is_file():
                stale.unlink()
    summary["files"] = files
    summary["complete"] = True
    summary["report_seconds"] = round(time.perf_counter() - start, 3)
    _write_json(out / SUMMARY, summary)
    return summary
