"""Strategies of reactive missions (issue 18): one Mealy machine per coupled group, synthesized
with Spot (:mod:`ltlabs.logic.synthesis`), and the play of those strategies against the
environment's inputs of :mod:`ltlabs.spec.environment`, as a plan the executor runs.

A group's game: its agents' joint regions (every round ends in a joint region that passes the
pairwise connectivity test and ``place_round``, the same rounds the planner may use,
:func:`ltlabs.logic.groups.group_product`), the inputs, and the formula ``assume -> tasks`` of the
group (its agents' tasks over ``agent.label``, the team task if it concerns the group; inputs keep
their names). Groups share no agent and ``assume`` speaks only of inputs, so the team wins
``assume -> (all tasks)`` iff every group wins its own game: a group whose environment wins makes
the mission unrealizable (:class:`UnrealizableError`, exit 2).

The inputs are an ω-word u·v^ω (a cycled or held script, or a seeded random draw that repeats) and
a strategy is finite-state, so the play of the strategies is a lasso too: :func:`play` follows it
round by round (the strategy reads each round's inputs before choosing where the round ends, never
a later round's) until the state (every group's joint region and memory, the position in the
inputs' cycle) repeats. That lasso is a :class:`ReactivePlan`, a :class:`TeamPlan` whose rounds
the executor runs as any plan's, with the inputs and choices of every round attached.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import spot

from ltlabs.abstraction.feasibility import feasibility_matrix
from ltlabs.abstraction.system import TransitionSystem, d_bars_of, transition_system
from ltlabs.errors import LtlabsError, PlanningError, SpecError
from ltlabs.logic.buchi import parse_formula, translate
from ltlabs.logic.groups import groups_of, has_team_task, must_stay_pairs, placeable_rows
from ltlabs.logic.product import agent_system, group_system
from ltlabs.logic.synthesis import (
    COUNTER_LASSO_LENGTH,
    GameResult,
    GameSystem,
    rename_except,
    solve_game,
)
from ltlabs.planning.results import AgentPlan, GroupPlan, PlanCost, TeamPlan
from ltlabs.spec.model import Mission

__all__ = [
    "ReactivePlan",
    "Synthesis",
    "UnrealizableError",
    "group_game",
    "input_word",
    "is_reactive",
    "play",
    "reactive_formula",
    "synthesize",
]

#: What a reactive plan's strategy optimises (printed by ``plan`` and in its JSON).
OPTIMISES = (
    "greedy: each decision a play can reach, breadth-first from the start, takes the winning "
    "move (given the decisions before it) of least round cost (sum of the agents' round costs) "
    "+ cost-to-go (the cheapest way to the automaton's next odd colour if the environment "
    "cooperated); not the least worst-case or mean cost"
)


class UnrealizableError(PlanningError):
    """The environment has a strategy against which every choice of some group's agents violates
    ``assume -> tasks`` (exit 2). ``diagnosis``: the group, its tasks, the counter-strategy."""

    status = "unrealizable"


def is_reactive(mission: Mission) -> bool:
    return getattr(mission, "environment", None) is not None


def group_tasks(mission: Mission, agents: Sequence[str]) -> list[tuple[str, spot.formula]]:
    """(location in the spec, formula over ``agent.label`` and inputs) of the group's tasks."""
    env = mission.environment
    inputs = set(env.inputs) if env else set()
    out = []
    for a in agents:
        task = mission.agent(a).task
        if task:
            f = parse_formula(task, location=f"agents.{a}.task", source=mission.source)
            out.append((f"agents.{a}.task", rename_except(f, a, inputs)))
    if has_team_task(mission, agents) and mission.team_task:
        f = parse_formula(mission.team_task, location="team_task", source=mission.source)
        out.append(("team_task", f))
    return out


def reactive_formula(
    mission: Mission, agents: Sequence[str], tasks: Sequence[spot.formula] | None = None
) -> spot.formula:
    """``assume -> (conjunction of the group's tasks)`` (``true`` tasks when it has none)."""
    parts = [f for _, f in group_tasks(mission, agents)] if tasks is None else list(tasks)
    goal = spot.formula.And(parts) if parts else spot.formula.tt()
    env = mission.environment
    if env is None or not env.assume:
        return goal
    assume = parse_formula(env.assume, location="environment.assume", source=mission.source)
    return spot.formula.Implies(assume, goal)


