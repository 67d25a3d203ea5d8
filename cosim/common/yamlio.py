"""The one YAML reader of the project: bounded, so that no file or submitted text can make it
hang or exhaust memory.

Every YAML the project reads (scenarios, parameter files, sweep specs, truth lists, fit
configurations) goes through :func:`load_yaml` / :func:`compose_yaml`:

- at most :data:`MAX_YAML_BYTES` of UTF-8 text (parsed by libyaml when PyYAML has it);
- no aliases (``*name``): a 282-byte alias bomb expands to gigabytes, and no scenario needs
  them (anchors alone are harmless and allowed);
- nesting at most :data:`MAX_DEPTH` levels;
- no duplicate keys in a mapping (YAML says they are an error; PyYAML silently keeps the
  last one);
- only the safe tags (plain data: PyYAML's safe loader).

Violations raise :class:`YamlLimitError` (a ``yaml.YAMLError``, so existing handlers catch
it) with the line, never the offending text.
"""

from __future__ import annotations

from typing import Any

import yaml

MAX_YAML_BYTES = 256 << 10
"""Largest YAML text read [bytes] (256 KiB: the shipped YAML files are 2 kB at most, and a file
at the limit, 16 000 keys, reads in about 0.5 s: the constructor is Python)."""
MAX_DEPTH = 64
"""Deepest nesting of mappings and sequences."""


class YamlLimitError(yaml.YAMLError):
    """YAML refused by a limit of :mod:`cosim.common.yamlio`; ``line`` is 1-based (None if unknown),
    ``reason`` the message without it."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message if line is None else f"line {line}: {message}")
        self.reason = message
        self.line = line
        self.problem_mark = None if line is None else yaml.Mark("<yaml>", 0, line - 1, 0, None, 0)


_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's parser when PyYAML has it (100x faster than the pure-Python one: a 1 MiB file
parses in well under a second), else PyYAML's own; both with the safe constructor."""


def _line(mark: Any) -> int | None:
    """1-based line of a parser mark (None when the event has none)."""
    return None if mark is None else int(mark.line) + 1


def _check_events(text: str) -> None:
    """Refuse aliases and nesting deeper than MAX_DEPTH from the parser's event stream, before
    any node is composed (so neither an alias bomb nor a deep document costs anything)."""
    depth = 0
    for ev in yaml.parse(text, Loader=_Loader):
        if isinstance(ev, yaml.AliasEvent):
            raise YamlLimitError("aliases (*name) are not allowed", _line(ev.start_mark))
        if isinstance(ev, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise YamlLimitError(f"nested deeper than {MAX_DEPTH} levels", _line(ev.start_mark))
        elif isinstance(ev, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1


def _check_keys(root: yaml.Node) -> None:
    """Refuse duplicate keys in any mapping (YAML says they are an error)."""
    stack = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, yaml.MappingNode):
            keys: set[tuple[str, str]] = set()
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode):
                    if (k.tag, k.value) in keys:
                        raise YamlLimitError(f"duplicate key {k.value!r}", k.start_mark.line + 1)
                    keys.add((k.tag, k.value))
                stack += [k, v]
        elif isinstance(node, yaml.SequenceNode):
            stack += node.value


def _check_size(text: str) -> None:
    n = len(text.encode("utf-8", errors="replace"))
    if n > MAX_YAML_BYTES:
        raise YamlLimitError(f"{n} bytes of YAML exceed the limit of {MAX_YAML_BYTES} bytes")


def compose_yaml(text: str) -> tuple[Any, yaml.Node | None]:
    """(data, root node) of one YAML document within the limits (module docstring); the node
    keeps the line of every key (for error messages)."""
    _check_size(text)
    _check_events(text)
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        _check_keys(node)
        return loader.construct_document(node), node
    finally:
        loader.dispose()


def load_yaml(text: str) -> Any:
    """The data of one YAML document within the limits (module docstring)."""
    return compose_yaml(text)[0]
