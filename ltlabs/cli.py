"""Command line: ``ltlabs {check,plan,product,run,sweep} SPEC``, ``ltlabs view RUN_DIR``.

Exit codes: 0 ok; 1 invalid spec or bad input, a usage error of the command line included (an
unknown option, ``--runs 0``: argparse's own code would be 2, which here means "no plan"); 2 no
plan exists; 3 a monitored guarantee was violated during execution (``run``) or an internal error
(a bug: a traceback is printed); 130 interrupted by Ctrl-C (SIGINT); 143 (128 + 15) stopped by
SIGTERM, which batch schedulers and CI timeouts send: handled as Ctrl-C is (``run`` saves the
trace so far, ``sweep`` the runs finished), then exit 143.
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
from collections.abc import Callable, Iterator
from typing import Any, NoReturn

from ltlabs import __version__
from ltlabs.commands.interrupts import EXIT_SIGINT, EXIT_SIGTERM, Terminated, sigterm_handled
from ltlabs.errors import LtlabsError, SpecError

#: Exit code of a usage error (bad option or value on the command line): bad input, as a bad spec.
USAGE_ERROR = 1


class _ArgumentParser(argparse.ArgumentParser):
    """argparse, with usage errors exiting :data:`USAGE_ERROR` (argparse's 2 is "no plan")."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(
        prog="ltlabs",
        description="Plan and execute LTL missions for teams of mobile manipulators.",
    )
    parser.add_argument("--version", action="version", version=f"ltlabs {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (_add_check, _add_plan, _add_product, _add_schema, _add_run, _add_view, _add_sweep):
        add(sub)
    return parser


def _add_check(sub: Any) -> None:
    """The ``check`` subcommand and its arguments."""
    p = sub.add_parser("check", help="validate a spec and print the paper's assumption checks")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--json", action="store_true", help="print the checks as JSON")


def _add_plan(sub: Any) -> None:
    """The ``plan`` subcommand and its arguments."""
    p = sub.add_parser("plan", help="find an optimal connectivity-feasible team plan")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.add_argument(
        "--torques",
        action="store_true",
        help="also predict the start torques of the first moving round (loads the compiled "
        "controller: about 1 s; check always predicts them)",
    )
    p.add_argument(
        "--time-limit",
        type=_seconds,
        metavar="SECONDS",
        help="stop improving an unproven plan after this long (default: planner.time_limit)",
    )


def _add_product(sub: Any) -> None:
    """The ``product`` subcommand and its arguments."""
    p = sub.add_parser("product", help="print a product automaton (T_i ⊗ B_i, or the team's)")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--agent", help="agent whose product T_i ⊗ B_i to print (default: the team)")
    p.add_argument(
        "--buchi",
        action="store_true",
        help="print the task's Büchi automaton alone (--agent A's task, else the team task)",
    )
    p.add_argument(
        "--strategy",
        action="store_true",
        help="print the synthesized strategy (Mealy machine) of a reactive spec's groups "
        "(--agent A: A's group)",
    )
    p.add_argument("--format", choices=("hoa", "dot", "json", "html"), default="hoa")


def _add_schema(sub: Any) -> None:
    """The ``schema`` subcommand and its arguments."""
    sub.add_parser("schema", help="print the JSON Schema of the spec format (for editors)")


def _add_run(sub: Any) -> None:
    """The ``run`` subcommand and its arguments."""
    p = sub.add_parser("run", help="plan, then execute the plan in simulation and report")
    p.add_argument("spec", help="YAML spec file")
    p.add_argument("--out", help="directory for trace, summary, plots and animation")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-animation", action="store_true", help="skip the animation")
    p.add_argument("--no-view", action="store_true", help="skip view.html (the run viewer)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument(
        "--no-replan",
        action="store_true",
        help="a round that stalls after its retries ends the run instead of being replanned",
    )


def _add_view(sub: Any) -> None:
    """The ``view`` subcommand and its arguments."""
    p = sub.add_parser("view", help="write a run's view.html: one offline page to scrub through")
    p.add_argument("run_dir", metavar="RUN_DIR", help="output directory of ltlabs run")
    p.add_argument("--out", metavar="FILE", help="the page (default: RUN_DIR/view.html)")
    p.add_argument("--spec", help="the run's spec (default: summary.json's source)")


def _add_sweep(sub: Any) -> None:
    """The ``sweep`` subcommand and its arguments."""
    p = sub.add_parser(
        "sweep", help="Monte Carlo robustness: many runs under sampled perturbations"
    )
    p.add_argument("spec", help="YAML spec file")
    p.add_argument(
        "--runs",
        type=_count("--runs", 1, MAX_SWEEP_RUNS),
        default=10,
        help=f"runs (per grid point; default 10; 1 to {MAX_SWEEP_RUNS:,})",
    )
    p.add_argument(
        "--vary",
        action="append",
        metavar="KEY=LO:HI|A,B|V",
        help="a parameter to vary: simulation.<key>, controller.<key>, friction-scale, "
        "start-jitter (repeatable)",
    )
    p.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler (tcp://host:8786) or 'local'")
    p.add_argument(
        "--workers",
        type=_count("--workers", 1, MAX_WORKERS),
        help=f"processes (default: all cores; 1 to {MAX_WORKERS})",
    )
    p.add_argument(
        "--seed",
        type=_count("--seed", 0, MAX_SEED),
        help="base seed, an integer ≥ 0 (default: simulation.seed)",
    )
    p.add_argument("--out", help="directory for sweep.csv, sweep.json, sweep.png, failed/")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _json_error(exc: LtlabsError) -> dict[str, Any]:
    """The ``--json`` form of an error that ends a command before it has a result."""
    if isinstance(exc, SpecError):
        return {"status": "invalid", "message": str(exc), "location": exc.location}
    return {"status": "error", "message": str(exc)}


#: Bounds of ``ltlabs sweep``'s numbers: runs as ltlabs.sweep.study.MAX_RUNS; workers far above
#: any machine's cores (each is a process); seeds non-negative, as numpy's (run r: seed + r).
MAX_SWEEP_RUNS = 100_000
MAX_WORKERS = 1024
MAX_SEED = 2**31 - 1


def _count(option: str, lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer from ``lo`` to ``hi``, the rule named in the message."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = None
        if n is None or not lo <= n <= hi:
            raise argparse.ArgumentTypeError(
                f"expected an integer from {lo:,} to {hi:,}, got {text!r}"
            )
        return n

    parse.__name__ = option  # argparse names the type in some messages
    return parse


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
    with process_gc() if argv is None else contextlib.nullcontext(), sigterm_handled() as term:
        # Numerical warnings (numpy overflow in a barrier far from its domain, matplotlib's font
        # fallback) are not the user's business: every guarantee is monitored and reported.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc = _dispatch(args)
        if term.received and rc == EXIT_SIGINT:
            print("ltlabs: stopped by SIGTERM", file=sys.stderr)
            return EXIT_SIGTERM
        return rc


#: Allocations between two young-generation collections while a command is the whole process
#: (Python's default: 700).
YOUNG_GC_THRESHOLD = 50_000


@contextlib.contextmanager
def process_gc() -> Iterator[None]:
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
    except KeyboardInterrupt as exc:
        if isinstance(exc, Terminated):
            print("ltlabs: stopped by SIGTERM", file=sys.stderr)
            return EXIT_SIGTERM
        print("ltlabs: interrupted", file=sys.stderr)
        return EXIT_SIGINT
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
