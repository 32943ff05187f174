"""``ltlabs plan`` and ``ltlabs product`` end to end."""

import itertools
import json
from pathlib import Path

import pytest
import spot

from ltlabs.cli import main

SPECS = Path(__file__).resolve().parents[2] / "specs"
PAPER = str(SPECS / "paper_cdc2017.yaml")


def test_plan_json(capsys):
    assert main(["plan", PAPER, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    assert out["agents"]["a1"] == {"prefix": ["pi1", "pi2", "pi1"], "suffix": ["pi1"]}
    assert out["agents"]["a3"] == {"prefix": ["pi1", "pi3", "pi2"], "suffix": ["pi2"]}
    assert set(out["cost"]) == {"prefix", "suffix", "total", "suffix_weight"}
    assert out["cost"]["total"] == out["cost"]["prefix"] + 10 * out["cost"]["suffix"]
    assert out["product"]["states"] > 0 and "seconds" in out


def test_plan_table(capsys):
    assert main(["plan", PAPER]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    row1 = next(x for x in lines if x.startswith("1 "))
    # a1 in pi2 with F_1 = (a2's region); a2 in pi1 with F_2 = (a1's, a3's)
    assert row1.split() == ["1", "prefix", "pi2", "F=(pi1)", "pi1", "F=(pi2,pi3)", "pi3", "F=(pi1)"]
    assert "cost: prefix 68.815 + 10 × suffix 0.000 = 68.815" in out


def test_plan_no_plan_exit_code_and_json(capsys):
    spec = str(SPECS / "infeasible" / "unsatisfiable_agent.yaml")
    assert main(["plan", spec, "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "unsatisfiable" and out["diagnosis"]["agent"] == "a1"
    assert main(["plan", spec]) == 2
    assert "a1's task is unsatisfiable" in capsys.readouterr().err


def test_product_formats(capsys):
    assert main(["product", PAPER, "--agent", "a1", "--format", "hoa"]) == 0
    aut = spot.automaton(capsys.readouterr().out)
    # a1 alone: pi1 · pi2 · pi1^ω is its only accepted word
    assert aut.intersects(
        spot.parse_word(
            "pi1 & !pi2 & !pi3; pi2 & !pi1 & !pi3; cycle{pi1 & !pi2 & !pi3}"
        ).as_automaton()
    )
    assert main(["product", PAPER, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (g,) = data["groups"]
    assert g["agents"] == ["a1", "a2", "a3"]
    assert [s["regions"] for s in g["states"] if s["initial"]] == [["pi1", "pi2", "pi1"]]
    assert main(["product", PAPER, "--format", "dot"]) == 0
    assert capsys.readouterr().out.startswith("digraph")
    assert main(["product", PAPER, "--agent", "a7"]) == 1


BASE = """\
workspace: {radius: 15}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3, labels: [pi2, dock]}
agents:
  a1: {start: {base: [-6, 0], joints: [3.14]}, sensing_radius: 13, connected_to: [a2],
       task: "F pi2"}
  a2: {start: {base: [6, 0]}, sensing_radius: 13}
"""

BAD = [
    ("", "the file is empty; expected a mapping with workspace, regions, agents"),
    ("- a\n- b\n", "expected a mapping at the top level, got ['a', 'b']"),
    (
        BASE.replace("radius: 15", "radius: .nan"),
        "workspace.radius: expected a positive number, got nan",
    ),
    (
        BASE.replace("[-6, 0], radius: 3", "[-6, 0], radius: -3"),
        "regions.pi1.radius: expected a positive number, got -3",
    ),
    (
        BASE.replace("radius: 15", "radius: 1" + "0" * 400),
        "workspace.radius: expected a positive number, got an integer of 401 digits",
    ),
    (
        BASE.replace("sensing_radius: 13,", "sensing_radius: true,"),
        "agents.a1.sensing_radius: expected a positive number, got true",
    ),
    (
        BASE.replace("radius: 3}", "radius: 3, labels: []}", 1),
        "regions.pi1.labels: expected at least one label",
    ),
    (
        BASE.replace("connected_to: [a2]", "connected_to: [a1]"),
        "agents.a1.connected_to: 'a1' cannot be connected to itself",
    ),
    (
        BASE.replace('task: "F pi2"', 'task: "F shed"'),
        "agents.a1.task: proposition 'shed' is not a label of any region (labels: dock, pi1, pi2)",
    ),
    (
        BASE + 'team_task: "G !(a1.pi2 & pi2)"\n',
        "team_task: proposition 'pi2' must name an agent: write agent.label (e.g. a1.pi2)",
    ),
    (
        BASE.replace("[-6, 0], radius: 3", "[-2, 0], radius: 3")
        .replace("[6, 0], radius: 3", "[2, 0], radius: 3")
        .replace("base: [6, 0]", "base: [2.5, 0]")
        .replace("base: [-6, 0]", "base: [-2.5, 0]"),
        "regions.pi2.center: pi1 and pi2 overlap",
    ),
]


@pytest.mark.parametrize("command", ["plan", "product"])
@pytest.mark.parametrize(("text", "expected"), BAD, ids=range(len(BAD)))
def test_bad_input_exits_1_with_the_place_and_no_traceback(
    tmp_path, capsys, command, text, expected
):
    path = tmp_path / "x.yaml"
    path.write_text(text)
    assert main([command, str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"ltlabs: {path}: {expected}"), err
    assert "Traceback" not in err


def test_non_utf8_directory_and_missing_spec(tmp_path, capsys):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(b"name: caf\xe9\n")
    for path, text in [
        (bad, "not a UTF-8 text file (invalid continuation byte at byte 9)"),
        (tmp_path, "is a directory, expected a YAML spec file"),
        (tmp_path / "none.yaml", "no such file"),
    ]:
        assert main(["plan", str(path)]) == 1
        assert capsys.readouterr().err == f"ltlabs: {path}: {text}\n"


def test_plan_refuses_a_colliding_start(capsys):
    spec = str(SPECS / "invalid" / "start_collision.yaml")
    assert main(["plan", spec, "--json"]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out) == {
        "status": "invalid",
        "message": f"{spec}: agents.a2.start: a1.base and a2.link1 collide "
        "(start collision-free (Problem 1))",
        "location": "agents.a2.start",
    }


def test_plan_warns_about_failed_non_fatal_checks(tmp_path, capsys):
    # d_con = 2.0 = 2 max d̄_B: Section III's strict inequality fails; nothing else does.
    spec = tmp_path / "x.yaml"
    spec.write_text(
        "workspace: {radius: 20}\n"
        "regions: {p: {center: [0, 0], radius: 4}}\n"
        "agents: {a1: {start: {base: [0, 0]}, sensing_radius: 2.0}}\n"
    )
    assert main(["plan", str(spec), "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["status"] == "ok"
    assert captured.err.splitlines() == [
        f"ltlabs: warning: {spec}: agents.a1.sensing_radius: a1: d_con = 2.000 m, need more "
        "than 2 max d̄_B = 2.000 m (sensing radius (Section III))"
    ]


def test_product_on_a_team_with_a_team_task(tmp_path, capsys):
    path = tmp_path / "x.yaml"
    path.write_text(BASE.replace("connected_to: [a2],", "") + 'team_task: "G !(a1.pi2 & a2.pi2)"\n')
    assert main(["product", str(path), "--format", "hoa"]) == 0
    aut = spot.automaton(capsys.readouterr().out)
    # a1 must reach pi2 while a2 (starting there) is not in it at the same time
    word = lambda a1, a2: " & ".join(  # noqa: E731
        [("" if a1 else "!") + '"a1.pi2"', ("" if a2 else "!") + '"a2.pi2"']
    )
    good = spot.parse_word(f"{word(0, 1)}; {word(0, 0)}; cycle{{{word(1, 0)}}}")
    clash = spot.parse_word(f"{word(0, 1)}; cycle{{{word(1, 1)}}}")
    assert aut.intersects(good.as_automaton()) and not aut.intersects(clash.as_automaton())
    assert main(["product", str(path), "--format", "json"]) == 0
    (g,) = json.loads(capsys.readouterr().out)["groups"]
    assert g["agents"] == ["a1", "a2"]
    assert not any(s["regions"] == ["pi2", "pi2"] for s in g["states"])
    assert main(["product", str(path), "--format", "dot"]) == 0
    assert capsys.readouterr().out.startswith("digraph product {")
    assert main(["product", str(path), "--agent", "a3"]) == 1
    assert capsys.readouterr().err == ("ltlabs: --agent: no agent named 'a3' (agents: a1, a2)\n")


SHIPPED = sorted(SPECS.glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_plan_json_contract_on_every_shipped_spec(path, capsys):
    """The --json contract of issue 2 §4, checked against the YAML itself (not the Mission):
    prefix[0] is the region the start base is in (Definition 1, d̄_B = 1 m for the paper's agent
    that every shipped spec uses), prefix[-1] == suffix[-1], one length for all agents, a plan
    where everyone stays has suffix == [prefix[-1]], and the costs recomputed from the centres."""
    import math

    import yaml

    assert main(["plan", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    raw = yaml.safe_load(path.read_text())
    regions, agents = raw["regions"], raw["agents"]
    planner = raw.get("planner") or {}
    w, stay = planner.get("suffix_weight", 10), planner.get("stay_cost", 0)

    actions = raw.get("actions") or {}

    def step(u, v):
        # an action site "region@action" (spec actions:): entered from its region at the
        # action's cost, left like its region (into it: a stay)
        (ru, _, au), (rv, _, av) = u.partition("@"), v.partition("@")
        if av:
            assert ru == rv, f"{u} → {v}: an action is a round that stays in its region"
            return actions[av].get("cost", 1.0)
        if au and ru == rv:
            return stay
        return stay if u == v else math.dist(regions[ru]["center"], regions[rv]["center"])

    assert set(out) >= {"status", "cost", "agents", "product", "seconds"}
    assert out["status"] == "ok" and set(out["agents"]) == set(agents)
    pre = suf = 0.0
    for name, p in out["agents"].items():
        base = agents[name]["start"]["base"]
        (start,) = [
            r
            for r, reg in regions.items()
            if math.dist(base, reg["center"]) <= reg["radius"] - 1.0 + 1e-9
        ]
        assert p["prefix"][0] == start
        assert p["prefix"][-1] == p["suffix"][-1]
        pre += sum(step(u, v) for u, v in itertools.pairwise(p["prefix"]))
        cyc = [p["prefix"][-1], *p["suffix"]]
        suf += sum(step(u, v) for u, v in itertools.pairwise(cyc))
    assert len({(len(p["prefix"]), len(p["suffix"])) for p in out["agents"].values()}) == 1
    if all(set(p["suffix"]) == {p["prefix"][-1]} for p in out["agents"].values()):
        assert all(p["suffix"] == [p["prefix"][-1]] for p in out["agents"].values())
    c = out["cost"]
    assert c["prefix"] == pytest.approx(pre, abs=1e-6)
    assert c["suffix"] == pytest.approx(suf, abs=1e-6)
    assert c["total"] == pytest.approx(pre + w * suf, abs=1e-6) and c["suffix_weight"] == w
    assert out["product"]["states"] > 0 and out["product"]["edges"] > 0
    assert isinstance(out["seconds"], float) and out["seconds"] >= 0


def test_plan_table_shows_every_round_of_a_plan_with_a_cycle(capsys):
    """patrol.yaml: the table has a row per team state (start, prefix, one suffix cycle), each
    agent's region and F_i = the other guard's region in that row."""
    assert main(["plan", str(SPECS / "patrol.yaml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    a1, a2 = out["agents"]["a1"], out["agents"]["a2"]
    seq1, seq2 = a1["prefix"] + a1["suffix"], a2["prefix"] + a2["suffix"]
    assert main(["plan", str(SPECS / "patrol.yaml")]) == 0
    rows = [x.split() for x in capsys.readouterr().out.splitlines() if x[:1].isdigit()]
    assert len(rows) == len(seq1)
    n_pre = len(a1["prefix"]) - 1
    for k, row in enumerate(rows):
        part = "start" if k == 0 else ("prefix" if k <= n_pre else "suffix")
        assert row == [str(k), part, seq1[k], f"F=({seq2[k]})", seq2[k], f"F=({seq1[k]})"]
