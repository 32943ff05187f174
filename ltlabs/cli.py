"""Command line: ``ltlabs {check,plan,product,run,sweep} SPEC``, ``ltlabs view RUN_DIR``.

Exit codes: 0 ok; 1 invalid spec or bad input; 2 no plan exists; 3 a monitored guarantee was
violated during execution (``run``) or an internal error (a bug: a traceback is printed);
130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import sys
import traceback
import warnings

from ltlabs import __version__
from ltlabs.errors import LtlabsError, SpecError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ltlabs",
        description="Plan and execute LTL missions for teams of mobile manipulators.",
    )
    parser.add_argument("--version", action="version", version=f"ltlabs {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("check", help="validate a spec and print the paper's assumption checks")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--json", action="store_true", help="print the checks as JSON")

    p = sub.add_parser("plan", help="find an optimal connectivity-feasible team plan")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.add_argument(
        "--time-limit",
        type=_seconds,
        metavar="SECONDS",
        help="stop improving an unproven plan after this long (default: planner.time_limit)",
    )

    p = sub.add_parser("product", help="print a product automaton (T_i ⊗ B_i, or the team's)")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--agent", help="agent whose product T_i ⊗ B_i to print (default: the team)")
    p.add_argument(
        "--buchi",
        action="store_true",
        help="print the task's Büchi automaton alone (--agent A's task, else the team task)",
    )
    p.add_argument("--format", choices=("hoa", "dot", "json", "html"), default="hoa")

    sub.add_parser("schema", help="print the JSON Schema of the spec format (for editors)")

    p = sub.add_parser("run", help="plan, then execute the plan in simulation and report")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--out", help="directory for trace, summary, plots and animation")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-animation", action="store_true", help="skip the animation")
    p.add_argument("--no-view", action="store_true", help="skip view.html (the run viewer)")
    p.add_argument("--quiet", action="store_true", help="no progress line")

    p = sub.add_parser("view", help="write a run's view.html: one offline page to scrub through")
    p.add_argument("run_dir", metavar="RUN_DIR", help="output directory of ltlabs run")
    p.add_argument("--out", metavar="FILE", help="the page (default: RUN_DIR/view.html)")
    p.add_argument("--spec", help="the run's spec (default: summary.json's source)")

    p = sub.add_parser(
        "sweep", help="Monte Carlo robustness: many runs under sampled perturbations"
    )
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--runs", type=int, default=10, help="runs (per grid point; default 10)")
    p.add_argument(
        "--vary",
        action="append",
        metavar="KEY=LO:HI|A,B|V",
        help="a parameter to vary: simulation.<key>, controller.<key>, friction-scale, "
        "start-jitter (repeatable)",
    )
    p.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler (tcp://host:8786) or 'local'")
    p.add_argument("--workers", type=int, help="processes (default: all cores)")
    p.add_argument("--seed", type=int, help="base seed (default: simulation.seed)")
    p.add_argument("--out", help="directory for sweep.csv, sweep.json, sweep.png, failed/")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _json_error(exc: LtlabsError) -> dict:
    """The ``--json`` form of an error that ends a command before it has a result."""
    if isinstance(exc, SpecError):
        return {"status": "invalid", "message": str(exc), "location": exc.location}
    return {"status": "error", "message": str(exc)}


def _seconds(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        x = -1.0
    if not (0 < x < 1e7):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return x


def main(argv: list[str] | None = None) -> int:
    """Run the command of ``argv`` (default: the process's command line) and return its exit
    code. Called with ``argv=None`` (the ``ltlabs`` script, ``python -m ltlabs``) the command is
    the whole process, and runs under :func:`process_gc`."""
    args = build_parser().parse_args(argv)
    with process_gc() if argv is None else contextlib.nullcontext():
        # Numerical warnings (numpy overflow in a barrier far from its domain, matplotlib's font
        # fallback) are not the user's business: every guarantee is monitored and reported.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return _dispatch(args)


#: Allocations between two young-generation collections while a command is the whole process
#: (Python's default: 700).
YOUNG_GC_THRESHOLD = 50_000


@contextlib.contextmanager
def process_gc():
    """The garbage collector tuned for one command that is the whole process.

    ``ltlabs run`` imports numba's typing and target tables, scipy and matplotlib: some
    2·10⁵ tracked objects that live until the process ends. With Python's default thresholds the
    collector traverses them again and again (paper spec: 437 young, 40 middle and 3 full
    collections, 0.27 s of CPU); with :data:`YOUNG_GC_THRESHOLD` 6 young ones (0.09 s). Garbage
    cycles are still collected, every 50,000 allocations instead of 700.

    On the way out every object is moved to the permanent generation (``gc.freeze``): the
    interpreter's shutdown otherwise runs full collections over all of them only to free memory
    the OS reclaims anyway (measured: loading one cached numba kernel, then exiting, 0.35 s of
    CPU after the last atexit handler; 0.04 s with this). atexit handlers still run, modules are
    still torn down and stdout/stderr flushed; every file ltlabs writes is closed before the
    command returns.
    """
    threshold = gc.get_threshold()
    gc.set_threshold(YOUNG_GC_THRESHOLD, *threshold[1:])
    try:
        yield
    finally:
        gc.set_threshold(*threshold)
        gc.freeze()


def _dispatch(args: argparse.Namespace) -> int:
    try:
        if args.command == "check":
            from ltlabs.commands.check import run_check

            return run_check(args)
        if args.command == "plan":
            from ltlabs.commands.plan import run_plan

            return run_plan(args)
        if args.command == "product":
            from ltlabs.commands.product import run_product

            return run_product(args)
        if args.command == "schema":
            from ltlabs.spec.schema import spec_schema

            print(json.dumps(spec_schema(), indent=1, ensure_ascii=False))
            return 0
        if args.command == "run":
            from ltlabs.commands.run import run_run

            return run_run(args)
        if args.command == "view":
            from ltlabs.commands.view import run_view

            return run_view(args)
        if args.command == "sweep":
            from ltlabs.commands.sweep import run_sweep

            return run_sweep(args)
    except KeyboardInterrupt:
        print("ltlabs: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`ltlabs plan --json x | head`): not an error of ours.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except LtlabsError as exc:
        if getattr(args, "json", False):
            print(json.dumps(_json_error(exc), indent=1, ensure_ascii=False))
        print(f"ltlabs: {exc}", file=sys.stderr)
        return exc.exit_code
    except Exception:  # a bug, not bad input
        traceback.print_exc()
        print("ltlabs: internal error (a bug); please report it with the spec", file=sys.stderr)
        return 3
    raise AssertionError(args.command)


if __name__ == "__main__":
    raise SystemExit(main())
