"""The one YAML reader of the project: bounded, so that no file or submitted text can make it
hang or exhaust memory.

Every YAML the project reads (scenarios, parameter files, sweep specs, truth lists, fit
configurations) goes through :func:`load_yaml` / :func:`compose_yaml`:

- at most :data:`MAX_YAML_BYTES` of UTF-8 text;
- no aliases (``*name``): a 282-byte alias bomb expands to gigabytes, and no scenario needs
  them (anchors alone are harmless and allowed);
- nesting at most :data:`MAX_DEPTH` levels;
- no duplicate keys in a mapping (YAML says they are an error; PyYAML silently keeps the
  last one);
- only the safe tags (plain data: PyYAML's ``SafeLoader``).

Violations raise :class:`YamlLimitError` (a ``yaml.YAMLError``, so existing handlers catch
it) with the line, never the offending text.
"""

from __future__ import annotations

from typing import Any

import yaml

MAX_YAML_BYTES = 4 << 20
"""Largest YAML text read [bytes] (4 MiB: scenario and parameter files are a few kB)."""
MAX_DEPTH = 64
"""Deepest nesting of mappings and sequences."""


class YamlLimitError(yaml.YAMLError):
    """YAML refused by a limit of :mod:`cosim.yamlio`; ``line`` is 1-based (None if unknown),
    ``reason`` the message without it."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message if line is None else f"line {line}: {message}")
        self.reason = message
        self.line = line
        self.problem_mark = None if line is None else yaml.Mark("<yaml>", 0, line - 1, 0, None, None)


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader refusing aliases, deep nesting and duplicate keys."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: ANN401 - PyYAML's signature
        if self.check_event(yaml.AliasEvent):
            ev = self.peek_event()
            raise YamlLimitError("aliases (*name) are not allowed", ev.start_mark.line + 1)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlLimitError(f"nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:  # noqa: ANN401
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                dup = key in seen
            except TypeError:  # an unhashable key: SafeConstructor reports it
                break
            if dup:
                raise YamlLimitError(f"duplicate key {key!r}", key_node.start_mark.line + 1)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _check_size(text: str) -> None:
    n = len(text.encode("utf-8", errors="replace"))
    if n > MAX_YAML_BYTES:
        raise YamlLimitError(f"{n} bytes of YAML exceed the limit of {MAX_YAML_BYTES} bytes")


def compose_yaml(text: str) -> tuple[Any, yaml.Node | None]:
    """(data, root node) of one YAML document within the limits (module docstring); the node
    keeps the line of every key (for error messages)."""
    _check_size(text)
    loader = _BoundedLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    finally:
        loader.dispose()
    return data, node


def load_yaml(text: str) -> Any:
    """The data of one YAML document within the limits (module docstring)."""
    return compose_yaml(text)[0]