def group_game(
    mission: Mission,
    agents: Sequence[str],
    tss: Mapping[str, TransitionSystem],
    d_bars: Mapping[str, float],
) -> tuple[GameSystem, np.ndarray]:
    """The agents' side of a group's game, and its (states, agents) region-index table. One
    agent: its T_i (every region). A group: the joint regions a round may end in (pairwise
    connectivity and ``place_round``, as the planner's products), plus the start. Labels are
    ``agent.label`` in both cases (:func:`group_tasks` renames every task so)."""
    trivial = translate("1", location="true")
    if len(agents) == 1 and not has_team_task(mission, agents):
        system = agent_system(tss[agents[0]], trivial)
    else:
        pairs = [p for p in must_stay_pairs(mission) if p[0] in agents and p[1] in agents]
        feas = {(i, j): feasibility_matrix(mission, d_bars, i, j, None) for i, j in pairs}
        joint = placeable_rows(mission, agents, d_bars, pairs)
        system = group_system([tss[a] for a in agents], trivial, feas, joint)
    names = mission.region_names
    tuples = np.asarray(system.tuples, dtype=np.int64)
    labels = [  # agent.label, as group_tasks names every task's propositions
        frozenset(
            f"{a}.{lab}"
            for a, k in zip(agents, row, strict=True)
            for lab in mission.region(names[k]).labels
        )
        for row in tuples.tolist()
    ]
    targets = np.flatnonzero(np.asarray(system.targets, dtype=bool))
    C = np.asarray(system.C, dtype=float)
    ttab = tuples[targets]

    def cost(s: int) -> np.ndarray:
        row = tuples[s]
        out: np.ndarray = C[row[None, :], ttab].sum(axis=1)
        return out

    display = tuple(
        ",".join(f"{a}={names[k]}" for a, k in zip(agents, row, strict=True))
        for row in tuples.tolist()
    )
    game = GameSystem(display, tuple(labels), int(system.initial[0]), targets, cost)
    return game, tuples


@dataclass(eq=False)
class GroupStrategy:
    agents: tuple[str, ...]
    tasks: tuple[str, ...]  # locations in the spec
    result: GameResult
    tuples: np.ndarray

    def regions(self, s: int, mission: Mission) -> dict[str, str]:
        names = mission.region_names
        return {a: names[k] for a, k in zip(self.agents, self.tuples[s].tolist(), strict=True)}


@dataclass(eq=False)
class Synthesis:
    """Every group's solved game (spec order of groups)."""

    groups: tuple[GroupStrategy, ...]
    inputs: tuple[str, ...]
    seconds: float

    def group_of(self, agent: str) -> GroupStrategy:
        for g in self.groups:
            if agent in g.agents:
                return g
        raise KeyError(agent)

    def to_dict(self) -> dict[str, Any]:
        return {
            "inputs": list(self.inputs),
            "seconds": round(self.seconds, 4),
            "optimises": OPTIMISES,
            "groups": [
                {"agents": list(g.agents), "tasks": list(g.tasks), **g.result.to_dict()}
                for g in self.groups
            ],
        }


def synthesize(
    mission: Mission,
    *,
    d_bars: Mapping[str, float] | None = None,
    time_limit: float | None = None,
    optimise: bool = True,
    group: Sequence[str] | None = None,
) -> Synthesis:
    """A winning strategy for every coupled group of a reactive mission (module docstring).

    ``time_limit`` (default ``planner.time_limit``) bounds the whole synthesis; sizes are checked
    before building (:func:`ltlabs.logic.synthesis.solve_game`). ``group``: only the group with
    these agents. Raises :class:`UnrealizableError` naming the group, its tasks (and which of
    them are unrealizable alone) and the environment's counter-strategy."""
    if not is_reactive(mission):
        raise LtlabsError(f"{mission.source}: the mission has no environment: section to react to")
    env = mission.environment
    assert env is not None
    t0 = time.monotonic()
    limit = float(mission.planner.time_limit if time_limit is None else time_limit)
    deadline = t0 + limit
    d_bars = dict(d_bars) if d_bars is not None else d_bars_of(mission)
    tss = {a: transition_system(mission, a, d_bar=d_bars[a]) for a in mission.agent_names}
    out = []
    for agents in groups_of(mission):
        if group is not None and set(group) != set(agents):
            continue
        where = f"group ({', '.join(agents)})"
        system, tuples = group_game(mission, agents, tss, d_bars)
        tasks = group_tasks(mission, agents)
        f = reactive_formula(mission, agents)
        left = max(0.5, deadline - time.monotonic())
        res = solve_game(f, env.inputs, system, time_limit=left, location=where)
        if not res.realizable:
            raise _unrealizable(mission, agents, tasks, res, system, deadline)
        out.append(GroupStrategy(tuple(agents), tuple(loc for loc, _ in tasks), res, tuples))
    if group is not None and not out:
        raise LtlabsError(
            f"no coupled group has exactly the agents {', '.join(group)} (groups: "
            + "; ".join(", ".join(g) for g in groups_of(mission))
            + ")"
        )
    return Synthesis(tuple(out), env.inputs, time.monotonic() - t0)


