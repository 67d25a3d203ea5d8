"""Name -> factory registry of fluid backends."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pydantic import BaseModel

from cosim.stages import FluidAdapter

_FACTORIES: dict[str, tuple[Callable[..., FluidAdapter], str, type[BaseModel]]] = {}


def register(name: str, description: str, options_model: type[BaseModel]
             ) -> Callable[[Callable[..., FluidAdapter]], Callable[..., FluidAdapter]]:
    """Decorator: register ``factory(options: dict, base_dir: Path) -> FluidAdapter`` under
    ``name``; ``options_model`` validates the scenario's backend options."""

    def deco(factory: Callable[..., FluidAdapter]) -> Callable[..., FluidAdapter]:
        if name in _FACTORIES:
            raise ValueError(f"fluid backend {name!r} registered twice")
        _FACTORIES[name] = (factory, description, options_model)
        return factory

    return deco


def _load_builtin() -> None:
    import adapters.external  # noqa: F401  (external solvers over files / ZeroMQ)
    import adapters.openfoam  # noqa: F401  (OpenFOAM interFoam; importing needs no OpenFOAM)
    import adapters.surrogate  # noqa: F401  (registers the in-process surrogates)


def available() -> dict[str, str]:
    """Registered backend names and one-line descriptions."""
    _load_builtin()
    return {k: d for k, (_, d, _) in sorted(_FACTORIES.items())}


def options_model(name: str) -> type[BaseModel]:
    """The pydantic model of backend ``name``'s options."""
    _load_builtin()
    if name not in _FACTORIES:
        raise ValueError(f"fluid.backend: got {name!r}; allowed: {sorted(_FACTORIES)}")
    return _FACTORIES[name][2]


def create(name: str, **kwargs: Any) -> FluidAdapter:
    """A new adapter of backend ``name`` (ValueError listing the allowed names otherwise)."""
    _load_builtin()
    if name not in _FACTORIES:
        raise ValueError(f"fluid.backend: got {name!r}; allowed: {sorted(_FACTORIES)}")
    return _FACTORIES[name][0](**kwargs)
