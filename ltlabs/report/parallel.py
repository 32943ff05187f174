"""The report's figures drawn in forked processes while the run plans and simulates.

``ltlabs run`` spends about as much CPU on its report as on its simulation: matplotlib's import
(≈ 0.4–0.8 s), five PNGs and the GIF (≈ 1–2 s), all single-threaded. On a machine with a second
core idle during the simulation, :func:`drawing_processes` forks one process *before* planning
(numba and the simulator not yet loaded, so no threads of theirs are copied) that imports
matplotlib and Pillow beside the simulation, then waits. Once the trace exists,
:meth:`Drawers.submit` sends it (pickled: the same arrays and records the serial path draws
from) with the figure names; that process forks once more, and the two draw their halves of the
figures while the run's own process writes ``view.html``. Every file is still written by
``ltlabs.report.writer.draw_figure`` (temporary name, rename), so the files are the same bytes as
the serial report's.

Used when two processors are available to this process, ``os.fork`` exists and the 1-minute
load average is below twice the processor count; ``LTLABS_REPORT_PROCESSES=0`` never, ``=2``
always. Measured on 2 cores (paper spec, whole process, five paired runs each): at load 2.4–3.6
3.97 s wall against 4.73 s drawn after the simulation (0.86×, CPU 1.06×); at load 9–10 the
drawing processes only compete with the simulation (1.08× wall, 1.10× CPU).

A failure in a drawing process comes back as the same exception type where it pickles
(else :class:`DrawingError` with the child's traceback text) and is raised by
:meth:`Drawers.collect`; Ctrl-C / SIGTERM reach the drawing processes as KeyboardInterrupt, so
their temporary files are removed as the serial path's are, and :meth:`Drawers.close` stops
and reaps them on every way out of the run.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import struct
import sys
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltlabs.sim.trace import Trace
    from ltlabs.spec.model import Mission


#: Environment variable: ``0`` turns the drawing processes off (figures drawn in the run's own
#: process, after the simulation), ``2`` on whatever the load; unset: by the load average.
ENV_PROCESSES = "LTLABS_REPORT_PROCESSES"

#: The figures of the second drawing process (forked from the first at drawing time); the rest
#: are the first one's. Balanced on the paper spec's report (CPU, load 2: animation 0.76 s; tau
#: 0.46, workspace 0.33, c_tilde 0.20, beta 0.15, V 0.12 s).
SECOND = frozenset({"workspace.png", "tau.png", "c_tilde.png"})

_HEADER = struct.Struct("<Q")


class DrawingError(RuntimeError):
    """A drawing process failed with an exception that does not pickle (its traceback text)."""


def processors() -> int:
    """Processors this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def enabled() -> bool:
    """Whether :func:`drawing_processes` forks (see the module docstring): ``os.fork`` exists,
    two processors are available, and :data:`ENV_PROCESSES` is ``2``, or unset while the load
    average is below twice the processor count (measured on 2 cores, paper spec: at load
    2.4–3.6 drawing beside took 0.86× the wall of drawing after the simulation, at load 9–10
    1.08×)."""
    if not hasattr(os, "fork") or processors() < 2:
        return False
    choice = os.environ.get(ENV_PROCESSES, "")
    if choice in ("0", "2"):
        return choice == "2"
    return os.getloadavg()[0] < 2 * processors()


def _send(fd: int, obj: object) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


def _read_exactly(fd: int, n: int) -> bytes | None:
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            return None  # the other end closed
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _receive(fd: int) -> Any:
    """The next object on ``fd``, or None at end of file."""
    head = _read_exactly(fd, _HEADER.size)
    if head is None:
        return None
    data = _read_exactly(fd, _HEADER.unpack(head)[0])
    return None if data is None else pickle.loads(data)


def _payload(exc: BaseException | None) -> object:
    """What a drawing process sends back for ``exc``: the exception if it pickles, else its
    traceback text (None: no failure)."""
    if exc is None:
        return None
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        return "".join(traceback.format_exception(exc))
    return exc


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _draw(
    mission: Mission,
    trace: Trace,
    out: Path,
    names: Sequence[str],
    max_frames: int | None,
    done: list[str],
) -> None:
    """Draw ``names`` in turn, each appended to ``done`` once its file is in place."""
    from ltlabs.report.writer import draw_figure

    for name in names:
        draw_figure(mission, trace, out, name, max_frames)
        done.append(name)


