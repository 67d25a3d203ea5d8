"""Tank geometry: exact closed forms against brute-force polygon clipping and reference data."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.physics.tank import SMALL_TANK, EllipticalTank, centroid_distance
from tests.conftest import REFERENCE_JSON

TANKS = [EllipticalTank(), SMALL_TANK]


def ellipse_polygon(a: float, b: float, n: int = 40_000) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def clip_below(poly: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Part of a convex polygon with normal . p <= offset (vectorised Sutherland-Hodgman)."""
    s = poly @ normal - offset
    nxt = np.roll(poly, -1, axis=0)
    s_nxt = np.roll(s, -1)
    inside = s <= 0
    cross = (s < 0) != (s_nxt < 0)
    t = np.where(cross, s / np.where(s == s_nxt, 1.0, s - s_nxt), 0.0)
    hit = poly + t[:, None] * (nxt - poly)
    both = np.stack([poly, hit], axis=1)  # per vertex: itself (if inside), then the crossing
    keep = np.stack([inside, cross], axis=1)
    return both[keep]


def area_centroid(poly: np.ndarray) -> tuple[float, np.ndarray]:
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    area = cr.sum() / 2
    cx = ((x + x1) * cr).sum() / (6 * area)
    cy = ((y + y1) * cr).sum() / (6 * area)
    return area, np.array([cx, cy])


def brute_force_cg(tank: EllipticalTank, fill: float, theta: float) -> np.ndarray:
    poly = ellipse_polygon(tank.a_m, tank.b_m)
    total, _ = area_centroid(poly)
    normal = np.array([-math.sin(theta), math.cos(theta)])
    lo, hi = -max(tank.a_m, tank.b_m), max(tank.a_m, tank.b_m)
    for _ in range(45):  # bisection on the surface offset for the area fraction
        mid = 0.5 * (lo + hi)
        a, _ = area_centroid(clip_below(poly, normal, mid))
        lo, hi = (mid, hi) if a / total < fill else (lo, mid)
    return area_centroid(clip_below(poly, normal, 0.5 * (lo + hi)))[1]


@pytest.mark.parametrize("tank", TANKS, ids=["default", "small"])
@pytest.mark.parametrize("fill", [0.1, 0.25, 0.5, 0.75, 0.95])
def test_fill_depth_round_trip(tank: EllipticalTank, fill: float) -> None:
    depth = tank.depth_from_fill(fill)
    assert 0 < depth < 2 * tank.b_m
    assert tank.fill_from_depth(depth) == pytest.approx(fill, abs=1e-13)


def test_fill_depth_against_independent_reference() -> None:
    ref = json.loads(REFERENCE_JSON.read_text())
    for case in ref["cases"]:
        assert SMALL_TANK.depth_from_fill(case["fill_area"]) == pytest.approx(case["depth_m"], abs=2e-6)
        assert SMALL_TANK.liquid_mass_per_m_kg(case["fill_area"]) == pytest.approx(
            case["liquid_mass_per_m_kg"], rel=1e-6)


def test_half_fill_facts() -> None:
    t = EllipticalTank()
    assert t.depth_from_fill(0.5) == pytest.approx(t.b_m, abs=1e-14)
    assert t.free_surface_width_m(0.5) == pytest.approx(2 * t.a_m, rel=1e-14)
    assert t.liquid_mass_kg(0.5) == pytest.approx(1000 * math.pi * 1.24 * 0.9 * 11 / 2, rel=1e-14)
    # c.g. of a half ellipse: 4 b / (3 pi) below the centre
    assert t.cg_upright_z_m(0.5) == pytest.approx(-4 * t.b_m / (3 * math.pi), rel=1e-13)


@pytest.mark.parametrize("tank", TANKS, ids=["default", "small"])
@pytest.mark.parametrize(
    "fill,theta_deg",
    [(0.25, 0.0), (0.25, 17.0), (0.5, -23.0), (0.6, 40.0), (0.75, -65.0), (0.9, 10.0), (0.4, 120.0), (0.3, -170.0)],
)
def test_tilted_cg_matches_polygon_clipping(tank: EllipticalTank, fill: float, theta_deg: float) -> None:
    theta = math.radians(theta_deg)
    exact = np.array(tank.cg_tilted(fill, theta))
    brute = brute_force_cg(tank, fill, theta)
    assert np.max(np.abs(exact - brute)) < 1e-6


def test_cg_moves_on_scaled_ellipse() -> None:
    t = EllipticalTank()
    for fill in (0.2, 0.5, 0.8):
        d = centroid_distance(fill)
        for th in np.linspace(-1.5, 1.5, 13):
            y, z = t.cg_tilted(fill, th)
            assert (y / (t.a_m * d)) ** 2 + (z / (t.b_m * d)) ** 2 == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("fill", [0.25, 0.5, 0.9])
@pytest.mark.parametrize("theta", [0.0, 0.3, -0.6])
def test_metacentric_radius_is_cg_displacement_per_tilt(fill: float, theta: float) -> None:
    """BM = I/A equals |dc/dtheta|: the c.g. locus radius of curvature (metacentre)."""
    t = EllipticalTank()
    h = 1e-6
    c1, c0 = np.array(t.cg_tilted(fill, theta + h)), np.array(t.cg_tilted(fill, theta - h))
    assert np.linalg.norm(c1 - c0) / (2 * h) == pytest.approx(t.metacentric_radius_m(fill, theta), rel=1e-7)


def test_free_surface_chord_is_on_the_wall_and_encloses_the_fill() -> None:
    t = EllipticalTank()
    for fill, th in ((0.3, 0.2), (0.7, -0.4)):
        p1, p2 = t.free_surface_chord(fill, th)
        for y, z in (p1, p2):
            assert (y / t.a_m) ** 2 + (z / t.b_m) ** 2 == pytest.approx(1.0, abs=1e-12)
        assert math.atan2(p2[1] - p1[1], p2[0] - p1[0]) == pytest.approx(th, abs=1e-12)
        assert math.dist(p1, p2) == pytest.approx(t.free_surface_width_m(fill, th), rel=1e-12)


def test_frozen_roll_inertia_matches_polygon_integration() -> None:
    t = EllipticalTank()
    for fill in (0.25, 0.5, 0.8):
        poly = clip_below(ellipse_polygon(t.a_m, t.b_m, 20000), np.array([0.0, 1.0]), t.depth_from_fill(fill) - t.b_m)
        # second moments of a polygon about the origin
        x, y = poly[:, 0], poly[:, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        cr = x * y1 - x1 * y
        ixx = ((y * y + y * y1 + y1 * y1) * cr).sum() / 12
        iyy = ((x * x + x * x1 + x1 * x1) * cr).sum() / 12
        area, cg = area_centroid(poly)
        i_cg = t.rho_kgpm3 * t.length_m * (ixx + iyy - area * (cg @ cg))
        assert t.frozen_roll_inertia_kgm2(fill) == pytest.approx(i_cg, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs,field",
    [({"a_m": -1.0}, "tank.a_m"), ({"b_m": 0.0}, "tank.b_m"), ({"length_m": float("nan")}, "tank.length_m"),
     ({"rho_kgpm3": -5.0}, "tank.rho_kgpm3")],
)
def test_bad_tank_errors_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        EllipticalTank(**kwargs)
    assert err.value.field == field
    assert str(err.value).startswith(field) and "allowed" in str(err.value)


def test_bad_fill_errors() -> None:
    with pytest.raises(ParameterError, match=r"fill: got 1.2; allowed: 0 <= fill <= 1"):
        EllipticalTank().liquid_mass_kg(1.2)
