"""``ltlabs run SPEC [--out DIR] [--json] [--no-animation] [--no-view] [--quiet]``: plan,
execute, report.

Steps: load and validate the spec, check the output directory (before any long computation),
plan (printed briefly), execute every round in simulation (a progress line on stderr when it is
a terminal), write the report (trace, summary, plots, animation), print the per-round table and
the files written.

``run.log`` in the output directory logs the same steps (``logging``, logger ``ltlabs.run``):
the plan, a progress line every :data:`LOG_INTERVAL` seconds of wall time while the rounds are
simulated (on a terminal or not), every stall / retry / replan event, the status and the
verification, so a long run started off a terminal (nohup, CI, a batch job) can be followed with
``tail -f``.

Exit codes: 0 every round completed with every monitored guarantee kept; 1 invalid spec or an
output directory ltlabs may not write into; 2 no plan exists; 3 a monitored guarantee was
violated, or a round timed out before every agent arrived (the transition of Def. agent
transition did not happen), or a torque status, or Spot's verification of the executed run
failed (status ``verification failed``: a task violated or the executed word incomplete although
every monitored guarantee held); 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import logging
import math
import re
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from ltlabs.commands.check import load_valid
from ltlabs.errors import LtlabsError, PlanningError
from ltlabs.report.action_plots import format_actions

if TYPE_CHECKING:
    from ltlabs.planning import TeamPlan
    from ltlabs.report.parallel import Drawers
    from ltlabs.spec.model import Mission

__all__ = [
    "LOG_INTERVAL",
    "MAX_SAMPLES_PER_RUN",
    "RUN_LOG",
    "ProgressLine",
    "ProgressLog",
    "check_sample_budget",
    "default_out_dir",
    "format_plan_brief",
    "run_run",
]

#: Most samples a run may store in the worst case (every round running to
#: ``simulation.max_time_per_round``); the paper spec needs 2 × 2,400.
MAX_SAMPLES_PER_RUN = 1_000_000

#: The log file ``ltlabs run`` writes into its output directory.
RUN_LOG = "run.log"
#: Wall seconds between two progress lines of the log.
LOG_INTERVAL = 10.0

log = logging.getLogger("ltlabs.run")

FILE_NOTES = {
    RUN_LOG: "log of the run: plan, progress every 10 s of wall time, events, status",
    "summary.json": "mission, status, plan, per-round figures, violation, versions",
    "trace.npz": "sampled trace: t, q, q̇, τ, ĉ, β, γ, V, link ellipsoids",
    "workspace.png": "regions and agents' paths, one panel per round",
    "beta.png": "β_i(t)",
    "tau.png": "τ_i(t), per agent and component",
    "c_tilde.png": "c̃_i(t) = ĉ_i − c_i",
    "V.png": "V(t), round boundaries dashed",
    "ee_error.png": "end-effector error of every action over its round (spec actions:)",
    "animation.gif": "the agents' ellipsoids moving through the rounds",
    "animation.mp4": "the agents' ellipsoids moving through the rounds",
    "view.html": "the run viewer: 3-D scene, timeline, plan, automata (offline, one file)",
}


#: Most characters of the mission's name in a default output folder (``out/<name>``); a longer
#: name is cut and given 8 hex digits of its hash, so two long names still get two folders.
MAX_DIR_NAME = 64


def default_out_dir(mission_name: str, suffix: str = "") -> Path:
    """``out/<mission name><suffix>/``, the name reduced to characters safe in a file name and
    to :data:`MAX_DIR_NAME` characters (a file name has at most 255 bytes).

    >>> default_out_dir("paper-cdc2017"), default_out_dir("a b/c", "-sweep")
    (PosixPath('out/paper-cdc2017'), PosixPath('out/a_b_c-sweep'))
    >>> len(default_out_dir("x" * 300).name)
    64
    """
    safe = re.sub(r"[^\w.-]+", "_", mission_name).strip("._") or "mission"
    if len(safe) > MAX_DIR_NAME or len(safe.encode()) > 4 * MAX_DIR_NAME - 40:
        digest = hashlib.sha256(mission_name.encode("utf-8", "replace")).hexdigest()[:8]
        safe = f"{safe[: MAX_DIR_NAME - 9]}-{digest}"
    return Path("out") / f"{safe}{suffix}"


class ProgressLine:
    """The ``progress(round_index, n_rounds, t_sim)`` callback of ``ltlabs.sim.execute``: one
    ``\\r``-rewritten line on ``stream`` (at most every ``min_interval`` wall seconds), cleared
    by :meth:`close`. ``round_index`` counts from 0, as the plan and the table number rounds.
    """

    def __init__(self, stream: IO[str], *, min_interval: float = 0.1):
        self.stream = stream
        self.min_interval = min_interval
        self._start = time.monotonic()
        self._last = -float("inf")
        self._width = 0

    def __call__(self, round_index: int, n_rounds: int, t_sim: float) -> None:
        now = time.monotonic()
        if now - self._last < self.min_interval:
            return
        self._last = now
        text = (
            f"executing: round {round_index} (rounds 0–{n_rounds - 1}), "
            f"t = {t_sim:8.2f} s simulated, {now - self._start:6.1f} s wall"
        )
        self.show(text)

    def show(self, text: str) -> None:
        """Replace the line with ``text`` (e.g. what runs after the simulation)."""
        self.stream.write("\r" + text.ljust(self._width))
        self.stream.flush()
        self._width = max(self._width, len(text))

    def close(self) -> None:
        if self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0


class ProgressLog:
    """The ``progress`` callback of ``ltlabs.sim.execute`` for the log: one ``INFO`` record
    every ``interval`` wall seconds (the first one at once), then passes the call on to ``then``
    (a :class:`ProgressLine`, or None)."""

    def __init__(
        self,
        logger: logging.Logger,
        *,
        interval: float = LOG_INTERVAL,
        then: Callable[[int, int, float], None] | None = None,
    ):
        self.logger, self.interval, self.then = logger, interval, then
        self._start = time.monotonic()
        self._last = -float("inf")

    def __call__(self, round_index: int, n_rounds: int, t_sim: float) -> None:
        now = time.monotonic()
        if now - self._last >= self.interval:
            self._last = now
            self.logger.info(
                "executing: round %d (rounds 0–%d), t = %.2f s simulated, %.1f s wall",
                round_index,
                n_rounds - 1,
                t_sim,
                now - self._start,
            )
        if self.then is not None:
            self.then(round_index, n_rounds, t_sim)


@contextlib.contextmanager
def run_log(path: Path) -> Iterator[logging.FileHandler]:
    """Log records of ``ltlabs.*`` into ``path`` (replaced) while the block runs."""
    handler = logging.FileHandler(path, mode="w", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    root = logging.getLogger("ltlabs")
    level = root.level
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    try:
        yield handler
    except BaseException as exc:
        # an error (the CLI prints it), Ctrl-C or a bug: the log says how the run ended
        log.error("ended by %s: %s", type(exc).__name__, exc)
        raise
    finally:
        root.removeHandler(handler)
        root.setLevel(level)
        handler.close()


def format_plan_brief(plan: TeamPlan, suffix_repeats: int = 1) -> str:
    """Cost, then one line per round of the plan (prefix rounds, one suffix cycle):
    ``agent src→dst`` for every agent; rounds in which no agent moves are marked."""
    rounds = plan.rounds()
    n_prefix = getattr(plan, "num_prefix_rounds", None)
    split = ""
    if n_prefix is not None:
        split = f" ({n_prefix} prefix + {len(rounds) - n_prefix} suffix"
        split += f", suffix executed {suffix_repeats}×)" if suffix_repeats != 1 else ")"
    from ltlabs.report.summary import plan_cost

    lines = [f"plan: cost {plan_cost(plan):g}, {len(rounds)} rounds{split}"]
    for k, step in enumerate(rounds):
        moves = ", ".join(f"{a} {src}→{dst}" for a, (src, dst) in step.items())
        idle = "  (no agent moves)" if all(src == dst for src, dst in step.values()) else ""
        lines.append(f"  round {k}: {moves}{idle}")
    return "\n".join(lines)


def check_sample_budget(mission: Mission, plan: TeamPlan) -> int:
    """The worst-case number of samples of executing ``plan`` (rounds in which some agent moves
    × ``max_time_per_round / sample_dt``); raises when it exceeds :data:`MAX_SAMPLES_PER_RUN`,
    before any simulation (memory grows with it)."""
    from ltlabs.sim.execute import schedule

    sim = mission.simulation
    moving = sum(
        any(src != dst for src, dst in moves.values()) for _, moves in schedule(mission, plan)
    )
    per_round = math.ceil(sim.max_time_per_round / sim.sample_dt)
    if moving * per_round > MAX_SAMPLES_PER_RUN:
        raise LtlabsError(
            f"{mission.source}: simulation: {moving} rounds to execute "
            f"(suffix_repeats = {sim.suffix_repeats}) × {per_round:,} samples per round "
            f"(max_time_per_round / sample_dt) = {moving * per_round:,} samples, more than "
            f"the {MAX_SAMPLES_PER_RUN:,} a run may store; raise simulation.sample_dt or lower "
            "simulation.suffix_repeats"
        )
    return int(moving * per_round)


def _print_files(out: Path, files: list[str]) -> None:
    print(f"\nfiles written to {out}/:")
    width = max(len(f) for f in files)
    for f in files:
        print(f"  {f.ljust(width)}  {FILE_NOTES.get(f, '')}".rstrip())
    pictures = [f for f in files if f.endswith((".png", ".gif", ".mp4"))]
    if pictures:
        print(f"plots are in {out}/: {', '.join(pictures)}")
    if "view.html" in files:
        print(f"run viewer (open in a browser, offline): {out}/view.html")


def run_run(args: argparse.Namespace) -> int:
    """Run ``ltlabs run`` for parsed ``args`` (see :func:`ltlabs.cli.build_parser`)."""
    from ltlabs.report.parallel import drawing_processes
    from ltlabs.report.writer import locked_out_dir

    mission = load_valid(args.spec)
    target = args.out if args.out is not None else default_out_dir(mission.name)
    # refuse a foreign or busy directory before planning and simulating; hold it until the end
    drawing = drawing_processes(animation=not args.no_animation)
    with locked_out_dir(target) as out, run_log(out / RUN_LOG), drawing as drawers:
        log.info("ltlabs run %s: mission %s, output %s/", args.spec, mission.name, out)
        rc = _plan_execute_report(args, mission, out, drawers=drawers)
        from ltlabs.commands.interrupts import exit_code  # 143 when SIGTERM interrupted the run

        log.info("exit code %d", exit_code(rc))
        return rc


def _plan_execute_report(
    args: argparse.Namespace, mission: Mission, out: Path, drawers: Drawers | None = None
) -> int:
    from ltlabs.report.summary import format_verification

    planned = _plan_and_brief(args, mission)
    if isinstance(planned, int):
        return planned  # no plan: --json printed the error
    plan, reactive = planned
    summary = _execute_and_report(args, mission, plan, reactive, out, drawers)
    log.info("execution: %s; files: %s", summary["status"], ", ".join(summary["files"]))
    log.info("%s", format_verification(summary))
    _print_summary(args, summary, out)
    return _exit_status(summary)


def _plan_and_brief(args: argparse.Namespace, mission: Mission) -> tuple[TeamPlan, bool] | int:
    """The plan (and whether it is a reactive play), its brief printed and logged; the exit code
    when there is none and ``--json`` printed the error."""
    from ltlabs.planning import plan_mission

    try:
        plan = plan_mission(mission)
    except PlanningError as exc:
        if not args.json:
            raise
        print(json.dumps(exc.to_dict(), indent=2, ensure_ascii=False))
        return exc.exit_code
    check_sample_budget(mission, plan)
    brief = format_plan_brief(plan, mission.simulation.suffix_repeats)
    reactive = bool(getattr(plan, "input_names", ()))  # issue 18: a strategy's play
    if reactive:
        from ltlabs.commands.reactive import reactive_brief
        from ltlabs.planning.strategy import ReactivePlan

        assert isinstance(plan, ReactivePlan)
        brief = reactive_brief(plan)
    from ltlabs.planning.soft import relaxed_exit, soft_lines  # soft tasks
    from ltlabs.robots.team import held_joint_notes  # joints the model holds (robot.hold_joints)

    brief = "\n".join([brief, *soft_lines(plan), *held_joint_notes(mission)])
    relaxed_exit(plan, note_exit=False)  # the warning on stderr when hard tasks were relaxed
    log.info("%s", brief)
    if not args.json:
        print(brief, flush=True)
    return plan, reactive


def _execute_and_report(
    args: argparse.Namespace,
    mission: Mission,
    plan: TeamPlan,
    reactive: bool,
    out: Path,
    drawers: Drawers | None,
) -> dict[str, Any]:
    """Execute ``plan`` with the progress line, then write the report; the summary."""
    from ltlabs.report import write_report
    from ltlabs.sim import execute

    progress = None
    if not args.quiet and sys.stderr.isatty():
        progress = ProgressLine(sys.stderr)
    try:
        replan = False if getattr(args, "no_replan", False) or reactive else None  # None: spec's
        trace = execute(mission, plan, progress=ProgressLog(log, then=progress), replan=replan)
        if reactive:  # the inputs of every round, for the workspace panels (issue 18)
            # plain data, not the plan's method: the trace is pickled to the drawing process
            inputs_at = plan.inputs_at  # type: ignore[attr-defined]
            trace.round_inputs = {  # type: ignore[attr-defined]
                rec.index: tuple(sorted(inputs_at(rec.index))) for rec in trace.rounds
            }
            trace.reactive = plan.to_dict()["reactive"]["rounds"]  # type: ignore[attr-defined]
        log.info(
            "executed: %d rounds, %.2f s simulated in %.1f s wall",
            len(trace.rounds),
            float(trace.t[-1]) if trace.t.size else 0.0,
            trace.wall_seconds,
        )
        for e in trace.events:
            log.info("event: %s at t = %.2f s: %s", e.kind, e.time, e.message)
        if progress is not None:
            progress.show(f"writing the report to {out}/ ...")
        log.info("writing the report to %s/", out)
        summary = write_report(
            mission,
            plan,
            trace,
            out,
            animation=not args.no_animation,
            view=not getattr(args, "no_view", False),
            drawers=drawers,  # the figures drawn beside the view (ltlabs.report.parallel)
        )
    finally:
        if progress is not None:
            progress.close()
    return summary


def _print_summary(args: argparse.Namespace, summary: dict[str, Any], out: Path) -> None:
    """The summary as JSON, or the execution line, the round table, actions, files, events and
    the verification lines."""
    from ltlabs.report import format_table
    from ltlabs.report.summary import format_events, format_verification

    if args.json:
        print(json.dumps(summary, indent=2, ensure_ascii=False))
    else:
        n = len(summary["rounds"])
        print(
            f"\nexecution: {summary['status']}; {n} round{'s' if n != 1 else ''} simulated "
            f"(idle rounds skipped), {summary['simulated_seconds']:.2f} s simulated in "
            f"{summary['wall_seconds']:.2f} s wall"
        )
        print(format_table(summary))
        print(format_actions(summary), end="")  # the actions performed (report.action_plots)
        _print_files(out, [*summary["files"], RUN_LOG])
        events = format_events(summary)
        if events:
            print(events)
        print(format_verification(summary))


def _exit_status(summary: dict[str, Any]) -> int:
    """The run's exit code, with the violation or the failed verification on stderr."""
    from ltlabs.report.summary import VERIFICATION_FAILED

    # exit 3 exactly when the summary's status is not "ok" (run_status: "violated", "timeout"
    # for guarantee "time limit", a torque status, or "verification failed" when Spot rejects the
    # executed run); execute() records what failed as trace.violation
    v = summary["violation"]
    if v is not None:
        log.warning(
            "guarantee violated: agent %s at t = %.3f s: %s: %s",
            v["agent"],
            v["time"],
            v["guarantee"],
            v["message"],
        )
        print(
            f"ltlabs: guarantee violated: agent {v['agent']} at t = {v['time']:.3f} s: "
            f"{v['guarantee']}: {v['message']}",
            file=sys.stderr,
        )
    if summary["status"] == VERIFICATION_FAILED:
        log.warning("verification failed: %s", summary["verification"]["status"])
        print(
            "ltlabs: verification failed: every monitored guarantee held, but Spot does not "
            f"accept the executed run ({summary['verification']['status']}; see the "
            "verification lines above)",
            file=sys.stderr,
        )
    if summary.get("partial"):
        print(
            "ltlabs: interrupted; the trace so far is saved (summary says partial)", file=sys.stderr
        )
        return 130
    return 0 if summary["status"] == "ok" else 3
