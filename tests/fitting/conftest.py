"""Small surrogate datasets for the fitting workflow (no CFD needed)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from cosim.dataset.generate import generate_dataset
from cosim.dataset.store import Dataset, load_dataset
from cosim.pendulum.defaults import default_params, scaled_params
from cosim.pendulum.params import DMTPParams
from cosim.physics.tank import EllipticalTank

TRUTH_FREQUENCY_SCALE = 1.08
TRUTH_DAMPING_SCALE = 4.0


def truth_params() -> DMTPParams:
    """The generating DMTP: the 50 % default with frequencies x1.08 and dampings x4, its fixed
    mass placed as a fit places it (at the liquid's rest c.g.: inside the search space)."""
    base = default_params("dmtp", EllipticalTank(), 0.5)
    p = scaled_params(base, TRUTH_FREQUENCY_SCALE, TRUTH_DAMPING_SCALE)
    assert isinstance(p, DMTPParams)
    return dataclasses.replace(p, z0_m=None)


def write_spec(path: Path, body: str) -> Path:
    path.write_text(body)
    return path


@pytest.fixture(scope="session")
def truth_dataset(tmp_path_factory: pytest.TempPathFactory) -> Dataset:
    """Steps of 1, 3, 5 m/s^2 at fill 0.5 from a DMTP that is NOT the linear-theory default
    (:func:`truth_params`), plus two sines, 8 s at 50 Hz."""
    return dmtp_dataset(tmp_path_factory.mktemp("truth"), "truth_dmtp", truth_params(), [1, 3, 5], [4, 2])


def dmtp_dataset(d: Path, name: str, params: DMTPParams, steps_mps2: list[float], periods_s: list[float]) -> Dataset:
    """A dataset ``d/<name>.h5`` at fill 0.5 of the 1.24 x 0.90 m tank from the DMTP ``params``:
    steps of ``steps_mps2`` and sines of 2 m/s^2 at ``periods_s``, 8 s at 50 Hz."""
    given = {k: v for k, v in params.as_dict().items() if v is not None}
    spec = write_spec(d / f"{name}.yaml", f"""
name: {name}
tank: {{a_m: 1.24, b_m: 0.90, length_m: 11.0}}
fills: [0.5]
rate_Hz: 50
excitation:
  - {{type: step, amplitudes_mps2: {json.dumps(steps_mps2)}, duration_s: 8}}
  - {{type: sine, amplitudes_mps2: [2], periods_s: {json.dumps(periods_s)}, duration_s: 8, min_periods: 1}}
fluid: {{backend: dmtp, params: {json.dumps(given)}}}
""")
    generate_dataset(spec, d / f"{name}.h5", n_workers=1, progress=False)
    return load_dataset(d / f"{name}.h5")
