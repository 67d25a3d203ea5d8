"""Free-surface descriptions handed to the sensing chain, and their construction from models.

The sensing chain never sees a model type: a fluid backend hands it a surface description.

- :class:`SurfaceLine`: a straight surface ``-sin(theta) y + cos(theta) z = offset_m``
  (pendulum models without a second mode, quasi-static and rigid liquid).
- :class:`SurfacePolyline`: a surface ``z(y)`` given by points ordered by increasing y
  (2-DOF pendulum models, or the iso-surface polyline of a CFD run).
- :class:`SurfaceField`: a liquid volume fraction field on a Cartesian grid (CFD backends).

All coordinates are tank axes (origin at the tank centre, y left, z up) in metres; angles
in radians, positive counter-clockwise about +x (the surface rises towards +y). Each
description answers ``z_at(y_m)``: the surface height at the given lateral positions
(NaN where it is not defined, e.g. outside the liquid).

Construction from a pendulum model (:func:`surface_from_model`):

1. The plane: angle ``theta_eq = model.surface_angle(x, u)`` (the model's equivalent
   free-surface angle, the mass-weighted mean of its masses' equilibrium angles), at the
   offset that keeps the liquid area (``tank.surface_offset_m``).
2. 2-DOF models (DMTP, TPSP) add the liquid's second lateral mode shape ``eta_2`` (from
   :func:`cosim.pendulum.defaults.modes`), laid along the tilted chord and displaced normal
   to it. Its amplitude comes from the model's *dynamic* second-mode coordinate (the state's
   second-mode content minus that of the quasi-static state under the same inputs, so a
   liquid at rest under any steady ``a_y`` stays a flat plane): the liquid mode carries the
   same lateral mass moment ``S_2 = sum m_i dy_i`` as the model's second mode,
   ``A_2 = S_2 / (rho L int y eta_2 dy)``. The linear part of ``eta_2`` is removed before
   adding it (least squares over the polyline's equally spaced points), so the full-width
   least-squares slope of the surface stays ``theta_eq``; ``eta_2`` is odd, so the liquid area
   is unchanged to first order. DMTP: second mode from its linear modes
   (``dmtp_linear_modes``); TPSP: the single pendulum (second mode by construction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.common.errors import ParameterError, check_range
from cosim.physics.tank import EllipticalTank

if TYPE_CHECKING:
    from cosim.pendulum.models import SloshModel


MAX_SURFACE_ANGLE_RAD = 1.54
"""Steepest surface a model's state is drawn with [rad] (88 deg; SurfaceLine allows < 1.55)."""


@dataclass(frozen=True)
class SurfaceLine:
    """Straight free surface ``-sin(theta) y + cos(theta) z = offset_m`` in tank axes.

    Attributes:
        theta_rad: surface angle [rad], |theta| < 1.55 rad (89 deg: z(y) must exist).
        offset_m: signed distance of the line from the tank centre [m].
    """

    theta_rad: float
    offset_m: float

    def __post_init__(self) -> None:
        check_range("surface.theta_rad", self.theta_rad, gt=-1.55, lt=1.55, unit="rad")
        check_range("surface.offset_m", self.offset_m, unit="m")

    @classmethod
    def level(cls, tank: EllipticalTank, fill: float, theta_rad: float) -> SurfaceLine:
        """The straight surface at ``theta_rad`` that holds the liquid area of ``fill``."""
        return cls(float(theta_rad), tank.surface_offset_m(fill, theta_rad))

    def z_at(self, y_m: np.ndarray) -> np.ndarray:
        y = np.asarray(y_m, dtype=float)
        return (self.offset_m + math.sin(self.theta_rad) * y) / math.cos(self.theta_rad)


