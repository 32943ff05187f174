"""Stalled rounds: detection long before the time limit, and recovery.

Multi-agent navigation functions have local minima: two agents sent into one region from the
same side can stop at its edge for good (measured: 1 of 18 random missions). A round is
**stalled** at time t when, while some agent is not yet in its target (Definition 1),

- V made no progress over the last ``stall_window`` seconds: V(t − W) − V(t) ≤ ``stall_progress``
  · |V(t − W)| (V the Lyapunov function of the paper's proof, evaluated on the accepted steps of
  the integrator), and
- every agent not yet arrived is nearly at rest: ‖q̇_i‖ ≤ ``stall_speed`` (in the units of q:
  m/s for the base, rad/s for joints),
- and the round has run for at least ``stall_window`` seconds.

Defaults (``simulation.stall``): window 10 s, progress 1e-3, speed 0.05. On the paper spec no
round comes near them (V drops by > 5 % in every 10 s of every round and the agents move at
> 0.1 m/s until they arrive); in the stall the issue measured, V is constant to 1e-6 and
‖q̇‖ < 1e-3 after ≈ 15 s.

Recovery, in order (:data:`RETRIES`), each attempt continuing the same round from the stalled
state:

1. ``new goals``: other goal configurations in the same target regions (the goal sampler with
   another seed);
2. ``arrival order``: the agents not yet arrived go one at a time, nearest to its target first;
   the others hold their current configuration (their goal is where they are) until it has
   arrived;
3. then, when ``simulation.stall.replan`` is on (``--no-replan`` turns it off), the round is given
   up and the rest of the task is replanned from the team's current regions and the automaton
   states reached by the executed word (:func:`ltlabs.planning.plan_mission` with ``history``),
   under the same connectivity rules.

Every stall, retry and replan is an :class:`~ltlabs.sim.trace.Event` of the trace.
"""

from __future__ import annotations

import bisect

import numpy as np

RETRIES = ("new goals", "arrival order")
GOAL_SEED_STRIDE = 1009  # seed offset of the goal sampler per retry (a prime: no overlap)


class StallDetector:
    """A terminal ``solve_ivp`` event: +1 while the round progresses, −1 once it is stalled.

    ``V_of(y)``: V at state y; ``speeds_of(y)``: ‖q̇_i‖ per agent; ``pending(y)``: mask of the
    agents not yet in their target. The history of V is kept at increasing times (root finding
    may call back at earlier times inside the last step; those calls are not recorded)."""

    def __init__(self, t0, V_of, speeds_of, pending, *, window, progress, speed):
        self.t0 = float(t0)
        self.V_of, self.speeds_of, self.pending = V_of, speeds_of, pending
        self.window, self.progress, self.speed = float(window), float(progress), float(speed)
        self.ts: list[float] = []
        self.Vs: list[float] = []
        self.reason = ""
        self.terminal = True
        self.direction = -1

    def __call__(self, t, y) -> float:
        t = float(t)
        V = self.V_of(y)
        if not self.ts or t > self.ts[-1]:
            self.ts.append(t)
            self.Vs.append(V)
        if t - self.t0 < self.window:
            return 1.0
        k = bisect.bisect_right(self.ts, t - self.window) - 1
        if k < 0:
            return 1.0
        V_old = self.Vs[k]
        drop = V_old - V
        if drop > self.progress * max(abs(V_old), 1e-12):
            return 1.0
        mask = self.pending(y)
        if not np.any(mask):
            return 1.0
        sp = np.asarray(self.speeds_of(y))[mask]
        if float(np.max(sp)) > self.speed:
            return 1.0
        self.reason = (
            f"V fell by {drop:.3g} (≤ {self.progress:g} × {abs(V_old):.4g}) in {self.window:g} s "
            f"and max ‖q̇_i‖ = {float(np.max(sp)):.3g} ≤ {self.speed:g} among agents not arrived"
        )
        return -1.0


def arrival_order(names, distances, pending) -> list[str]:
    """The agents not yet arrived, nearest to its target first (the order of retry 2)."""
    idx = [i for i in range(len(names)) if pending[i]]
    return [names[i] for i in sorted(idx, key=lambda i: (distances[i], i))]


def executed_history(records, start_regions, names) -> dict[str, list[str]]:
    """Each agent's executed region word for replanning: its start region, then the target of
    every completed round (the region it is in), one letter per round."""
    hist = {a: [start_regions[a]] for a in names}
    for r in records:
        if r.status == "ok":
            for a in names:
                hist[a].append(r.targets[a])
    return hist
