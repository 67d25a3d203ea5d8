"""Fluid backends behind one contract (:class:`cosim.stages.FluidAdapter`), registered by name.

Adding a backend touches one place: a module that calls :func:`adapters.registry.register`.
"""

from __future__ import annotations

from cosim.lazy import lazy_attributes

_WHERE = {"available": "adapters.registry", "create": "adapters.registry", "register": "adapters.registry"}
__all__ = sorted(_WHERE)

__getattr__ = lazy_attributes(__name__, _WHERE)  # loaded on first use: the CLI's parser imports none of it
