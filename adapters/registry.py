"""Name -> factory registry of fluid backends."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pydantic import BaseModel

from cosim.contract import FluidAdapter

_FACTORIES: dict[str, tuple[Callable[..., FluidAdapter], str, type[BaseModel]]] = {}
_CAPABILITIES: dict[str, frozenset[str]] = {}

_SURROGATES = ("dmtp", "tpsp", "sp", "linear-sp", "tp", "quasi-static", "rigid")
BUILTIN: dict[str, str] = {**dict.fromkeys(_SURROGATES, "cosim.adapters.surrogate"),
                           **dict.fromkeys(("external-files", "external-zmq"), "cosim.adapters.external"),
                           "openfoam": "cosim.adapters.openfoam"}
"""Built-in backend names -> the module that registers them, so that one backend's options are
validated without importing the others (the external ones load the solver protocols)."""


def register(name: str, description: str, options_model: type[BaseModel],
             capabilities: frozenset[str] | None = None
             ) -> Callable[[Callable[..., FluidAdapter]], Callable[..., FluidAdapter]]:
    """Decorator: register ``factory(options: dict, base_dir: Path) -> FluidAdapter`` under
    ``name``; ``options_model`` validates the scenario's backend options; ``capabilities``,
    when the backend's are fixed, let a scenario be checked against them before t = 0 (None:
    known only once the backend runs, e.g. what an external solver announces)."""

    def deco(factory: Callable[..., FluidAdapter]) -> Callable[..., FluidAdapter]:
        if name in _FACTORIES:
            raise ValueError(f"fluid backend {name!r} registered twice")
        _FACTORIES[name] = (factory, description, options_model)
        if capabilities is not None:
            _CAPABILITIES[name] = frozenset(capabilities)
        return factory

    return deco


def _load_builtin(name: str | None = None) -> None:
    """Import the module registering built-in backend ``name`` (None or a name that is not
    built in: all of them, so that an error lists every allowed name)."""
    import importlib

    from cosim.common import plugins

    if name is not None and name in _FACTORIES:
        return
    if name is not None and name not in BUILTIN and plugins.load("fluid", name):
        return  # an installed plugin's backend (cosim.common.plugins)
    for module in [BUILTIN[name]] if name in BUILTIN else sorted(set(BUILTIN.values())):
        importlib.import_module(module)  # importing needs no OpenFOAM and no solver running
    if name is None or name not in BUILTIN:
        plugins.load_all("fluid")  # so that an error lists every name


def available() -> dict[str, str]:
    """Registered backend names and one-line descriptions (plugins included, :mod:`cosim.common.plugins`)."""
    _load_builtin()
    return {k: d for k, (_, d, _) in sorted(_FACTORIES.items())}


def options_model(name: str) -> type[BaseModel]:
    """The pydantic model of backend ``name``'s options."""
    _load_builtin(name)
    if name not in _FACTORIES:
        raise ValueError(f"fluid.backend: got {name!r}; allowed: {sorted(_FACTORIES)}")
    return _FACTORIES[name][2]


def capabilities(name: str) -> frozenset[str] | None:
    """The fixed capabilities of backend ``name`` (``surface``, ``checkpoint``, ...), None when
    they are known only once it runs."""
    options_model(name)  # loads it, or says it does not exist
    return _CAPABILITIES.get(name)


def create(name: str, **kwargs: Any) -> FluidAdapter:
    """A new adapter of backend ``name`` (ValueError listing the allowed names otherwise)."""
    _load_builtin(name)
    if name not in _FACTORIES:
        raise ValueError(f"fluid.backend: got {name!r}; allowed: {sorted(_FACTORIES)}")
    return _FACTORIES[name][0](**kwargs)
