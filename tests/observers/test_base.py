"""Observer registry, options, sigma points / weights, Cholesky, metrics, IMU conditioning."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.observers import ObserverInputs, available, create, create_all
from cosim.observers.imu import ImuConditioner, ImuOptions, imu_of_kinematics
from cosim.observers.metrics import (
    running_mean_abs_error,
    time_averaged_error,
    with_ratios,
)
from cosim.observers.readings import SensorGate
from cosim.observers.ukf import CholeskyError, cholesky_upper, sigma_points
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank()


def test_registry_lists_the_four_observers() -> None:
    names = available()
    assert {"open-loop-sp", "open-loop-dmtp", "ukf-dmtp-paper", "ukf-dmtp-full"} <= set(names)
    assert all(names.values())  # every one has a description


def test_create_rejects_unknown_names_and_options() -> None:
    with pytest.raises(ParameterError, match="observer.name"):
        create("kalman-magic", tank=TANK, fill=0.5)
    with pytest.raises(ParameterError, match=r"observer\.ukf-dmtp-full\.Qq"):
        create("ukf-dmtp-full", tank=TANK, fill=0.5, options={"Qq": 1.0})
    with pytest.raises(ParameterError, match="R"):
        create("ukf-dmtp-paper", tank=TANK, fill=0.5, options={"R": -1.0})


def test_model_params_override_the_defaults() -> None:
    obs = create("open-loop-dmtp", tank=TANK, fill=0.5, model_params={"dmtp": {"c1_1ps": 0.3}})
    assert obs.model.params.c1_1ps == 0.3
    with pytest.raises(ParameterError, match="dmtp.nonsense"):
        create("open-loop-dmtp", tank=TANK, fill=0.5, model_params={"dmtp": {"nonsense": 1.0}})


@pytest.mark.parametrize("n, kappa", [(2, 1.0), (4, 1.0), (4, 0.5), (6, 2.0), (2, 0.0)])
def test_ukf_weights_sum_to_one_and_follow_the_corrected_eq41(n: int, kappa: float) -> None:
    pts = sigma_points(n, kappa)
    assert pts.Wm.size == 2 * n + 1
    assert math.isclose(pts.Wm.sum(), 1.0, rel_tol=0, abs_tol=1e-15)
    assert math.isclose(pts.Wc.sum(), 1.0, rel_tol=0, abs_tol=1e-15)
    assert pts.Wm[0] == pytest.approx(kappa / (n + kappa), abs=1e-15)
    assert np.allclose(pts.Wm[1:], 1.0 / (2.0 * (n + kappa)), rtol=1e-15, atol=0)


def test_sigma_points_reproduce_mean_and_covariance() -> None:
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    P = A @ A.T + 0.1 * np.eye(4)
    x = rng.normal(size=4)
    pts = sigma_points(4, 1.0)
    S = pts.sigma_points(x, P)
    mean = pts.Wm @ S
    cov = (S - mean).T @ np.diag(pts.Wc) @ (S - mean)
    assert np.allclose(mean, x, atol=1e-13)
    assert np.allclose(cov, P, atol=1e-12)


def test_kappa_must_keep_the_spread_positive() -> None:
    with pytest.raises(ParameterError, match="kappa"):
        sigma_points(2, -2.0)


def test_cholesky_fails_loudly() -> None:
    U = cholesky_upper(np.array([[4.0, 1.0], [1.0, 3.0]]))
    assert np.allclose(U.T @ U, [[4.0, 1.0], [1.0, 3.0]])
    with pytest.raises(CholeskyError, match="not positive definite"):
        cholesky_upper(np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_running_mean_error_is_fig16g() -> None:
    est, tru = np.array([1.0, -1.0, 4.0]), np.array([0.0, 1.0, 1.0])
    assert np.allclose(running_mean_abs_error(est, tru), [1.0, 1.5, 2.0])
    assert time_averaged_error(est, tru) == 2.0
    r = with_ratios({"open-loop-sp": {"Mx_Nm": 4.0}, "ukf": {"Mx_Nm": 1.0}}, ("open-loop-sp",))
    assert r["ukf"]["Mx_Nm_ratio_to_open-loop-sp"] == 0.25


def test_imu_conditioning_reproduces_the_measured_specific_force() -> None:
    """Whatever the roll-angle estimate, Y'' is chosen so that the model feels exactly the
    measured lateral specific force in tank axes (with Z'' = 0)."""
    g = TANK.g_mps2
    cond = ImuConditioner(ImuOptions(leak_tau_s=2.0), g)
    rng = np.random.default_rng(0)
    cond.first(0.5, 0.1)
    for _ in range(200):
        ay_m, rate_m = rng.normal(1.0, 0.5), rng.normal(0.05, 0.03)
        u = cond.next(ay_m, rate_m, 0.01)
        f_y, _ = imu_of_kinematics(u[None, :], g)
        assert f_y[0] == pytest.approx(ay_m, abs=1e-12)


def test_imu_roll_angle_integrates_the_rate() -> None:
    g = TANK.g_mps2
    pure = ImuConditioner(ImuOptions(leak_tau_s=math.inf), g)
    leaky = ImuConditioner(ImuOptions(leak_tau_s=1.0), g)
    pure.first(0.0, 0.02)
    leaky.first(0.0, 0.02)
    for _ in range(1000):  # 10 s of a constant 0.02 rad/s
        up = pure.next(0.0, 0.02, 0.01)
        ul = leaky.next(0.0, 0.02, 0.01)
    assert up[2] == pytest.approx(0.2, rel=1e-12)
    assert ul[2] == pytest.approx(0.02 * 1.0 * (1 - math.exp(-10.0)), rel=1e-9)  # tau * rate
    assert up[3] == pytest.approx(0.02, rel=1e-6)  # filtered rate settled
    assert abs(up[4]) < 1e-6                       # and its derivative


def test_sensor_gate_holds_off_after_a_flag() -> None:
    gate = SensorGate(0.5)

    def inp(t: float, ok: bool) -> ObserverInputs:
        return ObserverInputs(t, 0.01, 0.0, 0.0, 0.1, ok)

    assert gate.reading(inp(0.0, True)) == 0.1
    assert gate.reading(inp(0.1, False)) is None
    assert gate.reading(inp(0.5, True)) is None
    assert gate.reading(inp(0.61, True)) == 0.1
    assert gate.reading(ObserverInputs(0.7, 0.01, 0.0, 0.0, None, True)) is None


def test_create_all_builds_a_scenario_section_side_by_side() -> None:
    section = {"model_params": {"dmtp": {"c1_1ps": 0.3}},
               "run": [{"name": "open-loop-dmtp"},
                       {"name": "ukf-dmtp-full", "label": "full-surface", "options": {"measurement": "surface"}},
                       {"name": "ukf-dmtp-full"}]}
    obs = create_all(section, tank=TANK, fill=0.5)
    assert list(obs) == ["open-loop-dmtp", "full-surface", "ukf-dmtp-full"]
    assert obs["open-loop-dmtp"].model.params.c1_1ps == 0.3
    assert obs["full-surface"].opt.measurement == "surface"
    inp = ObserverInputs(0.0, 0.01, 0.0, 0.0, 0.0, True)
    assert all(o.update(inp).theta_sp_rad == 0.0 for o in obs.values())
    with pytest.raises(ParameterError, match="label"):
        create_all({"run": [{"name": "open-loop-sp"}, {"name": "open-loop-sp"}]}, tank=TANK, fill=0.5)
