"""Fluid backends and observers from other packages, found through entry points.

A package adds them by declaring entry points (``pyproject.toml``)::

    [project.entry-points."slosh_cosim.fluids"]
    my-liquid = "my_package.fluid"          # the module that registers backend "my-liquid"

    [project.entry-points."slosh_cosim.observers"]
    my-observer = "my_package.observer"     # the module that registers observer "my-observer"

    [project.entry-points."slosh_cosim.manoeuvres"]
    my-manoeuvre = "my_package.manoeuvre"   # registers manoeuvre type "my-manoeuvre"

The entry point's name is the registered name; its value names the module that registers it
with the same decorators the built-in ones use (:func:`cosim.adapters.registry.register`,
:func:`cosim.observers.base.register`; manoeuvres: :func:`cosim.config.scenario.register_manoeuvre`).
Nothing is imported until a scenario names the plugin or a listing asks for all of them
(``slosh-cosim list``, the JSON Schema). A one-off observer class needs no package:
``name: my_module:MyObserver`` in a scenario (see :func:`import_object`).
``examples/slosh_example_plugin`` is a complete plugin package.
"""

from __future__ import annotations

import importlib
import re
from functools import lru_cache
from typing import Any

from cosim.common.errors import SloshCosimError

GROUPS = {"fluid": "slosh_cosim.fluids", "observer": "slosh_cosim.observers", "manoeuvre": "slosh_cosim.manoeuvres"}
OBJECT_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
"""``module:attribute``: a one-off object named in a scenario."""


class PluginError(SloshCosimError):
    """A plugin could not be loaded; the message names the entry point and its package."""


@lru_cache(maxsize=None)
def names(kind: str) -> dict[str, str]:
    """Entry-point name -> value (``module`` or ``module:attr``) of ``kind`` (``fluid``,
    ``observer``, ``manoeuvre``), from the installed packages' metadata (nothing imported)."""
    from importlib.metadata import entry_points

    return {ep.name: ep.value for ep in entry_points(group=GROUPS[kind])}


def load(kind: str, name: str) -> bool:
    """Import the module of plugin ``name`` of ``kind`` (it registers itself); False when no
    installed package declares that name."""
    value = names(kind).get(name)
    if value is None:
        return False
    module = value.split(":", 1)[0]
    try:
        importlib.import_module(module)
    except Exception as exc:
        raise PluginError(f"{kind} plugin {name!r}: its entry point {value!r} ({GROUPS[kind]}) does not import: "
                          f"{type(exc).__name__}: {exc}") from exc
    return True


def load_all(kind: str) -> None:
    """Import every plugin of ``kind`` (for listings and the JSON Schema)."""
    for name in names(kind):
        load(kind, name)


def import_object(spec: str, where: str) -> Any:
    """The object ``module:attribute`` names (a one-off observer class in a scenario)."""
    if not OBJECT_SPEC.match(spec):
        raise PluginError(f"{where}: {spec!r} is not module:attribute")
    module, attr = spec.split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise PluginError(f"{where}: cannot import {spec!r}: {exc}") from None