def _unrealizable(
    mission: Mission,
    agents: Sequence[str],
    tasks: list[tuple[str, spot.formula]],
    res: GameResult,
    system: GameSystem,
    deadline: float,
) -> UnrealizableError:
    env = mission.environment
    assert env is not None
    alone = []
    if len(tasks) > 1:
        for loc, f in tasks:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            one = solve_game(
                reactive_formula(mission, agents, [f]),
                env.inputs,
                system,
                time_limit=left,
                optimise=False,
                counter=False,
            )
            if not one.realizable:
                alone.append(loc)
    counter = res.counter
    names = ", ".join(agents)
    what = "assume -> tasks" if env.assume else "its tasks"
    lines = [
        f"{mission.source}: unrealizable: the environment has a strategy against which every "
        f"choice of the group ({names}) violates {what}",
        "  tasks of the group: "
        + "; ".join(
            f"{loc} {mission.agent(loc.split('.')[1]).task!r}"
            if loc.startswith("agents.")
            else f"team_task {mission.team_task!r}"
            for loc, _ in tasks
        ),
    ]
    if env.assume:
        lines.append(f"  assuming environment.assume {env.assume!r}")
    if alone:
        lines.append(f"  unrealizable on their own: {', '.join(alone)}")
    elif len(tasks) > 1:
        lines.append("  every task is realizable on its own: only their conjunction is not")
    lines.append(format_counter(res, env.inputs))
    diagnosis = {
        "kind": "unrealizable",
        "group": list(agents),
        "tasks": [loc for loc, _ in tasks],
        "unrealizable_alone": alone,
        "formula": res.formula,
        "counter_strategy": counter.to_dict() if counter else None,
    }
    return UnrealizableError("\n".join(lines), diagnosis=diagnosis)


def format_counter(res: GameResult, inputs: Sequence[str], max_rows: int = 24) -> str:
    """The counter-strategy as text tables: the open-loop input lasso (when one was found), then
    the environment's strategy (inputs by the agents' regions and the automaton's state)."""
    c = res.counter
    if c is None:
        return "  (no counter-strategy computed)"
    lines = []
    if c.lasso is not None:
        prefix, cycle = c.lasso
        lines.append(
            "  counter-strategy: these inputs, round by round, then the cycle forever, beat every "
            "sequence of the agents' moves:"
        )
        lines.append("    round  " + "  ".join(f"{p:>6}" for p in inputs))
        for k, v in enumerate([*prefix, *cycle]):
            mark = "  ← cycle starts" if k == len(prefix) else ""
            row = "  ".join(f"{('1' if p in v else '0'):>6}" for p in inputs)
            lines.append(f"    {k:>5}  {row}{mark}")
    else:
        lines.append(
            f"  counter-strategy: no fixed input sequence of at most "
            f"{COUNTER_LASSO_LENGTH} rounds beats every move of the agents "
            f"({c.lasso_searched} tried): the environment must react to where they are, so its "
            f"strategy is the counter-example:"
        )
    lines.append(
        "  environment strategy (inputs by the agents' regions and the memory; where no row "
        "is listed, any inputs win):"
    )
    width = max([len("agents in")] + [len(s) for s, _, _ in c.table[:max_rows]])
    lines.append(f"    {'agents in'.ljust(width)}  memory  inputs true")
    for s, q, v in c.table[:max_rows]:
        lines.append(f"    {s.ljust(width)}  {q:>6}  {', '.join(sorted(v)) or '(none)'}")
    if len(c.table) > max_rows:
        lines.append(f"    … {len(c.table) - max_rows} more rows in --json")
    return "\n".join(lines)


