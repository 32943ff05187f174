"""The record of one execution: what the simulator writes and the report reads.

Arrays are sampled at the times ``t`` (dense output of the integrator, every
``SimulationOptions.sample_dt`` and at every event). Per-agent arrays whose width depends on the
agent (q, q̇, τ) are dicts keyed by agent name; per-team arrays have one column per agent in the
order of ``agents``.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class RoundRecord:
    """One synchronous round of the plan: every agent transits ``source → target`` (paper
    Def. agent transition)."""

    index: int
    phase: str  # "prefix" or "suffix"
    sources: dict[str, str]
    targets: dict[str, str]
    t_start: float
    t_end: float
    # "ok" (arrived, every guarantee held), "timeout", "violated", "torque limit" (a robot's
    # torque_limit clipped τ: the controller's guarantees assume the commanded τ is applied) or
    # "torque alarm" (no limit, but a peak ‖τ_i‖ above simulation.torque_alarm)
    status: str = "ok"
    min_beta: dict[str, float] = field(default_factory=dict)
    min_clearance: float = float("inf")
    min_connectivity_margin: float = float("inf")
    # peak commanded ‖τ_i‖ over every RHS evaluation of the accepted integration steps and the
    # samples (not only the samples); tau_saturated: accepted evaluations the limit clipped
    max_tau: dict[str, float] = field(default_factory=dict)
    max_tau_time: dict[str, float] = field(default_factory=dict)  # when max_tau was reached [s]
    tau_saturated: dict[str, int] = field(default_factory=dict)
    c_tilde_final: dict[str, float] = field(default_factory=dict)
    rhs_evaluations: int = 0
    rhs_seconds: float = 0.0  # wall time spent in those evaluations
    # the round's integrator (``simulation.method``, or chosen by ltlabs.sim.integrator) and the
    # spectral radius [1/s] of the linearisation at the round start it was chosen on
    method: str = ""
    stiffness: float | None = None

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass
class Violation:
    """A monitored guarantee that failed: which agent, when, which guarantee, and details."""

    agent: str
    time: float
    guarantee: str
    message: str


@dataclass
class Event:
    """Something that happened during the run besides the plan's own rounds: ``kind`` is
    ``"stall"`` (a round stopped progressing), ``"retry"`` (new goal configurations in the same
    target regions), ``"replan"`` (a new plan from the current regions), ``"recovered"``,
    ``"interrupt"`` (Ctrl-C: the trace ends here), ``"lyapunov unchecked"`` (the run leaves
    the assumptions of the paper's V argument, V is only recorded) or ``"stay unguaranteed"``
    (a staying agent starts its round on its region's Definition-1 edge: no stay factor, its
    stay is neither guaranteed nor monitored in that round)."""

    kind: str
    time: float
    round: int  # position in ``Trace.rounds`` (-1: before any round)
    message: str
    agents: tuple[str, ...] = ()


@dataclass
class Trace:
    """Sampled execution of a plan (see module docstring for the layout)."""

    agents: tuple[str, ...]
    t: np.ndarray  # (T,)
    round: np.ndarray  # (T,) int, index into ``rounds``
    q: dict[str, np.ndarray]  # agent -> (T, n_i)
    dq: dict[str, np.ndarray]
    tau: dict[str, np.ndarray]
    c_hat: np.ndarray  # (T, N)
    c_true: np.ndarray  # (N,)
    beta: np.ndarray  # (T, N)
    gamma: np.ndarray  # (T, N)
    V: np.ndarray  # (T,)
    link_center: np.ndarray  # (T, Lt, d)
    link_rotation: np.ndarray  # (T, Lt, d, d)
    link_semi_axes: np.ndarray  # (Lt, d)
    link_agent: np.ndarray  # (Lt,) int, index into ``agents``
    link_name: tuple[str, ...]
    rounds: list[RoundRecord] = field(default_factory=list)
    violation: Violation | None = None
    wall_seconds: float = 0.0
    events: list[Event] = field(default_factory=list)
    partial: bool = False  # the run was interrupted: the trace ends before the plan did
    # after a replan: rounds with index ≥ replan_offset follow the new plan (final_plan, kept in
    # memory only; summary.json records it)
    replan_offset: int = 0
    final_plan: object = None
    # not saved in trace.npz (summary.json has them): the predicted ‖τ_i‖ at each round's start
    # and the actions performed (ltlabs.sim.actions.ActionRecord; that module imports this one)
    start_torques: list[dict[str, Any]] = field(default_factory=list)
    actions: list[Any] = field(default_factory=list)

    @property
    def c_tilde(self) -> np.ndarray:
        """c̃_i = ĉ_i − c_i (paper, proof of the main theorem), (T, N)."""
        out: np.ndarray = self.c_hat - self.c_true[None, :]
        return out

    def save(self, path: str | Path) -> None:
        """Write ``trace.npz``; per-agent arrays are stored as ``q__<agent>`` etc.

        Atomic: written to a temporary file in the same directory, flushed to disk, then renamed
        over ``path``, so an interrupt never leaves a truncated file (the old one, if any, stays
        until the new one is complete)."""
        # Any: numpy's stub types the **kwds of savez_compressed like its keyword allow_pickle
        arrays: dict[str, Any] = {
            "agents": np.array(self.agents),
            "t": self.t,
            "round": self.round,
            "c_hat": self.c_hat,
            "c_true": self.c_true,
            "c_tilde": self.c_tilde,
            "beta": self.beta,
            "gamma": self.gamma,
            "V": self.V,
            "link_center": self.link_center,
            "link_rotation": self.link_rotation,
            "link_semi_axes": self.link_semi_axes,
            "link_agent": self.link_agent,
            "link_name": np.array(self.link_name),
            "rounds_json": np.array(json.dumps([asdict(r) for r in self.rounds])),
            "violation_json": np.array(
                json.dumps(asdict(self.violation) if self.violation else None)
            ),
            "events_json": np.array(json.dumps([asdict(e) for e in self.events])),
            "partial": np.array(bool(self.partial)),
            "replan_offset": np.array(int(self.replan_offset)),
        }
        if getattr(self, "reactive", None) is not None:  # issue 18: inputs and choices per round
            arrays["reactive_json"] = np.array(json.dumps(self.reactive))  # type: ignore[attr-defined]
        for name in self.agents:
            arrays[f"q__{name}"] = self.q[name]
            arrays[f"dq__{name}"] = self.dq[name]
            arrays[f"tau__{name}"] = self.tau[name]
        path = Path(path)
        # a fresh name beside the target; os.open applies the umask to 0666 as open() does
        # (mkstemp would make it 0600; changing the process's umask is not thread-safe)
        tmp = str(path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp")
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez_compressed(f, **arrays)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        with np.load(path, allow_pickle=False) as z:
            agents = tuple(str(a) for a in z["agents"])
            violation = json.loads(str(z["violation_json"]))
            trace = cls(
                agents=agents,
                t=z["t"],
                round=z["round"],
                q={a: z[f"q__{a}"] for a in agents},
                dq={a: z[f"dq__{a}"] for a in agents},
                tau={a: z[f"tau__{a}"] for a in agents},
                c_hat=z["c_hat"],
                c_true=z["c_true"],
                beta=z["beta"],
                gamma=z["gamma"],
                V=z["V"],
                link_center=z["link_center"],
                link_rotation=z["link_rotation"],
                link_semi_axes=z["link_semi_axes"],
                link_agent=z["link_agent"],
                link_name=tuple(str(n) for n in z["link_name"]),
                rounds=[RoundRecord(**r) for r in json.loads(str(z["rounds_json"]))],
                violation=Violation(**violation) if violation else None,
                events=[
                    Event(**{**e, "agents": tuple(e.get("agents", ()))})
                    for e in (json.loads(str(z["events_json"])) if "events_json" in z else [])
                ],
                partial=bool(z["partial"]) if "partial" in z else False,
                replan_offset=int(z["replan_offset"]) if "replan_offset" in z else 0,
            )
            if "reactive_json" in z:  # issue 18
                trace.reactive = json.loads(str(z["reactive_json"]))  # type: ignore[attr-defined]
            return trace
