"""Float-board free-surface sensor: board/rocker geometry (seed eq. 16), pulley board length
(seed section 5.1), magnetostrictive level meter, and the ideal board fit.

Geometry (seed Figure 10b), all in the tank's roll plane: a vertical measuring rod on the tank
centreline (y = 0) carries two floats. The LOWER float rides the free surface at the rod and
carries the board's centre hinge, so the board lies along the surface. A hinge on the -y
(right) half of the board at distance ``r_m`` from the centre, i.e. at ``-r (cos, sin)(theta)``
from the lower float, and a rocker arm of length ``l_m`` connect the board to the UPPER float,
a distance ``x`` above the lower one (a positive angle lowers the hinge and shortens x). The
triangle (lower float, board hinge, upper float) has sides r, l, x and its angle at the lower
float is ``pi/2 + theta_surf``:

    l^2 = r^2 + x^2 + 2 r x sin(theta_surf)                        (law of cosines)
    theta_surf = acos((r^2 + x^2 - l^2) / (2 r x)) - pi/2          (seed eq. 16)
    x(theta)   = -r sin(theta) + sqrt(l^2 - r^2 cos^2(theta))

With ``l > r`` x stays positive for any angle and ``dx/dtheta < 0`` strictly (monotone, so
the inverse is unique). The angular error caused by a relative distance error e is
``e x / |dx/dtheta|``, a function of ``l/r`` only; ``l/r = 1.1`` keeps it below 0.18 deg for
the meter's 0.5 % over +-20 deg while x stays above 60 mm (where 0.5 % beats the 0.3 mm
floor). Default ``r = 0.30 m, l = 0.33 m``: x = 69 mm at +20 deg, 138 mm at 0, 274 mm at
-20 deg. Mechanical stops limit the board to +-``range_rad`` (default 20 deg): beyond them x
stays at the stop and the reading is flagged saturated.

Board length (seed Figure 10c/d, the pulley): linear in the liquid depth between two design
points, clamped outside the 50-90 % fill design window:
- at ``fill_min`` (50 %) it covers ``cover_at_min`` (60 %) of the free-surface width
  (seed: at least half, to average out the third and higher modes);
- at ``fill_max`` (90 %) it is ``margin_at_max`` (90 %) of the longest board that stays on
  the surface for every angle in +-range (the surface narrows and shifts when it tilts).

Angles: radians, tank axes, positive counter-clockwise about +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cosim.common.errors import ParameterError, check_range
from cosim.physics.tank import EllipticalTank
from cosim.sensing.compiled import clib


@dataclass(frozen=True)
class BoardGeometry:
    """Board, rocker and pulley design of the float-board sensor.

    Attributes:
        r_m: board hinge distance from the board centre (lower float) [m].
        l_m: rocker arm length [m]; must exceed r_m.
        range_rad: mechanical range +-range_rad of the board angle [rad].
        fill_min, fill_max: design fill window (area fill ratio) [-].
        cover_at_min: board length / free-surface width at fill_min [-].
        margin_at_max: board length / longest board staying on the surface at fill_max [-].
    """

    r_m: float = 0.30
    l_m: float = 0.33
    range_rad: float = math.radians(20.0)
    fill_min: float = 0.50
    fill_max: float = 0.90
    cover_at_min: float = 0.60
    margin_at_max: float = 0.90

    def __post_init__(self) -> None:
        check_range("board.r_m", self.r_m, gt=0.0, le=1.0, unit="m")
        check_range("board.l_m", self.l_m, gt=self.r_m, le=2.0, unit="m",
                    why="l_m > r_m keeps x positive and monotone in theta")
        check_range("board.range_rad", self.range_rad, gt=0.0, le=math.radians(30.0), unit="rad")
        check_range("board.fill_min", self.fill_min, gt=0.0, lt=1.0)
        check_range("board.fill_max", self.fill_max, gt=self.fill_min, lt=1.0, why="fill_min < fill_max")
        check_range("board.cover_at_min", self.cover_at_min, ge=0.5, le=1.0,
                    why="seed 5.1: at least half the surface width")
        check_range("board.margin_at_max", self.margin_at_max, gt=0.0, le=1.0)

    # --- eq. (16) ---------------------------------------------------------------------------
    def x_from_theta(self, theta_rad: float | np.ndarray) -> float | np.ndarray:
        """Float distance x [m] for a board angle [rad] (inverse of eq. 16)."""
        r, l = self.r_m, self.l_m
        if isinstance(theta_rad, float):
            return -r * math.sin(theta_rad) + math.sqrt(l * l - (r * math.cos(theta_rad)) ** 2)
        return -r * np.sin(theta_rad) + np.sqrt(l * l - (r * np.cos(theta_rad)) ** 2)

    def theta_from_x(self, x_m: float | np.ndarray) -> float | np.ndarray:
        """Board angle [rad] from the float distance x [m], seed eq. (16)."""
        r, l = self.r_m, self.l_m
        if isinstance(x_m, float):
            c = (r * r + x_m * x_m - l * l) / (2.0 * r * x_m)
            return math.acos(min(max(c, -1.0), 1.0)) - math.pi / 2.0
        x = np.asarray(x_m, float)
        c = (r * r + x * x - l * l) / (2.0 * r * x)
        return np.arccos(np.clip(c, -1.0, 1.0)) - math.pi / 2.0

    @property
    def x_range_m(self) -> tuple[float, float]:
        """(x at +range, x at -range) [m]: the stops of the upper float."""
        return float(self.x_from_theta(self.range_rad)), float(self.x_from_theta(-self.range_rad))

    # --- pulley: board length as a function of fill -----------------------------------------
    def board_length_m(self, tank: EllipticalTank, fill: float) -> float:
        """Board length [m] the pulley sets at ``fill`` (clamped outside the design window)."""
        lo, hi = _design_lengths(self, tank)
        d_lo, d_hi = tank.depth_from_fill(self.fill_min), tank.depth_from_fill(self.fill_max)
        d = min(max(tank.depth_from_fill(fill), d_lo), d_hi)
        return lo + (hi - lo) * (d - d_lo) / (d_hi - d_lo)

    @classmethod
    def for_tank(cls, tank: EllipticalTank, **overrides: float) -> BoardGeometry:
        """Geometry scaled to ``tank``: ``r = 0.37 x`` the board length at fill_max (the hinge
        well inside the board) and ``l = 1.1 r``; any field may be overridden. For the default
        tank this gives the class defaults (r = 0.30 m, l = 0.33 m)."""
        base = cls(**{k: v for k, v in overrides.items() if k not in ("r_m", "l_m")})
        _, hi = _design_lengths(cls(r_m=1e-3, l_m=1.1e-3, **{k: getattr(base, k) for k in (
            "range_rad", "fill_min", "fill_max", "cover_at_min", "margin_at_max")}), tank)
        r = overrides.get("r_m", round(0.37 * hi, 3))
        return cls(**{**base.__dict__, "r_m": r, "l_m": overrides.get("l_m", 1.1 * r)})

    def in_design_window(self, fill: float) -> bool:
        return self.fill_min - 1e-12 <= fill <= self.fill_max + 1e-12


def max_board_length_m(tank: EllipticalTank, fill: float, range_rad: float, n: int = 81) -> float:
    """Longest board [m] centred on the rod (y = 0) whose ends stay on the free surface for
    every surface angle in +-range_rad at ``fill``."""
    best = math.inf
    for th in np.linspace(-range_rad, range_rad, n):
        (y1, z1), (y2, z2) = tank.free_surface_chord(fill, float(th))
        z_rod = tank.surface_offset_m(fill, float(th)) / math.cos(th)
        d1, d2 = math.hypot(y1, z1 - z_rod), math.hypot(y2, z2 - z_rod)
        best = min(best, 2.0 * min(d1, d2))
    return best


_LENGTH_CACHE: dict[tuple, tuple[float, float]] = {}


def _design_lengths(g: BoardGeometry, tank: EllipticalTank) -> tuple[float, float]:
    key = (g, tank)
    if key not in _LENGTH_CACHE:
        lo = g.cover_at_min * tank.free_surface_width_m(g.fill_min)
        hi = g.margin_at_max * max_board_length_m(tank, g.fill_max, g.range_rad)
        if hi < 2.0 * g.r_m:
            raise ParameterError("board.r_m", g.r_m, f"2 r_m <= board length at fill_max ({hi:.3f} m)")
        if lo > max_board_length_m(tank, g.fill_min, g.range_rad):
            raise ParameterError("board.cover_at_min", g.cover_at_min,
                                 "a board that stays on the surface at fill_min over +-range")
        _LENGTH_CACHE[key] = (lo, hi)
    return _LENGTH_CACHE[key]


# --- the board as a line fit ----------------------------------------------------------------
def fit_board_line(y_m: np.ndarray, z_m: np.ndarray, board_length_m: float, native: bool = True
                   ) -> tuple[float, float, int]:
    """Orthogonal least-squares line through the surface points under the board.

    The board is centred on the rod (y = 0) and spans ``board_length_m`` along the surface:
    a first fit over ``|y| <= L/2`` sets the direction, the second keeps the points whose
    distance along that line from the rod point is at most L/2. Non-finite points are
    ignored. ``native``: the compiled fit (``_pipeline.c``) when available, else NumPy.

    Returns:
        (theta [rad], z at the rod [m], number of points used); (nan, nan, n) if < 2 points.
    """
    lib = clib() if native else None
    if lib is not None:
        y, z = np.ascontiguousarray(y_m, dtype=np.float64), np.ascontiguousarray(z_m, dtype=np.float64)
        work, out = np.empty(y.size, np.uint8), np.empty(3)
        lib.board_fit(y.size, y.ctypes.data, z.ctypes.data, float(board_length_m), work.ctypes.data, out.ctypes.data)
        theta, z0, used = out.tolist()
        return theta, z0, int(used)
    y, z = np.asarray(y_m, float), np.asarray(z_m, float)
    ok = np.isfinite(y) & np.isfinite(z)
    y, z = y[ok], z[ok]
    half = 0.5 * board_length_m
    sel = np.abs(y) <= half
    theta, z0 = _tls(y[sel], z[sel])
    if not math.isfinite(theta):
        return math.nan, math.nan, int(sel.sum())
    sel = np.abs(y * math.cos(theta) + (z - z0) * math.sin(theta)) <= half
    theta, z0 = _tls(y[sel], z[sel])
    return theta, z0, int(sel.sum())


def _tls(y: np.ndarray, z: np.ndarray) -> tuple[float, float]:
    """Total-least-squares line: (angle [rad], height at y = 0 [m])."""
    if y.size < 2:
        return math.nan, math.nan
    ym, zm = y.mean(), z.mean()
    dy, dz = y - ym, z - zm
    theta = 0.5 * math.atan2(2.0 * float(dy @ dz), float(dy @ dy - dz @ dz))
    return theta, zm - math.tan(theta) * ym


def ideal_board_reading(surface, tank: EllipticalTank, board_length_m: float, n: int = 241,
                        native: bool = True) -> tuple[float, float]:
    """What a perfect board reads on ``surface``: (theta_surf [rad], surface z at the rod [m]).

    Straight surfaces are exact; others are sampled at ``n`` points over the board span.
    ``native``: a polyline's sampling and the compiled fit in one call (``ideal_polyline`` in
    ``_pipeline.c``: bit for bit ``z_at`` and :func:`fit_board_line`, tested) when available;
    False: ``z_at`` and the NumPy fit.
    """
    from cosim.sensing.surface import SurfaceLine, SurfacePolyline

    if isinstance(surface, SurfaceLine):
        return surface.theta_rad, surface.offset_m / math.cos(surface.theta_rad)
    y = _board_span(float(board_length_m), n)
    lib = clib() if native else None
    if lib is not None and isinstance(surface, SurfacePolyline):  # z_at and the fit in one compiled call
        yp, zp = np.ascontiguousarray(surface.y_m, np.float64), np.ascontiguousarray(surface.z_m, np.float64)
        z, work, out = np.empty(n), np.empty(n, np.uint8), np.empty(3)
        lib.ideal_polyline(yp.size, yp.ctypes.data, zp.ctypes.data, n, y.ctypes.data, float(board_length_m),
                           z.ctypes.data, work.ctypes.data, out.ctypes.data)
        theta, z0, _ = out.tolist()
        return theta, z0
    z = surface.z_at(y)
    theta, z0, _ = fit_board_line(y, z, board_length_m, native)
    return theta, z0


@lru_cache(maxsize=16)
def _board_span(board_length_m: float, n: int) -> np.ndarray:
    """n equally spaced points over the board span [m] (read-only, shared)."""
    y = np.linspace(-0.5 * board_length_m, 0.5 * board_length_m, n)
    y.setflags(write=False)
    return y


# --- the magnetostrictive level meter -------------------------------------------------------
ERROR_MODELS = ("quantise", "uniform", "none")


@dataclass(frozen=True)
class LevelMeter:
    """Magnetostrictive level meter measuring float distances (seed section 5.1).

    Accuracy bound ``e(x) = max(accuracy_rel * |x|, accuracy_abs_m)`` on each reading [m].
    Error models: ``quantise`` (deterministic: readings on a grid whose half-step is e(x),
    uniform 2 e below the knee ``accuracy_abs_m / accuracy_rel``, geometric above it),
    ``uniform`` (independent errors uniform in +-e(x) from the caller's rng), ``none``.

    Attributes:
        accuracy_rel: relative accuracy [-] (seed: 0.5 %).
        accuracy_abs_m: absolute accuracy floor [m] (seed: 0.3 mm).
        rate_Hz: meter sampling rate [Hz] (seed: up to 2500-4000 Hz); the sensing stage
            samples it at its own rate, which may not exceed this.
        error_model: one of ``quantise``, ``uniform``, ``none``.
    """

    accuracy_rel: float = 0.005
    accuracy_abs_m: float = 0.3e-3
    rate_Hz: float = 2500.0
    error_model: str = "quantise"

    def __post_init__(self) -> None:
        check_range("meter.accuracy_rel", self.accuracy_rel, ge=0.0, le=0.1)
        check_range("meter.accuracy_abs_m", self.accuracy_abs_m, gt=0.0, le=0.01, unit="m")
        check_range("meter.rate_Hz", self.rate_Hz, gt=0.0, le=4000.0, unit="Hz",
                    why="magnetostrictive meters: up to 2500-4000 Hz")
        if self.error_model not in ERROR_MODELS:
            raise ParameterError("meter.error_model", self.error_model, f"one of {list(ERROR_MODELS)}")

    def bound_m(self, x_m: float) -> float:
        """Accuracy bound e(x) [m]."""
        return max(self.accuracy_rel * abs(x_m), self.accuracy_abs_m)

    def read(self, x_m: float, rng: np.random.Generator | None = None) -> float:
        """One reading [m] of the true distance ``x_m`` (>= 0)."""
        if self.error_model == "none":
            return float(x_m)
        if self.error_model == "uniform":
            if rng is None:
                raise ParameterError("meter.rng", None, "a numpy Generator for error_model='uniform'")
            return float(x_m + self.bound_m(x_m) * rng.uniform(-1.0, 1.0))
        step = 2.0 * self.accuracy_abs_m
        knee = self.accuracy_abs_m / self.accuracy_rel if self.accuracy_rel > 0 else math.inf
        if abs(x_m) <= knee:
            return float(step * round(x_m / step))
        w = 2.0 * math.log1p(self.accuracy_rel)  # geometric step: relative error <= accuracy_rel
        k = round(math.log(abs(x_m) / knee) / w)
        return float(math.copysign(knee * math.exp(k * w), x_m))


# --- sensor: board + meter ------------------------------------------------------------------
@dataclass(frozen=True)
class BoardReading:
    """One float-board sensor reading.

    Attributes:
        theta_rad: measured surface angle [rad] (clipped to +-range when saturated).
        x_m: measured float distance [m].
        mean_height_m: measured liquid level at the rod above the tank bottom [m].
        saturated: board at (or within the meter accuracy of) a stop, or fill outside the
            design window.
        flags: comma-separated reasons, empty when the reading is clean.
    """

    theta_rad: float
    x_m: float
    mean_height_m: float
    saturated: bool
    flags: str


class FloatBoardSensor:
    """The float board on a given tank and fill, read by a level meter."""

    def __init__(self, tank: EllipticalTank, fill: float, geometry: BoardGeometry | None = None,
                 meter: LevelMeter | None = None, board_length_m: float | None = None) -> None:
        self.tank = tank
        self.fill = check_range("fill", fill, gt=0.0, lt=1.0)
        self.geometry = geometry or BoardGeometry()
        self.meter = meter or LevelMeter()
        self.board_length_m = (self.geometry.board_length_m(tank, self.fill) if board_length_m is None
                               else check_range("board_length_m", board_length_m, gt=0.0, unit="m"))
        self._x_stops = self.geometry.x_range_m

    def measure(self, theta_surf_rad: float, z_rod_m: float, rng: np.random.Generator | None = None
                ) -> BoardReading:
        """Reading for a board lying at ``theta_surf_rad`` with its centre at height ``z_rod_m``
        (tank axes). NaN inputs (no surface seen) give a NaN, flagged reading."""
        g, flags = self.geometry, []
        if not self.geometry.in_design_window(self.fill):
            flags.append(f"fill {self.fill:.2f} outside design window {g.fill_min:.2f}-{g.fill_max:.2f}")
        if not (math.isfinite(theta_surf_rad) and math.isfinite(z_rod_m)):
            return BoardReading(math.nan, math.nan, math.nan, bool(flags), ",".join(flags + ["no surface"]))
        th = min(max(theta_surf_rad, -g.range_rad), g.range_rad)  # mechanical stops
        x_lo, x_hi = self._x_stops
        x_read = min(max(self.meter.read(float(g.x_from_theta(float(th))), rng), x_lo), x_hi)
        at_stop = min(x_read - x_lo, x_hi - x_read) <= self.meter.bound_m(x_read)
        if at_stop:
            flags.append(f"saturated: board at its +-{math.degrees(g.range_rad):.0f} deg stop")
        theta = float(g.theta_from_x(x_read))
        height = self.meter.read(z_rod_m + self.tank.b_m, rng)
        return BoardReading(theta, x_read, height, bool(flags), ",".join(flags))
