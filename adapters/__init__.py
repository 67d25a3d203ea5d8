"""Fluid backends behind one contract (:class:`cosim.contract.FluidAdapter`), registered by name.

Adding a backend touches one place: a module that calls :func:`cosim.adapters.registry.register`.
"""

from __future__ import annotations

from cosim.common.lazy import lazy_attributes

_WHERE = dict.fromkeys(("available", "create", "register"), "cosim.adapters.registry")
__all__ = sorted(_WHERE)

__getattr__ = lazy_attributes(__name__, _WHERE)  # loaded on first use: the CLI's parser imports none of it
