"""Reading a spec file: YAML with positions in syntax errors, duplicate keys rejected, and
YAML 1.2 floats (``1e-3``) read as numbers.

PyYAML follows YAML 1.1, where ``1e-3`` (no dot, no sign in the exponent) is a *string*; users
write it as a number, so the loader adds the YAML 1.2 float pattern. Duplicate keys are silently
overwritten by PyYAML; here they are an error, since one of the two entries would be ignored.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from ltlabs.errors import SpecError

__all__ = ["read_yaml"]


class _Loader(yaml.SafeLoader):
    """SafeLoader + YAML 1.2 floats + duplicate-key errors."""


_FLOAT_12 = re.compile(
    r"""^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$""",
)
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    seen: dict = {}
    for key_node, _ in node.value:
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
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: str | Path) -> object:
    """Parse the YAML file at ``path``; any failure is a :class:`SpecError`.

    A syntax error names ``file:line:col`` (1-based) and YAML's own explanation.
    """
    source = str(path)
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError("", "no such file", source=source) from None
    except IsADirectoryError:
        raise SpecError("", "is a directory, expected a YAML spec file", source=source) from None
    except UnicodeDecodeError as exc:
        raise SpecError(
            "", f"not a UTF-8 text file ({exc.reason} at byte {exc.start})", source=source
        ) from None
    except OSError as exc:
        raise SpecError("", f"cannot read the file: {exc.strerror}", source=source) from None
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        problem = exc.problem or exc.context or "invalid YAML"
        hint = ""
        line = text.splitlines()[mark.line] if mark and mark.line < len(text.splitlines()) else ""
        if re.search(r":\s+[!&*@`%]", line) or ("tag" in problem and "!" in problem):
            hint = (
                " (a value starting with '!', '&' or '*' means something else in YAML: quote "
                'it, e.g. task: "!pi1 & F pi2")'
            )
        elif "expected <block end>" in problem or "mapping values are not allowed" in problem:
            hint = " (check the indentation, and quote values that contain ': ')"
        raise SpecError("", f"YAML syntax error: {problem}{hint}", source=where) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow (NUL, …)
        line = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        raise SpecError(
            "",
            f"YAML syntax error: unacceptable character #x{exc.character:04x} "
            f"(special characters are not allowed)",
            source=f"{source}:{line}:{col}",
        ) from None
    except yaml.YAMLError as exc:
        raise SpecError("", f"YAML syntax error: {exc}", source=source) from None
    except RecursionError:  # PyYAML recurses once per nesting level
        raise SpecError(
            "", "YAML nested too deeply (hundreds of levels); expected a spec file", source=source
        ) from None
