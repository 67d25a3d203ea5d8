"""Luenberger smoother: poles where configured, exact discretisation, stability, missing samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.sensing import LuenbergerSmoother


@pytest.mark.parametrize("omega", [0.0, 3.07])
@pytest.mark.parametrize("poles", [(-5.0, -5.0), (-3.0, -8.0), (-4.0 + 3.0j, -4.0 - 3.0j)])
def test_discrete_poles_are_exp_pT(poles, omega):
    dt = 0.01
    s = LuenbergerSmoother(poles, dt, omega)
    got = np.sort_complex(s.discrete_poles.astype(complex))
    want = np.sort_complex(np.exp(np.asarray(poles, complex) * dt))
    assert np.allclose(got, want, atol=1e-7)  # a double pole is only resolved to ~sqrt(eps)
    assert np.all(np.abs(got) < 1.0)


def _step_analytic(p1: float, p2: float, t: np.ndarray) -> np.ndarray:
    """Step response of (l1 s + l2) / ((s - p1)(s - p2)) from rest."""
    if p1 == p2:
        a = -p1
        return 1.0 - np.exp(-a * t) + a * t * np.exp(-a * t)
    l1, l2 = -(p1 + p2), p1 * p2
    c1 = (l1 * p1 + l2) / (p1 * (p1 - p2))
    c2 = (l1 * p2 + l2) / (p2 * (p2 - p1))
    return 1.0 + c1 * np.exp(p1 * t) + c2 * np.exp(p2 * t)


@pytest.mark.parametrize("poles", [(-5.0, -5.0), (-3.0, -8.0)])
def test_step_response_matches_continuous_observer(poles):
    dt = 0.01
    s = LuenbergerSmoother(poles, dt)
    s.reset(0.0)
    t = np.arange(1, 301) * dt
    y = np.array([s.update(1.0)[0] for _ in t])
    assert np.max(np.abs(y - _step_analytic(*poles, t))) < 1e-12


def test_default_time_constant():
    """Poles -5, -5: the tracking error of a step is (1 - 5 t) exp(-5 t), i.e. tau = 0.2 s."""
    s = LuenbergerSmoother(dt_s=0.01)
    s.reset(0.0)
    t = np.arange(1, 201) * 0.01
    err = 1.0 - np.array([s.update(1.0)[0] for _ in t])
    assert np.allclose(err, (1.0 - 5.0 * t) * np.exp(-5.0 * t), atol=1e-12)
    assert abs(err[99]) < 5 * math.exp(-5.0)  # after 5 tau


def test_stable_under_noise_and_tracks_ramp(rng):
    s = LuenbergerSmoother(dt_s=0.01)
    t = np.arange(3000) * 0.01
    y = 0.2 * t + 0.01 * rng.standard_normal(t.size)
    out = np.array([s.update(v) for v in y])
    assert np.all(np.isfinite(out))
    assert abs(out[-500:, 0] - 0.2 * t[-500:]).mean() < 0.005  # type-2 observer: no ramp lag
    assert abs(out[-500:, 1].mean() - 0.2) < 0.01


def test_missing_sample_predicts():
    s = LuenbergerSmoother(dt_s=0.01)
    s.reset(1.0, 0.5)
    th, rate = s.update(math.nan)
    assert th == pytest.approx(1.005) and rate == pytest.approx(0.5)


def test_first_sample_initialises_and_nan_before_it():
    s = LuenbergerSmoother()
    assert math.isnan(s.update(math.nan)[0])
    assert s.update(0.3) == (0.3, 0.0)


@pytest.mark.parametrize("poles", [(1.0, -5.0), (0.0, -1.0), (-1 + 1j, -2 - 1j)])
def test_bad_poles_rejected(poles):
    with pytest.raises(ParameterError, match="smoother.poles_radps"):
        LuenbergerSmoother(poles)


def _sine_tracking_error(omega_model: float, w: float = 3.07) -> float:
    """Steady-state |error| / amplitude for a sinusoid at w [rad/s], default poles."""
    s = LuenbergerSmoother(dt_s=0.01, omega_radps=omega_model)
    t = np.arange(2000) * 0.01
    y = np.sin(w * t)
    out = np.array([s.update(v)[0] for v in y])
    return float(np.max(np.abs(out[-600:] - y[-600:])))


def test_lag_at_the_sloshing_frequency():
    """Double integrator: error w^2 / |(jw + 5)^2| = 27 % at the first mode (3.07 rad/s);
    the oscillator model at that frequency removes all but the sample-and-hold error."""
    w = 3.07
    assert _sine_tracking_error(0.0, w) == pytest.approx(w**2 / (w**2 + 25.0), rel=0.08)
    assert _sine_tracking_error(w, w) < 0.025