@dataclass(frozen=True)
class SurfacePolyline:
    """Free surface ``z(y)`` through points ``(y_m[i], z_m[i])`` [m], y strictly increasing.

    ``z_at`` interpolates linearly inside and extends the end segments linearly outside
    (the renderer clips to the tank).
    """

    y_m: np.ndarray
    z_m: np.ndarray

    def __post_init__(self) -> None:
        y, z = np.asarray(self.y_m, float), np.asarray(self.z_m, float)
        if y.ndim != 1 or y.shape != z.shape or y.size < 2:
            raise ParameterError("surface.y_m/z_m", (y.shape, z.shape), "two 1-D arrays of equal length >= 2")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z)) and np.all(np.diff(y) > 0)):
            raise ParameterError("surface.y_m", "non-increasing or non-finite", "finite, strictly increasing y")
        object.__setattr__(self, "y_m", y)
        object.__setattr__(self, "z_m", z)

    @classmethod
    def checked(cls, y_m: np.ndarray, z_m: np.ndarray) -> SurfacePolyline:
        """A polyline from points the caller has already checked (float arrays, finite, y
        strictly increasing): the model-to-surface path builds one per step."""
        out = object.__new__(cls)
        object.__setattr__(out, "y_m", y_m)
        object.__setattr__(out, "z_m", z_m)
        return out

    def __reduce__(self) -> tuple[Any, ...]:
        # the points as raw bytes: a fifth of the cost of pickling the arrays (the
        # observation chain's process gets one surface per sensor sample)
        return _polyline_from_bytes, (self.y_m.tobytes(), self.z_m.tobytes())

    def z_at(self, y_m: np.ndarray) -> np.ndarray:
        y = np.asarray(y_m, dtype=float)
        z = np.interp(y, self.y_m, self.z_m)
        lo, hi = y < self.y_m[0], y > self.y_m[-1]
        if lo.any():
            s0 = (self.z_m[1] - self.z_m[0]) / (self.y_m[1] - self.y_m[0])
            z[lo] = self.z_m[0] + s0 * (y[lo] - self.y_m[0])
        if hi.any():
            s1 = (self.z_m[-1] - self.z_m[-2]) / (self.y_m[-1] - self.y_m[-2])
            z[hi] = self.z_m[-1] + s1 * (y[hi] - self.y_m[-1])
        return z


def _polyline_from_bytes(y: bytes, z: bytes) -> SurfacePolyline:
    """A pickled :class:`SurfacePolyline` back (it was checked when it was made)."""
    return SurfacePolyline.checked(np.frombuffer(y, float).copy(), np.frombuffer(z, float).copy())


@dataclass(frozen=True)
class SurfaceField:
    """Liquid volume fraction on a Cartesian grid of cell centres.

    ``alpha[i, j]`` (0 air .. 1 liquid) is the cell centred at
    ``y = y0_m + (j + 0.5) dy_m``, ``z = z0_m + (i + 0.5) dz_m``: row 0 is the LOWEST row
    (OpenFOAM ordering, z up). Cells outside the tank may hold anything (masked).
    """

    alpha: np.ndarray
    y0_m: float
    z0_m: float
    dy_m: float
    dz_m: float
    _heights: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = np.asarray(self.alpha, dtype=np.float32)
        if a.ndim != 2 or min(a.shape) < 2:
            raise ParameterError("surface.alpha", a.shape, "a 2-D array (nz >= 2, ny >= 2)")
        object.__setattr__(self, "alpha", np.nan_to_num(a, nan=0.0))
        check_range("surface.dy_m", self.dy_m, gt=0.0, unit="m")
        check_range("surface.dz_m", self.dz_m, gt=0.0, unit="m")

    def column_heights(self) -> tuple[np.ndarray, np.ndarray]:
        """(y of column centres [m], interface height per column [m], NaN without liquid).

        The interface is the first 0.5 crossing of alpha scanning upwards from the lowest
        liquid cell, linearly interpolated between cell centres (splash above it is ignored).
        """
        if "h" not in self._heights:
            a = self.alpha
            nz, ny = a.shape
            wet = a >= 0.5
            first_wet = np.where(wet.any(axis=0), wet.argmax(axis=0), -1)
            h = np.full(ny, np.nan)
            for j in range(ny):
                i0 = first_wet[j]
                if i0 < 0:
                    continue
                dry = np.nonzero(~wet[i0:, j])[0]
                if dry.size == 0:
                    h[j] = self.z0_m + nz * self.dz_m
                    continue
                i = i0 + dry[0]  # first dry cell above the liquid column
                lo, hi = a[i - 1, j], a[i, j]
                frac = (lo - 0.5) / max(lo - hi, 1e-9)
                h[j] = self.z0_m + (i - 0.5 + frac) * self.dz_m
            y = self.y0_m + (np.arange(ny) + 0.5) * self.dy_m
            self._heights["h"] = (y, h)
        return self._heights["h"]

    def z_at(self, y_m: np.ndarray) -> np.ndarray:
        yc, h = self.column_heights()
        ok = np.isfinite(h)
        y = np.asarray(y_m, dtype=float)
        if ok.sum() < 2:
            return np.full(y.shape, np.nan)
        z = np.interp(y, yc[ok], h[ok])
        return np.where((y < yc[ok][0]) | (y > yc[ok][-1]), np.nan, z)


SurfaceDescription = SurfaceLine | SurfacePolyline | SurfaceField
"""Any free-surface description the renderer and the float board accept."""


