"""The controller's parameters have one source: the spec's ``controller:`` section."""

import dataclasses

import pytest
import yaml

from ltlabs.control import Gains, TeamController
from ltlabs.errors import SpecError
from ltlabs.robots.team import build_team
from ltlabs.spec import parse_mission
from ltlabs.spec.model import ControllerOptions

SPEC = """
workspace: {radius: 12}
regions: {p1: {center: [0, 0], radius: 3}, p2: {center: [6, 0], radius: 3}}
agents:
  a1: {start: {base: [0.5, 0]}, sensing_radius: 8}
  a2: {start: {base: [6, 0]}, sensing_radius: 8}
"""


def _mission(controller):
    data = yaml.safe_load(SPEC)
    data["controller"] = controller
    return parse_mission(data, source="t.yaml")


def test_every_field_is_a_spec_key_and_reaches_the_controller():
    values = {
        "k": 4.0,
        "lambda": 7.0,
        "rho": 2.0,
        "sigma": 0.02,
        "c_hat0": 0.1,
        "epsilon": 0.3,
        "length": 9.0,
        "length_factor": 2.5,
        "E0": 321.0,
        "stiff_length": 33.0,
        "activation": 0.4,
        "damping_rate_cap": 25.0,
        "goal_clearance": 0.25,
        "goal_min_manipulability": 2e-3,
    }
    m = _mission(values)
    fields = {f.name for f in dataclasses.fields(ControllerOptions)}
    assert fields == {k.replace("lambda", "lambda_") for k in values}
    for key, v in values.items():
        assert getattr(m.controller, key.replace("lambda", "lambda_")) == v
    ctrl = TeamController(build_team(m))
    assert ctrl.gains is m.controller and Gains is ControllerOptions
    # the fixed length scale and the energy scale reach γ_i and φ_i
    assert list(ctrl.round.lengths) == [9.0, 9.0] and list(ctrl.round.E0) == [321.0, 321.0]
    # the activation clearance sets which pairs are evaluated (bounding spheres + 2 × 0.4 m)
    rho = ctrl.rho
    assert ctrl.inter_act2 == pytest.approx((rho[ctrl.inter_a] + rho[ctrl.inter_b] + 0.8) ** 2)
    assert ctrl.damping.lambda_ == 7.0 and ctrl.damping.rate_cap == 25.0


def test_defaults_and_null_length():
    m = _mission({"length": None})
    assert m.controller == ControllerOptions()
    assert Gains.from_mission(m, E0=5.0).E0 == 5.0 and m.controller.E0 == 800.0


@pytest.mark.parametrize(
    ("key", "value"), [("E0", 0), ("activation", -1), ("goal_clearance", "x"), ("nope", 1)]
)
def test_bad_values_name_the_key(key, value):
    with pytest.raises(SpecError, match=key):
        _mission({key: value})
