"""The validated, frozen form of a spec file: :class:`Mission` and its parts.

Everything downstream (abstraction, logic, planning, execution, report) reads a ``Mission``;
nothing downstream reads YAML. Vectors are tuples so the objects stay hashable and frozen;
use ``np.asarray(region.center)`` where arithmetic is needed.

Fields may be added (with defaults); existing names are the contract between the packages.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ltlabs.errors import SpecError

if TYPE_CHECKING:
    from ltlabs.spec.environment import EnvironmentSpec


@dataclass(frozen=True)
class Workspace:
    """The workspace W: the open ball of radius ``radius`` (r0) at the origin, ``dim`` = 2 or 3."""

    radius: float
    dim: int


@dataclass(frozen=True)
class Region:
    """A region of interest π_k = B(p_k, r_k) (paper eq. region matrix) with its labels L(π_k)."""

    name: str
    center: tuple[float, ...]
    radius: float
    labels: frozenset[str]


@dataclass(frozen=True)
class LinkSpec:
    """One rigid link of a built-in arm, approximated by one ellipsoid.

    ``length`` is joint-to-joint; the ellipsoid is centred on the link's centre of mass (its
    midpoint) with semi-axes (``length``/2 + ``pad``, ``width``, ``width``), the first one along
    the link.
    """

    length: float
    mass: float
    width: float
    pad: float = 0.0


@dataclass(frozen=True)
class RobotKind:
    """A built-in robot model (``robot.model: NAME``) as the spec knows it: the links it gets when
    the spec gives none and the link counts and workspace dimensions it accepts. Its Pinocchio
    model is built by the arm builder of the same name in :data:`ltlabs.robots.builtin.ARMS`.

    A new kind: one row of :data:`ROBOT_KINDS`, its arm builder in ``ltlabs/robots/builtin.py``
    and a line in docs/spec.md (and its test, e.g. in tests/robots/test_builtin.py)."""

    name: str
    summary: str
    default_links: tuple[LinkSpec, ...]
    min_links: int = 1
    max_links: int | None = None
    dims: tuple[int, ...] = (2, 3)

    def links_problem(self, count: int) -> str | None:
        """What is wrong with ``count`` links for this kind, or None (the loader and
        :mod:`ltlabs.robots.builtin` both say it)."""
        if self.max_links == self.min_links and count != self.min_links:
            exactly = "one link" if self.min_links == 1 else f"{self.min_links} links"
            return f"the {self.name!r} model has exactly {exactly}, got {count}"
        if count < self.min_links:
            return f"the {self.name!r} model needs at least {self.min_links} links, got {count}"
        if self.max_links is not None and count > self.max_links:
            return f"the {self.name!r} model has at most {self.max_links} links, got {count}"
        return None

    def dim_problem(self, dim: int) -> str | None:
        """What is wrong with workspace.dim ``dim`` for this kind, or None."""
        if dim in self.dims:
            return None
        return f"{self.name!r} needs workspace.dim {' or '.join(map(str, self.dims))}, got {dim}"


#: The built-in robot kinds (``robot.model``); a URDF robot is given by ``robot.urdf`` instead.
ROBOT_KINDS: dict[str, RobotKind] = {
    k.name: k
    for k in (
        # The paper's Section V agent: d̄_B = 1.0 m exactly (link 1 m from the base centre).
        RobotKind(
            "paper",
            "the paper's agent, an omnidirectional planar base and one revolute link",
            (LinkSpec(length=1.0, mass=1.0, width=0.1),),
            max_links=1,
        ),
        RobotKind(
            "planar_arm",
            "planar base + n revolute links (axes along z)",
            (LinkSpec(length=0.5, mass=1.0, width=0.05),) * 3,
        ),
        RobotKind(
            "spatial_arm",
            "planar base moving in 3D + an arm of ≥ 3 joints (yaw, then pitch axes)",
            (
                LinkSpec(length=0.4, mass=2.0, width=0.06),
                LinkSpec(length=0.5, mass=1.0, width=0.05),
                LinkSpec(length=0.4, mass=0.5, width=0.04),
            ),
            min_links=3,
            dims=(3,),
        ),
    )
}

#: Built-in robot models (``robot.model``), the names of :data:`ROBOT_KINDS`.
BUILTIN_MODELS = tuple(ROBOT_KINDS)

#: The links a built-in model gets when the spec gives none (the one source: the loader writes
#: them into the Mission, ``ltlabs.robots`` builds them).
DEFAULT_LINKS: dict[str, tuple[LinkSpec, ...]] = {
    name: kind.default_links for name, kind in ROBOT_KINDS.items()
}


@dataclass(frozen=True)
class RobotSpec:
    """The robot model of one agent, as the spec gives it (the Pinocchio model is built in
    :mod:`ltlabs.robots`).

    ``model``: a built-in kind of :data:`ROBOT_KINDS` (``"paper"``, ``"planar_arm"``,
    ``"spatial_arm"``), or ``"urdf"``: a URDF file (``urdf``, resolved to an absolute path; the
    spec gives a path, a ``package://`` URI or ``example: NAME`` of example-robot-data, see
    :mod:`ltlabs.spec.packages`) mounted on the base.

    ``torque_limit``: None (no limit), one positive number (|τ_k| ≤ it for every coordinate: base
    forces in N, joint torques in N·m), one per coordinate of q (base x, base y, then the joints
    in the order of ``start.joints``), or ``"urdf"`` (URDF robots: each joint's ``<limit
    effort=...>``; the base, which the URDF does not describe, unlimited). The built
    :class:`~ltlabs.robots.Robot` carries it as the (nq,) array ``robot.torque_limit`` (or None).

    ``hold_joints`` (URDF robots): joints (names or glob patterns) held rigid at their start
    angles, which the controller does not drive (a hand driven by its own servos); None: the
    default, the hand's joints (:data:`ltlabs.robots.urdf.HAND_JOINTS`); ``()``: none.
    ``hold_at``: the agent's start joints the held ones take their angles from (the loader sets
    it; empty: 0).
    """

    model: str = "paper"
    links: tuple[LinkSpec, ...] = ()
    base_semi_axes: tuple[float, ...] = (0.3, 0.3, 0.2)
    base_mass: float = 10.0
    base_height: float = 0.0
    urdf: str | None = None
    urdf_base: str = "planar"
    ellipsoids_from: str = "collision"
    torque_limit: float | tuple[float, ...] | str | None = None
    hold_joints: tuple[str, ...] | None = None
    hold_at: tuple[float, ...] = ()


#: ``robot.torque_limit: urdf``: the limits are the URDF joints' ``effort`` attributes.
URDF_TORQUE_LIMIT = "urdf"


@dataclass(frozen=True)
class AgentSpec:
    """One agent: robot, start configuration, sensing radius d_con_i, must-stay neighbours Ñ_i,
    and its own LTL task (Spot syntax over region labels), if any."""

    name: str
    robot: RobotSpec
    start_base: tuple[float, ...]
    start_joints: tuple[float, ...]
    sensing_radius: float
    connected_to: tuple[str, ...] = ()
    task: str | None = None
    # ``connected_to`` is symmetric (a pair listed by either agent binds both, in agent order);
    # ``declared_connected_to`` is the list exactly as this agent's entry in the file wrote it.
    declared_connected_to: tuple[str, ...] = ()
    #: A soft task (Spot syntax over region labels): satisfied when the hard tasks allow, else
    #: violated as little as possible (:mod:`ltlabs.planning.soft`).
    soft_task: str | None = None


@dataclass(frozen=True)
class PlannerOptions:
    """Cost and feasibility settings of the team planner (issue 2 §4).

    ``connectivity``: ``"exists"`` (goal configurations exist in the two target regions with bases
    within d_con − ``connectivity_margin``, the margin goal placement keeps too) or ``"strict"``
    (paper Problem 1: ‖p_k'i − p_k'j‖ + r_k'i + r_k'j ≤ d_con).
    ``time_limit``: seconds the planner may spend improving a plan it cannot prove optimal
    (it then reports the plan with its lower bound and gap).
    """

    suffix_weight: float = 10.0
    stay_cost: float = 0.0
    connectivity: str = "exists"
    connectivity_margin: float = 0.1
    time_limit: float = 15.0
    #: Soft tasks (:mod:`ltlabs.planning.soft`): the objective is cost + ``soft_weight`` ·
    #: violation; ``on_infeasible``: ``"error"`` (exit 2) or ``"min-violation"`` (the hard tasks
    #: are treated as soft when no plan satisfies them).
    soft_weight: float = 1000.0
    on_infeasible: str = "error"


@dataclass(frozen=True)
class ControllerOptions:
    """Every parameter of the decentralized controller and of its goal synthesis (the spec's
    ``controller:`` section; the one source: ``ltlabs.control.Gains`` is this class).

    From the paper (Section V uses k = 5, λ = 10, ρ = 1, σ = 0.01): ``k``: navigation-function
    exponent; ``lambda_``: damping λ_i of eq. (control law); ``rho``: ρ_i, the weight of β_i
    against γ_i^k; ``sigma``: σ_i of eq. (adaptation law); ``c_hat0``: ĉ_i(t0); ``epsilon``: ε, how
    far inside the Definition-1 disc the goal base position lies.

    Left free by the paper (our values, docs/control.md says why):

    - ``length``: the length scale L [m] of γ_i; ``None``: per agent and round,
      L_i = max(``length_factor`` × distance to the goal, target radius);
    - ``E0``: the energy scale [J] of φ_i; for a round whose L_i exceeds ``stiff_length`` [m] it is
      E0 (L_i / ``stiff_length``)², so the stiffness near the goal, ∝ E0 / L_i², does not fade;
    - ``activation``: the bounding-sphere clearance [m] below which a link-pair or link-region
      factor of β_i starts to act (pairs twice as far apart have factor exactly 1 and are skipped;
      :mod:`ltlabs.control.dbar`);
    - ``damping_rate_cap`` [1/s]: the fastest decay rate λ_i / m_k the damping may give a mode of
      inertia m_k (eigenvalue of M_i(q)); lighter modes get damping κ m_k instead of λ_i
      (:mod:`ltlabs.control.scaling`; never active for the paper's agent, whose fastest is 35.9);
    - ``goal_clearance``: the least clearance [m] between link ellipsoids of agents placed at
      their goal configurations; ``goal_min_manipulability``: the least det J Jᵀ of a goal.
      How far inside d_con must-stay neighbours' goal bases lie is
      ``PlannerOptions.connectivity_margin``, the one margin of the planner and goal placement
      (the spec key ``controller.goal_connect_margin`` is its deprecated alias).
    """

    k: float = 5.0
    lambda_: float = 10.0
    rho: float = 1.0
    sigma: float = 0.01
    c_hat0: float = 0.0
    epsilon: float = 0.25
    length: float | None = None
    length_factor: float = 3.0
    E0: float = 800.0
    stiff_length: float = 40.0
    activation: float = 0.5
    damping_rate_cap: float = 40.0
    goal_clearance: float = 0.3
    goal_min_manipulability: float = 1e-3

    @classmethod
    def from_mission(cls, mission: Mission, **overrides: Any) -> ControllerOptions:
        """The mission's controller options, with ``overrides`` (field names) replaced."""
        from dataclasses import replace

        options: ControllerOptions = replace(mission.controller, **overrides)
        return options

    @classmethod
    def resolve(
        cls, mission: Mission, gains: ControllerOptions | None = None, /, **overrides: Any
    ) -> ControllerOptions:
        """The one path to a run's controller parameters: ``gains`` (a whole set a caller
        gives, e.g. ``execute(gains=...)``) or else the mission's ``controller:`` section, with
        ``overrides`` (field names) replaced. A run resolves them once and carries them in its
        mission (:func:`ltlabs.control.params.with_gains`), so goal placement, the planner's
        feasibility, placement and assumption checks (when it replans) and the controller read
        one ε. Values from a user go through the loader's checks (``spec.loader.revalidate``).
        """
        from dataclasses import fields, replace

        base = mission.controller if gains is None else gains
        known = {f.name for f in fields(cls)}
        for name in overrides:
            if name not in known:
                raise SpecError(
                    f"controller.{name}",
                    f"unknown controller option (expected one of {', '.join(sorted(known))})",
                    source=mission.source,
                )
        return replace(base, **overrides) if overrides else base


#: The perturbation models a spec may name (``simulation.friction_model``,
#: ``simulation.disturbance.kind``); each is implemented in :mod:`ltlabs.sim.perturbation`, whose
#: registries must hold exactly these names (tests/sim/test_perturbation.py).
FRICTION_MODELS = ("dissipative", "adversarial")
DISTURBANCE_KINDS = ("none", "sinusoidal", "random")


@dataclass(frozen=True)
class SimulationOptions:
    """Simulation settings. ``friction`` maps agent name → the true c_i of Assumption 1 (never given
    to the controller). Perturbations (:mod:`ltlabs.sim.perturbation`, seeded by ``seed``):
    ``friction_model`` (``dissipative`` | ``adversarial``), ``initial_velocity`` (bound on each
    q̇ coordinate at t0), ``disturbance_kind`` (``none`` | ``sinusoidal`` | ``random``) with
    ``disturbance_bound`` (‖d_i(t)‖ ≤ bound) and ``disturbance_frequency`` [Hz],
    ``sensing_noise`` (bound per coordinate of the noise on the positions the controller reads).
    Stall detection and recovery (:mod:`ltlabs.sim.recovery`): ``stall_window`` [s],
    ``stall_progress`` (relative), ``stall_speed`` [1/s, ‖q̇‖ per agent], ``replan``."""

    friction: tuple[tuple[str, float], ...] = ()
    suffix_repeats: int = 1
    max_time_per_round: float = 120.0
    method: str = "auto"  # RK45, or LSODA when the round is stiff (ltlabs.sim.integrator)
    rtol: float = 1e-6
    atol: float = 1e-8
    sample_dt: float = 0.05
    seed: int = 0
    friction_model: str = "dissipative"
    initial_velocity: float = 0.0
    disturbance_kind: str = "none"
    disturbance_bound: float = 0.0
    disturbance_frequency: float = 0.5
    sensing_noise: float = 0.0
    stall_window: float = 10.0
    stall_progress: float = 1e-3
    stall_speed: float = 0.05
    replan: bool = True
    # peak ‖τ_i‖ [N, N·m] above which a round's status is "torque alarm" (not "ok")
    torque_alarm: float = 1e5

    def friction_of(self, agent: str, default: float = 0.0) -> float:
        return dict(self.friction).get(agent, default)


@dataclass(frozen=True)
class ActionSpec:
    """A manipulation action (the spec's ``actions:``, :mod:`ltlabs.spec.actions`): done at any of
    ``regions`` by any of ``agents``, in one round that stays in the region; the end-effector link
    (``end_effector``, None: the robot's last link) reaches ``reach`` (relative to the region's
    centre; 2 or 3 coordinates) within ``tolerance`` [m] and holds it ``duration`` [s]; ``cost``
    is added to the plan's cost. The action's name is a proposition of the tasks."""

    name: str
    regions: tuple[str, ...]
    agents: tuple[str, ...]
    reach: tuple[float, ...]
    duration: float = 2.0
    cost: float = 1.0
    tolerance: float = 0.05
    end_effector: str | None = None


@dataclass(frozen=True)
class Mission:
    """A validated spec file. ``source`` is the path it was read from (for messages)."""

    name: str
    workspace: Workspace
    regions: tuple[Region, ...]
    agents: tuple[AgentSpec, ...]
    team_task: str | None = None
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    controller: ControllerOptions = field(default_factory=ControllerOptions)
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    source: str | None = None
    #: The team's soft task over ``agent.label`` propositions (:mod:`ltlabs.planning.soft`).
    team_soft_task: str | None = None
    #: The inputs of a reactive mission (issue 18; None: a closed mission, planned as a lasso).
    environment: EnvironmentSpec | None = None
    actions: tuple[ActionSpec, ...] = ()

    def region(self, name: str) -> Region:
        """The region called ``name``; an action site ``region@action`` of a plan
        (:mod:`ltlabs.abstraction.actions`) is its region with the action's label added."""
        for r in self.regions:
            if r.name == name:
                return r
        base, sep, act = name.partition("@")
        if sep and act in {a.name for a in self.actions}:
            r = self.region(base)
            return Region(name, r.center, r.radius, frozenset(r.labels | {act}))
        raise KeyError(name)

    def agent(self, name: str) -> AgentSpec:
        for a in self.agents:
            if a.name == name:
                return a
        raise KeyError(name)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.regions)

    @property
    def agent_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.agents)

    @property
    def neighbours(self) -> dict[str, tuple[str, ...]]:
        """Ñ_i of every agent: the symmetric closure of ``connected_to``, in agent order (the one
        derivation of the must-stay relation; the loader already stores it symmetric).

        >>> ag = lambda n, c: AgentSpec(n, RobotSpec(), (0.0, 0.0), (0.0,), 8.0, c)
        >>> agents = (ag("a1", ("a2",)), ag("a2", ()), ag("a3", ()))
        >>> m = Mission("m", Workspace(10.0, 2), (), agents)
        >>> m.neighbours, m.connectivity_pairs
        ({'a1': ('a2',), 'a2': ('a1',), 'a3': ()}, (('a1', 'a2'),))
        """
        linked: dict[str, set[str]] = {a.name: set() for a in self.agents}
        for a in self.agents:
            for b in a.connected_to:
                if b in linked and b != a.name:
                    linked[a.name].add(b)
                    linked[b].add(a.name)
        return {n: tuple(x for x in self.agent_names if x in linked[n]) for n in linked}

    @property
    def connectivity_pairs(self) -> tuple[tuple[str, str], ...]:
        """The must-stay-connected pairs (i, j), i before j in agent order, each once."""
        order = {n: k for k, n in enumerate(self.agent_names)}
        return tuple((i, j) for i, nb in self.neighbours.items() for j in nb if order[i] < order[j])
