"""Job service: ``slosh-cosim serve`` runs scenarios submitted over ZeroMQ in worker processes.

Modules: :mod:`protocol` (versioned JSON messages, pydantic), :mod:`jobs` (SQLite job table),
:mod:`worker` (one job per spawned process), :mod:`server` (ROUTER commands + PUB events),
:mod:`client` (the ``submit / status / cancel / jobs`` side).
"""

from __future__ import annotations

import importlib
from typing import Any

DEFAULT_PORT = 5570
"""The service's default command port (events on the next one)."""

_WHERE = {"MAX_MESSAGE_BYTES": "cosim.service.protocol", "PROTOCOL_VERSION": "cosim.service.protocol"}
__all__ = ["DEFAULT_PORT", *sorted(_WHERE)]

def __getattr__(name: str) -> Any:
    # loaded on first use, so that building the CLI's parser imports none of it
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value

