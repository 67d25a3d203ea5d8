"""Float-board mechanics (eq. 16), pulley board length, level meter, saturation and flags."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.physics.tank import SMALL_TANK
from cosim.sensing import BoardGeometry, FloatBoardSensor, LevelMeter
from cosim.sensing.floatboard import max_board_length_m

RANGE = math.radians(20.0)


def test_eq16_round_trip_is_exact():
    g = BoardGeometry()
    th = np.linspace(-RANGE, RANGE, 2001)
    x = g.x_from_theta(th)
    assert np.max(np.abs(g.theta_from_x(x) - th)) < 1e-13
    assert np.max(np.abs(g.x_from_theta(g.theta_from_x(x)) - x)) < 1e-13


def test_eq16_is_the_law_of_cosines():
    g = BoardGeometry()
    th = math.radians(13.0)
    x = float(g.x_from_theta(th))
    assert math.isclose(math.acos((g.r_m**2 + x**2 - g.l_m**2) / (2 * g.r_m * x)) - math.pi / 2, th, abs_tol=1e-14)
    # the triangle closes: lower float (0, 0), hinge on the -y half of the board at
    # -r (cos th, sin th), upper float (0, x)
    assert math.isclose(math.hypot(g.r_m * math.cos(th), x + g.r_m * math.sin(th)), g.l_m, rel_tol=1e-14)


def test_x_positive_monotone_and_well_conditioned():
    g = BoardGeometry()
    th = np.linspace(-RANGE, RANGE, 401)
    x = g.x_from_theta(th)
    assert x.min() > 0.06  # above the meter's 0.3 mm / 0.5 % knee
    assert np.all(np.diff(x) < 0)
    dxdth = np.abs(np.gradient(x, th))
    worst_deg = math.degrees(np.max(0.005 * x / dxdth))
    assert worst_deg < 0.2  # 0.5 % of x is worth less than 0.2 deg anywhere in range


def test_bad_geometry_names_the_field():
    with pytest.raises(ParameterError, match="board.l_m"):
        BoardGeometry(r_m=0.3, l_m=0.3)
    with pytest.raises(ParameterError, match="board.range_rad"):
        BoardGeometry(range_rad=math.radians(40.0))


@pytest.mark.parametrize("tank_name", ["default", "small"])
def test_board_length_pulley_law(tank, tank_name):
    t = tank if tank_name == "default" else SMALL_TANK
    g = BoardGeometry.for_tank(t)
    assert g.board_length_m(t, 0.5) >= 0.5 * t.free_surface_width_m(0.5)  # seed 5.1: >= half the width
    for fill in np.linspace(0.5, 0.9, 17):
        L = g.board_length_m(t, float(fill))
        assert 2 * g.r_m < L <= max_board_length_m(t, float(fill), g.range_rad) + 1e-12  # stays on the surface
    assert g.board_length_m(t, 0.3) == g.board_length_m(t, 0.5)  # pulley at its stop
    assert g.board_length_m(t, 0.95) == g.board_length_m(t, 0.9)


def test_quantisation_error_bound():
    m = LevelMeter()
    x = np.linspace(0.0005, 0.5, 20001)
    err = np.array([m.read(v) - v for v in x])
    bound = np.array([m.bound_m(v) for v in x])
    assert np.all(np.abs(err) <= bound * (1 + 1e-9))
    assert np.max(np.abs(err) / bound) > 0.95  # the bound is reached, not just respected
    assert np.max(np.abs(err[x < 0.05])) > 0.29e-3  # 0.3 mm floor below the knee


def test_uniform_error_bound(rng):
    m = LevelMeter(error_model="uniform")
    x = rng.uniform(0.01, 0.3, 5000)
    err = np.array([m.read(v, rng) - v for v in x])
    assert np.all(np.abs(err) <= np.array([m.bound_m(v) for v in x]))
    assert abs(err.mean()) < 1e-4


def test_meter_error_propagates_to_bounded_angle_error(tank):
    s = FloatBoardSensor(tank, 0.5)
    g, m = s.geometry, s.meter
    for th in np.linspace(-0.95 * RANGE, 0.95 * RANGE, 301):
        r = s.measure(float(th), 0.0)
        x = float(g.x_from_theta(th))
        dxdth = abs(float(g.x_from_theta(th + 1e-6) - g.x_from_theta(th - 1e-6)) / 2e-6)
        assert abs(r.theta_rad - th) <= 1.05 * m.bound_m(x) / dxdth
        assert not r.saturated
        assert abs(r.mean_height_m - tank.b_m) <= m.bound_m(tank.b_m)


@pytest.mark.parametrize("deg", [23.0, -23.0, 45.0])
def test_out_of_range_angle_saturates_and_flags(tank, deg):
    r = FloatBoardSensor(tank, 0.5).measure(math.radians(deg), 0.0)
    assert r.saturated and "saturated" in r.flags
    assert abs(abs(r.theta_rad) - RANGE) < math.radians(0.2)
    assert math.copysign(1.0, r.theta_rad) == math.copysign(1.0, deg)


@pytest.mark.parametrize("fill", [0.3, 0.95])
def test_fill_outside_design_window_flags(tank, fill):
    r = FloatBoardSensor(tank, fill).measure(0.05, 0.0)
    assert r.saturated and "outside design window" in r.flags


def test_no_surface_gives_nan_not_a_number(tank):
    r = FloatBoardSensor(tank, 0.5).measure(math.nan, math.nan)
    assert math.isnan(r.theta_rad) and "no surface" in r.flags


def test_meter_config_errors():
    with pytest.raises(ParameterError, match="meter.rate_Hz"):
        LevelMeter(rate_Hz=5000.0)
    with pytest.raises(ParameterError, match="meter.error_model"):
        LevelMeter(error_model="gauss")


def test_the_compiled_ideal_reading_of_a_polyline_equals_sampling_and_fitting_bit_for_bit():
    """ideal_board_reading's one compiled call (the polyline at the board span, then the fit)
    against SurfacePolyline.z_at + fit_board_line on random polylines: wider and narrower than
    the span (extrapolated ends), nodes on span points, a missing point."""
    from cosim.sensing.compiled import clib
    from cosim.sensing.floatboard import _board_span, fit_board_line, ideal_board_reading
    from cosim.sensing.surface import SurfacePolyline

    if clib() is None:
        pytest.skip("no C compiler: the compiled path is unavailable")
    rng = np.random.default_rng(0)
    for trial in range(400):
        m = int(rng.integers(2, 200))
        y = np.unique([np.sort(rng.uniform(-1.3, 1.3, m)), np.linspace(-0.8, 0.8, m),
                       np.linspace(-0.744, 0.744, m), np.sort(rng.uniform(-0.9, 0.2, m))][trial % 4])
        if y.size < 2:
            continue
        z = 0.2 * np.sin(3 * y + rng.uniform()) + rng.normal(0, 0.01, y.size)
        if trial % 7 == 0:
            z[rng.integers(0, y.size)] = np.nan
        s, L = SurfacePolyline.checked(y, z), float(rng.choice([1.488, 1.2, 0.5]))
        span = _board_span(L, 241)
        want = fit_board_line(span, s.z_at(span), L)[:2]
        got = ideal_board_reading(s, SMALL_TANK, L)
        assert [repr(v) for v in got] == [repr(float(v)) for v in want], trial
