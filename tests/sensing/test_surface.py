"""Surface descriptions and their construction from pendulum models."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.pendulum import make_model
from cosim.sensing import (
    BoardGeometry,
    RenderConfig,
    Renderer,
    SurfaceLine,
    SurfacePolyline,
    ideal_board_reading,
    surface_from_model,
)

U0 = np.zeros(5)


def _area_fill(tank, surface) -> float:
    """Liquid fill of a surface measured on a fine rendering (pixel coverage)."""
    r = Renderer(tank, RenderConfig(width_px=1200, height_px=900, noise_sigma=0.0))
    cover = r.liquid_cover(surface) * r.tank_cover
    return float(cover.sum() / r.tank_cover.sum())


def test_level_line_holds_the_fill(tank):
    for fill, deg in [(0.3, 10.0), (0.5, -15.0), (0.85, 18.0)]:
        s = SurfaceLine.level(tank, fill, math.radians(deg))
        assert abs(_area_fill(tank, s) - fill) < 2e-3


@pytest.mark.parametrize("kind", ["sp", "linear-sp", "tp", "quasi-static", "rigid"])
def test_one_dof_models_give_the_equivalent_plane(tank, kind):
    m = make_model(kind, tank, 0.5)
    u = np.array([1.5, 0.0, 0.0, 0.0, 0.0])
    x = m.static_state(u)
    s = surface_from_model(m, x, u)
    assert isinstance(s, SurfaceLine)
    assert s.theta_rad == pytest.approx(m.surface_angle(x, u))


@pytest.mark.parametrize("kind", ["dmtp", "tpsp"])
def test_two_dof_static_state_is_a_flat_plane(tank, kind):
    """Quasi-static equilibrium under a steady a_y: no second-mode wiggle."""
    m = make_model(kind, tank, 0.5)
    u = np.array([2.0, 0.0, 0.0, 0.0, 0.0])
    s = surface_from_model(m, m.static_state(u), u)
    th, _ = ideal_board_reading(s, tank, BoardGeometry().board_length_m(tank, 0.5))
    assert th == pytest.approx(math.atan(-2.0 / tank.g_mps2), abs=1e-9)
    if isinstance(s, SurfacePolyline):
        plane = SurfaceLine.level(tank, 0.5, th)
        assert np.max(np.abs(s.z_m - plane.z_at(s.y_m))) < 1e-9


@pytest.mark.parametrize("kind", ["dmtp", "tpsp"])
def test_two_dof_dynamic_surface(tank, kind):
    """Free sloshing: the polyline keeps the equivalent angle (full-width LS slope), keeps the
    liquid area and carries a visible second-mode wiggle."""
    m = make_model(kind, tank, 0.5)
    x = m.static_state(np.array([2.0, 0.0, 0.0, 0.0, 0.0]))
    wiggles = []
    for _ in range(120):  # 1.2 s of free sloshing
        x = m.step(x, U0, 0.01, nsub=4)
        s = surface_from_model(m, x, U0)
        assert isinstance(s, SurfacePolyline)
        th_eq = m.surface_angle(x, U0)
        c, sn = math.cos(th_eq), math.sin(th_eq)
        along, normal = s.y_m * c + s.z_m * sn, -s.y_m * sn + s.z_m * c
        slope = np.polyfit(along, normal, 1)[0]
        assert abs(math.atan(slope)) < 1e-6
        wiggles.append(np.ptp(normal - np.polyval(np.polyfit(along, normal, 1), along)))
    assert max(wiggles) > 1e-3  # metres: the second mode is there
    assert abs(_area_fill(tank, s) - 0.5) < 2e-3


def test_polyline_validation():
    with pytest.raises(ParameterError, match="surface.y_m"):
        SurfacePolyline(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ParameterError, match="surface.theta_rad"):
        SurfaceLine(1.6, 0.0)


def test_a_near_vertical_model_surface_is_drawn_at_the_limit(tank) -> None:
    """A liquid tipped past 88 deg (the vehicle rolling over) still gives a surface the chain
    can draw and read (saturated), instead of ending the run."""
    from cosim.sensing.surface import MAX_SURFACE_ANGLE_RAD

    model = make_model("sp", tank, 0.5)
    surf = surface_from_model(model, np.array([1.565, 0.0]), U0)
    assert isinstance(surf, SurfaceLine) and surf.theta_rad == pytest.approx(MAX_SURFACE_ANGLE_RAD)
