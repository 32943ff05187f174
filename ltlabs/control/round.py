"""The round set-up: everything of the control law that holds for one round and no longer.

Pinocchio keeps the model (what the robot is) apart from the data (scratch of one evaluation);
the controller has three parts: the :class:`~ltlabs.robots.team.Team` (the model of the robots,
built once per mission), the :class:`RoundSetup` (frozen, built once per round by
:func:`round_setup`) and the state (q, q̇, ĉ) with the evaluation's work arrays. The controller,
its compiled kernel and the monitors all read the same set-up object; nothing of it is
recomputed elsewhere (docs/runtime.md).

A round fixes (module docstring of :mod:`ltlabs.control.controller` for the factors):

- the goal configurations q_{k'_i} (``ltlabs.sim.goals``) and the γ_i length scales L_i;
- the link–region pairs each agent avoids: every link of agent i against every region other
  than its source and target, with their Δ̄ and activation bounds;
- the stays: agents whose source and target are the same region π_k get the factor
  β_i,stay = 1 − ‖p_Bi − p_k‖²/(r_k − d̄_Bi)², unless they start the round outside the open
  disc where it is positive (``stay_dropped``: :func:`ltlabs.rules.strictly_inside`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ltlabs import rules
from ltlabs.control.dbar import activation_bars
from ltlabs.control.params import Gains

if TYPE_CHECKING:
    from ltlabs.robots.team import Team

__all__ = ["REFERENCE_MASS", "RoundSetup", "energy_scales", "round_setup"]

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]

# The mass [kg] of the paper's Section V agent (10 kg base, 1 kg link), for which E0 is given:
# agent i's navigation function has energy scale E0 m_i / REFERENCE_MASS (docs/control.md,
# "Energy scale per mass": with E0 alone a 65 kg TIAGo crawled into its goal at 0.03 m/s).
REFERENCE_MASS = 11.0


@dataclass(frozen=True, eq=False)
class RoundSetup:
    """The constants of one round (module docstring); arrays are read-only.

    ``sources`` / ``targets``: agent → region (None: no round yet, every region avoided);
    ``goals[i]`` = q_{k'_i}, ``goal_all`` the team vector; ``lengths`` L_i, ``E0`` φ_i's energy
    scale per agent, ``scale2[i]`` γ_i's squared metric weights (``scale2_all`` the team
    vector); ``reg_link``, ``reg_k`` the avoided link–region pairs (agent by agent, region by
    region, link by link), ``reg_center`` their region centres, ``reg_act2`` the squared
    centre distance beyond which a pair's factor is exactly 1, ``reg_bar`` its Δ̄;
    ``stay_agent``, ``stay_c``, ``stay_R`` (r_k − d̄_B), ``stay_R2``, ``stay_region`` the
    stays; ``stay_dropped`` the staying agents without a stay factor.
    """

    sources: Mapping[str, str] | None
    targets: Mapping[str, str] | None
    goals: tuple[F64, ...]
    goal_all: F64
    lengths: F64
    E0: F64
    scale2: tuple[F64, ...]
    scale2_all: F64
    reg_link: I64
    reg_k: I64
    reg_center: F64
    reg_act2: F64
    reg_bar: F64
    stay_agent: I64
    stay_c: F64
    stay_R: F64
    stay_R2: F64
    stay_region: tuple[str, ...]
    stay_dropped: tuple[str, ...]

    @property
    def stays(self) -> list[tuple[int, F64, float, str]]:
        """(agent index, region centre, r_k − d̄_B, region name) of every stay."""
        return [
            (int(i), self.stay_c[s], float(self.stay_R[s]), self.stay_region[s])
            for s, i in enumerate(self.stay_agent)
        ]

    def only_stays(self, which: slice | Sequence[int]) -> RoundSetup:
        """This set-up with only the stays ``which`` (indices into ``stay_agent``), e.g. a
        controller without a stay factor, in tests."""
        keep = np.arange(len(self.stay_agent))[which]
        return replace(
            self,
            stay_agent=_frozen(self.stay_agent[keep], np.int64),
            stay_c=_frozen(self.stay_c[keep].reshape(-1, self.stay_c.shape[1])),
            stay_R=_frozen(self.stay_R[keep]),
            stay_R2=_frozen(self.stay_R2[keep]),
            stay_region=tuple(self.stay_region[k] for k in keep),
        )


def _frozen(a: npt.ArrayLike, dtype: type = float) -> npt.NDArray[Any]:
    out: npt.NDArray[Any] = np.array(a, dtype=dtype)
    out.flags.writeable = False
    return out


def energy_scales(team: Team, gains: Gains, lengths: F64) -> F64:
    """φ_i's energy scale: E0 per ``REFERENCE_MASS`` of the agent's translational mass (M_i[0, 0],
    constant: the first coordinate is the base's prismatic x), grown with L_i² beyond
    ``stiff_length`` (:class:`~ltlabs.control.params.Gains`)."""
    mass = np.array([float(r.mass_matrix(np.zeros(r.nq))[0, 0]) for r in team.robots])
    grow = np.maximum(1.0, lengths / gains.stiff_length) ** 2
    out: F64 = gains.E0 * (mass / REFERENCE_MASS) * grow
    return out


def _lengths(
    team: Team,
    gains: Gains,
    goals: Sequence[F64],
    targets: Mapping[str, str] | None,
    q_start: Mapping[str, npt.ArrayLike] | None,
) -> F64:
    """L_i = ``Gains.length`` if set, else max(f ‖p_B(q_i(t0)) − p_B(q_{k'_i})‖, r_{k'_i}) with
    f = ``Gains.length_factor`` (every moving agent starts its round at γ_i ≈ 1/f², whatever the
    distance); the workspace radius r0 before any round."""
    if gains.length:
        return np.full(team.N, float(gains.length))
    if q_start is None or targets is None:
        return np.full(team.N, float(team.r0))
    out = []
    for i, n in enumerate(team.names):
        r = team.robots[i]
        dist = np.linalg.norm(
            r.base_position(np.asarray(q_start[n], float)) - r.base_position(goals[i])
        )
        out.append(max(gains.length_factor * dist, team.mission.region(targets[n]).radius))
    return np.array(out, float)


def _scales(team: Team, lengths: F64) -> tuple[F64, ...]:
    """γ_i metric (paper eq. gamma_i in normalised lengths): base translations / L_i; a joint
    angle moves points of the agent by at most d̄_B per radian, so joints are weighted
    d̄_B / L_i; squared."""
    out = []
    for r, L in zip(team.robots, lengths, strict=True):
        s = np.full(r.nq, r.d_B_bar / L)
        s[: r.n_base] = 1.0 / L
        out.append(_frozen(s**2))
    return tuple(out)


def _avoided(
    team: Team,
    gains: Gains,
    sources: Mapping[str, str] | None,
    targets: Mapping[str, str] | None,
) -> tuple[I64, I64]:
    """Link–region pairs of the round: every link of every agent against every region but its
    source and target (all regions before any round)."""
    names = team.mission.region_names
    links, regions = [], []
    for i, n in enumerate(team.names):
        skip: set[int] = set()
        if sources is not None and targets is not None:
            skip = {names.index(sources[n]), names.index(targets[n])}
        for k in range(len(names)):
            if k in skip:
                continue
            for link in range(team.l_off[i], team.l_off[i + 1]):
                links.append(link)
                regions.append(k)
    return np.array(links, np.int64), np.array(regions, np.int64)


def round_setup(
    team: Team,
    gains: Gains,
    goals: Mapping[str, npt.ArrayLike] | None,
    sources: Mapping[str, str] | None,
    targets: Mapping[str, str] | None,
    q_start: Mapping[str, npt.ArrayLike] | None = None,
) -> RoundSetup:
    """The :class:`RoundSetup` of a round: its goals (agent → q_{k'_i}; None: q = 0, before any
    round), its source and target regions (None: none yet) and where it starts (``q_start``,
    agent → q: the γ_i length scales and the stays' exemptions; None: L_i = r0 or
    ``Gains.length``, and no staying agent is exempted)."""
    goal_list = tuple(
        _frozen(np.zeros(n) if goals is None else np.asarray(goals[a], float))
        for a, n in zip(team.names, team.n, strict=True)
    )
    lengths = _lengths(team, gains, goal_list, targets, q_start)
    scale2 = _scales(team, lengths)
    reg_link, reg_k = _avoided(team, gains, sources, targets)
    act = float(gains.activation)
    semi = [tuple(float(x) for x in s) for s in team.semi]
    reg_bar = activation_bars(
        (semi[a], None, float(team.region_r[k]), act) for a, k in zip(reg_link, reg_k, strict=True)
    )
    stay_agent, stay_c, stay_R, stay_region, dropped = [], [], [], [], []
    for i, n in enumerate(team.names):
        if sources is None or targets is None or sources[n] != targets[n]:
            continue
        reg = team.mission.region(sources[n])
        c = np.asarray(reg.center, float)
        if q_start is not None:
            p = team.robots[i].base_position(np.asarray(q_start[n], float))
            if not rules.strictly_inside(p, c, reg.radius, team.d_B[i]):
                dropped.append(n)
                continue
        stay_agent.append(i)
        stay_c.append(c)
        stay_R.append(rules.definition1_radius(reg.radius, team.d_B[i]))
        stay_region.append(reg.name)
    return RoundSetup(
        sources=None if sources is None else dict(sources),
        targets=None if targets is None else dict(targets),
        goals=goal_list,
        goal_all=_frozen(np.concatenate(goal_list) if goal_list else np.zeros(0)),
        lengths=_frozen(lengths),
        E0=_frozen(energy_scales(team, gains, lengths)),
        scale2=scale2,
        scale2_all=_frozen(np.concatenate(scale2) if scale2 else np.zeros(0)),
        reg_link=_frozen(reg_link, np.int64),
        reg_k=_frozen(reg_k, np.int64),
        reg_center=_frozen(team.region_c[reg_k].reshape(-1, team.dim)),
        reg_act2=_frozen((team.rho[reg_link] + team.region_r[reg_k] + 2.0 * act) ** 2),
        reg_bar=_frozen(np.array(reg_bar, float)),
        stay_agent=_frozen(stay_agent, np.int64),
        stay_c=_frozen(np.array(stay_c, float).reshape(-1, team.dim)),
        stay_R=_frozen(np.array(stay_R, float)),
        stay_R2=_frozen(np.array(stay_R, float) ** 2),
        stay_region=tuple(stay_region),
        stay_dropped=tuple(dropped),
    )