def input_word(mission: Mission) -> tuple[list[frozenset[str]], list[frozenset[str]]]:
    """The environment's inputs per round as a lasso (prefix, cycle): the script then its cycle
    (``after: cycle``: the whole script; ``hold``: its last entry), or the seeded random draw of
    ``length`` rounds, cycled (:mod:`ltlabs.spec.environment`)."""
    env = mission.environment
    if env is None:
        raise LtlabsError("the mission has no environment: section")
    if env.mode == "script":
        rounds = list(env.script)
        if env.after == "hold":
            return rounds[:-1], rounds[-1:]
        return [], rounds
    rng = np.random.default_rng(env.seed)
    draws = rng.random((env.length, len(env.inputs)))
    p = np.array([env.probability(n) for n in env.inputs])
    return [], [
        frozenset(n for n, hit in zip(env.inputs, row, strict=True) if hit)
        for row in (draws < p[None, :]).tolist()
    ]


@dataclass(frozen=True)
class ReactivePlan(TeamPlan):
    """A :class:`TeamPlan` whose rounds are the play of the strategies against the environment's
    inputs (module docstring). ``inputs[k]``: the inputs of round k (set at word position k);
    ``memory[k]``: every group's automaton state before round k; ``synthesis``: the strategies."""

    inputs: tuple[frozenset[str], ...] = ()
    memory: tuple[tuple[int, ...], ...] = ()
    synthesis: Synthesis | None = field(default=None, compare=False)
    input_names: tuple[str, ...] = ()

    @property
    def optimality(self) -> str:
        return "strategy"

    def inputs_at(self, position: int) -> frozenset[str]:
        """The inputs of word position ``position`` (≥ 0), the cycle repeated."""
        n_p = self.num_prefix_rounds
        n = len(self.inputs) - 1  # positions 0..n, n ≡ n_p
        if position <= n:
            return self.inputs[position]
        period = n - n_p
        return self.inputs[n_p + (position - n_p) % period]

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out["optimality"] = "strategy"
        out["optimises"] = OPTIMISES
        out["reactive"] = {
            "inputs": list(self.input_names),
            "rounds": [
                {
                    "round": k,
                    "inputs": sorted(self.inputs[k]),
                    "memory": list(self.memory[k]),
                    "choice": {a: step[a][1] for a in step},
                }
                for k, step in enumerate(self.rounds())
            ],
            "synthesis": self.synthesis.to_dict() if self.synthesis else None,
        }
        return out


@dataclass(frozen=True)
class _Play:
    """Word positions 0..rounds of a play: every group's state and memory and the inputs at each;
    position ``rounds`` repeats position ``loop`` (the cycle's start)."""

    states: list[list[int]]
    memory: list[tuple[int, ...]]
    inputs: list[frozenset[str]]
    rounds: int
    loop: int


def play(mission: Mission, synthesis: Synthesis) -> ReactivePlan:
    """The play of the strategies against the mission's inputs (:func:`input_word`), followed
    until it closes its cycle; refused beyond ``environment.max_rounds`` rounds."""
    env = mission.environment
    assert env is not None
    run = _follow(mission, synthesis)
    seq: dict[str, list[str]] = {a: [] for a in mission.agent_names}
    for st in run.states:
        for gi, g in enumerate(synthesis.groups):
            for a, r in g.regions(st[gi], mission).items():
                seq[a].append(r)
    loop = run.loop
    agents = {a: AgentPlan(tuple(seq[a][: loop + 1]), tuple(seq[a][loop + 1 :])) for a in seq}
    w = mission.planner.suffix_weight
    gplans = [_played_group_plan(run, gi, g, agents, w) for gi, g in enumerate(synthesis.groups)]
    prefix_cost = suffix_cost = 0.0
    for gp in gplans:  # in group order, as plain float additions
        prefix_cost += gp.cost.prefix
        suffix_cost += gp.cost.suffix
    return ReactivePlan(
        agents=agents,
        cost=PlanCost(prefix_cost, suffix_cost, prefix_cost + w * suffix_cost, w),
        groups=tuple(gplans),
        neighbours=dict(mission.neighbours),
        seconds=synthesis.seconds,
        connectivity=mission.planner.connectivity,
        inputs=tuple(run.inputs),
        memory=tuple(run.memory),
        synthesis=synthesis,
        input_names=env.inputs,
    )


