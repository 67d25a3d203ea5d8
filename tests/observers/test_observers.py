"""Observers against references: a Kalman filter on a linear problem, the open-loop model,
the truth with zero noise and matched models, flagged sensor samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.observers import ObserverInputs, create
from cosim.observers import harness as H
from cosim.observers.base import model_params_for
from cosim.observers.ukf_full import white_accel_Q
from cosim.pendulum import make_model
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank()
FILL = 0.5


def stream(n: int, dt: float = 0.01, seed: int = 0, flag_every: int = 0, surf: bool = True) -> list[ObserverInputs]:
    """Noisy IMU-like inputs and a float-board reading; every ``flag_every``-th one flagged."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t = k * dt
        ay = 1.2 * math.sin(2 * math.pi * 0.3 * t) + rng.normal(0, 0.0316)
        rate = 0.04 * math.cos(2 * math.pi * 0.3 * t) + rng.normal(0, 0.0316)
        th = -0.1 * math.sin(2 * math.pi * 0.45 * t) + rng.normal(0, 0.005)
        ok = not (flag_every and k % flag_every == flag_every - 1)
        out.append(ObserverInputs(t, dt, ay, rate, th if surf else None, ok))
    return out


def test_ukf_on_a_linear_model_equals_the_kalman_filter() -> None:
    """ukf-dmtp-full run on the linearised SP (affine RK4 map, linear h): the UKF's mean and
    covariance must equal a Kalman filter's on the same problem, step by step."""
    q, R, P0a, P0r = 1e-3, 1e-4, 1e-3, 1e-2
    obs = create("ukf-dmtp-full", tank=TANK, fill=FILL, options={
        "model": "linear-sp", "q": [q], "R": R, "reading": "smoothed", "smoother_poles": None, "holdoff_s": 0.0,
        "P0_angle": P0a, "P0_rate": P0r, "kappa": 2.0})
    model = obs.model
    x, P = np.zeros(2), np.diag([P0a, P0r])
    H_ = np.array([[1.0, 0.0]])
    used = 0
    for k, inp in enumerate(stream(600, flag_every=7)):
        obs.update(inp)
        if k == 0:
            continue  # the first update only initialises
        u0, u1, dt = obs.track.u_prev, obs.track.u, inp.dt_s
        b = model.step(np.zeros(2), u0, dt, u1)
        F = np.column_stack([model.step(e, u0, dt, u1) - b for e in np.eye(2)])
        x = F @ x + b
        P = F @ P @ F.T + white_accel_Q((q,), dt)
        if inp.sensor_ok:
            S = H_ @ P @ H_.T + R
            G = P @ H_.T / S
            x = x + (G * (inp.theta_surf_rad - H_ @ x)).ravel()
            P = P - G @ S @ G.T
            used += 1
        assert np.allclose(obs.ukf.x, x, rtol=1e-9, atol=1e-13), k
        assert np.allclose(obs.ukf.P, P, rtol=1e-8, atol=1e-16), k
    assert 400 < used < 599  # both branches exercised


def test_paper_ukf_without_sensor_is_the_open_loop_dmtp() -> None:
    """With no float-board readings and a vanishing spread, the process model (32)
    (decompose g1 -> DMTP step -> fuse g2, nominal state carried) is the open-loop DMTP."""
    ukf = create("ukf-dmtp-paper", tank=TANK, fill=FILL, options={"Q": 1e-16, "P0": 1e-16})
    ol = create("open-loop-dmtp", tank=TANK, fill=FILL)
    for inp in stream(800, surf=False):
        a, b = ukf.update(inp), ol.update(inp)
        assert a.theta_sp_rad == pytest.approx(b.theta_sp_rad, abs=1e-12)
        assert a.extra["theta1_rad"] == pytest.approx(b.extra["theta1_rad"], abs=1e-12)
        assert np.allclose(a.loads, b.loads, rtol=1e-9, atol=1e-6)
    assert abs(b.theta_sp_rad) > 0.01  # it moved


