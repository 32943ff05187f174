"""The spec's ``actions:`` → :class:`~ltlabs.spec.model.ActionSpec` (docs/spec.md, "Actions").

::

    actions:
      pick:
        regions: [shelf]          # where it can be done (at least one region)
        agents: [t1]              # who can do it (default: every agent)
        reach: [0.6, 0.0, 0.9]    # end-effector target relative to the region's centre
        tolerance: 0.05           # [m] how close the end effector must be
        duration: 2.0             # [s] how long it holds the target
        cost: 1.0                 # added to the plan's cost for each time it is done
        end_effector: arm_7_link  # the link whose frame is the end effector (default: the last)

An action's name is a proposition of the agents' tasks (``F (shelf & pick)``) and of the team
task (``t1.pick``); it holds for an agent in the round in which it performs the action. The
loader reads the names first (:func:`action_names`, so the tasks may use them), then the bodies
(:func:`parse_actions`, which needs the agents). Whether the target can be reached is a check of
:mod:`ltlabs.abstraction.actions` (it needs the robot models).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ltlabs.spec.ltl import atomic_propositions, is_constant, parse_ltl, reads_as_itself, suggest
from ltlabs.spec.model import ActionSpec, AgentSpec, Region

if TYPE_CHECKING:
    from ltlabs.spec.values import ValueReader

__all__ = ["ACTION_KEYS", "action_names", "parse_actions"]

ACTION_KEYS = ("regions", "agents", "reach", "tolerance", "duration", "cost", "end_effector")
#: Most actions of a spec (each adds a state per region it can be done at to every T_i).
MAX_ACTIONS = 100
#: Longest hold [s]: a hold is simulated, sample by sample.
MAX_DURATION = 3600.0


def action_names(p: ValueReader, value: object, labels: Sequence[str]) -> list[str]:
    """The names of ``actions:`` (validated: identifiers, not a region label, not an LTL
    constant or operator)."""
    if value is None:
        return []
    if not isinstance(value, Mapping) or not value:
        raise p.fail("actions", "expected a mapping of action names (pick: {regions: …, reach: …})")
    if len(value) > MAX_ACTIONS:
        raise p.fail("actions", f"{len(value)} actions; a spec has at most {MAX_ACTIONS}")
    out = []
    for key in value:
        name = p.name(key, "actions", "action name")
        if is_constant(name) or not reads_as_itself(name):
            raise p.fail(
                "actions", f"{name!r} is an LTL constant or operator to Spot, not usable as a name"
            )
        if name in labels:
            raise p.fail(
                f"actions.{name}",
                f"{name!r} is also a region label: an action's name is a proposition of its own",
            )
        out.append(name)
    return out


def parse_actions(
    p: ValueReader,
    value: object,
    dim: int,
    regions: tuple[Region, ...],
    agents: tuple[AgentSpec, ...],
    team_task: str | None,
) -> tuple[ActionSpec, ...]:
    """The bodies of ``actions:``; also checks that every task names an action only for agents
    that may do it (else the task could never hold: said here, with the place)."""
    if value is None:
        return ()
    region_names = [r.name for r in regions]
    agent_names = [a.name for a in agents]
    out = []
    for name, body in dict(value).items():  # type: ignore[call-overload]
        loc = f"actions.{name}"
        m = p.mapping(body, loc, ACTION_KEYS, ("regions", "reach"))
        where = p.string_list(m["regions"], f"{loc}.regions", "region names")
        if not where:
            raise p.fail(f"{loc}.regions", "an action at no region: list at least one region")
        for n, r in enumerate(where):
            if r not in region_names:
                raise p.fail(
                    f"{loc}.regions[{n}]",
                    f"{r!r} is not a region{suggest(r, region_names)} "
                    f"(regions: {', '.join(region_names)})",
                )
        who = agent_names
        if m.get("agents") is not None:
            who = p.string_list(m["agents"], f"{loc}.agents", "agent names")
            if not who:
                raise p.fail(f"{loc}.agents", "expected at least one agent (or leave it out: all)")
            for n, a in enumerate(who):
                if a not in agent_names:
                    raise p.fail(
                        f"{loc}.agents[{n}]",
                        f"{a!r} is not an agent{suggest(a, agent_names)} "
                        f"(agents: {', '.join(agent_names)})",
                    )
        ee = m.get("end_effector")
        if ee is not None and (not isinstance(ee, str) or not ee.strip()):
            raise p.fail(f"{loc}.end_effector", f"expected a link name, got {ee!r}")
        out.append(
            ActionSpec(
                name=name,
                regions=tuple(where),
                agents=tuple(a for a in agent_names if a in who),
                reach=p.vector(m["reach"], f"{loc}.reach", dim, "the end-effector target"),
                duration=_bounded(p, m, "duration", 2.0, loc, "non-negative", MAX_DURATION),
                cost=p.number(m.get("cost", 1.0), f"{loc}.cost", kind="non-negative"),
                tolerance=p.number(m.get("tolerance", 0.05), f"{loc}.tolerance", kind="positive"),
                end_effector=ee,
            )
        )
    actions = tuple(out)
    _check_task_use(p, actions, agents, team_task)
    return actions


def _bounded(
    p: ValueReader, m: Mapping[str, Any], key: str, default: float, loc: str, kind: str, top: float
) -> float:
    x = p.number(m.get(key, default), f"{loc}.{key}", kind=kind)
    if x > top:
        raise p.fail(f"{loc}.{key}", f"expected at most {top:g}, got {x:g}")
    return x


def _check_task_use(
    p: ValueReader, actions: tuple[ActionSpec, ...], agents: tuple[AgentSpec, ...], team: str | None
) -> None:
    by_name = {a.name: a for a in actions}
    uses: list[tuple[str, str, str]] = []  # (location, agent, action)
    for ag in agents:
        if ag.task:
            uses += [
                (f"agents.{ag.name}.task", ag.name, x)
                for x in atomic_propositions(parse_ltl(ag.task))
                if x in by_name
            ]
    if team:
        for x in atomic_propositions(parse_ltl(team)):
            agent, _, prop = x.partition(".")
            if prop in by_name:
                uses.append(("team_task", agent, prop))
    for loc, agent, act in uses:
        if agent not in by_name[act].agents:
            raise p.fail(
                loc,
                f"action {act!r} is not one {agent} can do (actions.{act}.agents: "
                f"{', '.join(by_name[act].agents)})",
            )
