"""``ltlabs check SPEC [--json]``: validate a spec and print the paper's assumption checks.

After the checks, the controller's predicted ‖τ_i‖ at the start of the plan's first moving round,
with what drives it (:mod:`ltlabs.sim.start_torque`; advisory, not a check).

Exit codes: 0 every check passed; 1 the spec is invalid or a check failed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

from ltlabs.abstraction.assumptions import Check, check_assumptions, require_valid, warnings_of
from ltlabs.errors import SpecError
from ltlabs.spec import Mission, load_mission

if TYPE_CHECKING:
    from ltlabs.planning import TeamPlan

__all__ = ["format_checks", "load_valid", "run_check", "start_torques"]


def load_valid(path: str) -> Mission:
    """Load and validate the spec at ``path`` as ``plan``, ``product`` and ``run`` do: a failed
    fatal check raises :class:`SpecError`; every other failed check is printed on stderr as
    ``ltlabs: warning: FILE: LOCATION: MESSAGE (CHECK)`` (the plan is computed, but the paper's
    guarantees assume the check)."""
    mission = load_mission(path)
    with check_progress(mission) as progress:
        checks = require_valid(mission, progress)
    for loc, msg, name in warnings_of(checks):
        where = ": ".join(x for x in (path, loc) if x)
        print(f"ltlabs: warning: {where}: {msg} ({name})", file=sys.stderr)
    return mission


#: Agents × regions from which the checks show which one runs (on a terminal, on stderr).
PROGRESS_FROM = 20_000


@contextlib.contextmanager
def check_progress(mission: Mission) -> Iterator[Callable[[str, int, int], None] | None]:
    """A ``progress`` callback for the assumption checks of a big spec (a line on stderr,
    rewritten, cleared at the end), or None for a small one or off a terminal."""
    size = len(mission.agents) * len(mission.regions)
    if size < PROGRESS_FROM or not sys.stderr.isatty():
        yield None
        return
    width = 0

    def show(name: str, k: int, total: int) -> None:
        nonlocal width
        text = f"checking {len(mission.agents)} agents × {len(mission.regions)} regions: {name}"
        text += f" ({k} of {total})"
        sys.stderr.write("\r" + text.ljust(width))
        sys.stderr.flush()
        width = max(width, len(text))

    try:
        yield show
    finally:
        if width:
            sys.stderr.write("\r" + " " * width + "\r")
            sys.stderr.flush()


def _marks() -> tuple[str, str]:
    """✓/✗, or ASCII where stdout cannot encode them."""
    enc = getattr(sys.stdout, "encoding", None) or "ascii"
    try:
        "✓✗".encode(enc)
    except (UnicodeEncodeError, LookupError):
        return "ok", "FAIL"
    return "✓", "✗"


def _spec_check(mission: Mission) -> Check:
    tasks = sum(a.task is not None for a in mission.agents) + (mission.team_task is not None)
    counts = [
        (len(mission.regions), "region"),
        (len(mission.agents), "agent"),
        (len(mission.connectivity_pairs), "must-stay pair"),
        (tasks, "task"),
    ]
    text = ", ".join(f"{n} {w}{'s' * (n != 1)}" for n, w in counts)
    ws = mission.workspace
    return Check("spec file valid", True, f"{text}; workspace r0 = {ws.radius:g} m, dim {ws.dim}")


def format_checks(checks: list[Check], source: str) -> str:
    """The text ``ltlabs check`` prints: one line per check, then the verdict."""
    ok, bad = _marks()
    lines = []
    for c in checks:
        lines.append(f"{ok if c.passed else bad} {c.name}: {c.detail}")
        where = list(dict.fromkeys(loc for loc, _ in c.failures if loc)) if not c.passed else []
        if where:  # the places in the file, as plan and run name them
            lines.append(f"    at {source}: {'; '.join(where)}")
    failed = [c.name for c in checks if not c.passed]
    if failed:
        lines.append(f"{source}: {len(failed)} of {len(checks)} checks failed")
    else:
        lines.append(f"{source}: all {len(checks)} checks passed")
    return "\n".join(lines)


def run_check(args: argparse.Namespace) -> int:
    """Load ``args.spec``, run :func:`~ltlabs.abstraction.assumptions.check_assumptions`, print.

    An invalid spec prints its error (to stderr, or as a one-item JSON list with ``--json``) and
    returns 1.
    """
    try:
        mission = load_mission(args.spec)
    except SpecError as exc:
        if not args.json:
            raise
        checks = [Check("spec file valid", False, str(exc), True, ((exc.location, exc.message),))]
    else:
        with check_progress(mission) as progress:
            checks = [_spec_check(mission), *check_assumptions(mission, progress)]
    # the controller at the start of the plan's first round (advisory: not a check, exit code
    # unchanged); only for a spec that plan and run accept
    torques = None
    if all(c.passed or not c.fatal for c in checks):
        torques = start_torques(mission)
    if args.json:
        items = [c.as_dict() for c in checks]
        if torques is not None:
            items.append(torques[1])
        print(json.dumps(items, indent=2, ensure_ascii=False))
    else:
        text = format_checks(checks, args.spec)
        if torques is not None:  # before the verdict, which stays the last line
            head, _, verdict = text.rpartition("\n")
            text = f"{head}\n{torques[0]}\n{verdict}"
        print(text)
    return 0 if all(c.passed for c in checks) else 1


#: ``check`` and ``plan`` predict start torques for teams of at most this many agents: above it the
#: plan that ``check`` would need takes the planner's whole time limit (500 agents: 146 s CPU,
#: against 0.9 s for the checks themselves); ``run`` still predicts at every round start.
MAX_PREDICT_AGENTS = 24


def start_torques(mission: Mission, plan: TeamPlan | None = None) -> tuple[str, dict[str, Any]]:
    """The predicted ‖τ_i‖ at the start of the plan's first moving round
    (:mod:`ltlabs.sim.start_torque`) as text and as a JSON item (``"advisory": true``); the plan
    is computed when not given (the spec's planner options, as ``run`` plans). Teams of more than
    :data:`MAX_PREDICT_AGENTS` agents are not predicted (the item says so)."""
    from ltlabs.errors import LtlabsError
    from ltlabs.sim.start_torque import format_start_torques, predict_plan_start

    # shaped like a check; advisory: it never fails (``over_alarm`` says whether it is above)
    item: dict[str, Any] = {
        "name": "predicted start torques",
        "passed": True,
        "fatal": False,
        "failures": [],
        "advisory": True,
    }
    if len(mission.agents) > MAX_PREDICT_AGENTS:
        why = (
            f"not predicted: {len(mission.agents)} agents, more than the {MAX_PREDICT_AGENTS} "
            "for which check and plan evaluate the controller (run predicts every round start)"
        )
        item.update(detail=why)
        return f"predicted start torques: {why}", item
    try:
        if plan is None:
            from ltlabs.planning import plan_mission

            plan = plan_mission(mission)
        pred = predict_plan_start(mission, plan)
    except LtlabsError as exc:  # no plan, no goal placement: what run would say too
        item.update(detail=f"not predicted: {exc}")
        return f"predicted start torques: not predicted: {exc}", item
    if pred is None:
        item.update(detail="no agent moves")
        return "predicted start torques: no agent moves in the plan", item
    k, preds = pred
    where = f"round {k}, from the start configuration at rest"
    item.update(
        over_alarm=any(p.over_alarm for p in preds),
        round=k,
        alarm=preds[0].alarm,
        agents=[p.to_dict() for p in preds],
        detail="; ".join(p.text() for p in preds),
    )
    return format_start_torques(preds, where), item
