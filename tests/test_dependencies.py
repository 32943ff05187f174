"""What a command needs installs with ``pip install .`` (issue 21: after ``pip install .`` or
``make demo``, ``ltlabs sweep``'s progress bar raised ``ModuleNotFoundError: tqdm``): every
third-party module that ltlabs imports is a core dependency in pyproject.toml, except the two
optional extras whose absence the code reports with the command to install them."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Imported only behind an ImportError/LookupError that names the extra to install.
OPTIONAL = {"example_robot_data": "robots", "distributed": "sweep"}
#: Modules whose distribution packages_distributions() cannot see (cmeel wheels).
DISTRIBUTION = {"pinocchio": "pin", "coal": "pin"}


def imported_modules() -> set[str]:
    mods: set[str] = set()
    for f in (ROOT / "ltlabs").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module.split(".")[0])
    return {m for m in mods if m not in sys.stdlib_module_names and m != "ltlabs"}


def core_dependencies() -> set[str]:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    block = re.search(r"^dependencies = \[(.*?)^\]", text, re.S | re.M)
    assert block is not None
    names = re.findall(r'^\s*"([A-Za-z0-9_.-]+)', block.group(1), re.M)
    return {n.lower().replace("_", "-") for n in names}


def test_every_imported_module_is_a_core_dependency():
    found = importlib.metadata.packages_distributions()
    core = core_dependencies()
    missing = {}
    for module in sorted(imported_modules()):
        if module in OPTIONAL:
            continue
        dists = DISTRIBUTION.get(module) or (found.get(module) or [module])[0]
        if dists.lower().replace("_", "-") not in core:
            missing[module] = dists
    assert missing == {}, f"imported by ltlabs but not in [project].dependencies: {missing}"


def test_the_optional_imports_name_their_extra():
    for module, extra in OPTIONAL.items():
        users = [
            f
            for f in (ROOT / "ltlabs").rglob("*.py")
            if re.search(rf"^\s*(from|import) {module}\b", f.read_text(encoding="utf-8"), re.M)
        ]
        for f in users:
            assert f"ltlabs[{extra}]" in f.read_text(encoding="utf-8"), (f, extra)
