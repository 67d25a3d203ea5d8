"""Job service: ``slosh-cosim serve`` runs scenarios submitted over ZeroMQ in worker processes.

Modules: :mod:`protocol` (versioned JSON messages, pydantic), :mod:`jobs` (SQLite job table),
:mod:`worker` (one job per spawned process), :mod:`server` (ROUTER commands + PUB events),
:mod:`client` (the ``submit / status / cancel / jobs`` side).
"""

from cosim.service.protocol import MAX_MESSAGE_BYTES, PROTOCOL_VERSION

__all__ = ["MAX_MESSAGE_BYTES", "PROTOCOL_VERSION"]
