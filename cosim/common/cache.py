"""The per-user build cache (compiled FMUs and pendulum kernels).

Root: ``$SLOSH_COSIM_CACHE`` if set, else ``~/.cache/slosh-cosim``; each kind of artefact has
its own sub-folder keyed by a hash of its sources, so a change rebuilds and nothing is stale.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_root() -> Path:
    env = os.environ.get("SLOSH_COSIM_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "slosh-cosim"
