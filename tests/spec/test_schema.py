"""``ltlabs schema``: the JSON Schema of the spec format, checked with ``jsonschema``.

Every shipped spec validates; of the invalid examples, the schema rejects exactly those whose
error is structural (a key, a type, a range); the others need the whole spec or the robot models
(LTL propositions, agents named in ``connected_to``, coordinates against ``workspace.dim``, the
paper's assumptions) and only ``ltlabs check`` finds them.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from ltlabs.abstraction.assumptions import require_valid
from ltlabs.cli import main
from ltlabs.errors import SpecError
from ltlabs.spec import load_mission, parse_mission
from ltlabs.spec.schema import spec_schema

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "specs"
SHIPPED = sorted(SPECS.glob("*.yaml")) + sorted((SPECS / "infeasible").glob("*.yaml"))
INVALID = sorted((SPECS / "invalid").glob("*.yaml"))
#: invalid examples the schema catches (the rest are not structural)
STRUCTURAL = {"unknown_key", "wrong_type"}

VALIDATOR = jsonschema.Draft202012Validator(spec_schema())


def test_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(spec_schema())


def test_committed_schema_is_the_generated_one(capsys):
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == spec_schema()
    assert json.loads((SPECS / "spec.schema.json").read_text()) == spec_schema()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_specs_validate(path):
    VALIDATOR.validate(yaml.safe_load(path.read_text()))
    first = path.read_text().splitlines()[0]
    rel = "spec.schema.json" if path.parent == SPECS else "../spec.schema.json"
    assert first == f"# yaml-language-server: $schema={rel}"


@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_specs(path):
    with pytest.raises(SpecError):
        require_valid(load_mission(path))  # the loader or its fatal checks refuse every one
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        return  # not YAML at all
    errors = list(VALIDATOR.iter_errors(data))
    assert bool(errors) == (path.stem in STRUCTURAL), [e.message for e in errors]


@pytest.mark.parametrize(
    "patch",
    [
        {"simulation": {"suffix_repeats": 1_000_000}},
        {"simulation": {"method": "Euler"}},
        {"planner": {"connectivity": "always"}},
        {"workspace": {"radius": -1}},
        {"workspace": {"radius": 10, "dim": 4}},
        {"controller": {"lambda": 0}},
    ],
)
def test_schema_and_loader_refuse_the_same_values(patch):
    data = {
        "workspace": {"radius": 10},
        "regions": {"home": {"center": [0, 0], "radius": 3}},
        "agents": {"a1": {"start": {"base": [0.5, 0]}, "sensing_radius": 4}},
    }
    parse_mission(data, source="x.yaml")
    VALIDATOR.validate(data)
    data.update(patch)
    with pytest.raises(SpecError):
        parse_mission(data, source="x.yaml")
    assert list(VALIDATOR.iter_errors(data))
