"""The sensing chain as a stage: fields, clock contract, saturation, frames, config errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError, SloshCosimError
from cosim.sensing import (
    READING_UNITS,
    SensingConfig,
    SensingStage,
    SensorReading,
    SurfaceLine,
    chain_error,
)


def _run(stage, tank, fill, angles_rad, rng, rate=100.0):
    return [stage.update(k / rate, SurfaceLine.level(tank, fill, a), rng) for k, a in enumerate(angles_rad)]


@pytest.mark.parametrize("use_images", [True, False])
def test_static_surface_reading(tank, rng, use_images):
    stage = SensingStage(SensingConfig(use_images=use_images, store_frames=use_images), tank, 0.5)
    theta = math.radians(7.0)
    readings = _run(stage, tank, 0.5, [theta] * 50, rng)
    r = readings[-1]
    assert r.quality_ok and not r.saturated and r.flags == ""
    assert r.theta_surf_true_rad == pytest.approx(theta)
    assert abs(r.theta_surf_measured_rad - theta) < math.radians(0.5)
    assert abs(r.theta_surf_smoothed_rad - theta) < math.radians(0.5)
    assert abs(r.theta_surf_rate_radps) < 0.05
    assert abs(r.mean_height_m - tank.b_m) < 0.01  # level at the rod above the bottom, 50 %
    if use_images:
        assert r.frame is not None and r.frame.shape == (120, 160) and r.frame.dtype == np.uint8
    else:
        assert r.frame is None


def test_reading_fields_and_units():
    names = [f.name for f in dataclasses.fields(SensorReading)]
    for f in ("theta_surf_true_rad", "theta_surf_measured_rad", "theta_surf_smoothed_rad",
              "theta_surf_rate_radps", "mean_height_m", "quality_ok", "saturated", "flags", "frame"):
        assert f in names
    assert set(READING_UNITS) == set(names) - {"frame"}


@pytest.mark.parametrize("use_images", [True, False])
def test_cdlc_like_slope_saturates_and_flags(tank, rng, use_images):
    """DESIGN section 3: ~23 deg at 50 % fill exceeds the +-20 deg board."""
    stage = SensingStage(SensingConfig(use_images=use_images), tank, 0.5)
    r = _run(stage, tank, 0.5, [math.radians(23.0)] * 3, rng)[-1]
    assert r.saturated and "saturated" in r.flags
    assert abs(r.theta_surf_measured_rad - math.radians(20.0)) < math.radians(0.2)
    assert r.theta_surf_true_rad == pytest.approx(math.radians(23.0))


def test_fill_outside_design_window_is_flagged(tank, rng):
    r = _run(SensingStage(SensingConfig(), tank, 0.3), tank, 0.3, [0.05], rng)[0]
    assert r.saturated and "outside design window" in r.flags


def test_rejected_frame_gives_nan_and_smoother_predicts(tank, rng):
    stage = SensingStage(SensingConfig(use_images=True), tank, 0.5)
    _run(stage, tank, 0.5, [0.1] * 20, rng)
    bad = stage.update(0.20, SurfaceLine(0.0, -5.0), rng)  # no surface in the tank
    assert not bad.quality_ok and math.isnan(bad.theta_surf_measured_rad)
    assert math.isfinite(bad.theta_surf_smoothed_rad)


def test_clock_contract(tank, rng):
    stage = SensingStage(SensingConfig(use_images=False), tank, 0.5)
    s = SurfaceLine.level(tank, 0.5, 0.0)
    stage.update(1.00, s, rng)
    stage.update(1.01, s, rng)
    stage.update(1.03, s, rng)  # a skipped period is allowed
    with pytest.raises(SloshCosimError, match="sensing stage"):
        stage.update(1.035, s, rng)  # off the 100 Hz grid
    with pytest.raises(SloshCosimError, match="sensing stage"):
        stage.update(1.02, s, rng)  # back in time


@pytest.mark.parametrize("field, value", [("rate_Hz", 3000.0), ("width_px", 8), ("noise_sigma", -1.0),
                                          ("meter_rate_Hz", 9000.0), ("smoother_poles_radps", (1.0, -5.0)),
                                          ("store_frames", True)])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ParameterError, match=field.split("_")[0]):
        SensingConfig(**{field: value, **({"use_images": False} if field == "store_frames" else {})})


def test_chain_error_over_a_sine_run(tank, rng):
    stage = SensingStage(SensingConfig(use_images=True), tank, 0.5)
    t = np.arange(300) / 100.0
    angles = math.radians(15.0) * np.sin(2 * math.pi * 0.5 * t)
    ce = chain_error(_run(stage, tank, 0.5, angles, rng))
    assert ce.n_samples == 300 and ce.n_usable == 300 and ce.n_rejected == 0
    assert ce.rms_measured_rad < math.radians(0.3)
    assert ce.max_abs_measured_rad < math.radians(0.5)
    assert ce.rms_smoothed_rad > ce.rms_measured_rad  # the smoother's lag shows in the error
