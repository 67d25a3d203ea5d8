"""K calibration (eq. 17) and the free-sloshing helper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.pendulum import make_model
from cosim.sensing import (
    SensingConfig,
    calibrate_K_from_model,
    free_sloshing_run,
    least_squares_K,
    rms_error_rad,
)


def test_least_squares_K_exact_and_skips_nan():
    s = np.sin(np.linspace(0, 10, 200))
    K, rms = least_squares_K(1.3 * s, s)
    assert K == pytest.approx(1.3, rel=1e-12) and rms < 1e-12
    s2 = s.copy()
    s2[::7] = np.nan
    K2, _ = least_squares_K(1.3 * s, s2)
    assert K2 == pytest.approx(1.3, rel=1e-12)


def test_least_squares_K_rejects_empty():
    with pytest.raises(ParameterError, match="least_squares_K"):
        least_squares_K(np.zeros(5), np.zeros(5))


def test_rms_error():
    assert rms_error_rad(np.zeros(4), np.array([1.0, -1.0, np.nan, 1.0])) == (1.0, 3)
    assert math.isnan(rms_error_rad(np.zeros(2), np.full(2, np.nan))[0])


def test_free_sloshing_release(tank, rng):
    m = make_model("linear-sp", tank, 0.5)
    run = free_sloshing_run(m, SensingConfig(use_images=False), a_y_mps2=1.5, duration_s=4.0, rng=rng)
    assert run.t_s.size == 401 and len(run.readings) == 401
    assert run.theta_model_rad[0] == pytest.approx(-1.5 / tank.g_mps2)  # linear SP static tilt
    assert np.ptp(run.theta_model_rad[200:]) > 0.1  # still sloshing after 2 s (1 % damping)


@pytest.mark.parametrize("use_images", [False, True])
def test_K_of_linear_sp_is_one(tank, rng, use_images):
    """The surface of a one-DOF model is the plane of its angle: K = 1 up to sensor error."""
    m = make_model("linear-sp", tank, 0.5)
    K, rms, _ = calibrate_K_from_model(m, SensingConfig(use_images=use_images), duration_s=5.0, rng=rng)
    assert abs(K - 1.0) < 0.01
    assert rms < math.radians(0.3)


def test_K_of_dmtp(tank, rng):
    """DMTP: the board sees the second mode too, so K departs from 1 and the residual grows."""
    m = make_model("dmtp", tank, 0.5)
    K, rms, _ = calibrate_K_from_model(m, SensingConfig(use_images=False), duration_s=10.0, rng=rng)
    assert 0.9 < K < 1.1
    assert rms < math.radians(1.0)


def test_K_of_a_memory_damped_linear_sp_is_one(tank, rng):
    """The free-sloshing run steps a memory-damped model with its intensities (the memory does
    damp it: it decays faster than without), and the surface of a one-DOF model is still the
    plane of its angle: K = 1 up to sensor error."""
    import dataclasses

    from cosim.pendulum.defaults import default_params

    p = default_params("linear-sp", tank, 0.5)
    mem = make_model("linear-sp", tank, 0.5, dataclasses.replace(p, km1_s=5.0, wm_radps=0.05, tm_s=2.0))
    cfg = SensingConfig(use_images=False)
    K, rms, run = calibrate_K_from_model(mem, cfg, duration_s=10.0, rng=rng)
    assert abs(K - 1.0) < 0.01 and rms < math.radians(0.3)
    plain = free_sloshing_run(make_model("linear-sp", tank, 0.5, p), cfg, duration_s=10.0, rng=rng)
    late = run.t_s > 7.0
    assert np.ptp(run.theta_model_rad[late]) < 0.8 * np.ptp(plain.theta_model_rad[late])
