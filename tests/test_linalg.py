"""cosim.common.linalg (the run path's expm and generalised eigh) against SciPy."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from cosim.common.linalg import eigh_generalised, expm


@pytest.mark.parametrize("scale", [1e-4, 0.01, 1.0, 30.0])
def test_expm_equals_scipy(scale: float) -> None:
    """Norms from far below to far above the run path's (which stay below ~1: 10 ms steps).
    (Beyond ~100 the squarings amplify round-off by the problem's own conditioning, and two
    correct implementations differ there by ~1e-11 relative.)"""
    rng = np.random.default_rng(int(scale * 1000) % 97)
    for n in (1, 2, 3, 6, 10):
        A = scale * rng.normal(size=(n, n)) / n
        ref = scipy.linalg.expm(A)
        np.testing.assert_allclose(expm(A), ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())


def test_expm_of_the_run_paths_systems() -> None:
    """A damped oscillator's ZOH augmentation at 10 ms (what the smoother, the IMU's filter
    and the modal liquid discretise) and the exact exponential of a rotation."""
    w, z, dt = 2 * np.pi * 2.0, 0.7071, 0.01
    M = np.zeros((3, 3))
    M[:2, :2] = np.array([[0.0, 1.0], [-w * w, -2 * z * w]]) * dt
    M[:2, 2] = np.array([0.0, w * w]) * dt
    np.testing.assert_allclose(expm(M), scipy.linalg.expm(M), rtol=1e-13, atol=1e-16)
    t = 0.3
    np.testing.assert_allclose(expm(np.array([[0.0, -t], [t, 0.0]])),
                               [[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]], atol=1e-15)


def test_generalised_eigh_equals_scipy() -> None:
    rng = np.random.default_rng(5)
    for n in (2, 3, 5):
        A, B = rng.normal(size=(n, n)), rng.normal(size=(n, n))
        K, M = A @ A.T, B @ B.T + n * np.eye(n)
        lam, V = eigh_generalised(K, M)
        lam_ref, V_ref = scipy.linalg.eigh(K, M)
        np.testing.assert_allclose(lam, lam_ref, rtol=1e-12)
        np.testing.assert_allclose(np.abs(V), np.abs(V_ref), rtol=1e-9, atol=1e-12)  # up to sign
        np.testing.assert_allclose(V.T @ M @ V, np.eye(n), atol=1e-12)
        np.testing.assert_allclose(K @ V, M @ V * lam, rtol=1e-10, atol=1e-10)
