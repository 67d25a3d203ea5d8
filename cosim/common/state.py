"""The run state of stateful stages as plain data, so a checkpoint on disk can continue a run
bit for bit.

A class names the attributes that change while it runs in ``STATE`` (its constants, caches
and scratch buffers stay out: they are rebuilt by the constructor or recomputed exactly);
:class:`Stateful` turns them into a :data:`State` and back. Attributes that hold a
:class:`Stateful` nest; arrays are copied; attributes named in ``BUFFERS`` are arrays that
compiled code points at, so they are written in place instead of rebound.

:func:`to_disk` / :func:`from_disk` split a State into a JSON tree (numbers, strings, None,
lists, dicts; floats round-trip exactly through ``repr``) and arrays (:mod:`cosim.run.checkpoint` stores them), so no
checkpoint needs pickle to load.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

State = dict[str, Any]
"""Attribute name -> value: None, bool, int, float, str, tuples/lists of these, np.ndarray,
dicts with string keys, or a nested State."""

_ARRAY = "__array__"


class Stateful:
    """Mixin: ``state()`` / ``set_state(s)`` over the attributes named in ``STATE``."""

    STATE: ClassVar[tuple[str, ...]] = ()
    BUFFERS: ClassVar[tuple[str, ...]] = ()

    def state(self) -> State:
        out: State = {}
        for name in self.STATE:
            v = getattr(self, name)
            out[name] = v.state() if isinstance(v, Stateful) else _copy(v)
        return out

    def set_state(self, s: State) -> None:
        """Continue from what :meth:`state` returned (of an object built the same way)."""
        missing = [n for n in self.STATE if n not in s]
        if missing:
            raise ValueError(f"{type(self).__name__}.set_state: no {missing} in the checkpoint")
        for name in self.STATE:
            v, cur = s[name], getattr(self, name)
            if isinstance(cur, Stateful):
                cur.set_state(v)
            elif name in self.BUFFERS and isinstance(cur, np.ndarray):
                a = np.asarray(v, dtype=cur.dtype)
                if a.shape != cur.shape:
                    raise ValueError(f"{type(self).__name__}.{name}: checkpoint shape {a.shape}, "
                                     f"this run's {cur.shape}")
                cur[...] = a
            elif isinstance(cur, tuple) and isinstance(v, list | tuple):
                setattr(self, name, tuple(v))
            else:
                setattr(self, name, _copy(v))


def _copy(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.copy()
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return type(v)(_copy(x) for x in v)
    if isinstance(v, np.generic):
        return v.item()
    return v


def generator_from_state(s: dict[str, Any]) -> np.random.Generator:
    """A NumPy generator continuing from ``bit_generator.state`` ``s`` (PCG64, MT19937, ...)."""
    name = s.get("bit_generator") if isinstance(s, dict) else None
    cls = getattr(np.random, name, None) if isinstance(name, str) else None
    if not (isinstance(cls, type) and issubclass(cls, np.random.BitGenerator)):
        raise ValueError(f"checkpoint: {name!r} is not a NumPy bit generator")
    bits = cls()
    bits.state = s
    return np.random.Generator(bits)


def to_disk(state: State, prefix: str = "state") -> tuple[Any, dict[str, np.ndarray]]:
    """(JSON-able tree, arrays by key) of ``state``; arrays become ``{"__array__": key}``."""
    arrays: dict[str, np.ndarray] = {}

    def walk(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            key = f"{prefix}{len(arrays)}"
            arrays[key] = v
            return {_ARRAY: key}
        if isinstance(v, dict):
            bad = [k for k in v if not isinstance(k, str) or k == _ARRAY]
            if bad:
                raise TypeError(f"state: dict key {bad[0]!r} is not a plain string")
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [walk(x) for x in v]
        if isinstance(v, np.generic):
            return v.item()
        if v is None or isinstance(v, bool | int | float | str):
            return v
        raise TypeError(f"state: cannot store a {type(v).__name__}")

    return walk(state), arrays


def from_disk(tree: Any, arrays: dict[str, np.ndarray]) -> Any:
    """Inverse of :func:`to_disk` (tuples come back as lists; ``set_state`` restores them)."""
    if isinstance(tree, dict):
        if set(tree) == {_ARRAY}:
            return np.array(arrays[tree[_ARRAY]], copy=True)
        return {k: from_disk(x, arrays) for k, x in tree.items()}
    if isinstance(tree, list):
        return [from_disk(x, arrays) for x in tree]
    return tree
