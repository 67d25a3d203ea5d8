"""Image pipeline on CFD free surfaces: it reads what the ideal board reads.

The polylines are OpenFOAM alpha = 0.5 iso-lines of the default tank (30 mm cells) under a
resonant lateral sine, a lateral step and a roll sine, shipped in ``tests/data`` (see
``tests/data/README_cfd_surfaces.md``), so no OpenFOAM is needed. They are curved (mode 2,
wall run-up), and in the resonant sine often broken (overturning crests, spray): those frames
must be rejected (NaN), the others must agree with
:func:`cosim.sensing.floatboard.ideal_board_reading` of the same polyline.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.sensing import SensingConfig, SensingStage, SurfacePolyline, ideal_board_reading

DATA = Path(__file__).resolve().parents[1] / "data"


def _polylines(fill: float) -> list[SurfacePolyline]:
    with np.load(DATA / f"cfd_surfaces_f{round(100 * fill):02d}.npz") as d:
        y, z, start = d["y_m"].astype(float), d["z_m"].astype(float), d["start"]
    return [SurfacePolyline(y[i:j], z[i:j]) for i, j in zip(start[:-1], start[1:], strict=True)]


def _errors_deg(tank, fill: float, noise_sigma: float) -> np.ndarray:
    """Pipeline minus ideal board angle [deg] per polyline; NaN where the frame was rejected."""
    stage = SensingStage(SensingConfig(use_images=True, noise_sigma=noise_sigma), tank, fill)
    rng = np.random.default_rng(7)
    L, err = stage.board_length_m, []
    for s in _polylines(fill):
        ideal, _ = ideal_board_reading(s, tank, L)
        res = stage.pipeline.process(stage.renderer.render(s, rng), L, stage.z_band_m)
        assert res.quality_ok == math.isfinite(res.theta_rad), res
        err.append(math.degrees(res.theta_rad - ideal))
    return np.array(err)


@pytest.mark.parametrize("fill", [0.5, 0.75])
@pytest.mark.parametrize("noise_sigma", [4.0, 0.0], ids=["noise", "clean"])
def test_cfd_surfaces_read_as_the_ideal_board(tank, fill, noise_sigma):
    err = _errors_deg(tank, fill, noise_sigma)
    ok = np.isfinite(err)
    assert ok.sum() >= 0.6 * err.size  # the step and roll cases are intact surfaces
    assert math.sqrt(np.mean(err[ok] ** 2)) <= 0.3
    assert np.abs(err[ok]).max() < 1.5  # no accepted frame carries a wrong number


def test_broken_cfd_surfaces_are_rejected(tank):
    """The resonant sine overturns the surface: most of its late frames must be NaN."""
    err = _errors_deg(tank, 0.5, 4.0)
    with np.load(DATA / "cfd_surfaces_f50.npz") as d:
        sine = (d["case"] == list(d["cases"]).index("sine")) & (d["t_s"] > 2.5)
    assert np.isnan(err[sine]).mean() > 0.8