def _child_main(recv: int, send: int, animation: bool = True) -> None:
    """The first drawing process: import, wait for the job, draw (with one more fork), reply
    (names drawn, failure or None)."""
    from ltlabs.report import writer

    for fd in writer.held_lock_fds():  # the run's directory lock stays the parent's alone
        os.close(fd)
    signal.signal(signal.SIGTERM, _terminate)
    # Ctrl-C while the run simulates: the run saves its partial trace and reports it, drawn here
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # matplotlib (and Pillow when the run writes an animation), imported while the run simulates
    import ltlabs.report.plots

    if animation:
        import ltlabs.report.animation  # noqa: F401

    job = _receive(recv)
    if job is None:  # the run ended without a trace to draw
        return
    signal.signal(signal.SIGINT, signal.default_int_handler)
    mission, trace, out, names, max_frames = job
    first = [n for n in names if n not in SECOND]
    second = [n for n in names if n in SECOND]
    if not first:
        first, second = second, []
    done: list[str] = []
    error: BaseException | None = None
    helper = None
    try:
        if second:
            helper = _fork_helper(mission, trace, out, second, max_frames)
        _draw(mission, trace, out, first, max_frames, done)
    except BaseException as exc:
        error = exc
    if helper is not None:
        pid, r = helper
        if error is not None:  # interrupted or failed: the helper must not write on
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        reply = _receive(r)
        os.close(r)
        os.waitpid(pid, 0)
        if reply is not None:
            done += reply[0]
            error = error or reply[1]
        elif error is None:
            error = DrawingError("the second drawing process ended without a reply")
    _send(send, ([n for n in names if n in done], _payload(error)))


def _fork_helper(
    mission: Mission, trace: Trace, out: Path, names: list[str], max_frames: int | None
) -> tuple[int, int]:
    """Fork the second drawing process (matplotlib already imported); (pid, reply pipe)."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        done: list[str] = []
        try:
            _draw(mission, trace, out, names, max_frames, done)
            _send(w, (done, None))
        except BaseException as exc:
            with contextlib.suppress(OSError):
                _send(w, (done, _payload(exc)))
        finally:
            os._exit(0)
    os.close(w)
    return pid, r


class Drawers:
    """The forked drawing process of one run (:func:`drawing_processes`)."""

    def __init__(self, pid: int, send: int, recv: int):
        self.pid: int | None = pid
        self.send: int | None = send
        self.recv: int | None = recv
        self.submitted = False
        self.replied = False

    def submit(
        self,
        mission: Mission,
        trace: Trace,
        out: Path,
        names: Sequence[str],
        max_frames: int | None,
    ) -> bool:
        """Send the figures ``names`` of ``trace`` to be drawn into ``out``; False when the
        drawing process is gone (the caller draws them itself)."""
        assert self.send is not None and not self.submitted
        try:
            _send(self.send, (mission, trace, Path(out), list(names), max_frames))
        except OSError:
            self.close()
            return False
        os.close(self.send)
        self.send = None
        self.submitted = True
        return True

    def collect(self) -> tuple[list[str], BaseException | None] | None:
        """Wait for the submitted figures: (the names drawn, in the submitted order; the
        failure that stopped the others, or None), or None when the drawing process ended
        without a reply (killed: the caller draws the figures itself)."""
        assert self.recv is not None and self.submitted
        reply = _receive(self.recv)
        self.replied = reply is not None
        self.close()
        if reply is None:
            return None
        done, failure = reply
        if isinstance(failure, str):
            failure = DrawingError(f"drawing the report failed:\n{failure}")
        return list(done), failure

    def close(self) -> None:
        """Stop the drawing process unless it has replied (the run failed or was interrupted
        before its figures were collected) and reap it."""
        for attr in ("send", "recv"):
            fd = getattr(self, attr)
            if fd is not None:
                os.close(fd)
                setattr(self, attr, None)
        if self.pid is not None:
            pid, self.pid = self.pid, None
            if not self.replied:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGTERM)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)


def start(animation: bool = True) -> Drawers | None:
    """Fork the drawing process (None where :func:`enabled` says no)."""
    if not enabled():
        return None
    to_child_r, to_child_w = os.pipe()
    to_parent_r, to_parent_w = os.pipe()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()  # nothing buffered is written twice
    pid = os.fork()
    if pid == 0:
        os.close(to_child_w)
        os.close(to_parent_r)
        try:
            _child_main(to_child_r, to_parent_w, animation)
        finally:
            os._exit(0)
    os.close(to_child_r)
    os.close(to_parent_w)
    return Drawers(pid, to_child_w, to_parent_r)


@contextlib.contextmanager
def drawing_processes(animation: bool = True) -> Iterator[Drawers | None]:
    """:func:`start` (preloading the animation's modules only when the run writes one), and
    :meth:`Drawers.close` on the way out."""
    drawers = start(animation)
    try:
        yield drawers
    finally:
        if drawers is not None:
            drawers.close()
