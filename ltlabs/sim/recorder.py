"""The record of a run as it is checked: every sample's state, input, β, γ, V and link poses,
appended by :class:`ltlabs.sim.execute.Execution` and turned into a :class:`Trace` at the end."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.sim.trace import RoundRecord, Trace, Violation

if TYPE_CHECKING:
    from ltlabs.control.controller import TeamController
    from ltlabs.control.evaluation import TeamEval
    from ltlabs.spec.model import Mission


class Recorder:
    """The samples of the run, appended as they are checked; :meth:`trace` makes the arrays."""

    def __init__(self, ctrl: TeamController) -> None:
        self.ctrl = ctrl
        keys = ("t", "round", "c_hat", "beta", "gamma", "V", "lc", "lr")
        self.rows: dict[str, list[Any]] = {k: [] for k in keys}
        self.q: list[list[np.ndarray]] = [[] for _ in range(ctrl.N)]
        self.dq: list[list[np.ndarray]] = [[] for _ in range(ctrl.N)]
        self.tau: list[list[np.ndarray]] = [[] for _ in range(ctrl.N)]

    def add(
        self,
        t: float,
        r: int,
        q: Sequence[np.ndarray],
        dq: Sequence[np.ndarray],
        c_hat: np.ndarray,
        ev: TeamEval,
        V: float,
    ) -> None:
        R = self.rows
        R["t"].append(t)
        R["round"].append(r)
        R["c_hat"].append(np.array(c_hat))
        R["beta"].append(ev.beta)
        R["gamma"].append(ev.gamma)
        R["V"].append(V)
        R["lc"].append(ev.centers)
        R["lr"].append(ev.rotations)
        for i, tau in enumerate(ev.tau):
            self.q[i].append(np.array(q[i]))
            self.dq[i].append(np.array(dq[i]))
            self.tau[i].append(tau)

    def trace(
        self,
        mission: Mission,
        c_true: np.ndarray,
        rounds: list[RoundRecord],
        violation: Violation | None,
        wall: float,
    ) -> Trace:
        c, R, N = self.ctrl, self.rows, self.ctrl.N
        names = mission.agent_names
        d = c.dim

        def arr(key: str, shape: tuple[int, ...]) -> np.ndarray:
            return np.array(R[key]) if R[key] else np.zeros((0, *shape))

        return Trace(
            agents=tuple(names),
            t=np.array(R["t"], float),
            round=np.array(R["round"], int),
            q={n: np.array(self.q[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            dq={n: np.array(self.dq[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            tau={n: np.array(self.tau[i]).reshape(-1, c.n[i]) for i, n in enumerate(names)},
            c_hat=arr("c_hat", (N,)),
            c_true=np.asarray(c_true, float),
            beta=arr("beta", (N,)),
            gamma=arr("gamma", (N,)),
            V=np.array(R["V"], float),
            link_center=arr("lc", (c.Lt, d)),
            link_rotation=arr("lr", (c.Lt, d, d)),
            link_semi_axes=c.semi.copy(),
            link_agent=c.link_agent.copy(),
            link_name=c.team.link_names,
            rounds=rounds,
            violation=violation,
            wall_seconds=wall,
        )
