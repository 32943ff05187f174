"""The option sections of a spec, ``planner:``, ``controller:`` and ``simulation:`` (with its
``disturbance:`` and ``stall:``), and :func:`revalidate`, which reads them again from a Mission
whose options were replaced (``ltlabs sweep --vary``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from ltlabs.errors import SpecError
from ltlabs.spec.ltl import suggest
from ltlabs.spec.model import (
    DISTURBANCE_KINDS,
    FRICTION_MODELS,
    ControllerOptions,
    Mission,
    PlannerOptions,
    SimulationOptions,
)
from ltlabs.spec.soft import soft_planner_options
from ltlabs.spec.values import (
    MAX_SAMPLES_PER_ROUND,
    MAX_SUFFIX_REPEATS,
    ValueReader,
    is_number,
    show,
)

__all__ = [
    "CONTROLLER_KEYS",
    "PLANNER_KEYS",
    "SIMULATION_KEYS",
    "OptionsReader",
    "option_keys",
    "revalidate",
    "with_options",
    "written_options",
]

CONNECTIVITY = ("exists", "strict")
METHODS = ("auto", "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
PLANNER_KEYS = (
    "suffix_weight",
    "stay_cost",
    "connectivity",
    "connectivity_margin",
    "time_limit",
    "soft_weight",
    "on_infeasible",
)
CONTROLLER_KEYS = (
    "k",
    "lambda",
    "rho",
    "sigma",
    "c_hat0",
    "epsilon",
    "length",
    "length_factor",
    "E0",
    "stiff_length",
    "activation",
    "damping_rate_cap",
    "goal_clearance",
    "goal_connect_margin",
    "goal_min_manipulability",
)
SIMULATION_KEYS = (
    "friction",
    "suffix_repeats",
    "max_time_per_round",
    "method",
    "rtol",
    "atol",
    "sample_dt",
    "seed",
    "friction_model",
    "initial_velocity",
    "disturbance",
    "sensing_noise",
    "stall",
    "torque_alarm",
)
DISTURBANCE_KEYS = ("kind", "bound", "frequency")
STALL_KEYS = ("window", "progress", "speed", "replan")


class OptionsReader(ValueReader):
    """``planner:``, ``controller:``, ``simulation:``."""

    def planner(self, value: object, controller: object = None) -> PlannerOptions:
        p = self.mapping(value, "planner", PLANNER_KEYS)
        d = PlannerOptions()
        margin = p.get("connectivity_margin", d.connectivity_margin)
        # deprecated alias: controller.goal_connect_margin was a second source for the margin
        old = controller.get("goal_connect_margin") if isinstance(controller, Mapping) else None
        if old is not None:
            old = self.number(old, "controller.goal_connect_margin", kind="non-negative")
            if (
                "connectivity_margin" in p
                and self.number(margin, "planner.connectivity_margin", kind="non-negative") != old
            ):
                raise self.fail(
                    "controller.goal_connect_margin",
                    f"{old:g} differs from planner.connectivity_margin = {margin}: they are one "
                    "setting (the margin inside d_con of must-stay goal bases, for the planner "
                    "and goal placement alike); keep planner.connectivity_margin only "
                    "(goal_connect_margin is a deprecated alias)",
                )
            margin = old
        options = PlannerOptions(
            suffix_weight=self.number(
                p.get("suffix_weight", d.suffix_weight),
                "planner.suffix_weight",
                kind="non-negative",
            ),
            stay_cost=self.number(
                p.get("stay_cost", d.stay_cost), "planner.stay_cost", kind="non-negative"
            ),
            connectivity=self.choice(
                p.get("connectivity", d.connectivity), "planner.connectivity", CONNECTIVITY
            ),
            connectivity_margin=self.number(
                margin,
                "planner.connectivity_margin",
                kind="non-negative",
            ),
            time_limit=self.number(
                p.get("time_limit", d.time_limit), "planner.time_limit", kind="positive"
            ),
        )
        return soft_planner_options(self, p, options)  # soft tasks: ltlabs.spec.soft

    def controller(self, value: object) -> ControllerOptions:
        c = self.mapping(value, "controller", CONTROLLER_KEYS)
        d = ControllerOptions()

        def get(key: str, default: float | None, kind: str) -> float:
            return self.number(c.get(key, default), f"controller.{key}", kind=kind)

        return ControllerOptions(
            k=get("k", d.k, "positive"),
            lambda_=get("lambda", d.lambda_, "positive"),
            rho=get("rho", d.rho, "positive"),
            sigma=get("sigma", d.sigma, "non-negative"),  # 0: no adaptation, for comparison
            c_hat0=get("c_hat0", d.c_hat0, "non-negative"),
            epsilon=get("epsilon", d.epsilon, "positive"),
            length=None if c.get("length") is None else get("length", d.length, "positive"),
            length_factor=get("length_factor", d.length_factor, "positive"),
            E0=get("E0", d.E0, "positive"),
            stiff_length=get("stiff_length", d.stiff_length, "positive"),
            activation=get("activation", d.activation, "positive"),
            damping_rate_cap=get("damping_rate_cap", d.damping_rate_cap, "positive"),
            goal_clearance=get("goal_clearance", d.goal_clearance, "non-negative"),
            goal_min_manipulability=get(
                "goal_min_manipulability", d.goal_min_manipulability, "positive"
            ),
        )

    def simulation(self, value: object, agents: list[str]) -> SimulationOptions:
        s = self.mapping(value, "simulation", SIMULATION_KEYS)
        d = SimulationOptions()
        friction = self.friction(s.get("friction"), agents)
        max_time = self.number(
            s.get("max_time_per_round", d.max_time_per_round),
            "simulation.max_time_per_round",
            kind="positive",
        )
        sample_dt = self.number(
            s.get("sample_dt", d.sample_dt), "simulation.sample_dt", kind="positive"
        )
        if max_time / sample_dt > MAX_SAMPLES_PER_ROUND:
            raise self.fail(
                "simulation.sample_dt",
                f"{sample_dt:g} s gives {max_time / sample_dt:,.0f} samples in a round of "
                f"max_time_per_round = {max_time:g} s; at most {MAX_SAMPLES_PER_ROUND:,} "
                f"(sample_dt ≥ {max_time / MAX_SAMPLES_PER_ROUND:g} s)",
            )
        return SimulationOptions(
            friction=friction,
            suffix_repeats=self.integer(
                s.get("suffix_repeats", d.suffix_repeats),
                "simulation.suffix_repeats",
                minimum=1,
                maximum=MAX_SUFFIX_REPEATS,
            ),
            max_time_per_round=max_time,
            method=self.choice(s.get("method", d.method), "simulation.method", METHODS),
            rtol=self.number(s.get("rtol", d.rtol), "simulation.rtol", kind="positive"),
            atol=self.number(s.get("atol", d.atol), "simulation.atol", kind="positive"),
            sample_dt=sample_dt,
            seed=self.integer(s.get("seed", d.seed), "simulation.seed", minimum=0),
            friction_model=self.choice(
                s.get("friction_model", d.friction_model),
                "simulation.friction_model",
                FRICTION_MODELS,
            ),
            initial_velocity=self.number(
                s.get("initial_velocity", d.initial_velocity),
                "simulation.initial_velocity",
                kind="non-negative",
            ),
            **self.disturbance(s.get("disturbance", {}), d),
            sensing_noise=self.number(
                s.get("sensing_noise", d.sensing_noise),
                "simulation.sensing_noise",
                kind="non-negative",
            ),
            **self.stall(s.get("stall", {}), d),
            torque_alarm=self.number(
                s.get("torque_alarm", d.torque_alarm), "simulation.torque_alarm", kind="positive"
            ),
        )

    def friction(self, raw: object, agents: list[str]) -> tuple[tuple[str, float], ...]:
        """``simulation.friction``: one c_i for every agent, or a mapping agent → c_i."""
        if raw is None:
            return ()
        if is_number(raw) or not isinstance(raw, Mapping):
            c = self.number(raw, "simulation.friction", kind="non-negative")
            return tuple((a, c) for a in agents)
        for key in raw:
            if key not in agents:
                raise self.fail(
                    "simulation.friction",
                    f"{show(key)} is not an agent{suggest(str(key), agents)} "
                    f"(agents: {', '.join(agents)})",
                )
        return tuple(
            (a, self.number(raw[a], f"simulation.friction.{a}", kind="non-negative"))
            for a in agents
            if a in raw
        )

    def disturbance(self, value: object, d: SimulationOptions) -> dict[str, Any]:
        """``simulation.disturbance: {kind: none|sinusoidal|random, bound, frequency}``."""
        m = self.mapping(value, "simulation.disturbance", DISTURBANCE_KEYS)
        kind = self.choice(
            m.get("kind", "sinusoidal" if m else "none"),
            "simulation.disturbance.kind",
            DISTURBANCE_KINDS,
        )
        return {
            "disturbance_kind": kind,
            "disturbance_bound": self.number(
                m.get("bound", d.disturbance_bound),
                "simulation.disturbance.bound",
                kind="non-negative",
            ),
            "disturbance_frequency": self.number(
                m.get("frequency", d.disturbance_frequency),
                "simulation.disturbance.frequency",
                kind="positive",
            ),
        }

    def stall(self, value: object, d: SimulationOptions) -> dict[str, Any]:
        """``simulation.stall: {window, progress, speed, replan}`` (stall detection/recovery)."""
        m = self.mapping(value, "simulation.stall", STALL_KEYS)
        replan = m.get("replan", d.replan)
        if not isinstance(replan, bool):
            raise self.fail(
                "simulation.stall.replan", f"expected true or false, got {show(replan)}"
            )
        return {
            "stall_window": self.number(
                m.get("window", d.stall_window), "simulation.stall.window", kind="positive"
            ),
            "stall_progress": self.number(
                m.get("progress", d.stall_progress),
                "simulation.stall.progress",
                kind="positive",
            ),
            "stall_speed": self.number(
                m.get("speed", d.stall_speed), "simulation.stall.speed", kind="positive"
            ),
            "replan": replan,
        }


def revalidate(mission: Mission) -> Mission:
    """``mission`` with its ``planner``, ``controller`` and ``simulation`` sections read again by
    the loader, from their values written back as the file's keys (:func:`with_options` with no
    override): a Mission whose options were replaced in Python passes the same checks, with the
    same messages, as the file. Raises :class:`SpecError` (location ``controller.k``, …).

    >>> from ltlabs.errors import SpecError
    >>> from ltlabs.spec import load_mission
    >>> import dataclasses
    >>> m = load_mission("specs/paper_cdc2017.yaml")
    >>> revalidate(m) == m
    True
    >>> bad = dataclasses.replace(m, controller=dataclasses.replace(m.controller, k=-1.0))
    >>> try:
    ...     revalidate(bad)
    ... except SpecError as exc:
    ...     print(exc.location, "|", exc.message)
    controller.k | expected a positive number, got -1.0
    """
    return with_options(mission, {})


def with_options(mission: Mission, overrides: Mapping[str, object]) -> Mission:
    """``mission`` with each option of ``overrides`` set as the spec file would set it, by its
    dotted key in the file (``controller.lambda``, ``simulation.friction`` (one c_i for every
    agent, or a mapping), ``simulation.disturbance.bound``), then its option sections read by
    the loader: a value the file could not hold raises the file's :class:`SpecError` (an unknown
    key too, with the keys it could be). What ``ltlabs sweep --vary`` applies.

    >>> from ltlabs.spec import load_mission
    >>> m = load_mission("specs/paper_cdc2017.yaml")
    >>> varied = with_options(m, {"controller.lambda": 2, "simulation.disturbance.bound": 0.5})
    >>> varied.controller.lambda_, varied.simulation.disturbance_bound
    (2.0, 0.5)
    >>> try:
    ...     with_options(m, {"controller.lamda": 2})
    ... except SpecError as exc:
    ...     print(exc.location, "|", exc.message)
    controller | unknown key 'lamda'; did you mean 'lambda'?
    """
    sections = written_options(mission)
    for key, value in overrides.items():
        section, _, rest = key.partition(".")
        if section not in sections or not rest:
            raise SpecError(
                key,
                f"expected {', '.join(f'{s}.<key>' for s in sections)}",
                source=mission.source,
            )
        node = sections[section]
        *path, last = rest.split(".")
        for n, part in enumerate(path):
            child = node.get(part)
            if not isinstance(child, dict):
                where = ".".join([section, *path[: n + 1]])
                raise SpecError(key, f"{where} is not a section of keys", source=mission.source)
            node = child
        node[last] = value
    reader = OptionsReader(mission.source or "")
    return dataclasses.replace(
        mission,
        planner=reader.planner(sections["planner"]),
        controller=reader.controller(sections["controller"]),
        simulation=reader.simulation(sections["simulation"], list(mission.agent_names)),
    )


def written_options(mission: Mission) -> dict[str, dict[str, Any]]:
    """The ``planner``, ``controller`` and ``simulation`` sections of ``mission`` as the spec
    file's keys and values (what the loader reads back to the same options)."""
    p, c, s = mission.planner, mission.controller, mission.simulation
    planner = {
        "suffix_weight": p.suffix_weight,
        "stay_cost": p.stay_cost,
        "connectivity": p.connectivity,
        "connectivity_margin": p.connectivity_margin,
        "time_limit": p.time_limit,
        "soft_weight": p.soft_weight,
        "on_infeasible": p.on_infeasible,
    }
    controller: dict[str, Any] = {
        ("lambda" if f.name == "lambda_" else f.name): getattr(c, f.name)
        for f in dataclasses.fields(c)
        if not (f.name == "length" and c.length is None)
    }
    simulation: dict[str, Any] = {
        f.name: getattr(s, f.name)
        for f in dataclasses.fields(s)
        if not f.name.startswith(("disturbance_", "stall_"))
        and f.name not in ("friction", "replan")
    }
    simulation["friction"] = dict(s.friction)
    simulation["disturbance"] = {
        "kind": s.disturbance_kind,
        "bound": s.disturbance_bound,
        "frequency": s.disturbance_frequency,
    }
    simulation["stall"] = {
        "window": s.stall_window,
        "progress": s.stall_progress,
        "speed": s.stall_speed,
        "replan": s.replan,
    }
    return {"planner": planner, "controller": controller, "simulation": simulation}


def option_keys(section: str) -> tuple[str, ...]:
    """Every dotted file key of one value in ``section`` (``planner``, ``controller`` or
    ``simulation``; ``simulation.disturbance.kind``, …): what :func:`with_options` can set."""
    if section == "planner":
        return tuple(f"planner.{k}" for k in PLANNER_KEYS)
    if section == "controller":
        return tuple(f"controller.{k}" for k in CONTROLLER_KEYS)
    nested = {"disturbance": DISTURBANCE_KEYS, "stall": STALL_KEYS}
    out = []
    for k in SIMULATION_KEYS:
        keys = nested.get(k)
        out += [f"simulation.{k}.{n}" for n in keys] if keys else [f"simulation.{k}"]
    return tuple(out)
