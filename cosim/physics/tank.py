"""Horizontal elliptical tank cross-section and its liquid.

Frame: tank axes in the roll plane, origin at the tank centre (the ellipse centre), y to the
left, z up (ISO 8855, seen from behind the vehicle). The section is
``y^2/a^2 + z^2/b^2 <= 1`` with ``a`` the horizontal and ``b`` the vertical semi-axis.

Fill ratio is by cross-section AREA (liquid area / section area) unless a name says depth.
Angles of the free surface are measured in tank axes, positive counter-clockwise about +x
(the same sense as the roll angle): a surface angle ``theta > 0`` rises towards +y (left).
Under a steady lateral acceleration ``a_y`` (positive to the left) the surface settles at
``tan(theta) = -a_y / g``.

Exact geometry used throughout: the ellipse is the unit circle stretched by (a, b). An affine
map keeps area ratios and centroids, so every liquid segment is the image of a circle segment
with the same fill ratio. The circle segment below a chord at distance ``cos(alpha)`` from
the centre (half-angle ``alpha`` seen from the centre, measured from straight down) has area
``alpha - sin(alpha) cos(alpha)`` and its centroid at distance
``d = (2/3) sin^3(alpha) / (alpha - sin(alpha) cos(alpha))`` from the centre. Hence the liquid
centre of gravity under a surface tilted by ``theta`` lies exactly on the ellipse of semi-axes
``(a d, b d)``: ``(a d sin(theta_c), -b d cos(theta_c))`` with
``theta_c = atan2(sin(theta)/b, cos(theta)/a)`` the chord angle in circle coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from cosim.common.errors import check_range

G_STANDARD_MPS2 = 9.81
"""Gravitational acceleration used by default everywhere [m/s^2]."""


@lru_cache(maxsize=1024)
def segment_half_angle(fill: float) -> float:
    """Half-angle alpha [rad] of the unit-circle segment holding area fraction ``fill``.

    Solves ``(alpha - sin(alpha) cos(alpha)) / pi = fill`` for alpha in [0, pi]: Newton's
    method kept inside a shrinking bracket (the left side is monotone in alpha), to round-off.
    """
    f = check_range("fill", fill, ge=0.0, le=1.0, why="area fill ratio")
    if f == 0.0:
        return 0.0
    if f == 1.0:
        return math.pi
    lo, hi, al = 0.0, math.pi, math.pi * f
    for _ in range(200):
        r = (al - math.sin(al) * math.cos(al)) / math.pi - f
        if r == 0.0:
            return al
        if r > 0.0:
            hi = al
        else:
            lo = al
        slope = 2.0 * math.sin(al) ** 2 / math.pi
        nxt = al - r / slope if slope > 0.0 else 0.5 * (lo + hi)
        if not lo < nxt < hi:
            nxt = 0.5 * (lo + hi)
        if abs(nxt - al) <= 4e-16 * max(1.0, al) or hi - lo <= 4e-16:
            return nxt
        al = nxt
    return al


def centroid_distance(fill: float) -> float:
    """Normalised centroid distance d (unit circle) of the liquid segment for ``fill``.

    The liquid c.g. sits at distance ``d`` from the centre of the equivalent unit circle,
    opposite to the free surface. ``d -> 1`` as fill -> 0 and ``d = 0`` when full.
    """
    al = segment_half_angle(fill)
    if al == 0.0:
        return 1.0
    area = al - math.sin(al) * math.cos(al)
    return (2.0 / 3.0) * math.sin(al) ** 3 / area


@dataclass(frozen=True)
class EllipticalTank:
    """Horizontal tank of elliptical cross-section, filled with one liquid.

    Attributes:
        a_m: horizontal semi-axis [m].
        b_m: vertical semi-axis [m].
        length_m: barrel length [m]; 2-D (per metre) quantities are multiplied by it.
        rho_kgpm3: liquid density [kg/m^3].
        g_mps2: gravitational acceleration [m/s^2].

    The default is the project's full-size tanker (semi-axes 1.24 m x 0.90 m, 11 m, water).
    """

    a_m: float = 1.24
    b_m: float = 0.90
    length_m: float = 11.0
    rho_kgpm3: float = 1000.0
    g_mps2: float = G_STANDARD_MPS2

    def __post_init__(self) -> None:
        check_range("tank.a_m", self.a_m, gt=0.0, le=10.0, unit="m")
        check_range("tank.b_m", self.b_m, gt=0.0, le=10.0, unit="m")
        check_range("tank.length_m", self.length_m, gt=0.0, le=100.0, unit="m")
        check_range("tank.rho_kgpm3", self.rho_kgpm3, gt=0.0, le=25000.0, unit="kg/m^3")
        check_range("tank.g_mps2", self.g_mps2, gt=0.0, le=100.0, unit="m/s^2")

    # --- section -------------------------------------------------------------------------
    @property
    def section_area_m2(self) -> float:
        """Cross-section area pi a b [m^2]."""
        return math.pi * self.a_m * self.b_m

    @property
    def volume_m3(self) -> float:
        """Barrel volume [m^3]."""
        return self.section_area_m2 * self.length_m

    def contains(self, y_m: float, z_m: float) -> bool:
        """True if the point (y, z) in tank axes lies inside or on the section."""
        return (y_m / self.a_m) ** 2 + (z_m / self.b_m) ** 2 <= 1.0 + 1e-12

    # --- fill <-> depth ------------------------------------------------------------------
    def depth_from_fill(self, fill: float) -> float:
        """Liquid depth from the bottom [m] for an area fill ratio (upright surface)."""
        al = segment_half_angle(fill)
        return self.b_m * (1.0 - math.cos(al))

    def fill_from_depth(self, depth_m: float) -> float:
        """Area fill ratio for a liquid depth from the bottom [m] (upright surface)."""
        h = check_range("depth_m", depth_m, ge=0.0, le=2.0 * self.b_m, unit="m", why="0 .. 2 b_m")
        al = math.acos(max(-1.0, min(1.0, 1.0 - h / self.b_m)))
        return (al - math.sin(al) * math.cos(al)) / math.pi

    # --- liquid --------------------------------------------------------------------------
    def liquid_area_m2(self, fill: float) -> float:
        """Liquid cross-section area [m^2]."""
        return check_range("fill", fill, ge=0.0, le=1.0) * self.section_area_m2

    def liquid_mass_kg(self, fill: float) -> float:
        """Liquid mass in the whole barrel [kg]."""
        return self.rho_kgpm3 * self.liquid_area_m2(fill) * self.length_m

    def liquid_mass_per_m_kg(self, fill: float) -> float:
        """Liquid mass per metre of barrel [kg/m]."""
        return self.rho_kgpm3 * self.liquid_area_m2(fill)

    def free_surface_width_m(self, fill: float, theta_rad: float = 0.0) -> float:
        """Length of the free-surface chord [m] for a surface tilted by ``theta_rad``."""
        al = segment_half_angle(fill)
        tc = self.chord_angle_rad(theta_rad)
        return 2.0 * math.sin(al) * math.hypot(self.a_m * math.cos(tc), self.b_m * math.sin(tc))

    def chord_angle_rad(self, theta_rad: float) -> float:
        """Angle of the free-surface chord in the equivalent unit circle [rad]."""
        return math.atan2(math.sin(theta_rad) / self.b_m, math.cos(theta_rad) / self.a_m)

    def cg_tilted(self, fill: float, theta_rad: float) -> tuple[float, float]:
        """Liquid c.g. (y, z) [m] in tank axes for a free surface tilted by ``theta_rad``.

        Exact closed form (see module docstring); valid for any angle, the liquid always on
        the side of the surface opposite to its upward normal (-sin(theta), cos(theta)).
        """
        d = centroid_distance(fill)
        tc = self.chord_angle_rad(theta_rad)
        return self.a_m * d * math.sin(tc), -self.b_m * d * math.cos(tc)

    def cg_upright_z_m(self, fill: float) -> float:
        """Height of the liquid c.g. relative to the tank centre for a level surface [m]."""
        return -self.b_m * centroid_distance(fill)

    def free_surface_chord(
        self, fill: float, theta_rad: float
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """End points ((y1, z1), (y2, z2)) [m] of the free surface tilted by ``theta_rad``.

        The first point is the one at the lower-y end of the chord direction
        (cos(theta), sin(theta)).
        """
        al = segment_half_angle(fill)
        tc = self.chord_angle_rad(theta_rad)
        cy, cz = -math.cos(al) * -math.sin(tc), -math.cos(al) * math.cos(tc)  # chord middle
        ty, tz = math.cos(tc), math.sin(tc)
        s = math.sin(al)
        p1 = (self.a_m * (cy - s * ty), self.b_m * (cz - s * tz))
        p2 = (self.a_m * (cy + s * ty), self.b_m * (cz + s * tz))
        return p1, p2

    def surface_offset_m(self, fill: float, theta_rad: float) -> float:
        """Signed distance [m] of the tilted free-surface line from the tank centre.

        The surface is the line ``-sin(theta) y + cos(theta) z = offset`` in tank axes.
        """
        (y1, z1), _ = self.free_surface_chord(fill, theta_rad)
        return -math.sin(theta_rad) * y1 + math.cos(theta_rad) * z1

    def metacentric_radius_m(self, fill: float, theta_rad: float = 0.0) -> float:
        """Metacentric radius [m]: second moment of the free-surface chord over liquid area.

        ``BM = w^3 / (12 A)`` with ``w`` the chord length at tilt ``theta_rad``; it is also the
        radius of curvature of the c.g. locus, i.e. the length of the quasi-static pendulum.
        """
        area = self.liquid_area_m2(fill)
        if area == 0.0:
            return 0.0
        w = self.free_surface_width_m(fill, theta_rad)
        return w**3 / (12.0 * area)

    def frozen_roll_inertia_kgm2(self, fill: float) -> float:
        """Roll moment of inertia of the liquid frozen as a rigid body, about its own c.g.

        Whole barrel [kg m^2], upright surface; integral of (y^2 + z^2) rho dA times length.
        On the unit circle with ``z = -cos t`` (t from 0 to the segment half-angle alpha):
        ``int y^2 dA = 2/3 int sin^4 t dt`` and ``int z^2 dA = 1/2 int sin^2 2t dt``, in closed form.
        """
        al = segment_half_angle(fill)
        if al == 0.0:
            return 0.0
        iy2 = (2.0 / 3.0) * (3.0 * al / 8.0 - math.sin(2.0 * al) / 4.0 + math.sin(4.0 * al) / 32.0)
        iz2 = 0.5 * (al / 2.0 - math.sin(4.0 * al) / 8.0)
        a, b = self.a_m, self.b_m
        polar_centre = self.rho_kgpm3 * (a**3 * b * iy2 + a * b**3 * iz2) * self.length_m
        zcg = self.cg_upright_z_m(fill)
        return polar_centre - self.liquid_mass_kg(fill) * zcg**2


SMALL_TANK = EllipticalTank(a_m=0.62, b_m=0.45)
"""The seed's 0.62 m x 0.45 m section (full axes 1240 x 900 mm read as semi-axes halved)."""
