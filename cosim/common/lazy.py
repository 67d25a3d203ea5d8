"""Package attributes loaded on first use (PEP 562 module ``__getattr__``).

A package lists which of its public names live in which module; importing the package then
imports none of them, so that e.g. building the CLI's parser or reading a scenario does not
load OpenCV, filterpy or the solver protocols. ``from package import name`` and
``package.name`` work as before.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_attributes(package: str, where: Mapping[str, str]) -> Callable[[str], Any]:
    """The ``__getattr__`` of ``package``: ``where`` maps each name to its module's full name."""

    def __getattr__(name: str) -> Any:
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where[name]), name)
        setattr(sys.modules[package], name, value)  # later look-ups skip this function
        return value

    return __getattr__
