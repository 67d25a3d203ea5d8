"""What the float board sees of each lateral sloshing mode (linear theory).

The board spans only part of the free surface, so it reads more than the surface's mean
slope of a curved mode, and some of every higher mode. With the liquid's linear lateral modes
(:func:`cosim.physics.modal.lateral_modes`: surface shapes ``eta_n(y)`` over the full free-surface
width, L2-orthogonal there):

- **Mode angle.** A static tilt of the surface by a small angle ``theta`` is the plane
  ``theta y = sum_n theta c_n eta_n(y)`` with ``c_n = int y eta_n dy / int eta_n^2 dy`` (full
  width). So ``theta_n``, the *angle of mode n*, is the amplitude ``theta_n c_n eta_n(y)``;
  under a steady specific force every mode angle equals the surface angle, and the mode's
  equivalent pendulum (modal mass, ``g / omega_n^2``, hinge height) swings by ``theta_n``.
- **Board-span slope.** The board (centred on the rod, y = 0, length ``L``) reads the
  least-squares slope of the surface over ``|y| <= L/2``; per unit mode angle that is
  ``k_n = c_n int_{-L/2}^{L/2} y eta_n dy / (L^3 / 12)``. Over the full width ``k_1 ~ 0.99``
  and ``k_n ~ 0`` for n > 1; the sum over all modes is 1 for any board (a plane reads its own
  slope). Default tank at 50 % with the pulley's board (0.6 of the width): ``k_1 = 1.130``,
  ``k_2 = -0.136``.
- **Board reading** of a liquid whose first N modes have angles ``theta_n`` and whose higher
  modes follow the quasi-static surface angle ``theta_qs``:
  ``theta_board = sum_{n <= N} k_n theta_n + (1 - sum_{n <= N} k_n) theta_qs``.
- **Physical K** (seed eq. 17, ``theta_1 = K theta_board`` for a liquid in its first mode):
  ``K = 1 / k_1`` (0.885 at 50 %, 0.77 at 90 % with the pulley's board).
- **A board blind to mode 2**: ``k_2(L)`` changes sign at one length per fill
  (:func:`mode2_blind_length_m`), where the second mode is filtered out (the seed sizes the
  board "to filter out the 3rd mode and higher", counting the symmetric mode).

Lengths [m], angles [rad], tank axes (y left, z up), small-amplitude linear theory.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from cosim.common.errors import ParameterError
from cosim.physics.modal import MAX_MODES, ModalResult
from cosim.physics.tank import EllipticalTank


def _modes(tank: EllipticalTank, fill: float) -> ModalResult:
    from cosim.pendulum.defaults import modes

    return modes(tank, fill, MAX_MODES)


def mode_angle_coefficients(result: ModalResult) -> np.ndarray:
    """``c_n`` (n_modes,): surface elevation per unit mode angle is ``c_n eta_n(y)`` [m/rad]."""
    out = []
    for m in result.modes:
        y, eta = m.surface_y_m, m.surface_shape
        out.append(np.trapezoid(y * eta, y) / np.trapezoid(eta * eta, y))
    return np.array(out)


def span_slopes(result: ModalResult, board_length_m: float, n_points: int = 2001) -> np.ndarray:
    """``k_n`` (n_modes,) [-]: least-squares slope over ``|y| <= L/2`` of each mode's surface per
    unit mode angle (module docstring)."""
    width = float(result.modes[0].surface_y_m[-1] - result.modes[0].surface_y_m[0])
    if not 0.0 < board_length_m <= width * (1.0 + 1e-9):
        raise ParameterError("board_length_m", board_length_m, f"0 < L <= free-surface width {width:.4f} m")
    half = 0.5 * board_length_m
    yy = np.linspace(-half, half, n_points)
    den = np.trapezoid(yy * yy, yy)
    c = mode_angle_coefficients(result)
    return np.array([ci * np.trapezoid(yy * np.interp(yy, m.surface_y_m, m.surface_shape), yy) / den
                     for ci, m in zip(c, result.modes, strict=True)])


@lru_cache(maxsize=256)
def _board_slopes(tank: EllipticalTank, fill: float, board_length_m: float) -> tuple[float, ...]:
    return tuple(float(v) for v in span_slopes(_modes(tank, fill), board_length_m))


def board_slopes(tank: EllipticalTank, fill: float, board_length_m: float, n_modes: int = MAX_MODES) -> np.ndarray:
    """``k_1..k_n`` of ``tank`` at ``fill`` for a board of ``board_length_m`` (cached)."""
    if not 1 <= n_modes <= MAX_MODES:
        raise ParameterError("n_modes", n_modes, f"1..{MAX_MODES}")
    return np.array(_board_slopes(tank, float(fill), float(board_length_m))[:n_modes])


def physical_K(tank: EllipticalTank, fill: float, board_length_m: float) -> float:
    """Seed eq. (17)'s K from linear theory: first-mode angle per board angle, ``1 / k_1``."""
    return 1.0 / float(board_slopes(tank, fill, board_length_m, 1)[0])


@lru_cache(maxsize=64)
def mode2_blind_length_m(tank: EllipticalTank, fill: float) -> float:
    """Board length [m] at which the second lateral mode gives no board slope (``k_2 = 0``).

    ``k_2`` is negative for boards shorter than this (the pulley's 0.6 of the width at 50 %)
    and positive just above it; the root is searched between 30 % and 99 % of the width.
    """
    res = _modes(tank, fill)
    width = float(res.modes[0].surface_y_m[-1] - res.modes[0].surface_y_m[0])

    def k2(L: float) -> float:
        return float(span_slopes(res, L)[1])

    lo, hi = 0.3 * width, 0.99 * width
    grid = np.linspace(lo, hi, 40)
    vals = [k2(L) for L in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa == 0.0:
            return float(a)
        if fa * fb < 0.0:
            from scipy.optimize import brentq

            return float(brentq(k2, a, b, xtol=1e-6))
    raise ParameterError("board (mode-2 blind)", fill, f"a fill where k_2 changes sign between {lo:.3f} and "
                                                       f"{hi:.3f} m (k_2 there: {min(vals):.3g}..{max(vals):.3g})")


def board_reading(k: np.ndarray, theta_modes: np.ndarray, theta_qs: float | np.ndarray) -> np.ndarray | float:
    """Linear board reading [rad] of mode angles ``theta_modes`` (..., N) with the higher modes
    at the quasi-static angle ``theta_qs`` (module docstring)."""
    k = np.asarray(k, float)
    return np.asarray(theta_modes, float) @ k + (1.0 - float(k.sum())) * np.asarray(theta_qs, float)


__all__ = ["board_reading", "board_slopes", "mode2_blind_length_m", "mode_angle_coefficients", "physical_K",
           "span_slopes"]
