"""Where the runs of a sweep execute: a local process pool (``concurrent.futures``, all cores by
default) or a Dask ``distributed`` cluster (``--dask tcp://scheduler:8786``, or ``local`` for a
``LocalCluster`` on this machine). Both map :func:`ltlabs.sweep.runs.run_one` over the tasks;
results come back in completion order and are sorted by run number, so the same tasks give the
same results on either engine.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

from ltlabs.errors import LtlabsError
from ltlabs.sweep.runs import Result, RunTask, run_one

#: Called with each run's results as it arrives.
OnResult = Callable[[Result], None]


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def _progress(total: int, quiet: bool) -> Any:
    if quiet:
        return None
    from tqdm import tqdm  # type: ignore[import-untyped]

    tty = sys.stderr.isatty()
    # off a terminal (CI logs, nohup) a line every 10 s rather than a redrawn bar
    return tqdm(
        total=total, desc="sweep", unit="run", file=sys.stderr, mininterval=0.2 if tty else 10.0
    )


def run_pool(
    tasks: Sequence[RunTask],
    *,
    workers: int | None = None,
    quiet: bool = False,
    on_result: OnResult | None = None,
) -> list[Result]:
    """Run ``tasks`` on a process pool of ``workers`` processes (all cores by default)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    workers = workers or default_workers()
    bar = _progress(len(tasks), quiet)
    out: list[Result] = []
    with ProcessPoolExecutor(max_workers=min(workers, max(1, len(tasks)))) as pool:
        futures = [pool.submit(run_one, t) for t in tasks]
        try:
            for f in as_completed(futures):
                _collect(f.result(), out, bar, on_result)
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            # Ctrl-C reaches the workers too (the terminal's process group); SIGTERM (a batch
            # scheduler, CI) only this process: end the runs in progress rather than wait
            # for them (their results would be dropped anyway)
            for process in list((getattr(pool, "_processes", None) or {}).values()):
                process.terminate()
            raise
        finally:
            if bar is not None:
                bar.close()
    return sorted(out, key=lambda r: r["run"])


def run_dask(
    tasks: Sequence[RunTask],
    address: str,
    *,
    workers: int | None = None,
    quiet: bool = False,
    on_result: OnResult | None = None,
) -> list[Result]:
    """Run ``tasks`` on the Dask cluster at ``address`` (``local``: a ``LocalCluster`` of
    ``workers`` single-threaded worker processes, all cores by default)."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise LtlabsError(
            "--dask needs the Dask 'distributed' package: pip install 'ltlabs[sweep]'"
        ) from None
    cluster = None
    try:
        if address == "local":
            cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=workers or default_workers(),
                threads_per_worker=1,  # the simulation is single-threaded numpy/pinocchio
                processes=True,
                dashboard_address=None,
            )
            client = Client(cluster)  # type: ignore[no-untyped-call]
        else:
            try:
                client = Client(address, timeout="20s")  # type: ignore[no-untyped-call]
            except OSError as exc:
                raise LtlabsError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
        bar = _progress(len(tasks), quiet)
        out: list[Result] = []
        try:
            futures = client.map(run_one, list(tasks), pure=False)
            for f in as_completed(futures):  # type: ignore[no-untyped-call]
                _collect(f.result(), out, bar, on_result)
        finally:
            if bar is not None:
                bar.close()
            client.close()  # type: ignore[no-untyped-call]
    finally:
        if cluster is not None:
            cluster.close()
    return sorted(out, key=lambda r: r["run"])


def _collect(result: Result, out: list[Result], bar: Any, on_result: OnResult | None) -> None:
    out.append(result)
    if on_result is not None:
        on_result(result)
    if bar is not None:
        bar.update(1)
        ok = sum(r["status"] == "ok" for r in out)
        bar.set_postfix_str(f"{ok}/{len(out)} ok", refresh=False)
