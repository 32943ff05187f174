import pytest

from ltlabs.spec import load_mission

PAPER = "specs/paper_cdc2017.yaml"


@pytest.fixture(scope="session")
def paper_mission():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    return load_mission(root / PAPER)
