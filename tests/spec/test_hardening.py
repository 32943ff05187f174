"""Validation holes of issue 21: names with a final newline, YAML merge keys, YAML-1.1 booleans as
names, agent names Spot reads as operators, and the sweep's varied options re-read by the loader
(:func:`ltlabs.spec.loader.revalidate`)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ltlabs.errors import SpecError
from ltlabs.spec import load_mission, parse_mission
from ltlabs.spec.loader import revalidate

ROOT = Path(__file__).resolve().parents[2]
TWO = """\
workspace: {radius: 12}
regions: {pi1: {center: [-5, 0], radius: 3}, pi2: {center: [5, 0], radius: 3}}
"""


def load_text(tmp_path: Path, text: str):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    return load_mission(f)


def error(tmp_path: Path, text: str) -> str:
    with pytest.raises(SpecError) as info:
        load_text(tmp_path, text)
    return str(info.value).removeprefix(f"{tmp_path / 's.yaml'}")


@pytest.mark.parametrize("section", ["agents", "regions"])
def test_name_with_final_newline_is_refused(section):
    data = {
        "workspace": {"radius": 12},
        "regions": {"pi1": {"center": [-5, 0], "radius": 3}},
        "agents": {"a1": {"start": {"base": [-5, 0]}, "sensing_radius": 20}},
    }
    old = next(iter(data[section]))
    data[section][old + "\n"] = data[section].pop(old)
    with pytest.raises(SpecError) as info:
        parse_mission(data, source="x.yaml")
    what = "agent" if section == "agents" else "region"
    assert str(info.value) == (
        f"x.yaml: {section}: {what} name '{old}\\n' is not a valid name (letters, digits and "
        "'_', not starting with a digit)"
    )


def test_label_with_final_newline_is_refused():
    data = {
        "workspace": {"radius": 12},
        "regions": {"pi1": {"center": [-5, 0], "radius": 3, "labels": ["dock\n"]}},
        "agents": {"a1": {"start": {"base": [-5, 0]}, "sensing_radius": 20}},
    }
    with pytest.raises(SpecError, match=r"regions\.pi1\.labels\[0\]: label 'dock\\n' is not"):
        parse_mission(data, source="x.yaml")


def test_merge_key_with_overrides(tmp_path):
    m = load_text(
        tmp_path,
        TWO + "agents:\n"
        "  a1: &a1 {start: {base: [-5, 0]}, sensing_radius: 20, task: F pi2}\n"
        "  a2: {<<: *a1, start: {base: [5, 0]}, task: F pi1}\n",
    )
    a1, a2 = m.agent("a1"), m.agent("a2")
    assert (a1.start_base, a1.task) == ((-5.0, 0.0), "F pi2")
    assert (a2.start_base, a2.task, a2.sensing_radius) == ((5.0, 0.0), "F pi1", 20.0)


def test_merge_of_several_mappings_first_wins(tmp_path):
    # YAML's merge: with <<: [*a, *b] a key of *a wins over the same key of *b
    m = load_text(
        tmp_path,
        TWO + "agents:\n"
        "  a1: &a1 {start: {base: [-5, 0]}, sensing_radius: 20}\n"
        "  a2: {<<: [{sensing_radius: 9}, *a1], start: {base: [5, 0]}}\n",
    )
    assert m.agent("a2").sensing_radius == 9.0


def test_real_duplicates_are_still_refused(tmp_path):
    text = (
        TWO + "agents:\n"
        "  a1: &a1 {start: {base: [-5, 0]}, sensing_radius: 20}\n"
        "  a2: {<<: *a1, start: {base: [5, 0]}, start: {base: [4, 0]}}\n"
    )
    assert error(tmp_path, text) == ":5:40: YAML syntax error: duplicate key 'start'"
    inside = TWO + "agents:\n  a1: &a1 {start: {base: [-5, 0]}, sensing_radius: 20, start: 1}\n"
    assert "duplicate key 'start'" in error(tmp_path, inside)


@pytest.mark.parametrize("word", ["on", "off", "yes", "no", "true"])
def test_yaml_boolean_as_region_name_gets_the_quoting_hint(tmp_path, word):
    text = (
        f"workspace: {{radius: 12}}\nregions: {{{word}: {{center: [-5, 0], radius: 3}}}}\n"
        "agents: {a1: {start: {base: [-5, 0]}, sensing_radius: 20}}\n"
    )
    shown = "true" if word in ("on", "yes", "true") else "false"
    assert error(tmp_path, text) == (
        f": regions: region name {shown} is not a valid name (letters, digits and '_', not "
        "starting with a digit); YAML reads an unquoted on, off, yes, no, true, false (or null, "
        "~) as that value, not as a name: quote it, e.g. 'on'"
    )
    if word != "true":  # quoted, a name (true is a constant in LTL, refused as a label)
        quoted = text.replace(f"{{{word}:", f"{{'{word}':")
        assert load_text(tmp_path, quoted).region_names == (word,)


@pytest.mark.parametrize(
    ("agent", "task", "first"),
    [
        ("Fa", "F Fa.pi2", "proposition 'a.pi2': 'a' is not an agent; did you mean 'Fa'?"),
        ("X", "F X.pi2", "proposition '.pi2': '' is not an agent"),
        ("Gx", "G !Gx.pi1", "proposition 'x.pi1': 'x' is not an agent; did you mean 'Gx'?"),
    ],
)
def test_agent_read_as_an_operator_gets_the_quoting_hint(tmp_path, agent, task, first):
    text = (
        TWO + f"agents:\n  {agent}: {{start: {{base: [-5, 0]}}, sensing_radius: 20}}\n"
        "  b1: {start: {base: [5, 0]}, sensing_radius: 20}\n"
        f"team_task: '{task}'\n"
    )
    prop = task.split()[-1].lstrip("!")
    assert error(tmp_path, text) == (
        f": team_task: {first} (agents: {agent}, b1)\n(Spot reads agent {agent!r} as an LTL "
        f'operator applied to the rest: quote its propositions, e.g. "{prop}")'
    )
    # the hint is right: quoted, the team task is accepted and names the agent
    fixed = text.replace(f"team_task: '{task}'", f"team_task: '{task.replace(prop, repr(prop))}'")
    fixed = fixed.replace(f"'{prop}'", f'"{prop}"')
    assert load_text(tmp_path, fixed).team_task is not None


def test_revalidate_round_trips_every_shipped_spec():
    # an independent check of revalidate's write-back: the loader's own result comes back
    for path in sorted((ROOT / "specs").glob("*.yaml")):
        try:
            m = load_mission(path)
        except SpecError:  # tiago without the robots extra
            continue
        assert revalidate(m) == m, path.name


@pytest.mark.parametrize(
    ("section", "field", "value", "message"),
    [
        ("controller", "k", float("nan"), "controller.k: expected a positive number, got nan"),
        ("simulation", "rtol", -1.0, "simulation.rtol: expected a positive number, got -1.0"),
        (
            "simulation",
            "sample_dt",
            1e-6,
            "simulation.sample_dt: 1e-06 s gives 120,000,000 samples in a round of "
            "max_time_per_round = 120 s; at most 100,000 (sample_dt ≥ 0.0012 s)",
        ),
        ("simulation", "method", "Euler", "simulation.method: expected one of 'auto', "),
    ],
)
def test_revalidate_refuses_what_the_file_would(section, field, value, message):
    m = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
    bad = dataclasses.replace(
        m, **{section: dataclasses.replace(getattr(m, section), **{field: value})}
    )
    with pytest.raises(SpecError) as info:
        revalidate(bad)
    assert str(info.value).startswith(f"{m.source}: {message}")
