"""Luenberger smoother of the float-board signal: a 2-state observer of (theta, theta_dot).

Model: a double integrator (default) or, optionally, an undamped oscillator at a known
sloshing frequency ``omega`` [rad/s]:

    d/dt [theta, theta_dot] = A [theta, theta_dot],   A = [[0, 1], [-omega^2, 0]],
    y = C x,  C = [1, 0]

Observer: ``xh' = A xh + L (y - C xh) = (A - L C) xh + L y``. With ``L = [l1, l2]`` the
characteristic polynomial of ``A - L C`` is ``s^2 + l1 s + (omega^2 + l2)``, so poles p1, p2
give ``l1 = -(p1 + p2)``, ``l2 = p1 p2 - omega^2`` (default poles -5, -5 rad/s, omega = 0:
l1 = 10 1/s, l2 = 25 1/s^2).

From y to theta-hat the transfer function is ``1 - (s^2 + omega^2) / ((s - p1)(s - p2))``:
unit DC gain; with omega = 0 no steady-state error for ramps, but a sinusoid at frequency w is
tracked with an error of ``w^2 / |(jw - p1)(jw - p2)|`` of its amplitude (27 % at the default
tank's first sloshing mode, 3.07 rad/s, with the default poles). Setting ``omega`` to the
sloshing frequency removes that error at that frequency.

Discretisation: exact for a measurement held constant over each sensor period T (zero-order
hold: the matrix exponential of the augmented system), so the discrete poles are exactly ``exp(p T)``. A missing
sample (NaN: the image pipeline rejected the frame) only propagates the model,
``xh <- expm(A T) xh``.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.common.errors import ParameterError, check_range
from cosim.common.linalg import expm
from cosim.common.state import Stateful


def check_poles(poles_radps: tuple[complex, complex]) -> np.ndarray:
    """The smoother's two poles as an array, or a ParameterError saying what is allowed."""
    p = np.asarray(poles_radps, dtype=complex)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ParameterError("smoother.poles_radps", poles_radps, "two finite poles [rad/s]")
    if np.any(p.real >= 0.0) or np.any(p.real < -1000.0):
        raise ParameterError("smoother.poles_radps", poles_radps, "-1000 <= Re(p) < 0 [rad/s] (stable)")
    conjugate = abs(p[0].imag + p[1].imag) <= 1e-9 * max(1.0, abs(p[0]))
    if not conjugate or (p[0].imag != 0 and abs(p[0].real - p[1].real) > 1e-9):
        raise ParameterError("smoother.poles_radps", poles_radps, "real poles or a complex-conjugate pair")
    return p


class LuenbergerSmoother(Stateful):
    """Smoothed theta_surf [rad] and its rate [rad/s] from samples every ``dt_s``.

    Call order: construct -> ``update(y)`` once per sensor period (``reset`` any time). The
    state starts at the first finite sample with zero rate (no start-up transient) unless
    ``reset`` set it.

    Args:
        poles_radps: the two observer poles [rad/s], real and negative, or a complex-conjugate
            pair with negative real part.
        dt_s: sensor period [s].
        omega_radps: frequency of the oscillator model [rad/s]; 0: double integrator.
    """

    C = np.array([[1.0, 0.0]])
    STATE = ("x",)

    def __init__(self, poles_radps: tuple[complex, complex] = (-5.0, -5.0), dt_s: float = 0.01,
                 omega_radps: float = 0.0) -> None:
        self.dt_s = check_range("smoother.dt_s", dt_s, gt=0.0, le=1.0, unit="s")
        self.omega_radps = check_range("smoother.omega_radps", omega_radps, ge=0.0, le=100.0, unit="rad/s")
        self.A = np.array([[0.0, 1.0], [-self.omega_radps**2, 0.0]])
        p = check_poles(poles_radps)
        self.poles_radps = p
        l1, l2 = float(-(p[0] + p[1]).real), float((p[0] * p[1]).real) - self.omega_radps**2
        self.L = np.array([[l1], [l2]])
        # zero-order hold: expm([[F, L], [0, 0]] T) = [[Ad, Bd], [0, 1]] with F = A - L C
        aug = np.zeros((3, 3))
        aug[:2, :2] = self.A - self.L @ self.C
        aug[:2, 2:] = self.L
        E = expm(aug * self.dt_s)
        self.Ad, self.Bd = E[:2, :2], E[:2, 2].copy()
        self.Ap = expm(self.A * self.dt_s)
        self.x: np.ndarray | None = None

    def reset(self, theta_rad: float = 0.0, rate_radps: float = 0.0) -> None:
        self.x = np.array([float(theta_rad), float(rate_radps)])

    def update(self, y_rad: float) -> tuple[float, float]:
        """Advance one period with the sample ``y_rad`` (NaN: missing); returns (theta, rate)."""
        finite = math.isfinite(y_rad)
        if self.x is None:
            if not finite:
                return math.nan, math.nan
            self.reset(y_rad)
        elif finite:
            self.x = self.Ad @ self.x + self.Bd * y_rad
        else:
            self.x = self.Ap @ self.x
        assert self.x is not None
        return float(self.x[0]), float(self.x[1])

    def predict(self) -> tuple[float, float]:
        """Advance one period without a sample."""
        return self.update(math.nan)

    @property
    def discrete_poles(self) -> np.ndarray:
        """Eigenvalues of the discrete observer matrix (= exp(p T))."""
        return np.linalg.eigvals(self.Ad)
