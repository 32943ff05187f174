"""ltlabs: LTL missions for teams of mobile manipulators, planned and executed.

Data flows one way: ``spec`` → ``abstraction`` → ``logic`` → ``planning`` → ``sim``
(using ``control``, ``robots``, ``geometry``) → ``report``; ``cli`` ties them together.

The four steps of ``ltlabs run``, from Python (imported on first use, so ``import ltlabs`` stays
cheap)::

    import ltlabs

    mission = ltlabs.load_mission("specs/paper_cdc2017.yaml")   # ltlabs.spec
    ltlabs.require_valid(mission)          # the paper's assumptions; raises on a fatal failure
    plan = ltlabs.plan_mission(mission)    # ltlabs.planning
    trace = ltlabs.execute(mission, plan)  # ltlabs.sim
    summary = ltlabs.write_report(mission, plan, trace, "out/paper")   # ltlabs.report

The product automata the planner searched, to inspect (``ltlabs product`` prints them)::

    products = ltlabs.mission_products(mission)   # one per group; agent="a1" for T_i ⊗ B_i

A reactive mission (an ``environment:`` section): the strategies, one Mealy machine per group
(``plan_mission`` returns their play against the spec's inputs)::

    synthesis = ltlabs.synthesize(mission)
    machine = synthesis.groups[0].result.mealy()   # a Spot twa_graph; spot.is_mealy(machine)
"""

from __future__ import annotations

from ltlabs._lazy import lazy_attributes
from ltlabs.errors import (
    GuaranteeViolation,
    InfeasibleError,
    LtlabsError,
    PlacementError,
    PlanningError,
    SpecError,
    UnsatisfiableError,
)

__version__ = "0.1.0"

#: The facade: name → the module that defines it.
_FACADE = {
    "load_mission": "ltlabs.spec.loader",
    "check_assumptions": "ltlabs.abstraction.assumptions",
    "require_valid": "ltlabs.abstraction.assumptions",
    "plan_mission": "ltlabs.planning",
    "mission_products": "ltlabs.planning",
    "execute": "ltlabs.sim.execute",
    "write_report": "ltlabs.report.writer",
    "synthesize": "ltlabs.planning.strategy",  # reactive missions (issue 18)
}

__all__ = [
    "GuaranteeViolation",
    "InfeasibleError",
    "LtlabsError",
    "PlacementError",
    "PlanningError",
    "SpecError",
    "UnsatisfiableError",
    "__version__",
    *sorted(_FACADE),
]


__getattr__, __dir__ = lazy_attributes(__name__, _FACADE)
