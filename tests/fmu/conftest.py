"""Fixtures for the vehicle-FMU tests: both FMUs are built once per session via cosim.fmu.build."""
from __future__ import annotations

from pathlib import Path

import pytest

from cosim.fmu.build import build_fmu


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fmu")


@pytest.fixture(scope="session")
def truck_fmu(fmu_dir: Path) -> Path:
    """Path of a freshly built TractorSemitrailer.fmu (built from the working-tree sources)."""
    return build_fmu("TractorSemitrailer", fmu_dir)


@pytest.fixture(scope="session")
def noop_fmu(fmu_dir: Path) -> Path:
    """Path of a freshly built Noop.fmu."""
    return build_fmu("Noop", fmu_dir)
