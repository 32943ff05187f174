"""ltlabs.spec: YAML spec files → a validated, frozen :class:`Mission`.

>>> from ltlabs.spec import parse_mission
>>> m = parse_mission(
...     {"workspace": {"radius": 10},
...      "regions": {"home": {"center": [0, 0], "radius": 3}},
...      "agents": {"a1": {"start": {"base": [0.5, 0]}, "sensing_radius": 4,
...                        "task": "G home"}}},
...     source="inline.yaml")
>>> m.agent("a1").robot.model, m.agent("a1").start_joints, sorted(m.region("home").labels)
('paper', (0.0,), ['home'])
"""

from ltlabs.spec.loader import BUILTIN_MODELS, default_links, load_mission, parse_mission
from ltlabs.spec.model import (
    AgentSpec,
    ControllerOptions,
    LinkSpec,
    Mission,
    PlannerOptions,
    Region,
    RobotSpec,
    SimulationOptions,
    Workspace,
)

__all__ = [
    "BUILTIN_MODELS",
    "AgentSpec",
    "ControllerOptions",
    "LinkSpec",
    "Mission",
    "PlannerOptions",
    "Region",
    "RobotSpec",
    "SimulationOptions",
    "Workspace",
    "default_links",
    "load_mission",
    "parse_mission",
]
