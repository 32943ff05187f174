"""Regions and agents named like LTL operators, quoted as the README advises (issue 10)."""

import spot

from ltlabs.logic import translate
from ltlabs.planning import plan_mission
from ltlabs.spec import parse_mission


def _spec():
    return {
        "name": "garage",
        "workspace": {"radius": 15.0, "dim": 2},
        "regions": {
            "Garage": {"center": [0, -9], "radius": 3},
            "Field": {"center": [-9, 0], "radius": 3},
            "X": {"center": [9, 0], "radius": 3},
        },
        "agents": {
            "Gx": {
                "start": {"base": [0, -9], "joints": [-1.5707963267948966]},
                "sensing_radius": 30.0,
                "task": 'F "Field" & GF "X"',
            },
            "a2": {
                "start": {"base": [9, 0], "joints": [0.0]},
                "sensing_radius": 30.0,
                "connected_to": ["Gx"],
                "task": 'F "Garage"',
            },
        },
        "team_task": 'G !("Gx.Garage" & a2.Garage)',
    }


def test_operator_like_names_are_plain_propositions():
    b = translate('F "Garage"')
    assert b.aps == ("Garage",)
    assert b.accepts([set()], [{"Garage"}]) and not b.accepts([set()], [set()])


def test_operator_like_names_plan():
    m = parse_mission(_spec(), source="garage.yaml")
    plan = plan_mission(m)
    a1, a2 = plan.agents["Gx"], plan.agents["a2"]
    assert "Field" in a1.prefix + a1.suffix and "X" in a1.suffix
    assert "Garage" in a2.prefix + a2.suffix
    # the team task holds in every state of the plan (checked on the states directly)
    for st in plan.states():
        assert not (st["Gx"] == "Garage" and st["a2"] == "Garage")
    assert spot.formula('"Gx.Garage"').ap_name() == "Gx.Garage"
