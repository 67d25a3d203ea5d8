"""Shared fixtures of the sensing tests."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.physics.tank import EllipticalTank


@pytest.fixture(scope="session")
def tank() -> EllipticalTank:
    return EllipticalTank()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20231108)
