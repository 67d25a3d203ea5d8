"""A small unscented Kalman filter for the observers: the seed's sigma points (eq. 36), its
corrected weights (eq. 41), and the predict / update of eqs. (37)-(51), in a few NumPy
expressions per step.

The same algorithm as filterpy's ``UnscentedKalmanFilter`` with ``JulierSigmaPoints`` (the
reference it is tested against to 1e-9, ``tests/observers/test_ukf.py``), without its general
machinery: the sigma points go through the process and measurement maps in one batched call
each (the DMTP sigma points are one C call), and nothing is copied or logged per step.
As in filterpy 2.0, :meth:`UKF.update` uses sigma points redrawn from the prior mean and
covariance (not the propagated ones). Covariances are symmetrised after every step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cosim.errors import ParameterError


class CholeskyError(ArithmeticError):
    """A covariance lost positive definiteness (the filter is broken: fail loudly)."""


def cholesky_upper(A: np.ndarray) -> np.ndarray:
    """Upper factor U with ``U.T @ U = A`` of the symmetrised ``A`` (the rows of U are the
    columns of the lower factor L of eq. 35).

    Raises CholeskyError naming the matrix when ``A`` is not positive definite.
    """
    S = 0.5 * (A + A.T)
    try:
        L = np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        L = None
    if L is None or not np.all(np.isfinite(L)):
        raise CholeskyError(f"Cholesky factorisation failed (eq. 35): matrix not positive definite; "
                            f"eigenvalues {np.linalg.eigvalsh(S)!r}, matrix {S.tolist()!r}")
    return L.T


class SigmaPoints:
    """The seed's 2N + 1 sigma points (eq. 36) and weights (eq. 41, corrected, DESIGN
    section 4): ``kappa / (N + kappa)`` for i = 0 and ``1 / (2 (N + kappa))`` otherwise.

    Attributes:
        n: state dimension N; kappa: spread; Wm, Wc: mean and covariance weights (equal).
    """

    def __init__(self, n: int, kappa: float) -> None:
        if not n + kappa > 0.0:
            raise ParameterError("kappa", kappa, f"N + kappa > 0 (N = {n})")
        self.n = n
        self.kappa = float(kappa)
        self.Wm = np.full(2 * n + 1, 0.5 / (n + kappa))
        self.Wm[0] = kappa / (n + kappa)
        self.Wc = self.Wm.copy()

    def sigma_points(self, x: np.ndarray, P: np.ndarray) -> np.ndarray:
        """Sigma points (2N + 1, N): z_0 = x, z_i = x + sqrt(N + kappa) L_i, z_N+i = x - ..."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.n:
            raise ValueError(f"expected size(x) {self.n}, but size is {x.size}")
        U = cholesky_upper((self.n + self.kappa) * np.atleast_2d(P))
        return np.vstack([x, x + U, x - U])


def sigma_points(n: int, kappa: float) -> SigmaPoints:
    """The seed's sigma points for an N = ``n`` state (see :class:`SigmaPoints`)."""
    return SigmaPoints(n, kappa)


BatchMap = Callable[[np.ndarray], np.ndarray]


class UKF:
    """Unscented Kalman filter with additive noises and batched maps.

    Args:
        points: the sigma points and weights.
        fx_batch: ``fx_batch(sigmas (2N+1, N), dt [s]) -> (2N+1, N)``, the process map.
        hx_batch: ``hx_batch(sigmas (2N+1, N)) -> (2N+1, M)``, the measurement map.

    Attributes (read and set between steps): ``x`` (N,), ``P`` (N, N), ``Q`` (N, N) additive
    process noise of the next :meth:`predict`; after an :meth:`update` with a measurement:
    ``y`` innovation (M,), ``S`` its covariance (M, M), ``K`` the gain (N, M).
    """

    def __init__(self, points: SigmaPoints, fx_batch: Callable[[np.ndarray, float], np.ndarray],
                 hx_batch: BatchMap) -> None:
        n = points.n
        self.points = points
        self.fx_batch = fx_batch
        self.hx_batch = hx_batch
        self.Wm = points.Wm
        self.Wc = points.Wc
        self.x = np.zeros(n)
        self.P = np.eye(n)
        self.Q = np.zeros((n, n))
        self.sigmas_f = np.zeros((2 * n + 1, n))
        self.y = np.zeros(0)
        self.S = np.zeros((0, 0))
        self.K = np.zeros((n, 0))

    def predict(self, dt: float) -> None:
        """Eqs. (35)-(41): the sigma points of (x, P) through the process map, plus Q."""
        sf = np.asarray(self.fx_batch(self.points.sigma_points(self.x, self.P), dt), dtype=float)
        x = self.Wm @ sf
        d = sf - x
        P = (d.T * self.Wc) @ d + self.Q
        self.x = x
        self.P = 0.5 * (P + P.T)
        self.sigmas_f = self.points.sigma_points(self.x, self.P)

    def update(self, z: np.ndarray | None, R: np.ndarray) -> None:
        """Eqs. (42)-(51) with additive measurement noise ``R`` (M, M); None: no measurement
        (the prior is kept)."""
        if z is None:
            return
        sh = np.atleast_2d(np.asarray(self.hx_batch(self.sigmas_f), dtype=float))
        if sh.shape[0] != self.sigmas_f.shape[0]:
            sh = sh.T
        zp = self.Wm @ sh
        dz = sh - zp
        Wdz = dz.T * self.Wc
        S = Wdz @ dz + R
        Pxz = Wdz @ (self.sigmas_f - self.x)  # (M, N): eq. (48) transposed
        K = np.linalg.solve(S, Pxz).T if S.shape[0] > 1 else Pxz.T / S[0, 0]
        y = np.asarray(z, dtype=float).reshape(-1) - zp
        self.x = self.x + K @ y
        P = self.P - K @ S @ K.T
        self.P = 0.5 * (P + P.T)
        self.y, self.S, self.K = y, S, K
