"""Safe YAML loading that remembers where each key is.

:func:`load_yaml` returns the data (a ``yaml.SafeLoader``: no Python objects;
a key given twice in a mapping is an error, not a silent override) and
a map from dotted key paths (``obstacles[2].radius``) to 1-based line numbers,
so that validation errors can name the line. Parser errors are re-raised as
:class:`~wmm.errors.ScenarioError` with the file and line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from ..errors import ScenarioError

__all__ = ["key_lines", "load_yaml"]


def _walk(node: yaml.Node, prefix: str, out: dict[str, int]) -> None:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = str(key_node.value)
            path = f"{prefix}.{key}" if prefix else key
            out[path] = key_node.start_mark.line + 1
            _walk(value_node, path, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            path = f"{prefix}[{i}]"
            out[path] = item.start_mark.line + 1
            _walk(item, path, out)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (YAML would keep the last)."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping",
                node.start_mark,
                f"key {key!r} is given twice (first on line {seen[key]}); the second would silently win",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line + 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def key_lines(text: str) -> dict[str, int]:
    """Dotted key path -> line number for a YAML document (empty if it does not compose)."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return {}
    out: dict[str, int] = {}
    if node is not None:
        _walk(node, "", out)
    return out


def load_yaml(path: str | Path) -> tuple[Any, dict[str, int]]:
    """``(data, key_lines)`` of the YAML file ``path``.

    Raises:
        ScenarioError: the file is missing or unreadable, or is not valid YAML
            (with the parser's line and problem).
    """
    path = Path(path)
    if path.is_dir():
        found = sorted(p.name for p in path.glob("*.yaml"))
        hint = f" (it holds {', '.join(found)})" if found else ""
        raise ScenarioError(f"is a folder, not a scenario file{hint}", path=str(path))
    if not path.is_file():
        raise ScenarioError("scenario file not found", path=str(path))
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read the file: {exc}", path=str(path)) from exc
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader: no Python objects
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(f"not valid YAML: {problem}", path=str(path), line=line) from exc
    return data, key_lines(text)
