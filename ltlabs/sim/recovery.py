"""Stalled rounds: detection long before the time limit, and recovery.

Multi-agent navigation functions have local minima: two agents sent into one region from the
same side can stop at its edge for good (measured: 1 of 18 random missions). A round is
**stalled** at time t when, while some agent is not yet in its target (Definition 1),

- the task energy E = Σ φ_i + ½ q̇ᵀMq̇ made no progress over the last ``stall_window`` seconds:
  E(t − W) − E(t) ≤ ``stall_progress`` · E(t − W), evaluated on the accepted steps of the
  integrator. E is the paper's Lyapunov function V without the parameter error c̃_i²/(2σ_i):
  that term does not vanish on arrival (ĉ only grows) and can dominate V (patrol, round 4: 72 of
  75.5 J), so a relative test on V called a steady approach a stall (docs/robustness.md),
- or E settles: extrapolated geometrically from the last two windows (Aitken's Δ²), less than
  ``SETTLING_FACTOR`` × ``stall_progress`` of it is still to fall (a local minimum settles at
  E* > 0, an approach to the goal at 0), and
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
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs import rules

if TYPE_CHECKING:
    from ltlabs.robots.team import Team
    from ltlabs.sim.trace import RoundRecord

RETRIES = ("new goals", "arrival order")
CHECKS_PER_WINDOW = 20  # V samples per stall window
MAX_REPLANS = 3  # per run: a stall that comes back after as many replans ends the run
GOAL_SEED_STRIDE = 1009  # seed offset of the goal sampler per retry (a prime: no overlap)
# A task energy that settles geometrically with less than SETTLING_FACTOR × progress of it still
# to fall is stalled (StallDetector._settling): the two-agent column of test_recovery_two is then
# found at ≈ 43 s instead of 59.5 s of its 60 s round (the relative-drop test alone).
SETTLING_FACTOR = 10.0


class StallDetector:
    """A terminal ``solve_ivp`` event: +1 while the round progresses, −1 once it is stalled.

    ``V_of(y)``: the task energy Σ φ_i + ½ q̇ᵀMq̇ at state y (module docstring);
    ``speeds_of(y)``: ‖q̇_i‖ per agent; ``pending(y)``: mask of the agents not yet in their
    target. The history is kept at increasing times (root finding may call back at earlier
    times inside the last step)."""

    def __init__(
        self,
        t0: float,
        V_of: Callable[[np.ndarray], float],
        speeds_of: Callable[[np.ndarray], np.ndarray],
        pending: Callable[[np.ndarray], np.ndarray],
        *,
        window: float,
        progress: float,
        speed: float,
    ) -> None:
        self.t0 = float(t0)
        self.V_of, self.speeds_of, self.pending = V_of, speeds_of, pending
        self.window, self.progress, self.speed = float(window), float(progress), float(speed)
        self.ts: list[float] = []
        self.Vs: list[float] = []
        self.reason = ""
        self.t_stall: float | None = None
        self.terminal = True
        self.direction = -1

    def __call__(self, t: float, y: np.ndarray) -> float:
        # V is evaluated every window / CHECKS_PER_WINDOW seconds of simulated time only (the
        # mass matrices cost about as much as a right-hand side). The value is a step at the
        # time the stall was found (+1 before, −1 from then on), so the integrator's root
        # finding between two steps sees a sign change and ends the attempt there.
        t = float(t)
        if self.t_stall is not None:
            return -1.0 if t >= self.t_stall else 1.0
        if self.ts and t < self.ts[-1] + self.window / CHECKS_PER_WINDOW:
            return 1.0
        V = self.V_of(y)
        self.ts.append(t)
        self.Vs.append(V)
        if self._verdict(t, V, y) < 0.0:
            self.t_stall = t
            return -1.0
        return 1.0

    def _verdict(self, t: float, V: float, y: np.ndarray) -> float:
        if t - self.t0 < self.window:
            return 1.0
        k = bisect.bisect_right(self.ts, t - self.window) - 1
        if k < 0:
            return 1.0
        V_old = self.Vs[k]
        drop = V_old - V
        settling = self._settling(t, V, k)
        if drop > self.progress * max(abs(V_old), 1e-12) and settling is None:
            return 1.0
        mask = self.pending(y)
        if not np.any(mask):
            return 1.0
        sp = np.asarray(self.speeds_of(y))[mask]
        if float(np.max(sp)) > self.speed:
            return 1.0
        how = (
            f"fell by {drop:.3g} (≤ {self.progress:g} × {abs(V_old):.4g}) in {t - self.ts[k]:.3g} s"
            if settling is None
            else f"settles at {settling:.4g}: it fell by {drop:.3g} in {t - self.ts[k]:.3g} s, "
            f"geometrically slower, and will fall by < {SETTLING_FACTOR * self.progress:g} of it"
        )
        self.reason = (
            f"Σφ + kinetic energy {how} "
            f"and max ‖q̇_i‖ = {float(np.max(sp)):.3g} ≤ {self.speed:g} among agents not arrived"
        )
        return -1.0

    def _settling(self, t: float, E: float, k: int) -> float | None:
        """The limit E* of the task energy if it settles geometrically at a positive value: from
        E at t − 2W, t − W and t (drops d1 > d2 > 0), Aitken's Δ² extrapolation
        E* = E − d2² / (d1 − d2); returned when the fall still to come, E − E*, is below
        ``SETTLING_FACTOR`` × ``progress`` of E (an approach to the goal settles at 0, a local
        minimum at E* > 0); else None."""
        k2 = bisect.bisect_right(self.ts, t - 2.0 * self.window) - 1
        if k2 < 0 or k2 >= k:
            return None
        d1, d2 = self.Vs[k2] - self.Vs[k], self.Vs[k] - E
        if not d1 > d2 > 0.0:
            return None
        rest = d2 * d2 / (d1 - d2)
        if rest > SETTLING_FACTOR * self.progress * E:
            return None
        return E - rest


def arrival_order(
    names: Sequence[str], distances: Sequence[float], pending: Sequence[bool]
) -> list[str]:
    """The agents not yet arrived, nearest to its target first (the order of retry 2)."""
    idx = [i for i in range(len(names)) if pending[i]]
    return [names[i] for i in sorted(idx, key=lambda i: (distances[i], i))]


def executed_history(
    records: Sequence[RoundRecord], start_regions: Mapping[str, str], names: Sequence[str]
) -> dict[str, list[str]]:
    """Each agent's executed region word for replanning: its start region, then the target of
    every completed round (the region it is in), one letter per round."""
    hist = {a: [start_regions[a]] for a in names}
    for r in records:
        if r.status not in ("timeout", "violated", "stalled", "interrupted"):
            for a in names:
                hist[a].append(r.targets[a])
    return hist


def retry_anchor(
    team: Team,
    q_now: Mapping[str, Any],
    targets: Mapping[str, str],
    rng: np.random.Generator,
    pending: Collection[str] | None = None,
) -> dict[str, np.ndarray]:
    """Configurations whose bases sit at a random point of each pending agent's target disc (the
    joints as now): the goal sampler, asked for goals nearest to them, returns other goal points
    than the stalled ones (retry 1, ``new goals``). An agent already in its target (``pending``
    given and it is not in it) keeps its own configuration as anchor, so its new goal is the one
    nearest to where it is: a random goal across its region gave a staying agent near its stay
    factor's edge inputs of 10⁷ N (docs/robustness.md)."""
    out: dict[str, np.ndarray] = {}
    for a, robot in zip(team.names, team.robots, strict=True):
        reg = team.mission.region(targets[a])
        q = np.array(q_now[a], float)
        if pending is not None and a not in pending:
            out[a] = q
            continue
        R = max(rules.definition1_radius(reg.radius, robot.d_B_bar), 0.0)
        th, r = rng.uniform(0.0, 2.0 * np.pi), R * np.sqrt(rng.uniform())
        q[0] = reg.center[0] + r * np.cos(th)
        q[1] = reg.center[1] + r * np.sin(th)
        out[a] = q
    return out