def _follow(mission: Mission, synthesis: Synthesis) -> _Play:
    """Play every group's strategy round by round against :func:`input_word` until the state
    (states, memories, position in the inputs' cycle) repeats."""
    env = mission.environment
    assert env is not None
    pre, cyc = input_word(mission)
    states = [g.result.system.initial for g in synthesis.groups]
    mems = [g.result.init_memory for g in synthesis.groups]
    seen: dict[tuple[Any, ...], int] = {}
    pos_states: list[list[int]] = []
    pos_mems: list[tuple[int, ...]] = []
    pos_inputs: list[frozenset[str]] = []
    k = 0
    while True:
        ipos = k if k < len(pre) else len(pre) + (k - len(pre)) % len(cyc)
        key = (tuple(states), tuple(mems), ipos if k >= len(pre) else ("pre", k))
        if key in seen:
            loop = seen[key]
            break
        if k >= env.max_rounds:
            raise LtlabsError(
                f"{mission.source}: environment.max_rounds: the play of the strategies against "
                f"the inputs does not close its cycle within {env.max_rounds} rounds; raise "
                f"environment.max_rounds or shorten the input cycle (script, random.length)"
            )
        seen[key] = k
        letter = pre[k] if k < len(pre) else cyc[(k - len(pre)) % len(cyc)]
        pos_states.append(list(states))
        pos_mems.append(tuple(mems))
        pos_inputs.append(letter)
        for gi, g in enumerate(synthesis.groups):
            states[gi], mems[gi] = g.result.step(states[gi], mems[gi], letter & set(env.inputs))
        k += 1
    # positions 0..k-1 played; position k repeats position ``loop``
    pos_states.append(list(pos_states[loop]))
    pos_mems.append(pos_mems[loop])
    pos_inputs.append(pos_inputs[loop])
    return _Play(pos_states, pos_mems, pos_inputs, k, loop)


def _played_group_plan(
    run: _Play, gi: int, g: GroupStrategy, agents: Mapping[str, AgentPlan], w: float
) -> GroupPlan:
    """Group ``gi``'s plan in the play: its rounds' costs before and in the cycle."""
    sysg = g.result.system
    pc = sc = 0.0
    for t in range(run.rounds):
        s, s2 = run.states[t][gi], run.states[t + 1][gi]
        row = sysg.cost(s)
        c = float(row[int(np.flatnonzero(sysg.targets == s2)[0])])
        if t < run.loop:
            pc += c
        else:
            sc += c
    return GroupPlan(
        agents=g.agents,
        formula=g.result.formula,
        plans={a: agents[a] for a in g.agents},
        cost=PlanCost(pc, sc, pc + w * sc, w),
        product_states=g.result.arena_states,
        product_edges=g.result.arena_edges,
        optimality="bounded",
        lower_bound=0.0,
        method="strategy",
    )


def reactive_plan(
    mission: Mission, *, time_limit: float | None = None, replanning: bool = False
) -> ReactivePlan:
    """:func:`synthesize` then :func:`play`: what ``ltlabs plan`` and ``ltlabs run`` use for a
    mission with an ``environment:`` section (``plan_mission`` delegates here)."""
    if replanning:
        raise PlanningError(
            "replanning a reactive mission from where a run stands is not supported: the "
            "strategy already answers every input; a round that failed ends the run"
        )
    return play(mission, synthesize(mission, time_limit=time_limit))


def environment_seed(mission: Mission, value: object, rng: Any) -> Mission:
    """``ltlabs sweep --vary environment.seed=…``: the mission with ``environment.random.seed``
    set to ``value`` (an integer ≥ 0; a range's sample is rounded), or with ``value == "run"``
    to the run's own seed (``--seed`` + run number, the seed ``rng`` was made from; ``rng`` None:
    only checked). Raises :class:`SpecError` at ``environment.seed`` for a mission without a
    random environment or a bad value."""
    env = mission.environment
    if env is None or env.mode != "random":
        what = "has no environment: section" if env is None else "draws its inputs from a script"
        raise SpecError(
            "environment.seed",
            f"the mission {what}; environment.seed varies environment.random.seed",
            source=mission.source,
        )
    if value == "run":
        if rng is None:
            return mission
        seed = int(rng.bit_generator.seed_seq.entropy)
    elif isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0:
        seed = round(float(value))
    else:
        raise SpecError(
            "environment.seed",
            f"expected an integer ≥ 0 or 'run' (the run's seed), got {value!r}",
            source=mission.source,
        )
    return with_seed(mission, seed)


def with_seed(mission: Mission, seed: int) -> Mission:
    """The mission with ``environment.random.seed`` replaced (``ltlabs sweep``)."""
    env = mission.environment
    if env is None:
        raise LtlabsError("environment.seed: the mission has no environment: section")
    return dataclasses.replace(mission, environment=dataclasses.replace(env, seed=int(seed)))
