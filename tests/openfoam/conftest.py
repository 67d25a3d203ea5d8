"""OpenFOAM tests: marked ``openfoam``; skipped with the reason when OpenFOAM is not usable,
except under ``CI=true``, where they run (and fail if OpenFOAM is missing)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from cosim.adapters.openfoam import openfoam_available

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    why = openfoam_available()
    ci = os.environ.get("CI", "").lower() == "true"
    for item in items:
        if HERE not in Path(str(item.fspath)).resolve().parents:
            continue
        item.add_marker(pytest.mark.openfoam)
        if why and not ci:
            item.add_marker(pytest.mark.skip(reason=f"OpenFOAM not usable: {why} (set CI=true to fail instead)"))
