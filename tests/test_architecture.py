"""The layout rules of docs/architecture.md, checked statically over ``ltlabs/`` (issue 20, "Done
when"): no import cycle between modules (imports inside functions and under ``TYPE_CHECKING``
included), no import against the flow (the allowed package graph is parsed from the table of
docs/architecture.md, so the two cannot drift), no module over 800 lines, at most 8 functions over
60 lines in the whole package (named below), and no private name imported across modules.

Nothing of ltlabs is imported: the checker reads the sources with :mod:`ast`, and its own unit
tests run it on small synthetic packages where each rule must fire.

Offenders whose fix belongs to another helper's branch of this session are listed by name in the
``PENDING_*`` sets: the test fails both on an offender that is not listed and on a listed one that
no longer offends (then remove it from its set), so the sets can only shrink.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 60
MAX_LONG_FUNCTIONS = 8

#: The long functions the package keeps (at most MAX_LONG_FUNCTIONS), each with why.
LONG_FUNCTIONS_KEPT: dict[str, str] = {
    "ltlabs.geometry.compiled.barrier_row_2d": (
        "numba kernel of the 2-D gated paper barrier and its gradient (twelve typed array "
        "arguments); one straight-line body, as barrier_row_3d"
    ),
    "ltlabs.geometry.compiled.barrier_row_3d": (
        "numba kernel of the 3-D pencil barrier and its gradient; one straight-line body so that "
        "the compiled hot loop keeps its locals in registers"
    ),
}

#: The runtime core (control/, sim/ but sim/perturbation.py): the "runtime" helper's branch.
PENDING_RUNTIME: frozenset[str] = frozenset()

#: planning/: the "bounds" helper's branch (issue 16).
PENDING_PLANNING: frozenset[str] = frozenset()

#: report/ and the import structure of cli/commands: the "speed" helper's branch (issue 15).
PENDING_SPEED: frozenset[str] = frozenset({})

#: Shared hook files (cli.py, commands/*.py, logic/product.py): five helpers of this session add
#: a few lines each to them, so they are split after the merge, not on a branch.
PENDING_SHARED: frozenset[str] = frozenset()

PENDING = PENDING_RUNTIME | PENDING_PLANNING | PENDING_SPEED | PENDING_SHARED


# ---------------------------------------------------------------------------------------------
# The checker


@dataclass
class Module:
    name: str
    path: Path
    is_package: bool
    tree: ast.Module
    lines: int
    imports: set[str] = field(default_factory=set)  # modules of the tree this one imports


def read_modules(root: Path) -> dict[str, Module]:
    """Every module of the package directory ``root`` by dotted name, with its imports resolved
    to modules of the same tree (``from p import m`` is module p.m when it exists, else p)."""
    modules: dict[str, Module] = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts.pop()
        text = path.read_text(encoding="utf-8")
        name = ".".join(parts)
        modules[name] = Module(name, path, is_package, ast.parse(text), len(text.splitlines()))
    for module in modules.values():
        for target, _ in imported_names(module, modules):
            module.imports.add(target)
    return modules


def _owner(name: str, modules: dict[str, Module]) -> str | None:
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _from_source(node: ast.ImportFrom, module: Module) -> str:
    if not node.level:
        return node.module or ""
    package = module.name if module.is_package else module.name.rpartition(".")[0]
    base = package.split(".")[: len(package.split(".")) - node.level + 1]
    return ".".join([*base, *([node.module] if node.module else [])])


def imported_names(module: Module, modules: dict[str, Module]) -> list[tuple[str, str | None]]:
    """(module imported, name taken from it or None) for every import anywhere in ``module``."""
    root = next(iter(modules)).split(".")[0]
    out: list[tuple[str, str | None]] = []
    for node in ast.walk(module.tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _owner(alias.name, modules)
                if target is not None and alias.name.split(".")[0] == root:
                    out.append((target, None))
        elif isinstance(node, ast.ImportFrom):
            source = _from_source(node, module)
            if source.split(".")[0] != root:
                continue
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                if sub in modules:
                    out.append((sub, None))
                elif (target := _owner(source, modules)) is not None:
                    out.append((target, alias.name))
    return out


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_imports(modules: dict[str, Module]) -> set[str]:
    """``from m import _x`` in another module than m, ``m._x`` read through an imported module,
    and a private module ``p._m`` imported from outside its package p."""
    found: set[str] = set()
    for module in modules.values():
        module_aliases: dict[str, str] = {}  # local name -> module it is bound to
        for node in ast.walk(module.tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname and alias.name in modules:
                        module_aliases[alias.asname] = alias.name
            elif isinstance(node, ast.ImportFrom):
                source = _from_source(node, module)
                for alias in node.names:
                    if f"{source}.{alias.name}" in modules:
                        module_aliases[alias.asname or alias.name] = f"{source}.{alias.name}"
        for target, taken in imported_names(module, modules):
            if taken is not None and _private(taken) and target != module.name:
                found.add(f"private {module.name} <- {target}.{taken}")
            last = target.rpartition(".")
            inside = module.name == last[0] or module.name.startswith(last[0] + ".")
            if _private(last[2]) and not inside:
                found.add(f"private {module.name} <- {target}")
        for node in ast.walk(module.tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in module_aliases
                and _private(node.attr)
                and module_aliases[node.value.id] != module.name
            ):
                found.add(f"private {module.name} <- {module_aliases[node.value.id]}.{node.attr}")
    return found


def cycles(modules: dict[str, Module]) -> set[str]:
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    graph.add_edges_from((m.name, t) for m in modules.values() for t in m.imports if t != m.name)
    return {
        "cycle " + " ".join(sorted(scc))
        for scc in nx.strongly_connected_components(graph)
        if len(scc) > 1
    }


def long_modules(modules: dict[str, Module], limit: int = MAX_MODULE_LINES) -> set[str]:
    return {f"long-module {m.name}" for m in modules.values() if m.lines > limit}


def long_functions(modules: dict[str, Module], limit: int = MAX_FUNCTION_LINES) -> set[str]:
    """Functions (methods and nested functions too) whose ``def`` to last line exceeds ``limit``
    lines, by qualified name."""
    found: set[str] = set()

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}.{child.name}"
                if not isinstance(child, ast.ClassDef):
                    assert child.end_lineno is not None
                    if child.end_lineno - child.lineno + 1 > limit:
                        found.add(f"long-function {name}")
                visit(child, name)
            else:
                visit(child, prefix)

    for module in modules.values():
        visit(module.tree, module.name)
    return found


# --- the package graph of docs/architecture.md ------------------------------------------------


@dataclass(frozen=True)
class Layers:
    """Packages of the table (a dotted module or package name each) and what each may import."""

    may_import: dict[str, frozenset[str]]
    ground: frozenset[str]  # importable by every package

    def package_of(self, module: str) -> str | None:
        """The most specific package of the table that holds ``module``."""
        best = None
        for package in self.may_import:
            inside = "." in package and module.startswith(package + ".")  # the root: itself
            if module == package or inside:
                if best is None or len(package) > len(best):
                    best = package
        return best

    def allows(self, importer: str, target: str) -> bool:
        source, dest = self.package_of(importer), self.package_of(target)
        if source is None or dest is None or source == dest or dest in self.ground:
            return True
        return any(  # a package of the table, or one module of it (`spec.model`)
            a == dest or ("." in a and (target == a or target.startswith(a + ".")))
            for a in self.may_import[source]
        )


def parse_layers(markdown: str, root: str = "ltlabs") -> Layers:
    """The table ``| package | one job | may import |``: the first cell names packages in
    backticks (several per row allowed), the third lists what they may import in backticks
    (relative to ``root``), ``—`` for nothing, ``everything`` or ``everything but `a`, `b```.
    Names without backticks (third-party libraries) are not ltlabs packages. A package whose row
    says it may be imported by every package is ground (``(imported by every package)``)."""
    rows = []
    in_table = False
    for line in markdown.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[:3] == ["package", "one job", "may import"]:
            in_table = True
            continue
        if in_table:
            if not line.startswith("|"):
                break
            if set(cells[0]) <= {"-", ":"}:
                continue
            rows.append(cells)
    if not rows:
        raise ValueError("no '| package | one job | may import |' table")
    packages = {}
    ground = set()
    for cells in rows:
        names = [n.split()[0] for n in re.findall(r"`([^`]+)`", cells[0])]
        for name in names:
            packages[name] = cells[2]
            if "imported by every package" in cells[1]:
                ground.add(name)

    def qualify(name: str) -> str:
        return name if name == root or name.startswith(root + ".") else f"{root}.{name}"

    may_import: dict[str, frozenset[str]] = {}
    for name, cell in packages.items():
        listed = {qualify(n.split()[0]) for n in re.findall(r"`([^`]+)`", cell)}
        unknown = [n for n in listed if n not in packages and _package_in(n, packages) is None]
        if unknown:
            raise ValueError(f"row {name}: may import unknown {sorted(unknown)}")
        if cell.startswith("everything"):
            allowed = set(packages) - listed - {name}
        else:
            allowed = listed
        may_import[name] = frozenset(allowed)
    return Layers(may_import, frozenset(ground))


def _package_in(name: str, packages: dict[str, str]) -> str | None:
    return next((p for p in packages if "." in p and name.startswith(p + ".")), None)


def flow_violations(modules: dict[str, Module], layers: Layers) -> set[str]:
    found = set()
    for module in modules.values():
        for target in module.imports:
            if not layers.allows(module.name, target):
                found.add(f"flow {module.name} -> {layers.package_of(target)}")
    return found


def unplaced(modules: dict[str, Module], layers: Layers) -> set[str]:
    return {f"unplaced {m}" for m in modules if layers.package_of(m) is None}


def violations(root: Path, layers: Layers) -> set[str]:
    modules = read_modules(root)
    return (
        cycles(modules)
        | flow_violations(modules, layers)
        | unplaced(modules, layers)
        | long_modules(modules)
        | private_imports(modules)
        | (long_functions(modules) - {f"long-function {n}" for n in LONG_FUNCTIONS_KEPT})
    )


# ---------------------------------------------------------------------------------------------
# ltlabs itself


@pytest.fixture(scope="module")
def layers() -> Layers:
    return parse_layers((ROOT / "docs" / "architecture.md").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def found(layers: Layers) -> set[str]:
    return violations(ROOT / "ltlabs", layers)


def test_no_violation_outside_the_pending_sets(found: set[str]) -> None:
    new = sorted(found - PENDING)
    assert not new, "layout rules broken (docs/architecture.md):\n" + "\n".join(new)


def test_pending_sets_hold_only_live_offenders(found: set[str]) -> None:
    fixed = sorted(PENDING - found)
    assert not fixed, "no longer offending, remove from its PENDING_* set:\n" + "\n".join(fixed)


def test_at_most_eight_long_functions_are_kept() -> None:
    modules = read_modules(ROOT / "ltlabs")
    assert len(LONG_FUNCTIONS_KEPT) <= MAX_LONG_FUNCTIONS
    stale = {f"long-function {n}" for n in LONG_FUNCTIONS_KEPT} - long_functions(modules)
    assert not stale, f"kept but no longer long: {sorted(stale)}"


def test_the_table_is_a_layering(layers: Layers) -> None:
    """The allowed package graph has no cycle, so a module graph that follows it has none
    between packages; every package of the tree has a row."""
    graph = nx.DiGraph()
    for package, allowed in layers.may_import.items():
        graph.add_node(package)
        for target in allowed:
            dest = layers.package_of(target)
            if dest is not None and dest != package and dest not in layers.ground:
                graph.add_edge(package, dest)
    assert nx.is_directed_acyclic_graph(graph), list(nx.simple_cycles(graph))
    packages = {p.parent for p in (ROOT / "ltlabs").rglob("__init__.py")}
    names = {".".join(p.relative_to(ROOT).parts) for p in packages}
    rows = set(layers.may_import) | {"ltlabs"}
    # a subpackage (ltlabs.planning.algorithms) belongs to its package's row
    assert {n for n in names if n not in rows and layers.package_of(n) in (None, "ltlabs")} == set()


def test_abstraction_facade_keeps_its_names() -> None:
    """``ltlabs.abstraction.transition_system`` is the function of the contract, and the module
    that defines it has another name, so the two no longer shadow each other."""
    import ltlabs.abstraction as abstraction

    assert callable(abstraction.transition_system)
    assert not hasattr(abstraction.transition_system, "__path__")
    assert not (ROOT / "ltlabs" / "abstraction" / "transition_system.py").exists()


# ---------------------------------------------------------------------------------------------
# The checker on synthetic packages: every rule can fail

TABLE = """
| package | one job | may import |
|---|---|---|
| `pkg.errors` | exceptions (imported by every package) | — |
| `pkg.low` | bottom | — |
| `pkg.mid` | middle | `low`, numpy |
| `pkg.top` | top | everything but `mid` |
| `pkg` | the facade | — |
"""


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / "pkg" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    for directory in [root / "pkg", *(root / "pkg").rglob("*")]:
        if directory.is_dir():
            (directory / "__init__.py").touch()
    return root / "pkg"


CLEAN = {
    "errors.py": "class E(Exception): ...\n",
    "low/a.py": "from pkg.errors import E\n\ndef _helper(): ...\ndef f(): return _helper()\n",
    "low/_impl.py": "X = 1\n",
    "low/b.py": "from pkg.low._impl import X\nfrom . import a\n",
    "mid/m.py": "import numpy\nfrom pkg.low import a\n",
    "top/t.py": "from pkg.low.a import f\n",
}


def _found(tmp_path: Path, changes: dict[str, str]) -> set[str]:
    return violations(_write(tmp_path, {**CLEAN, **changes}), parse_layers(TABLE, "pkg"))


def test_checker_passes_a_clean_package(tmp_path: Path) -> None:
    assert _found(tmp_path, {}) == set()


def test_checker_finds_a_cycle_through_a_function_import(tmp_path: Path) -> None:
    found = _found(tmp_path, {"low/_impl.py": "def g():\n    from pkg.low.b import a\n"})
    assert found == {"cycle pkg.low._impl pkg.low.b"}


def test_checker_finds_imports_against_the_flow(tmp_path: Path) -> None:
    found = _found(
        tmp_path,
        {
            "low/c.py": "from pkg.mid.m import numpy\n",  # upward
            "top/t.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    import pkg.mid.m\n",  # excluded by "everything but"
        },
    )
    assert found == {"flow pkg.low.c -> pkg.mid", "flow pkg.top.t -> pkg.mid"}


def test_checker_finds_private_names_across_modules(tmp_path: Path) -> None:
    found = _found(
        tmp_path,
        {
            "low/c.py": "from pkg.low.a import _helper\n",
            "mid/n.py": "from pkg.low import _impl\n",
            "top/u.py": "import pkg.low.a as la\nla._helper()\n",
        },
    )
    assert found == {
        "private pkg.low.c <- pkg.low.a._helper",
        "private pkg.mid.n <- pkg.low._impl",
        "private pkg.top.u <- pkg.low.a._helper",
    }


def test_checker_finds_long_modules_and_functions(tmp_path: Path) -> None:
    def body(n: int) -> str:  # n lines of body, indented for a method
        return "".join(f"        x{i} = {i}\n" for i in range(n))

    found = _found(
        tmp_path,
        {
            "low/long.py": "X = 0\n" * (MAX_MODULE_LINES + 1),
            "low/ok.py": "X = 0\n" * MAX_MODULE_LINES,
            "low/fn.py": f"class C:\n    def ok(self):\n{body(MAX_FUNCTION_LINES - 1)}"
            f"    def method(self):\n{body(MAX_FUNCTION_LINES)}",
        },
    )
    assert found == {"long-module pkg.low.long", "long-function pkg.low.fn.C.method"}


def test_table_parser_rejects_an_unknown_package() -> None:
    with pytest.raises(ValueError, match="unknown"):
        parse_layers(TABLE.replace("`low`, numpy", "`lower`"), "pkg")
