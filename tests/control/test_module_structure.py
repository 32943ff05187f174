"""The runtime's module structure (issue 20): the controller and its compiled kernel do not
import each other (function-level imports included), and no module of control/ or sim/ takes a
private name from another module."""

from __future__ import annotations

import ast
from pathlib import Path

import ltlabs

PACKAGE = Path(ltlabs.__file__).parent
RUNTIME = sorted([*(PACKAGE / "control").glob("*.py"), *(PACKAGE / "sim").glob("*.py")])


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """(module, names) of every import in ``path``, at any depth (functions included)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out.extend((a.name, []) for a in node.names)
    return out


def _module(path: Path) -> str:
    return "ltlabs." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts)


def test_no_import_cycle_in_the_runtime():
    graph = {_module(p): {m for m, _ in _imports(p) if m.startswith("ltlabs.")} for p in RUNTIME}
    # depth-first search for a cycle among the runtime's modules
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for n in graph.get(m, ()):
            if n not in graph:
                continue
            assert state.get(n) != 1, " → ".join([*trail, m, n])
            if n not in state:
                visit(n, [*trail, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])
    # and the pair the issue named, explicitly
    assert "ltlabs.control.controller" not in graph["ltlabs.control.kernel"]
    assert "ltlabs.control.controller" not in graph["ltlabs.control.team_kernel"]


def test_no_private_name_imported_across_modules():
    found = [
        f"{p.relative_to(PACKAGE)}: from {m} import {n}"
        for p in RUNTIME
        for m, names in _imports(p)
        for n in names
        if m.startswith("ltlabs.") and n.startswith("_")
    ]
    assert not found, "\n".join(found)
