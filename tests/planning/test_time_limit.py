"""planner.time_limit (spec) and ``ltlabs plan --time-limit``."""

import json
from pathlib import Path

import pytest
import yaml

from ltlabs.cli import main
from ltlabs.errors import SpecError
from ltlabs.planning.families import chain_spec
from ltlabs.spec import load_mission, parse_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"


def test_time_limit_key_is_validated():
    spec = chain_spec(3, 3, time_limit=-1)
    with pytest.raises(SpecError, match=r"planner\.time_limit: expected a positive number"):
        parse_mission(spec, source="x.yaml")
    assert parse_mission(chain_spec(3, 3, time_limit=2.5), source="x").planner.time_limit == 2.5
    assert load_mission(SPECS / "paper_cdc2017.yaml").planner.time_limit == 15.0


def test_plan_json_reports_bound_and_gap_and_honours_the_limit(tmp_path, capsys):
    path = tmp_path / "chain.yaml"
    path.write_text(yaml.safe_dump(chain_spec(8, 5)))
    assert main(["plan", "--json", "--time-limit", "2", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["optimality"] in {"exact", "bounded"}
    assert 0 <= out["lower_bound"] <= out["cost"]["total"] + 1e-9
    (g,) = out["groups"]
    assert g["method"] == "anytime" and g["gap"] == pytest.approx(out["gap"])


def test_time_limit_flag_rejects_non_positive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--time-limit", "0", str(SPECS / "paper_cdc2017.yaml")])
    assert exc.value.code == 1  # a usage error: bad input (2 is "no plan"; issue 21)
    assert "expected a positive number of seconds, got '0'" in capsys.readouterr().err