@pytest.mark.parametrize("name", ["ukf-dmtp-paper", "ukf-dmtp-full"])
def test_flagged_samples_are_not_used_and_the_variance_grows(name: str) -> None:
    obs = create(name, tank=TANK, fill=FILL)
    s = stream(300)
    for inp in s[:200]:
        obs.update(inp)
    p_ok = obs.update(s[200]).extra["P"]
    for inp in s[201:260]:
        e = obs.update(ObserverInputs(inp.t_s, inp.dt_s, inp.imu_ay_mps2, inp.imu_roll_rate_radps,
                                      math.radians(20.0), False))
        assert e.extra["sensor_used"] == 0.0
        assert np.all(np.isfinite(e.loads))
    assert e.extra["P"] > p_ok


def _zero_noise_case() -> tuple[H.Excitation, object, dict]:
    """Matched models, no roll (the IMU conditioning is then exact), no flags."""
    mp = H.damped_model_params(TANK, FILL, 0.05)
    truth = make_model("dmtp", TANK, FILL, model_params_for("dmtp", TANK, FILL, mp))
    exc = H.cdlc_excitation(H.ManoeuvreOptions(duration_s=12.0, peak_ay_mps2=1.0,
                                               roll_gain_rad_per_mps2=0.0, roll_arm_m=0.0))
    return exc, truth, mp


def test_zero_noise_matched_models_estimate_equals_truth() -> None:
    exc, truth, mp = _zero_noise_case()
    tr = H.simulate_truth(truth, exc)
    meas = H.make_measurements(exc, tr, TANK.g_mps2,
                               H.MeasurementOptions(imu_ay_var=0.0, imu_rate_var=0.0, sensor_noise_deg=0.0))
    assert meas.sensor_ok.all()
    runs = H.run_observers({"ol": ("open-loop-dmtp", {}),
                            "full": ("ukf-dmtp-full", {"measurement": "surface", "reading": "smoothed"})},
                           TANK, FILL, exc, meas, mp)
    th = H.truth_theta_sp(truth, tr)
    assert np.max(np.abs(th)) > 0.2
    # the open-loop DMTP is the truth model with the same inputs: identical to round-off
    assert np.max(np.abs(runs["ol"].theta_sp_rad - th)) < 1e-12
    assert np.allclose(runs["ol"].extra["Mx_model"], tr.loads[:, 2], rtol=1e-10, atol=1e-6)
    # the full-state UKF (its h and its smoother model exact here): equal up to the
    # unscented-transform bias of the nonlinear maps, O(P) ~ 1e-7 rad^2 x curvature
    full = runs["full"]
    assert np.max(np.abs(full.theta_sp_rad - th)) < 1e-5


def test_zero_noise_bias_of_the_full_ukf_vanishes_with_its_spread() -> None:
    """The residual above is the sigma-point bias, not a modelling error: it shrinks with
    the process noise and the initial spread."""
    exc, truth, mp = _zero_noise_case()
    tr = H.simulate_truth(truth, exc)
    meas = H.make_measurements(exc, tr, TANK.g_mps2,
                               H.MeasurementOptions(imu_ay_var=0.0, imu_rate_var=0.0, sensor_noise_deg=0.0))
    th = H.truth_theta_sp(truth, tr)
    small = {"measurement": "surface", "reading": "smoothed", "q": [1e-6, 1e-6], "R": 1e-11, "P0_angle": 1e-10,
             "P0_rate": 1e-10}
    runs = H.run_observers({"wide": ("ukf-dmtp-full", {"measurement": "surface", "reading": "smoothed"}),
                            "small": ("ukf-dmtp-full", small)}, TANK, FILL, exc, meas, mp)
    e_wide = np.max(np.abs(runs["wide"].theta_sp_rad - th))
    e_small = np.max(np.abs(runs["small"].theta_sp_rad - th))
    assert e_small < e_wide / 10
    assert e_small < 1e-7
    # and then the whole DMTP state (angles 0.1-0.3 rad, rates ~1 rad/s) is the truth's
    for j, key in enumerate(("theta1_rad", "theta2_rad", "theta1_rate_radps", "theta2_rate_radps")):
        assert np.max(np.abs(runs["small"].extra[key] - tr.x[:, j])) < 1e-6, key
