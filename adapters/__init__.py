"""Fluid backends behind one contract (:class:`cosim.stages.FluidAdapter`), registered by name.

Adding a backend touches one place: a module that calls :func:`adapters.registry.register`.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {"available": "adapters.registry", "create": "adapters.registry", "register": "adapters.registry"}
__all__ = sorted(_WHERE)

def __getattr__(name: str) -> Any:
    # loaded on first use, so that building the CLI's parser imports none of it
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value

