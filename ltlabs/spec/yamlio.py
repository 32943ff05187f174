"""Reading a spec file: YAML with positions in syntax errors, duplicate keys rejected, and
YAML 1.2 floats (``1e-3``) read as numbers, within bounded time and memory.

Limits a spec never reaches by accident (the largest shipped spec is 2 kB and 300 YAML values),
each refused with its number: :data:`MAX_SPEC_BYTES` of file, :data:`MAX_YAML_VALUES` values
after alias expansion (a 676-byte "billion laughs" file expands to 10⁹), integers of at most
:data:`MAX_INT_DIGITS` digits (Python refuses to print more than 4,300), and only regular files
(``/dev/zero`` never ends, a FIFO blocks until someone writes to it). The parser is libyaml's
(``yaml.CSafeLoader``, 5× faster than PyYAML's pure-Python one) with the safe constructors; a
file with a syntax error is parsed again by PyYAML's own parser, whose messages are clearer
("expected <block end>, but found '<block mapping start>'" rather than "did not find expected
key").

PyYAML follows YAML 1.1, where ``1e-3`` (no dot, no sign in the exponent) is a *string*; users
write it as a number, so the loader adds the YAML 1.2 float pattern. Duplicate keys are silently
overwritten by PyYAML; here they are an error, since one of the two entries would be ignored.
Merge keys (``a2: {<<: *a1, start: {base: [6, 0]}}``) work as YAML defines them: a key of the
mapping overrides the merged one (that is not a duplicate).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from ltlabs.errors import SpecError

__all__ = ["MAX_INT_DIGITS", "MAX_SPEC_BYTES", "MAX_YAML_VALUES", "read_yaml"]

#: Largest spec file, in bytes (1,000 regions and 500 agents take about 100 kB).
MAX_SPEC_BYTES = 1_000_000
#: Most YAML values (scalars, lists, mappings) a spec may hold once its aliases are expanded.
MAX_YAML_VALUES = 200_000
#: Longest integer literal, in digits (Python refuses to convert more than 4,300; every number
#: of a spec is at most 1e6 anyway, which the loader says with the place in the file).
MAX_INT_DIGITS = 4000

_BASE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml ships with PyYAML wheels


class _Loader(_BASE_LOADER):  # type: ignore[valid-type,misc]
    """SafeLoader + YAML 1.2 floats + duplicate-key errors + bounded integers."""


class _PyLoader(yaml.SafeLoader):
    """The same, on PyYAML's pure-Python parser (for its error messages)."""


_FLOAT_12 = re.compile(
    r"""^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$""",
)
for _cls in (_Loader, _PyLoader):
    _cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _construct_mapping(
    loader: _Loader, node: yaml.MappingNode, deep: bool = False
) -> dict[Any, Any]:
    # Duplicates are looked for among the mapping's own keys, before the merge keys (<<: *a1)
    # bring theirs in: YAML lets a key of the mapping override a merged one (merged keys come
    # first after flatten_mapping, so the mapping's own value wins), and a duplicate inside the
    # merged mapping is found when that mapping itself is constructed.
    own = [key_node for key_node, _ in node.value if key_node.tag != _MERGE_TAG]
    loader.flatten_mapping(node)
    seen: dict[Any, bool] = {}
    for key_node in own:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "a mapping key must be a plain value", key_node.start_mark
            ) from None
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen[key] = True
    mapping: dict[Any, Any] = loader.construct_mapping(node, deep=deep)
    return mapping


for _cls in (_Loader, _PyLoader):
    _cls.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _construct_int(loader: _Loader, node: yaml.ScalarNode) -> int:
    digits = sum(ch.isdigit() for ch in str(node.value))
    if digits > MAX_INT_DIGITS:
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"an integer of {digits} digits; a spec's integers have at most {MAX_INT_DIGITS}",
            node.start_mark,
        )
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


