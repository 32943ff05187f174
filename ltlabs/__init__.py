"""ltlabs: LTL missions for teams of mobile manipulators, planned and executed.

Data flows one way: ``spec`` → ``abstraction`` → ``logic`` → ``planning`` → ``sim``
(using ``control``, ``robots``, ``geometry``) → ``report``; ``cli`` ties them together.
"""

from ltlabs.errors import (
    GuaranteeViolation,
    InfeasibleError,
    LtlabsError,
    PlanningError,
    SpecError,
    UnsatisfiableError,
)

__version__ = "0.1.0"

__all__ = [
    "GuaranteeViolation",
    "InfeasibleError",
    "LtlabsError",
    "PlanningError",
    "SpecError",
    "UnsatisfiableError",
    "__version__",
]
