"""Small things users hit: --version, Büchi automata alone, grammar, no leaked warnings."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import spot

import ltlabs
from ltlabs.cli import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = str(ROOT / "specs" / "paper_cdc2017.yaml")
ONE = """\
workspace: {radius: 10}
regions: {home: {center: [0, 0], radius: 3}, away: {center: [0, 7], radius: 2}}
agents: {a1: {start: {base: [0.5, 0]}, sensing_radius: 4, task: GF away & GF home}}
"""


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"ltlabs {ltlabs.__version__}\n"


@pytest.mark.parametrize("fmt", ["hoa", "json"])
def test_buchi_of_an_agent_task_alone(tmp_path, capsys, fmt):
    spec = tmp_path / "one.yaml"
    spec.write_text(ONE)
    assert main(["product", str(spec), "--agent", "a1", "--buchi", "--format", fmt]) == 0
    out = capsys.readouterr().out
    want = spot.translate("GF away & GF home", "Buchi", "sbacc")
    if fmt == "hoa":
        assert spot.are_equivalent(spot.automaton(out), want)  # Spot's own language check
    else:
        data = json.loads(out)
        assert data["aps"] == ["away", "home"] and data["states"] == want.num_states()


def test_buchi_of_the_team_task_needs_one(capsys):
    assert main(["product", PAPER, "--buchi"]) == 1
    assert capsys.readouterr().err == (
        "ltlabs: --buchi: the spec has no team_task; name an agent with --agent A\n"
    )


def test_one_agent_grammar(tmp_path, capsys):
    spec = tmp_path / "one.yaml"
    spec.write_text(ONE)
    assert main(["plan", str(spec)]) == 0
    assert capsys.readouterr().out.splitlines()[0] == (
        "one: optimal team plan (1 agent, 1 group, connectivity: exists)"
    )


def test_plan_json_on_an_invalid_spec_is_json(tmp_path, capsys):
    spec = tmp_path / "bad.yaml"
    spec.write_text(ONE.replace("sensing_radius: 4", "sensing_radius: far"))
    assert main(["plan", str(spec), "--json"]) == 1
    assert json.loads(capsys.readouterr().out) == {
        "status": "invalid",
        "message": f"{spec}: agents.a1.sensing_radius: expected a positive number, got 'far'",
        "location": "agents.a1.sensing_radius",
    }


def test_numerical_warnings_do_not_reach_the_terminal(tmp_path):
    # A spec whose check evaluates numpy far outside its comfortable range would print
    # RuntimeWarnings; the CLI silences them (every guarantee is monitored and reported).
    code = (
        "import numpy as np, sys\n"
        "from ltlabs import cli\n"
        "orig = cli._dispatch\n"
        "def noisy(args):\n"
        "    np.float64(1e308) * 10\n"
        "    import warnings; warnings.warn('font fallback', UserWarning)\n"
        "    return orig(args)\n"
        "cli._dispatch = noisy\n"
        f"sys.exit(cli.main(['check', {PAPER!r}]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == ""


def test_process_gc_tunes_the_collector_for_one_command_and_restores_it():
    """``main()`` as the whole process: young collections every YOUNG_GC_THRESHOLD allocations
    while the command runs, the thresholds restored after it and every object frozen (the
    shutdown's full collections skip them)."""
    import gc

    from ltlabs.cli import YOUNG_GC_THRESHOLD, process_gc

    before = gc.get_threshold()
    assert before[0] != YOUNG_GC_THRESHOLD
    try:
        with process_gc():
            assert gc.get_threshold() == (YOUNG_GC_THRESHOLD, *before[1:])
        assert gc.get_threshold() == before
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()


def test_every_option_the_readme_lists_for_run_parses():
    """The README's command table is the user's reference: each ``[--option VALUE]`` of the
    ``ltlabs run`` row must parse (``--no-replan`` was listed but never defined)."""
    import re
    from pathlib import Path

    from ltlabs.cli import build_parser

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    row = next(line for line in readme.splitlines() if line.startswith("| `ltlabs run SPEC"))
    usage = row.split("`")[1]
    options = re.findall(r"\[(--[a-z-]+)(?: ([A-Z]+))?\]", usage)
    assert ("--no-replan", "") in options and len(options) >= 5
    for flag, value in options:
        args = build_parser().parse_args(["run", "spec.yaml", flag, *(["x"] if value else [])])
        assert getattr(args, flag[2:].replace("-", "_")) not in (None, False)
