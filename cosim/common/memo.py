"""Results of deterministic set-up computations kept on disk between runs.

The linear modal solution of the tank section and the geometry-based pendulum defaults take
tenths of a second each and a large part of SciPy to compute, and every run of the same tank
and fill needs the same numbers. :func:`disk_memo` keeps them as JSON under
``<cache root>/memo/<name>/`` (:func:`cosim.common.cache.cache_root`), keyed by the arguments *and*
a hash of the source files that compute them, so a code change recomputes and nothing is
stale (the sources are hashed once per process). A file that cannot be read or decoded is
recomputed and rewritten (never an error); writes are atomic (a concurrent run never reads
half a file). ``SLOSH_COSIM_MEMO=off`` disables the disk layer (the in-process ``lru_cache`` of
the callers stays).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from cosim.common.cache import cache_root

T = TypeVar("T")


@functools.lru_cache(maxsize=None)
def _sources_digest(sources: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for s in sources:
        h.update(Path(s).read_bytes())
    return h.hexdigest()[:16]


def disk_memo(name: str, sources: tuple[Path, ...], encode: Callable[[T], Any],
              decode: Callable[[Any], T]) -> Callable[[Callable[..., T]], Callable[..., T]]:
    """Decorator: keep ``fn(*args)`` on disk as ``encode(result)`` (JSON-able), keyed by
    ``repr(args)`` and the contents of ``sources``; ``decode`` turns the JSON back.

    The arguments must have a stable, complete ``repr`` (numbers, strings, frozen
    dataclasses of them). Floats go through JSON's shortest round-trip repr, so decoded
    numbers are bit-identical to the computed ones.
    """

    def deco(fn: Callable[..., T]) -> Callable[..., T]:
        @functools.wraps(fn)
        def wrapper(*args: Any) -> T:
            if os.environ.get("SLOSH_COSIM_MEMO", "").lower() == "off":
                return fn(*args)
            digest = _sources_digest(tuple(str(s) for s in sources))
            key = hashlib.sha256(repr(args).encode()).hexdigest()[:24]
            path = cache_root() / "memo" / name / digest / f"{key}.json"
            try:
                doc = json.loads(path.read_text())
                if doc.get("args") == repr(args):
                    return decode(doc["value"])
            except (OSError, ValueError, KeyError, TypeError):
                pass
            value = fn(*args)
            text = json.dumps({"args": repr(args), "value": encode(value)})
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
                try:
                    with os.fdopen(fd, "w") as f:
                        f.write(text)
                    os.replace(tmp, path)
                finally:
                    if os.path.exists(tmp):
                        os.unlink(tmp)
            except OSError:
                pass  # a read-only cache only costs the recomputation next time
            return value

        return wrapper

    return deco
