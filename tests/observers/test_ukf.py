"""The observers' UKF (cosim.observers.ukf) against filterpy's UnscentedKalmanFilter with
Julier sigma points, the reference implementation: the same nonlinear problem, step by step."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import JulierSigmaPoints, UnscentedKalmanFilter

from cosim.observers.ukf import UKF, CholeskyError, sigma_points


def _fx(x: np.ndarray, dt: float) -> np.ndarray:
    """A damped nonlinear pendulum pair (angles, rates), one explicit step."""
    n = x.shape[-1] // 2
    q, w = x[..., :n], x[..., n:]
    acc = -9.0 * np.sin(q) - 0.3 * w + 0.5 * np.roll(q, 1, axis=-1)
    return np.concatenate([q + dt * w, w + dt * acc], axis=-1)


def _hx(x: np.ndarray, m: int) -> np.ndarray:
    """m nonlinear readings of the state."""
    rows = [np.arctan2(np.sin(x[..., 0]) + 0.2 * x[..., 1], np.cos(x[..., 0])),
            x[..., 0] * x[..., -1] + 0.1 * x[..., 1] ** 2, np.sin(x[..., 1] - x[..., 0])]
    return np.stack(rows[:m], axis=-1)


@pytest.mark.parametrize("native", [True, False], ids=["compiled", "numpy"])
@pytest.mark.parametrize("n, m, kappa", [(2, 1, 1.0), (4, 1, 1.0), (4, 2, 0.5), (6, 2, 2.0), (6, 3, 1.0)])
def test_equals_filterpy_ukf(n: int, m: int, kappa: float, native: bool) -> None:
    rng = np.random.default_rng(n + m)
    dt = 0.01
    A = rng.normal(size=(n, n))
    P0 = 1e-2 * (A @ A.T) + 1e-3 * np.eye(n)
    x0 = 0.3 * rng.normal(size=n)
    Q = 1e-5 * np.eye(n)
    R = np.diag(np.full(m, 1e-3))

    ref = UnscentedKalmanFilter(dim_x=n, dim_z=m, dt=dt, hx=lambda s: _hx(s, m), fx=_fx,
                                points=JulierSigmaPoints(n, kappa=kappa))
    ref.x, ref.P, ref.Q = x0.copy(), P0.copy(), Q.copy()
    ours = UKF(sigma_points(n, kappa), _fx, lambda S: _hx(S, m), dim_z=m, native=native)
    if native and not ours.native:
        pytest.skip("no C compiler: the compiled UKF is unavailable (NumPy path tested)")
    ours.x, ours.P, ours.Q = x0.copy(), P0.copy(), Q.copy()

    truth = x0 + 0.05
    for k in range(300):
        truth = _fx(truth, dt)
        z = None if k % 9 == 4 else _hx(truth, m) + rng.normal(0.0, 0.03, size=m)
        ref.predict()
        ref.P = 0.5 * (ref.P + ref.P.T)
        ours.predict(dt)
        assert np.allclose(ours.x, ref.x, rtol=1e-9, atol=1e-12), k
        assert np.allclose(ours.P, ref.P, rtol=1e-9, atol=1e-14), k
        ref.update(z, R=R)
        ref.P = 0.5 * (ref.P + ref.P.T)
        ours.update(z, R)
        assert np.allclose(ours.x, ref.x, rtol=1e-9, atol=1e-12), k
        assert np.allclose(ours.P, ref.P, rtol=1e-9, atol=1e-14), k
        if z is not None:
            assert np.allclose(ours.y, ref.y, rtol=1e-9, atol=1e-12), k
    assert np.abs(ours.x - x0).max() > 0.05  # the state moved: the comparison is not trivial


@pytest.mark.parametrize("native", [True, False], ids=["compiled", "numpy"])
def test_a_broken_covariance_fails_loudly(native: bool) -> None:
    ukf = UKF(sigma_points(2, 1.0), _fx, lambda S: _hx(S, 1), native=native)
    ukf.P = np.array([[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(CholeskyError, match="not positive definite"):
        ukf.predict(0.01)
