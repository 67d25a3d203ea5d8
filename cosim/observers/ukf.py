"""A small unscented Kalman filter for the observers: the seed's sigma points (eq. 36), its
corrected weights (eq. 41), and the predict / update of eqs. (37)-(51), compiled, with a NumPy
twin.

The same algorithm as filterpy's ``UnscentedKalmanFilter`` with ``JulierSigmaPoints`` (the
reference both paths are tested against to 1e-9, ``tests/observers/test_ukf.py``), without its
general machinery: the sigma points go through the process and measurement maps in one
batched call each (the DMTP sigma points are one C call), and the filter's own arithmetic
(Cholesky, sigma points, moments, gain) is compiled (``_filters.c``, built on first use like the
pendulum kernels), with this module's NumPy expressions as the fallback.
As in filterpy 2.0, :meth:`UKF.update` uses sigma points redrawn from the prior mean and
covariance (not the propagated ones). Covariances are symmetrised after every step.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.common.errors import ParameterError
from cosim.common.state import Stateful
from cosim.observers.compiled import MAX_MEASUREMENT, MAX_STATE, clib, dp

if TYPE_CHECKING:
    from cosim.pendulum.kernels import Stepper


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


class UKF(Stateful):
    """Unscented Kalman filter with additive noises and batched maps.

    Args:
        points: the sigma points and weights.
        fx_batch: ``fx_batch(sigmas (2N+1, N), dt [s]) -> (2N+1, N)``, the process map.
        hx_batch: ``hx_batch(sigmas (2N+1, N)) -> (2N+1, M)``, the measurement map.
        dim_z: M, the measurement size.
        native: use the compiled steps (``_filters.c``) when available; False: the NumPy path.

    Attributes (read, set or changed in place between steps): ``x`` (N,), ``P`` (N, N),
    ``Q`` (N, N) additive process noise of the next :meth:`predict`; after an :meth:`update`
    with a measurement: ``y`` innovation (M,), ``S`` its covariance (M, M), ``K`` the gain
    (N, M). The maps get the filter's own sigma-point buffer: they must not keep it.
    """

    STATE = ("_x", "_P", "_Q", "sigmas_f", "y", "S", "K")
    BUFFERS = STATE  # the compiled steps point at them

    def __init__(self, points: SigmaPoints, fx_batch: Callable[[np.ndarray, float], np.ndarray],
                 hx_batch: BatchMap, dim_z: int = 1, native: bool = True) -> None:
        n = points.n
        self.points = points
        self.fx_batch = fx_batch
        self.hx_batch = hx_batch
        self.Wm = points.Wm
        self.Wc = points.Wc
        self._x = np.zeros(n)
        self._P = np.eye(n)
        self._Q = np.zeros((n, n))
        self.sigmas_f = np.zeros((2 * n + 1, n))
        self.y = np.zeros(dim_z)
        self.S = np.zeros((dim_z, dim_z))
        self.K = np.zeros((n, dim_z))
        lib = clib() if native and n <= MAX_STATE and dim_z <= MAX_MEASUREMENT else None
        self.native = lib is not None
        if lib is not None:
            self._lib = lib
            self._sig = np.zeros((2 * n + 1, n))
            self._sf = np.zeros((2 * n + 1, n))
            self._h = np.zeros((2 * n + 1, dim_z))
            self._z = np.zeros(dim_z)
            self._R = np.zeros((dim_z, dim_z))
            ptr = {k: getattr(self, k).ctypes.data_as(dp) for k in ("_x", "_P", "_Q", "_sig", "_sf", "_h", "_z",
                                                                      "_R", "y", "S", "K", "Wm", "sigmas_f")}
            c = float(n + points.kappa)
            self._sigma_args = (n, c, ptr["_x"], ptr["_P"], ptr["_sig"])
            self._finish_args = (n, c, ptr["Wm"], ptr["_sf"], ptr["_Q"], ptr["_x"], ptr["_P"], ptr["sigmas_f"])
            self._update_args = (n, dim_z, ptr["Wm"], ptr["sigmas_f"], ptr["_h"], ptr["_z"], ptr["_R"], ptr["_x"],
                                 ptr["_P"], ptr["y"], ptr["S"], ptr["K"])

    def buffer_pointers(self) -> tuple[Any, ...]:
        """Pointers to the compiled path's buffers, for a compiled caller that runs whole
        updates itself (``paper_ukf_step``): x, P, Q, sigma points, propagated points, redrawn
        points, innovation, its covariance, the gain."""
        return tuple(getattr(self, k).ctypes.data_as(dp) for k in ("_x", "_P", "_Q", "_sig", "_sf", "sigmas_f",
                                                                     "y", "S", "K"))

    def model_pointers(self, model: Stepper, loads: Stepper) -> tuple[Any, ...] | None:
        """What a compiled whole update (``paper_ukf_step``, ``full_ukf_step``) needs besides
        :meth:`buffer_pointers`: the sigma weights, ``model``'s kernel step and parameters, the
        ``loads`` stepper's kernel eval and parameters (kernels by address); None unless this
        filter and both kernels are compiled and ``model`` has no memory damping (whose intensities
        only :meth:`cosim.pendulum.kernels.Stepper.step` updates)."""
        if not (self.native and model.kernels.native and loads.kernels.native) or model.has_memory:
            return None
        step = ctypes.cast(model.kernels._c_step, ctypes.c_void_p).value
        evaluate = ctypes.cast(loads.kernels._c_eval, ctypes.c_void_p).value
        return (self.Wm.ctypes.data_as(dp), step, model.p.ctypes.data_as(dp), evaluate, loads.p.ctypes.data_as(dp))

    def raise_status(self, status: int) -> None:
        """Raise what :meth:`predict` / :meth:`update` raise for the status of a compiled whole
        update (``paper_ukf_step``, ``full_ukf_step``: 10 / 20 / 30 for eqs. 35 / 40 / 47, plus
        the step's own status)."""
        scaled = lambda: (self.points.n + self.points.kappa) * self._P  # noqa: E731
        what, matrix = {1: ("eq. 35, prior", scaled), 2: ("eq. 40, predicted covariance", scaled),
                        3: ("eq. 47, innovation covariance", lambda: self.S)}[status // 10]
        self._check(status % 10, what, matrix)
        raise CholeskyError(f"UKF {what}: compiled step status {status}")

    # the state and covariances live in buffers the compiled path points at: assignments copy
    @property
    def x(self) -> np.ndarray:
        return self._x

    @x.setter
    def x(self, value: np.ndarray) -> None:
        self._x[...] = value

    @property
    def P(self) -> np.ndarray:
        return self._P

    @P.setter
    def P(self, value: np.ndarray) -> None:
        self._P[...] = value

    @property
    def Q(self) -> np.ndarray:
        return self._Q

    @Q.setter
    def Q(self, value: np.ndarray) -> None:
        self._Q[...] = value

    def _check(self, status: int, what: str, matrix: Callable[[], np.ndarray]) -> None:
        if status == 1:
            cholesky_upper(matrix())  # raises the CholeskyError that names the matrix
            raise CholeskyError(f"Cholesky factorisation failed ({what}): matrix {matrix().tolist()!r}")
        if status != 0:
            raise CholeskyError(f"UKF {what}: non-finite state {self._x.tolist()!r}")

    def predict(self, dt: float) -> None:
        """Eqs. (35)-(41): the sigma points of (x, P) through the process map, plus Q."""
        if not self.native:
            return self._predict_numpy(dt)
        lib = self._lib
        scaled = lambda: (self.points.n + self.points.kappa) * self._P  # noqa: E731
        self._check(lib.ukf_sigma(*self._sigma_args), "eq. 35, prior", scaled)
        self._sf[...] = self.fx_batch(self._sig, dt)
        self._check(lib.ukf_predict_finish(*self._finish_args), "eq. 40, predicted covariance", scaled)
        return None

    def update(self, z: np.ndarray | None, R: np.ndarray) -> None:
        """Eqs. (42)-(51) with additive measurement noise ``R`` (M, M); None: no measurement
        (the prior is kept)."""
        if z is None:
            return
        if not self.native:
            return self._update_numpy(z, R)
        self._h[...] = np.reshape(self.hx_batch(self.sigmas_f), self._h.shape)
        self._z[...] = np.reshape(z, self._z.shape)
        self._R[...] = R
        self._check(self._lib.ukf_update(*self._update_args), "eq. 47, innovation covariance", lambda: self.S)
        return None

    # --- the NumPy path (same algorithm, same order of operations) ----------------------
    def _predict_numpy(self, dt: float) -> None:
        sf = np.asarray(self.fx_batch(self.points.sigma_points(self._x, self._P), dt), dtype=float)
        x = self.Wm @ sf
        d = sf - x
        P = (d.T * self.Wc) @ d + self._Q
        self._x[...] = x
        self._P[...] = 0.5 * (P + P.T)
        self.sigmas_f = self.points.sigma_points(self._x, self._P)

    def _update_numpy(self, z: np.ndarray, R: np.ndarray) -> None:
        sh = np.reshape(np.asarray(self.hx_batch(self.sigmas_f), dtype=float), (self.sigmas_f.shape[0], -1))
        zp = self.Wm @ sh
        dz = sh - zp
        Wdz = dz.T * self.Wc
        S = Wdz @ dz + R
        Pxz = Wdz @ (self.sigmas_f - self._x)  # (M, N): eq. (48) transposed
        K = np.linalg.solve(S, Pxz).T
        y = np.asarray(z, dtype=float).reshape(-1) - zp
        self._x[...] = self._x + K @ y
        P = self._P - K @ S @ K.T
        self._P[...] = 0.5 * (P + P.T)
        self.y, self.S, self.K = y, S, K
