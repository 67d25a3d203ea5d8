"""OpenFOAM (interFoam) fluid backend, registered as ``openfoam`` (see README.md here).

Importing this package registers the backend (:mod:`cosim.adapters.registry`); it needs no
OpenFOAM installation until a case is started.
"""

from pathlib import Path
from typing import Any

from cosim.adapters.openfoam.adapter import (
    OpenFOAMFluid,
    OpenFOAMOptions,
    openfoam_available,
    openfoam_env,
)
from cosim.adapters.registry import register

__all__ = ["OpenFOAMFluid", "OpenFOAMOptions", "openfoam_available", "openfoam_env"]


@register("openfoam", "OpenFOAM interFoam, 2-D section, one live solver process in lockstep", OpenFOAMOptions,
          OpenFOAMFluid.capabilities)
def _make(options: dict[str, Any] | None = None, base_dir: Path | None = None) -> OpenFOAMFluid:
    return OpenFOAMFluid(options, base_dir)
