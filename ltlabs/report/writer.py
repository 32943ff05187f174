"""``write_report``: everything ``ltlabs run`` leaves in its output directory.

An output directory belongs to ltlabs once it holds a ``summary.json`` whose ``format`` is
:data:`~ltlabs.report.summary.SUMMARY_FORMAT` and whose ``files`` lists what that run wrote.
ltlabs writes only into an empty (or new) directory or into one of its own, and there it replaces
only the files the previous summary lists: a user's ``notes.txt`` beside the plots is never
touched, and neither is a ``workspace.png`` that a (crafted or foreign) summary does not list.

Every file is written to a temporary name in the same directory and renamed into place
(``os.replace``, atomic on POSIX), so a reader never sees half a file. A run holds an exclusive
lock (``fcntl.flock`` on the directory itself, so no lock file is left behind) from before
planning until the report is complete: a second run into the same directory is refused at once.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ltlabs.errors import LtlabsError
from ltlabs.report.action_plots import EE_PLOT, action_summary, plot_ee_error
from ltlabs.report.summary import SUMMARY_FORMAT, summary_dict
from ltlabs.sim.trace import Trace

if TYPE_CHECKING:
    from ltlabs.spec.model import Mission


SUMMARY = "summary.json"
TRACE = "trace.npz"
#: The run viewer (ltlabs.report.viewer): one offline HTML page.
VIEW = "view.html"
#: The plots, file name → function of :mod:`ltlabs.report.plots` (imported when they are drawn:
#: matplotlib is not loaded before the run has a trace to draw).
PLOTS = {
    "workspace.png": "plot_workspace",
    "beta.png": "plot_beta",
    "tau.png": "plot_tau",
    "c_tilde.png": "plot_c_tilde",
    "V.png": "plot_V",
}
OUTPUT_NAMES = frozenset(
    {SUMMARY, TRACE, *PLOTS, "animation.gif", "animation.mp4", VIEW, EE_PLOT}  # EE_PLOT: actions
)

#: Directories this process has locked (a second flock conflicts even within one process).
_HELD: dict[Path, int] = {}


def read_own_summary(out_dir: Path) -> dict[str, Any] | None:
    """The ``summary.json`` of a previous ltlabs run in ``out_dir``, or None if there is none
    (or it is not one: it must carry the format line and the list of the files it wrote)."""
    f = out_dir / SUMMARY
    if not f.is_file():
        return None
    try:
        with f.open("rb") as fh:
            raw = fh.read(_MAX_SUMMARY_BYTES + 1)
        data = json.loads(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        return None
    if len(raw) > _MAX_SUMMARY_BYTES or not isinstance(data, dict):
        return None
    files = data.get("files")
    if (
        data.get("format") != SUMMARY_FORMAT
        or not isinstance(files, list)
        or not all(isinstance(x, str) for x in files)
    ):
        return None
    return data


#: A summary.json larger than this is not one ltlabs wrote (the paper run's is 6 kB).
_MAX_SUMMARY_BYTES = 50_000_000


def _bad_out(out: Path, why: str) -> LtlabsError:
    return LtlabsError(f"--out {str(out)!r}: {why}")


def prepare_out_dir(out_dir: str | Path) -> Path:
    """Create ``out_dir`` if needed and check that ltlabs may write there.

    Raises
    ------
    LtlabsError
        (exit code 1) if ``out_dir`` is empty text, cannot be created (below a file, in /proc, no
        permission), is a file, a non-empty directory without a previous ltlabs
        ``summary.json``, or holds an output file name that summary does not list.
    """
    if str(out_dir) == "":
        raise LtlabsError("--out: expected a directory name, got an empty string")
    out = Path(out_dir)
    check_out_path(out)
    if out.exists() and not out.is_dir():
        raise _bad_out(out, "exists and is not a directory; choose another --out")
    if out.is_dir():
        # run.log: ltlabs run's log (commands/run.py), written before any summary exists
        present = {p.name for p in out.iterdir()} - {"run.log"}
        previous = read_own_summary(out)
        if present and previous is None:
            raise _bad_out(
                out,
                "directory is not empty and holds no summary.json of a previous ltlabs run; "
                "refusing to write into it (choose another --out, or empty it)",
            )
        if previous is not None:
            foreign = sorted((present & OUTPUT_NAMES) - set(previous["files"]) - {SUMMARY})
            if foreign:
                raise _bad_out(
                    out,
                    f"holds {', '.join(foreign)}, which its summary.json does not list as "
                    "written by ltlabs; refusing to overwrite (choose another --out)",
                )
    make_out_dir(out)
    if not os.access(out, os.W_OK | os.X_OK):
        raise _bad_out(out, "directory is not writable")
    return out


#: Longest file name (one path component), in bytes, where the file system does not say.
NAME_MAX = 255


def make_out_dir(out: Path, option: str = "--out") -> None:
    """``mkdir -p out``, every failure a clear :class:`LtlabsError` naming ``option``: a path
    component longer than the file system's limit (255 bytes), a dangling symbolic link, no
    permission, below a file."""
    check_out_path(out, option)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LtlabsError(
            f"{option} {_short(str(out))!r}: cannot create the directory: {exc.strerror}"
        ) from None


def check_out_path(out: Path, option: str = "--out") -> None:
    """Refuse, before anything looks at it, an output path the file system cannot hold (a
    component of more than 255 bytes: ENAMETOOLONG) or that goes through a dangling symbolic
    link (mkdir's "File exists")."""
    for part in out.parts:
        size = len(os.fsencode(part))
        if size > _name_max(out):
            raise LtlabsError(
                f"{option} {_short(str(out))!r}: a path component of {size:,} bytes; a file "
                f"name has at most {_name_max(out)} bytes on this file system (choose a shorter "
                f"{option})"
            )
    for p in [*reversed(out.parents), out]:
        if _dangling(p):
            raise LtlabsError(
                f"{option} {_short(str(out))!r}: {str(p)!r} is a symbolic link to "
                f"{os.readlink(p)!r}, which does not exist (create its target or choose another "
                f"{option})"
            )


def _dangling(p: Path) -> bool:
    """Whether ``p`` is a symbolic link whose target does not exist (False where it cannot be
    looked at: mkdir then says why)."""
    try:
        return p.is_symlink() and not p.exists()
    except OSError:
        return False


def _name_max(out: Path) -> int:
    """The file system's NAME_MAX at the deepest existing ancestor of ``out``."""
    for p in [out, *out.parents]:
        with contextlib.suppress(OSError, ValueError):
            if p.exists():
                return int(os.pathconf(p, "PC_NAME_MAX"))
    return NAME_MAX


def _short(text: str, limit: int = 120) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


@contextlib.contextmanager
def locked_out_dir(out_dir: str | Path) -> Iterator[Path]:
    """Prepare ``out_dir`` (:func:`prepare_out_dir`) and hold its lock while the block runs.

    Re-entrant within one process (``write_report`` inside ``ltlabs run``'s lock).

    Raises
    ------
    LtlabsError
        if another process holds the lock (another ``ltlabs run`` writes there).
    """
    out = prepare_out_dir(out_dir)
    key = out.resolve()
    if key in _HELD:
        yield out
        return
    try:
        fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError as exc:
        raise _bad_out(out, f"cannot open the directory: {exc.strerror}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise _bad_out(
                out,
                "another ltlabs run is writing into this directory (it holds its lock); "
                "wait for it or choose another --out",
            ) from None
        raise _bad_out(out, f"cannot lock the directory: {exc.strerror}") from None
    _HELD[key] = fd
    try:
        yield out
    finally:
        del _HELD[key]
        os.close(fd)  # closing the last descriptor releases the flock


def _atomic(path: Path, write: Callable[[Path], object]) -> None:
    """``write(tmp)`` to a temporary name beside ``path`` (same suffix, so writers that choose
    the format by it still do), then rename it over ``path``."""
    tmp = path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def animation_suffix() -> str:
    """``.mp4`` where ffmpeg is on PATH, else ``.gif``."""
    return ".mp4" if shutil.which("ffmpeg") else ".gif"


def write_json(path: Path, data: dict[str, Any]) -> None:
    """``data`` as indented UTF-8 JSON at ``path``, atomically (temporary name, rename)."""
    text = json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    _atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_report(
    mission: Mission,
    plan: Any,
    trace: Trace,
    out_dir: str | Path,
    *,
    animation: bool = True,
    max_frames: int | None = None,
    view: bool = True,
    drawers: Drawers | None = None,
) -> dict[str, Any]:
    """Write ``summary.json``, ``trace.npz``, the plots and (unless ``animation=False``) the
    animation into ``out_dir``; return the summary dict (the content of ``summary.json``).

    ``summary.json`` is written first with ``"complete": false`` and the files this run is about
    to write (so an interrupted report still marks the directory and its files as ltlabs's) and
    rewritten at the end with the files written. Files of a previous ltlabs run in the same
    directory that this run does not write again (e.g. the animation after ``--no-animation``)
    are removed, so the directory never mixes two runs. The directory is locked meanwhile
    (:func:`locked_out_dir`). ``max_frames``: of the animation (default
    :data:`ltlabs.report.animation.MAX_FRAMES`); the animation module (and its imports) is
    loaded only when an animation is written. ``view``: also write ``view.html``
    (:mod:`ltlabs.report.viewer`), last, from the finished summary. ``drawers``: the run's
    :class:`ltlabs.report.parallel.Drawers`, which then draw the plots and the animation while
    this process writes the view (the same files).
    """
    start = time.perf_counter()
    with locked_out_dir(out_dir) as out:
        previous = read_own_summary(out)
        summary = summary_dict(mission, plan, trace)
        summary.update(action_summary(trace))  # actions performed (ltlabs.report.action_plots)
        figures = _figures(trace, animation, actions="actions" in summary)
        planned = [SUMMARY, TRACE, *figures, *([VIEW] if figures and view else [])]
        summary["complete"] = False
        summary["files"] = planned
        write_json(out / SUMMARY, summary)

        files = [SUMMARY]
        try:
            _write_files(mission, trace, out, files, figures, max_frames, view, summary, drawers)
        except BaseException:
            # Ctrl-C / SIGTERM (or a failure) while writing: the summary must not list files
            # never written nor say "ok" of a report that is not complete; files of the previous
            # run that this one did not get to rewrite go, so the directory holds one run
            _remove_stale(out, previous, files)
            summary["execution_status"] = summary["status"]
            summary["status"] = "interrupted"
            summary["files"] = files
            write_json(out / SUMMARY, summary)
            raise
        _remove_stale(out, previous, files)
        summary["files"] = files
        summary["complete"] = True
        summary["report_seconds"] = round(time.perf_counter() - start, 3)
        write_json(out / SUMMARY, summary)
    return summary


def _remove_stale(out: Path, previous: dict[str, Any] | None, files: list[str]) -> None:
    if previous is not None:
        for name in previous["files"]:
            stale = out / name
            if name in OUTPUT_NAMES and name not in files and stale.is_file():
                stale.unlink()


class Drawers(Protocol):
    """What :func:`write_report` needs of the run's drawing processes
    (:class:`ltlabs.report.parallel.Drawers`; a protocol, so that the writer does not import the
    module that imports it)."""

    def submit(
        self,
        mission: Mission,
        trace: Trace,
        out: Path,
        names: Sequence[str],
        max_frames: int | None,
    ) -> bool: ...

    def collect(self) -> tuple[list[str], BaseException | None] | None: ...


def held_lock_fds() -> list[int]:
    """The descriptors of the directory locks this process holds (a forked drawing process
    closes its copies: :mod:`ltlabs.report.parallel`)."""
    return list(_HELD.values())


def _figures(trace: Trace, animation: bool, *, actions: bool = False) -> list[str]:
    """The plots (the end-effector error too where ``actions`` were performed) and the
    animation a report of ``trace`` draws (none for an empty trace)."""
    if not trace.t.size:
        return []
    ee = [EE_PLOT] if actions else []
    return [*PLOTS, *ee, *(["animation" + animation_suffix()] if animation else [])]


def draw_figure(
    mission: Mission, trace: Trace, out: Path, name: str, max_frames: int | None
) -> None:
    """Draw the plot or animation ``name`` (a :data:`PLOTS` name, ``animation.gif`` or
    ``animation.mp4``) of ``trace`` into ``out / name``, atomically."""
    if name == EE_PLOT:  # end-effector error of every action (ltlabs.report.action_plots)
        _atomic(out / EE_PLOT, lambda tmp: plot_ee_error(mission, trace, tmp))
        return
    if name in PLOTS:
        from ltlabs.report import plots

        plot = getattr(plots, PLOTS[name])
        if name == "workspace.png":
            _atomic(out / name, lambda tmp: plot(mission, trace, tmp))
        elif name == "tau.png":  # draws robot.torque_limit
            _atomic(out / name, lambda tmp: plot(trace, tmp, mission=mission))
        else:
            _atomic(out / name, lambda tmp: plot(trace, tmp))
        return
    from ltlabs.report.animation import MAX_FRAMES, write_animation

    frames = MAX_FRAMES if max_frames is None else max_frames
    _atomic(out / name, lambda tmp: write_animation(mission, trace, tmp, max_frames=frames))


def _write_files(
    mission: Mission,
    trace: Trace,
    out: Path,
    files: list[str],
    figures: list[str],
    max_frames: int | None,
    view: bool,
    summary: dict[str, Any],
    drawers: Drawers | None,
) -> None:
    """The trace, figures and view, each name appended to ``files`` once in place; the figures
    by ``drawers`` while the view is written, where they are given."""
    _atomic(out / TRACE, trace.save)
    files.append(TRACE)
    if not figures:
        return
    final = {**summary, "files": [*files, *figures, VIEW], "complete": True}
    if drawers is not None and drawers.submit(mission, trace, out, figures, max_frames):
        try:
            if view:
                _write_view(mission, trace, out, final)
            drawn = drawers.collect()
            if drawn is not None:
                files += drawn[0]  # each drawn figure listed, also when another one failed
                if drawn[1] is not None:
                    raise drawn[1]
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                (out / VIEW).unlink()  # listed after the figures only
            raise
        if drawn is None:  # the drawing process was killed: draw them here
            for name in figures:
                draw_figure(mission, trace, out, name, max_frames)
                files.append(name)
    else:
        for name in figures:
            draw_figure(mission, trace, out, name, max_frames)
            files.append(name)
        if view:
            _write_view(mission, trace, out, final)
    if view:
        files.append(VIEW)


def _write_view(mission: Mission, trace: Trace, out: Path, final: dict[str, Any]) -> None:
    from ltlabs.report.viewer import write_view

    # the page shows the summary's figures and verdict: written with the final list
    _atomic(out / VIEW, lambda tmp: write_view(mission, trace, final, tmp))