def surface_points(surface: SurfaceDescription, tank: EllipticalTank, fill: float, n: int = 97) -> np.ndarray:
    """Points ``(y, z)`` [m] (n, 2), tank axes, by increasing y, of any surface description:
    a polyline's own points; a line or a field sampled at ``n`` points across the free-surface
    chord of the level surface at ``fill`` (field columns without liquid left out)."""
    if isinstance(surface, SurfacePolyline):
        return np.column_stack([surface.y_m, surface.z_m])
    th = surface.theta_rad if isinstance(surface, SurfaceLine) else 0.0
    (y1, _), (y2, _) = tank.free_surface_chord(fill, th)
    y = np.linspace(min(y1, y2), max(y1, y2), n)
    z = surface.z_at(y)
    ok = np.isfinite(z)
    return np.column_stack([y[ok], z[ok]])


class SurfaceTrack:
    """Free-surface polylines recorded over time, in the truth-file layout
    (:mod:`cosim.observe.truth`): ``surface/t_s`` (m,), ``surface/lengths`` (m,) points per sample,
    ``surface/points`` (sum of lengths, 2) as ``(y, z)`` [m], tank axes."""

    def __init__(self, tank: EllipticalTank, fill: float) -> None:
        self.tank, self.fill = tank, fill
        self.t: list[float] = []
        self.pts: list[np.ndarray] = []

    def add(self, t_s: float, surface: SurfaceDescription) -> None:
        self.t.append(float(t_s))
        self.pts.append(surface_points(surface, self.tank, self.fill))

    def arrays(self) -> dict[str, np.ndarray]:
        return {"surface/t_s": np.array(self.t, float),
                "surface/lengths": np.array([p.shape[0] for p in self.pts], float),
                "surface/points": np.vstack(self.pts) if self.pts else np.zeros((0, 2))}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Continue from what :meth:`arrays` returned (a checkpoint)."""
        ends = np.cumsum(arrays["surface/lengths"].astype(int))
        pts = arrays["surface/points"]
        self.t = [float(v) for v in arrays["surface/t_s"]]
        self.pts = [pts[a:b].copy() for a, b in zip(np.concatenate([[0], ends[:-1]]), ends, strict=True)]


# --- construction from pendulum / quasi-static models -------------------------------------
@lru_cache(maxsize=64)
def _mode2(tank: EllipticalTank, fill: float, n: int) -> tuple[np.ndarray, float]:
    """(eta_2 at n equally spaced points across the width, linear part removed;
    int y eta_2 dy [m^2] of the original shape)."""
    from cosim.pendulum.defaults import modes

    md = modes(tank, fill).modes[1]
    y, eta = np.asarray(md.surface_y_m, float), np.asarray(md.surface_shape, float)
    moment = float(np.trapezoid(y * eta, y))
    s = np.linspace(-1.0, 1.0, n)
    shape = np.interp(s, y / (0.5 * (y[-1] - y[0])), eta)
    shape -= (s @ shape) / (s @ s) * s + shape.mean()
    return shape, moment


def _mode2_moment_kgm(model: SloshModel, x: np.ndarray) -> float:
    """Lateral mass moment [kg m] of the model's second-mode content at state ``x`` (a DMTP or
    TPSP pendulum model)."""
    p: Any = model.params  # type: ignore[attr-defined]  # a PendulumModel's (the caller checked the kind)
    if model.kind == "tpsp":
        return p.m2_kg * p.L2_m * math.sin(float(x[1]))
    (v0, v1), (w0, w1) = _dmtp_mode2(p.m1_kg, p.m2_kg, p.ap_m, p.bp_m, p.r_m, model.tank.g_mps2)
    th1 = float(x[0])
    q2 = w0 * th1 + w1 * (th1 + float(x[1]))  # second modal coordinate of (theta1, psi)
    return (p.m1_kg + p.m2_kg) * p.ap_m * v0 * q2 + p.m2_kg * p.r_m * v1 * q2


@lru_cache(maxsize=64)
def _dmtp_mode2(m1: float, m2: float, ap: float, bp: float, r: float, g: float
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    """(second linear mode shape in (theta1, psi), the row of V^-1 extracting its coordinate)."""
    from cosim.pendulum.defaults import dmtp_linear_modes

    _, _, vec = dmtp_linear_modes(m1, m2, ap, bp, r, g)
    v, w = vec[:, 1], np.linalg.inv(vec)[1]
    return (float(v[0]), float(v[1])), (float(w[0]), float(w[1]))


@lru_cache(maxsize=64)
def _mode_shapes(tank: EllipticalTank, fill: float, n_modes: int, n: int) -> np.ndarray:
    """(n_modes, n) ``c_k eta_k`` [m/rad] at n equally spaced points across the free surface:
    the elevation per unit mode angle (:mod:`cosim.sensing.board_modes`)."""
    from cosim.pendulum.defaults import modes
    from cosim.sensing.board_modes import mode_angle_coefficients

    res = modes(tank, fill, n_modes)
    s = np.linspace(-1.0, 1.0, n)
    out = np.empty((n_modes, n))
    for k, (m, c) in enumerate(zip(res.modes, mode_angle_coefficients(res), strict=True)):
        y = np.asarray(m.surface_y_m, float)
        out[k] = c * np.interp(s * 0.5 * (y[-1] - y[0]), y, np.asarray(m.surface_shape, float))
    out.setflags(write=False)
    return out


def _modal_surface(model: SloshModel, x: np.ndarray, theta: float, line: SurfaceLine, n_points: int
                   ) -> SurfaceDescription:
    """The modal liquid's surface: across the chord of the quasi-static plane at ``theta``, each
    mode's elevation ``(theta_k - theta) c_k eta_k`` (mode shapes of the upright liquid mapped
    onto the chord by the fraction of its length: small-angle linear theory)."""
    tank, fill = model.tank, model.fill
    n = model.state_size // 2
    eta = (np.asarray(x[:n], float) - theta) @ _mode_shapes(tank, fill, n, n_points)
    (y1, z1), (y2, z2) = tank.free_surface_chord(fill, theta)
    # the mode shapes span the upright surface's width: scale them to this chord's
    width = tank.free_surface_width_m(fill)
    half = 0.5 * math.hypot(y2 - y1, z2 - z1)
    eta = eta * (2.0 * half / width)
    cy, cz = 0.5 * (y1 + y2), 0.5 * (z1 + z2)
    s = _unit_span(n_points)
    c, sn = math.cos(theta), math.sin(theta)
    y = cy + s * half * c - eta * sn
    z = cz + s * half * sn + eta * c
    if not np.all(y[1:] > y[:-1]):  # too steep to be a graph z(y): keep the plane
        return line
    return SurfacePolyline.checked(y, z)


@lru_cache(maxsize=16)
def _unit_span(n: int) -> np.ndarray:
    """n equally spaced points on [-1, 1] (read-only, shared)."""
    s = np.linspace(-1.0, 1.0, n)
    s.setflags(write=False)
    return s


def surface_from_model(model: SloshModel, x: np.ndarray, u: np.ndarray, n_points: int = 97) -> SurfaceDescription:
    """Free surface implied by a sloshing-model state (construction in the module docstring).

    Args:
        model: a :class:`cosim.pendulum.SloshModel` (pendulum, quasi-static or rigid).
        x: model state; u: inputs ``[Y'', Z'', phi, phi', phi'']``.
        n_points: polyline points for 2-DOF models.

    Returns:
        :class:`SurfaceLine` for 0/1-DOF models, :class:`SurfacePolyline` for DMTP / TPSP.
    """
    tank, fill = model.tank, model.fill
    theta = float(model.surface_angle(x, u))
    # a surface within a degree of vertical (the vehicle rolling over) is drawn at that limit:
    # the board is long saturated by then, and a z(y) surface must exist for the renderer
    theta = min(max(theta, -MAX_SURFACE_ANGLE_RAD), MAX_SURFACE_ANGLE_RAD)
    kind = getattr(model, "kind", "")
    if kind == "modal":
        return _modal_surface(model, x, theta, SurfaceLine.level(tank, fill, theta), n_points)
    if kind not in ("dmtp", "tpsp"):
        return SurfaceLine.level(tank, fill, theta)
    shape, moment_m2 = _mode2(tank, fill, n_points)
    x = np.asarray(x, float)
    s2 = _mode2_moment_kgm(model, x) - _mode2_moment_kgm(model, model.static_state(u))
    amp_m = s2 / (tank.rho_kgpm3 * tank.length_m * moment_m2)
    (y1, z1), (y2, z2) = tank.free_surface_chord(fill, theta)
    cy, cz = 0.5 * (y1 + y2), 0.5 * (z1 + z2)
    half = 0.5 * math.hypot(y2 - y1, z2 - z1)
    s = _unit_span(n_points)
    eta = amp_m * shape
    c, sn = math.cos(theta), math.sin(theta)
    y = cy + s * half * c - eta * sn
    z = cz + s * half * sn + eta * c
    if not (y[1:] > y[:-1]).all():  # wave too steep to be a graph z(y): keep the plane
        return SurfaceLine.level(tank, fill, theta)
    return SurfacePolyline.checked(y, z)
