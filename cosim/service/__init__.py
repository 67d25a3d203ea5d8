"""Job service: ``slosh-cosim serve`` runs scenarios submitted over ZeroMQ in worker processes.

Modules: :mod:`protocol` (versioned JSON messages, pydantic), :mod:`jobs` (SQLite job table),
:mod:`worker` (one job per spawned process), :mod:`server` (ROUTER commands + PUB events),
:mod:`client` (the ``submit / status / cancel / jobs`` side).
"""

from __future__ import annotations

from cosim.common.lazy import lazy_attributes

DEFAULT_PORT = 5570
"""The service's default command port (events on the next one)."""

_WHERE = {"MAX_MESSAGE_BYTES": "cosim.service.protocol", "PROTOCOL_VERSION": "cosim.service.protocol"}
__all__ = ["DEFAULT_PORT", *sorted(_WHERE)]

__getattr__ = lazy_attributes(__name__, _WHERE)  # loaded on first use: the CLI's parser imports none of it
