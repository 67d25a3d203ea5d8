"""What the float board sees of each sloshing mode: against the board's own reading and linear theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.pendulum.defaults import modes
from cosim.physics.modal import MAX_MODES
from cosim.physics.tank import EllipticalTank
from cosim.sensing.board_modes import (
    board_reading,
    board_slopes,
    mode2_blind_length_m,
    mode_angle_coefficients,
    physical_K,
    span_slopes,
)
from cosim.sensing.floatboard import BoardGeometry, FloatBoardSensor, ideal_board_reading
from cosim.sensing.surface import SurfacePolyline

TANK = EllipticalTank()


def _pulley_length(fill: float) -> float:
    return FloatBoardSensor(TANK, fill, BoardGeometry.for_tank(TANK)).board_length_m


@pytest.mark.parametrize("fill", [0.3, 0.5, 0.75, 0.9])
def test_a_plane_reads_its_own_slope(fill: float) -> None:
    """The modes' surfaces per unit angle add up to the tilted plane, so sum_n k_n = 1 for any
    board (to the truncation at MAX_MODES modes), and the full-width reading is mode 1's."""
    res = modes(TANK, fill, MAX_MODES)
    width = TANK.free_surface_width_m(fill)
    for L in (0.3 * width, _pulley_length(fill) if 0.5 <= fill <= 0.9 else 0.6 * width, width):
        assert span_slopes(res, L).sum() == pytest.approx(1.0, abs=2e-3)
    full = span_slopes(res, width)
    assert full[0] == pytest.approx(1.0, abs=0.04)
    assert np.all(np.abs(full[1:]) < 0.03)


def test_mode_angle_is_the_static_tilt() -> None:
    """sum_n theta c_n eta_n(y) = theta y over the free surface (each mode angle = surface angle at rest)."""
    res = modes(TANK, 0.5, MAX_MODES)
    c = mode_angle_coefficients(res)
    y = res.modes[0].surface_y_m
    plane = sum(ci * m.surface_shape for ci, m in zip(c, res.modes, strict=True))
    assert np.max(np.abs(plane - y)) < 0.03 * np.max(np.abs(y))


@pytest.mark.parametrize("fill", [0.5, 0.75])
def test_slopes_are_what_the_board_reads(fill: float) -> None:
    """k_n against the float board's own fit (ideal_board_reading: two-pass orthogonal least
    squares) on the surface c_n eta_n theta_n of a small-amplitude mode."""
    res = modes(TANK, fill, 3)
    L = _pulley_length(fill)
    k = board_slopes(TANK, fill, L, 3)
    c = mode_angle_coefficients(res)
    z0 = TANK.surface_offset_m(fill, 0.0)
    th = math.radians(0.5)
    for n in range(3):
        m = res.modes[n]
        surf = SurfacePolyline(m.surface_y_m, z0 + th * c[n] * m.surface_shape)
        read, _ = ideal_board_reading(surf, TANK, L)
        assert read == pytest.approx(k[n] * th, abs=2e-3 * th + 1e-7)


def test_physical_K_and_the_seed_board() -> None:
    """At 50 % the pulley board covers 0.6 of the width: it sees mode 1 steeper than it is
    (K < 1) and mode 2 with the opposite sign; K falls with fill (shorter board, more curvature)."""
    k50 = board_slopes(TANK, 0.5, _pulley_length(0.5), 2)
    assert 1.05 < k50[0] < 1.25 and -0.25 < k50[1] < -0.05
    Ks = [physical_K(TANK, f, _pulley_length(f)) for f in (0.5, 0.6, 0.75, 0.9)]
    assert all(0.6 < K < 1.0 for K in Ks)
    assert all(a > b for a, b in zip(Ks, Ks[1:], strict=False))


@pytest.mark.parametrize("fill", [0.5, 0.75, 0.9])
def test_mode2_blind_board(fill: float) -> None:
    L = mode2_blind_length_m(TANK, fill)
    width = TANK.free_surface_width_m(fill)
    assert 0.3 * width < L < width
    assert abs(board_slopes(TANK, fill, L, 2)[1]) < 1e-4
    assert abs(board_slopes(TANK, fill, 0.99 * L, 2)[1]) > 1e-4  # a real root, not a flat stretch


def test_board_reading_formula() -> None:
    k = np.array([1.1, -0.15])
    assert board_reading(k, np.array([0.1, 0.1]), 0.1) == pytest.approx(0.1)  # at rest: the surface angle
    assert board_reading(k, np.array([0.1, 0.0]), 0.0) == pytest.approx(0.11)


def test_board_length_is_checked() -> None:
    from cosim.common.errors import ParameterError

    with pytest.raises(ParameterError, match="board_length_m"):
        board_slopes(TANK, 0.5, 5.0)
