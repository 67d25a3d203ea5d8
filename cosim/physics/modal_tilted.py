"""The lowest sloshing frequency about a tilted mean free surface (elliptical tank section).

Under a steady specific force ``f = (f_y, f_z)`` (tank axes) the liquid at rest has a plane
surface tilted by ``alpha = atan2(f_y, f_z)`` relative to the tank and feels an effective
gravity ``|f|``. Small sloshing about that state is the linear problem of
:mod:`cosim.physics.modal` on a different domain: in axes turned by ``alpha`` (surface horizontal,
``|f|`` down) the liquid fills the tank ellipse *turned by alpha* below a horizontal line, so

    omega_1(f)^2 = |f| lambda_1(alpha),

with ``lambda_1(alpha)`` the lowest non-zero Steklov eigenvalue of that domain [1/m]. Both
factors raise the frequency of a laterally loaded liquid: ``|f| = g / cos(alpha)`` at
``f_z = g``, and an ellipse wider than tall (``a > b``) turned by ``alpha`` is narrower along
its new surface. A circle gives ``lambda_1`` independent of ``alpha`` (tested). This is what the
CFD free-sloshing frequency after a lateral step does (``data/README.md``: +11 % at 50 % for
5 m/s^2, about half of it the effective gravity); the modal observers' liquid can follow it
(:class:`cosim.physics.modal_model.ModalOptions` ``frequency_law``).

The turned domain has no symmetry, so the whole section is meshed (P2 triangles, the
assembly and condensation of :mod:`cosim.physics.modal`); the constant potential is the zero
eigenvalue and is skipped. The level keeps the liquid area: a line cuts the same fraction of
an ellipse's area as of a circle's at the same ratio of its distance from the centre to the
ellipse's half-extent across it (an affine map keeps both), so the surface lies at
``z' = h (depth - b) / b`` with ``h = sqrt(a^2 sin^2 alpha + b^2 cos^2 alpha)``.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from cosim.common.memo import disk_memo
from cosim.physics.modal import _assemble, _boundary_edges_where, _graded_points, _Mesh, _p2_mesh

TILT_GRID_RAD = tuple(round(0.1 * k, 1) for k in range(9))
"""Tilts [rad] at which :func:`tilt_factor_table` solves (0..46 deg); in between the factor is
a cubic spline in alpha^2 (smooth and even in alpha: within 1e-6 of direct solves at the
default tank), beyond 0.8 rad it is held (lane changes stay below ~30 deg)."""

RESOLUTION = 16
"""Mesh resolution of the tilted solves (lambda_1 converged to ~1e-6 relative at 50 %)."""


def _turned_mesh(a: float, b: float, depth: float, alpha: float, resolution: int) -> _Mesh:
    """P2 mesh of the liquid of depth ``depth`` (untilted) in axes turned by ``alpha``."""
    h = math.sqrt((a * math.sin(alpha)) ** 2 + (b * math.cos(alpha)) ** 2)
    c = h * (depth - b) / b  # surface level in the turned axes
    t0 = math.atan2(-a * math.sin(alpha), b * math.cos(alpha))  # ellipse parameter of the lowest point
    tc = math.acos(-c / h)  # half the wetted arc in the parameter
    ca, sa = math.cos(alpha), math.sin(alpha)

    def wall_at(t: np.ndarray) -> np.ndarray:
        y, z = a * np.sin(t), -b * np.cos(t)
        return np.column_stack([y * ca - z * sa, y * sa + z * ca])

    ends = wall_at(np.array([t0 - tc, t0 + tc]))
    width = float(abs(ends[1, 0] - ends[0, 0]))
    depth_t = c + h
    h_far = max(width / 2, depth_t) / resolution
    h_s = min(h_far, 3.0 * width / 2 / resolution, 6.0 * depth_t / resolution)

    def size(z: np.ndarray) -> np.ndarray:
        return np.minimum(h_far, h_s + 0.25 * (c - z))

    s_wall = _graded_points(lambda s: np.hypot(a * np.cos(t0 - tc + s), b * np.sin(t0 - tc + s))
                            / size(wall_at(t0 - tc + s)[:, 1]), 2.0 * tc)
    t_wall = t0 - tc + s_wall
    wall = wall_at(t_wall)
    y_lo, y_hi = sorted((float(ends[0, 0]), float(ends[1, 0])))
    n_surf = max(20, math.ceil(width / h_s))
    ys = np.linspace(y_lo, y_hi, n_surf + 1)[1:-1]
    surf = np.column_stack([ys, np.full_like(ys, c)])
    boundary = np.vstack([wall, surf])

    def inside(p: np.ndarray) -> np.ndarray:
        y, z = p[:, 0] * ca + p[:, 1] * sa, -p[:, 0] * sa + p[:, 1] * ca
        return (y / a) ** 2 + (z / b) ** 2 < 1.0

    rows, z, k = [], c, 0
    while z > c - depth_t:
        z -= 0.5 * math.sqrt(3.0) * float(size(np.array(z)))
        s_row = float(size(np.array(z)))
        yy = np.arange(-max(a, b) + 0.5 * s_row * (k % 2), max(a, b), s_row)
        rows.append(np.column_stack([yy, np.full_like(yy, z)]))
        k += 1
    lattice = np.vstack(rows)
    lattice = lattice[inside(lattice) & (lattice[:, 1] < c)]
    from scipy.spatial import cKDTree

    dense = wall_at(np.linspace(t0 - tc, t0 + tc, 20 * len(t_wall)))
    d_wall, _ = cKDTree(dense).query(lattice)
    interior = lattice[np.minimum(d_wall, c - lattice[:, 1]) > 0.55 * size(lattice[:, 1])]

    pts = np.vstack([boundary, interior])
    nodes, tri6 = _p2_mesh(pts, len(boundary), t_wall, wall_at)  # the domain (an ellipse cut by a line) is convex
    on_line = np.abs(pts[:, 1] - c) < 1e-9 * max(a, b)
    surf_edges = _boundary_edges_where(tri6, lambda i, j: on_line[i] & on_line[j])
    return _Mesh(nodes, tri6, surf_edges, np.zeros(len(nodes), bool))


def tilted_lambda1(a_m: float, b_m: float, depth_m: float, alpha_rad: float, resolution: int = 24) -> float:
    """lambda_1 [1/m] of the liquid of untilted depth ``depth_m`` about a mean surface tilted
    by ``alpha_rad`` (module docstring); ``omega_1^2 = |f| lambda_1``."""
    import scipy.linalg
    import scipy.sparse.linalg as spla

    mesh = _turned_mesh(a_m, b_m, depth_m, abs(alpha_rad), resolution)
    sysm = _assemble(mesh)
    n = len(mesh.nodes)
    on_surf = np.zeros(n, bool)
    on_surf[mesh.surf_edges.ravel()] = True
    S, I = np.flatnonzero(on_surf), np.flatnonzero(~on_surf)
    K = sysm.K
    K_IS = K[I][:, S].toarray()
    X = spla.splu(K[I][:, I].tocsc()).solve(K_IS)
    schur = K[S][:, S].toarray() - K_IS.T @ X
    lam = scipy.linalg.eigh(0.5 * (schur + schur.T), sysm.MF[S][:, S].toarray(), eigvals_only=True,
                            subset_by_index=[0, 1])
    return float(lam[1])  # lam[0] ~ 0: the constant potential


@functools.lru_cache(maxsize=64)
@disk_memo("tilt-factor", (Path(__file__), Path(__file__).with_name("modal.py")), list, tuple)
def tilt_factor_table(a_m: float, b_m: float, depth_m: float) -> tuple[float, ...]:
    """``lambda_1(alpha) / lambda_1(0)`` [-] at each of :data:`TILT_GRID_RAD` (about 1 s once per
    tank and fill, then from the disk cache, :mod:`cosim.common.memo`)."""
    lam = [tilted_lambda1(a_m, b_m, depth_m, al, RESOLUTION) for al in TILT_GRID_RAD]
    return tuple(v / lam[0] for v in lam)


@functools.lru_cache(maxsize=64)
@disk_memo("tilt-factor-fine", (Path(__file__), Path(__file__).with_name("modal.py")), list, tuple)
def fine_tilt_table(a_m: float, b_m: float, depth_m: float) -> tuple[float, ...]:
    """The cubic spline in alpha^2 through :func:`tilt_factor_table`, sampled at
    ``TiltFactor.N_FINE + 1`` equal steps of alpha^2 up to the last tilt (on disk too: a run
    reads it without importing SciPy)."""
    from scipy.interpolate import CubicSpline

    grid2 = np.array(TILT_GRID_RAD) ** 2
    spline = CubicSpline(grid2, np.array(tilt_factor_table(a_m, b_m, depth_m)))
    return tuple(float(v) for v in spline(np.linspace(0.0, float(grid2[-1]), TiltFactor.N_FINE + 1)))


class TiltFactor:
    """``lambda_1(alpha) / lambda_1(0)`` of one tank and fill as a function of the tilt [rad]:
    the spline of :data:`TILT_GRID_RAD` sampled on a fine grid in ``alpha^2``
    (:func:`fine_tilt_table`) and read by linear interpolation (about a microsecond per call:
    the observers call it every update; within 1e-8 of the spline)."""

    N_FINE = 2048

    def __init__(self, a_m: float, b_m: float, depth_m: float) -> None:
        self._max2 = float(TILT_GRID_RAD[-1] ** 2)
        self._step = self._max2 / self.N_FINE
        self._values = list(fine_tilt_table(a_m, b_m, depth_m))

    def table(self) -> tuple[list[float], float, float]:
        """(the factor at ``N_FINE + 1`` equal steps of alpha^2 from 0, the last alpha^2
        [rad^2], the step [rad^2]): what a compiled twin of :meth:`__call__` reads."""
        return self._values, self._max2, self._step

    def __call__(self, alpha_rad: float) -> float:
        x = min(alpha_rad * alpha_rad, self._max2) / self._step
        i = min(int(x), self.N_FINE - 1)
        v = self._values
        return v[i] + (x - i) * (v[i + 1] - v[i])
