"""Calibration of K in ``theta = K theta_surf`` (seed eq. 17) and the chain's accuracy.

``theta`` is the angle of the linearised SP the controller uses; ``theta_surf`` the sensor's
reading. K is the least-squares gain over a free-sloshing run (release from a static tilt),
recorded with the same sensor configuration that will be used on line.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.common.errors import ParameterError, check_range
from cosim.sensing.config import SensingConfig
from cosim.sensing.stage import SensingStage, SensorReading
from cosim.sensing.surface import surface_from_model


def least_squares_K(theta_model: np.ndarray, theta_surf_measured: np.ndarray) -> tuple[float, float]:
    """Least-squares K of ``theta_model ~ K theta_surf_measured`` (seed eq. 17).

    Samples where either value is NaN (rejected frames) are skipped.

    Returns:
        (K [-], RMS residual [rad] of ``theta_model - K theta_surf_measured``).
    """
    a, b = np.asarray(theta_model, float), np.asarray(theta_surf_measured, float)
    if a.shape != b.shape or a.ndim != 1:
        raise ParameterError("least_squares_K", (a.shape, b.shape), "two 1-D arrays of equal length")
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    den = float(b @ b)
    if a.size < 2 or den <= 1e-16:
        raise ParameterError("least_squares_K.theta_surf_measured", f"{a.size} valid samples, sum of squares {den:g}",
                             ">= 2 finite samples with a non-zero signal")
    K = float(a @ b) / den
    return K, float(np.sqrt(np.mean((a - K * b) ** 2)))


def rms_error_rad(theta_true: np.ndarray, theta_measured: np.ndarray) -> tuple[float, int]:
    """RMS of ``measured - true`` [rad] over the samples where both are finite, and their count
    (NaN, 0 when none)."""
    a, b = np.asarray(theta_true, float), np.asarray(theta_measured, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if not ok.any():
        return math.nan, 0
    return float(np.sqrt(np.mean((b[ok] - a[ok]) ** 2))), int(ok.sum())


@dataclass(frozen=True)
class ChainError:
    """Accuracy of the sensing chain over a run.

    Attributes:
        rms_measured_rad: RMS of measured - true over usable samples (quality ok, not saturated).
        rms_smoothed_rad: the same for the smoothed signal (includes the smoother's lag).
        max_abs_measured_rad: largest |measured - true| over usable samples.
        n_samples, n_usable, n_rejected, n_saturated: sample counts.
    """

    rms_measured_rad: float
    rms_smoothed_rad: float
    max_abs_measured_rad: float
    n_samples: int
    n_usable: int
    n_rejected: int
    n_saturated: int


def chain_error(readings: Sequence[SensorReading]) -> ChainError:
    """RMS error of measured (and smoothed) vs true theta_surf over a run of readings."""
    true = np.array([r.theta_surf_true_rad for r in readings], float)
    meas = np.array([r.theta_surf_measured_rad for r in readings], float)
    smo = np.array([r.theta_surf_smoothed_rad for r in readings], float)
    usable = np.array([r.quality_ok and not r.saturated for r in readings], bool)
    rm, n = rms_error_rad(true[usable], meas[usable])
    rs, _ = rms_error_rad(true[usable], smo[usable])
    err = np.abs(meas[usable] - true[usable])
    return ChainError(rm, rs, float(np.nanmax(err)) if n else math.nan, len(readings), n,
                      int(sum(not r.quality_ok for r in readings)), int(sum(r.saturated for r in readings)))


@dataclass(frozen=True)
class FreeSloshingRun:
    """A free-sloshing run recorded through the sensing chain.

    Attributes:
        t_s: sample times [s]; theta_model_rad: the model angle to calibrate against [rad];
        readings: the stage's readings at the same times.
    """

    t_s: np.ndarray
    theta_model_rad: np.ndarray
    readings: tuple[SensorReading, ...]

    @property
    def theta_surf_true_rad(self) -> np.ndarray:
        return np.array([r.theta_surf_true_rad for r in self.readings])

    @property
    def theta_surf_measured_rad(self) -> np.ndarray:
        return np.array([r.theta_surf_measured_rad for r in self.readings])


def free_sloshing_run(model, config: SensingConfig, *, a_y_mps2: float = 1.5, duration_s: float = 20.0,
                      rng: np.random.Generator | None = None,
                      theta_of: Callable[[Any, np.ndarray, np.ndarray], float] | None = None,
                      nsub: int = 4) -> FreeSloshingRun:
    """Release ``model`` from its static tilt under a lateral acceleration and record it.

    The liquid starts at the static state under ``u = [a_y, 0, 0, 0, 0]`` and sloshes freely
    with ``u = 0`` (the acceleration steps to zero at t = 0). At every sensor period the
    surface built from the state (:func:`surface_from_model`) goes through a
    :class:`SensingStage` with ``config``; the model angle is ``theta_of(model, x, u)``
    (default: ``model.surface_angle``; pass e.g. a DMTP -> linearised-SP fusion).
    """
    check_range("free_sloshing_run.a_y_mps2", a_y_mps2, ge=-9.81, le=9.81, unit="m/s^2")
    check_range("free_sloshing_run.duration_s", duration_s, gt=0.0, le=600.0, unit="s")
    from cosim.pendulum.models import PendulumModel

    theta_of = theta_of or (lambda m, x, u: float(m.surface_angle(x, u)))
    stage = SensingStage(config, model.tank, model.fill)
    dt = 1.0 / config.rate_Hz
    u = np.zeros(5)
    x = model.static_state(np.array([a_y_mps2, 0.0, 0.0, 0.0, 0.0]))
    # a memory damping's intensities live in a stepper (the others step as they always did)
    stepper = model.stepper(x[None, :]) if isinstance(model, PendulumModel) and model.params.has_memory else None
    n = round(duration_s * config.rate_Hz) + 1
    t = np.arange(n) * dt
    theta = np.empty(n)
    readings = []
    for k in range(n):
        theta[k] = theta_of(model, x, u)
        readings.append(stage.update(float(t[k]), surface_from_model(model, x, u), rng))
        if stepper is not None:
            stepper.step(u, None, dt, nsub, with_loads=False)
            x = stepper.x[0].copy()
        else:
            x = model.step(x, u, dt, nsub=nsub)
    return FreeSloshingRun(t, theta, tuple(readings))


def calibrate_K_from_model(model, config: SensingConfig, **run_options) -> tuple[float, float, FreeSloshingRun]:
    """K and its RMS residual [rad] from a :func:`free_sloshing_run` of ``model``."""
    run = free_sloshing_run(model, config, **run_options)
    usable = np.array([r.quality_ok and not r.saturated for r in run.readings])
    meas = np.where(usable, run.theta_surf_measured_rad, np.nan)
    K, rms = least_squares_K(run.theta_model_rad, meas)
    return K, rms, run