for _cls in (_Loader, _PyLoader):
    _cls.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _expanded_size(root: yaml.Node) -> int:
    """How many values the node graph holds with every alias expanded (aliases share nodes, so
    this is computed once per node); raises ValueError on a node that contains itself."""
    size: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            open_.discard(key)
            children = _children(node)
            size[key] = 1 + sum(size[id(c)] for c in children)
            if size[key] > MAX_YAML_VALUES:
                return size[key]
            continue
        if key in size:
            continue
        if key in open_:
            raise ValueError("an alias refers to a value that contains it")
        open_.add(key)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in open_:
                raise ValueError("an alias refers to a value that contains it")
            if id(child) not in size:
                stack.append((child, False))
    return size[id(root)]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [x for pair in node.value for x in pair]
    return []


def _read_text(path: Path, source: str) -> str:
    """The file's text, refusing what is not a regular file or is larger than the limit."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SpecError("", "no such file", source=source) from None
    except IsADirectoryError:
        raise SpecError("", "is a directory, expected a YAML spec file", source=source) from None
    except OSError as exc:
        raise SpecError("", f"cannot read the file: {exc.strerror}", source=source) from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        if stat.S_ISDIR(mode):
            raise SpecError("", "is a directory, expected a YAML spec file", source=source)
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device or socket"
        raise SpecError(
            "", f"is {kind}, not a regular file; expected a YAML spec file", source=source
        )
    with os.fdopen(fd, "rb") as fh:
        try:
            raw = fh.read(MAX_SPEC_BYTES + 1)
        except OSError as exc:
            raise SpecError("", f"cannot read the file: {exc.strerror}", source=source) from None
    if len(raw) > MAX_SPEC_BYTES:
        raise SpecError(
            "",
            f"the file is larger than {MAX_SPEC_BYTES:,} bytes, the limit of a spec file "
            f"(ltlabs.spec.yamlio.MAX_SPEC_BYTES)",
            source=source,
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(
            "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})", source=source
        ) from None


def _load(text: str, loader_class: type = _Loader) -> object:
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        n = _expanded_size(node)
        if n > MAX_YAML_VALUES:
            raise _TooLarge(
                f"the YAML holds more than {MAX_YAML_VALUES:,} values once its aliases (*name) "
                "are expanded, the limit of a spec file (ltlabs.spec.yamlio.MAX_YAML_VALUES)"
            )
        return loader.construct_document(node)
    finally:
        loader.dispose()


class _TooLarge(Exception):
    pass


def read_yaml(path: str | Path) -> object:
    """Parse the YAML file at ``path``; any failure is a :class:`SpecError`.

    A syntax error names ``file:line:col`` (1-based) and YAML's own explanation.
    """
    source = str(path)
    text = _read_text(Path(path), source)
    try:
        try:
            return _load(text)
        except (yaml.MarkedYAMLError, yaml.reader.ReaderError):
            return _load(text, _PyLoader)  # raises again, with PyYAML's own message
    except _TooLarge as exc:
        raise SpecError("", str(exc), source=source) from None
    except ValueError as exc:  # a recursive alias (&a [*a])
        raise SpecError("", f"YAML: {exc}; expected a spec file", source=source) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        problem = exc.problem or exc.context or "invalid YAML"
        hint = ""
        line = text.splitlines()[mark.line] if mark and mark.line < len(text.splitlines()) else ""
        if problem.startswith("duplicate key"):
            hint = ""
        elif re.search(r":\s+[!&*@`%]", line) or ("tag" in problem and "!" in problem):
            hint = (
                " (a value starting with '!', '&' or '*' means something else in YAML: quote "
                'it, e.g. task: "!pi1 & F pi2")'
            )
        elif "expected <block end>" in problem or "mapping values are not allowed" in problem:
            hint = " (check the indentation, and quote values that contain ': ')"
        raise SpecError("", f"YAML syntax error: {problem}{hint}", source=where) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow (NUL, …)
        row = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        raise SpecError(
            "",
            f"YAML syntax error: unacceptable character #x{exc.character:04x} "
            f"(special characters are not allowed)",
            source=f"{source}:{row}:{col}",
        ) from None
    except yaml.YAMLError as exc:
        raise SpecError("", f"YAML syntax error: {exc}", source=source) from None
    except RecursionError:  # PyYAML recurses once per nesting level
        raise SpecError(
            "", "YAML nested too deeply (hundreds of levels); expected a spec file", source=source
        ) from None
