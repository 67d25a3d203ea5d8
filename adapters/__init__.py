"""Fluid backends behind one contract (:class:`cosim.stages.FluidAdapter`), registered by name.

Adding a backend touches one place: a module that calls :func:`adapters.registry.register`.
"""

from adapters.registry import available, create, register

__all__ = ["available", "create", "register"]
