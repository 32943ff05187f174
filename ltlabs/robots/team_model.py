"""The team's Pinocchio model: the forward dynamics of every agent in one ``pin.aba`` call per
block of agents (24 paper agents: one call) instead of one call per agent.

The agents are independent kinematic trees (no coupling in M, N or g), so the team's dynamics
are block-diagonal: a model with every agent's tree appended under the universe, in team order,
gives q̈ of every agent at once. ``pin.appendModel`` builds it (each agent's joint and frame names
prefixed with ``<index>/``: appendModel refuses repeated names); the joint layout is checked to
be the team's concatenation (agent i's coordinates at ``q_off[i]`` …), so team vectors go to
Pinocchio as they are.

Blocks: one model holds at most :data:`MAX_BLOCK_COORDS` coordinates, because Pinocchio's
``createData`` grows faster than quadratically with nv (1.06 s for 100 paper agents in one
model); larger teams get consecutive blocks, one ABA call each.

Why: at 24 and 100 paper agents the per-agent Python loop of ``pin.aba`` calls was about half
of a right-hand side; the binding's per-call overhead was most of each call (README, "Measured",
for the figures). ``Robot.forward_dynamics`` stays the per-agent API;
``tests/robots/test_team_model.py`` checks the team call against ``pin.aba`` of every agent.

ABA runs in Pinocchio's default LOCAL convention. The WORLD one costs ≈ 15 % less at 24 and 100
paper agents but loses accuracy where the world origin is far from the joints: TIAGo at a base
3 m out, q̈ of its wrist off by 1e-4 (relative 1.4e-11 of a 7e6 entry; LOCAL agrees with
M⁻¹(τ − h) by crba and rnea to 2e-9).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ltlabs.robots.robot import Robot

#: coordinates per team model: ``createData`` grows faster than quadratically with nv (per-joint
#: 6 × nv work matrices): 0.021 s at nv = 72 (24 paper agents, one block), 1.06 s at nv = 300
#: (100 agents in one model; 5 blocks: ≈ 0.09 s). A block costs one binding call (≈ 0.5 µs).
MAX_BLOCK_COORDS = 72


def prefixed_copy(model: pin.Model, prefix: str) -> pin.Model:
    """A copy of ``model`` with every joint and frame name (the universe's aside) prefixed."""
    out = pin.Model(model)
    for j in range(1, out.njoints):
        out.names[j] = prefix + out.names[j]
    for f in range(out.nframes):
        frame = out.frames[f]
        if frame.name != "universe":
            frame.name = prefix + frame.name
            out.frames[f] = frame
    return out


def append_team(models: list[pin.Model]) -> pin.Model:
    """The models appended under the universe in list order, as a balanced merge (each
    ``appendModel`` copies both operands: O(N log N) joints copied instead of O(N²))."""
    if not models:
        return pin.Model()
    layer = list(models)
    while len(layer) > 1:
        merged = [
            pin.appendModel(layer[k], layer[k + 1], 0, pin.SE3.Identity())
            for k in range(0, len(layer) - 1, 2)
        ]
        if len(layer) % 2:
            merged.append(layer[-1])
        layer = merged
    return layer[0]


def blocks_of(n: list[int] | tuple[int, ...], max_coords: int) -> list[tuple[int, int]]:
    """Consecutive agent ranges [a, b) of at most ``max_coords`` coordinates each (an agent larger
    than that gets a block of its own).

    >>> blocks_of([3] * 50, 72)
    [(0, 24), (24, 48), (48, 50)]
    """
    out, a, size = [], 0, 0
    for i, ni in enumerate(n):
        if i > a and size + ni > max_coords:
            out.append((a, i))
            a, size = i, 0
        size += ni
    if len(n) > a:
        out.append((a, len(n)))
    return out


class TeamDynamics:
    """The team's Pinocchio models and data: q̈ of every agent from team vectors, one ``pin.aba``
    call per block of agents (one block up to :data:`MAX_BLOCK_COORDS` coordinates)."""

    def __init__(
        self,
        robots: tuple[Robot, ...] | list[Robot],
        q_off: np.ndarray,
        max_coords: int | None = None,
    ):
        self.q_off = q_off = np.asarray(q_off, dtype=int)
        limit = MAX_BLOCK_COORDS if max_coords is None else max_coords
        n = [int(r.nq) for r in robots]
        self.blocks = []  # (model, data, coordinate slice) of every block
        for a, b in blocks_of(n, limit):
            model = append_team([prefixed_copy(robots[i].model, f"{i}/") for i in range(a, b)])
            _check_layout(model, robots[a:b], q_off[a : b + 1] - q_off[a])
            self.blocks.append((model, model.createData(), slice(int(q_off[a]), int(q_off[b]))))
        self._out = np.empty(int(q_off[-1]))

    @property
    def models(self) -> list[pin.Model]:
        return [m for m, _, _ in self.blocks]

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹(τ − N q̇ − g) of the whole team (team vectors). The result is a work array
        (Pinocchio's or this object's), overwritten by the next call: copy it to keep it."""
        if len(self.blocks) == 1:  # Pinocchio's own result array (data.ddq)
            model, data, _ = self.blocks[0]
            ddq: np.ndarray = pin.aba(model, data, q, v, tau)
            return ddq
        out = self._out
        for model, data, sl in self.blocks:
            out[sl] = pin.aba(model, data, q[sl], v[sl], tau[sl])
        return out


def _check_layout(model: pin.Model, robots: Sequence[Robot], q_off: np.ndarray) -> None:
    """Agent i's joint j sits at coordinate q_off[i] + (its own idx_q) of the block (same for v):
    team vectors go to Pinocchio as they are."""
    if model.nq != int(q_off[-1]) or model.nv != model.nq:
        raise AssertionError(f"team model nq={model.nq}, nv={model.nv}, team {q_off[-1]}")
    k = 1
    for i, r in enumerate(robots):
        for j in range(1, r.model.njoints):
            own, team = r.model.joints[j], model.joints[k]
            want = (q_off[i] + own.idx_q, q_off[i] + own.idx_v)
            if (team.idx_q, team.idx_v) != want:
                raise AssertionError(
                    f"joint {model.names[k]!r} at (q, v) index {(team.idx_q, team.idx_v)}, "
                    f"expected {want}"
                )
            k += 1
