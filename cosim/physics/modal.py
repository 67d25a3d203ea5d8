"""Linear lateral sloshing modes of a horizontal elliptical tank cross-section.

Problem (2-D roll plane, inviscid, irrotational, linear): the liquid occupies

    Omega = {(y, z) : y^2/a^2 + z^2/b^2 <= 1,  z <= z_s},   z_s = h - b,

in a tank-fixed frame with its origin at the tank centre (ISO axes: x forward,
y left/lateral, z up; all lengths in m).  The velocity potential phi solves
Laplace's equation with d(phi)/dn = 0 on the wetted wall and the sloshing
(Steklov) condition d(phi)/dn = lambda * phi on the flat free surface
z = z_s; the natural circular frequency is omega = sqrt(g * lambda).

Discretisation: isoparametric quadratic (P2) triangles.  Only antisymmetric
(lateral) modes are wanted, so only the half domain y >= 0 is meshed and
phi = 0 is imposed on the symmetry line y = 0.  The generalised eigenproblem
K phi = lambda M_F phi (M_F lives on the free surface only, so it is
singular) is condensed onto the free-surface unknowns with a Schur complement
(the discrete Dirichlet-to-Neumann map), leaving a small dense symmetric-
definite problem.

Equivalent mechanical model quantities per metre of tank (x direction):

* modal mass  m_n = rho * lambda_n * (int_F y phi_n dy)^2 / int_F phi_n^2 dy
  (integrals over the full free-surface width; for a rectangular tank this is
  the classical m_n = m_liq * 8 tanh(k_n h) / (k_n^3 W^2 h), k_n = (2n-1) pi/W);
* hinge height z_n = height (above the tank centre) of the line of action of
  the mode's lateral wall force, from the dynamic pressure p = -rho phi_t on the
  mean wetted wall: z_n = -M_x,n / F_y,n with M_x = int (y dF_z - z dF_y).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.common.memo import disk_memo
from cosim.physics.tank import EllipticalTank

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = [
    "LateralMode",
    "ModalResult",
    "lateral_modes",
    "MIN_DEPTH_RATIO",
    "MAX_DEPTH_RATIO",
    "DEFAULT_RESOLUTION",
    "MAX_MODES",
]

#: Supported depth range as a fraction of the tank height 2b.  Outside it the
#: liquid is a sliver (or the free surface a sliver) and the problem degenerates.
MIN_DEPTH_RATIO = 0.02
MAX_DEPTH_RATIO = 0.98
#: Default mesh resolution (see lateral_modes).
DEFAULT_RESOLUTION = 24
MAX_MODES = 10


@dataclass(frozen=True)
class LateralMode:
    """One antisymmetric (lateral) sloshing mode, tank-fixed frame, per metre of tank.

    Attributes:
        omega_radps: natural circular frequency [rad/s].
        freq_Hz: natural frequency [Hz].
        mass_kg_per_m: modal (sloshing) mass per metre of tank length [kg/m].
        mass_fraction: modal mass / liquid mass [-].
        pendulum_length_m: equivalent simple-pendulum length g/omega^2 [m].
        hinge_z_m: height of the line of action of the mode's lateral wall
            force above the tank centre (z up) [m]; the equivalent pendulum is
            hinged there, so its bob hangs at hinge_z_m - pendulum_length_m.
        surface_y_m: lateral coordinates of the free-surface nodes over the full
            width, ascending [m].
        surface_shape: free-surface elevation shape eta_n(y) at surface_y_m,
            normalised to max |eta| = 1, positive at y = +half-width [-].
    """

    omega_radps: float
    freq_Hz: float
    mass_kg_per_m: float
    mass_fraction: float
    pendulum_length_m: float
    hinge_z_m: float
    surface_y_m: np.ndarray
    surface_shape: np.ndarray


@dataclass(frozen=True)
class ModalResult:
    """Lateral sloshing modes of one tank cross-section at one fill.

    Attributes:
        a_m: horizontal semi-axis [m].
        b_m: vertical semi-axis [m].
        depth_m: liquid depth above the tank bottom [m].
        g_mps2: gravitational acceleration [m/s^2].
        rho_kgpm3: liquid density [kg/m^3].
        liquid_mass_kg_per_m: liquid mass per metre of tank [kg/m] (exact segment area).
        modes: antisymmetric modes in ascending frequency.
    """

    a_m: float
    b_m: float
    depth_m: float
    g_mps2: float
    rho_kgpm3: float
    liquid_mass_kg_per_m: float
    modes: tuple[LateralMode, ...]


# ----------------------------------------------------------------------------
# Geometry helpers
# ----------------------------------------------------------------------------


def _check_axes(a_m: float, b_m: float) -> None:
    for name, v in (("a_m", a_m), ("b_m", b_m)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite semi-axis length > 0 m, got {v!r}")


# ----------------------------------------------------------------------------
# Meshes (half domain y >= 0).  A mesh is nodes (N, 2) as (y, z), P2 triangles
# (ne, 6) [v0, v1, v2, m01, m12, m20], free-surface edges (ns, 3) [end, mid,
# end], and a mask of nodes on the symmetry line (phi = 0).
# ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Mesh:
    nodes: np.ndarray
    tri: np.ndarray
    surf_edges: np.ndarray
    fixed: np.ndarray


def _graded_points(density, x_end: float, n_fine: int = 4001) -> np.ndarray:
    """Parameters in [0, x_end] with local spacing ~ 1/density(x) (density in points per parameter unit)."""
    x = np.linspace(0.0, x_end, n_fine)
    d = density(x)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (d[1:] + d[:-1]) * np.diff(x))])
    n_seg = max(2, math.ceil(cum[-1]))
    return np.interp(np.linspace(0.0, cum[-1], n_seg + 1), cum, x)


def _ellipse_mesh(a: float, b: float, depth: float, resolution: int) -> _Mesh:
    """Boundary-conforming P2 mesh of the half liquid region {y >= 0} of the elliptical tank.

    Element size is smallest at the free surface and grows linearly with
    distance below it: the modes decay away from the surface, and near-full
    tanks have a free surface much narrower than the tank.
    """
    z_s = depth - b
    t_c = math.acos(-z_s / b)  # ellipse parameter (y, z) = (a sin t, -b cos t) of the contact point
    y_c = a * math.sin(t_c)  # free-surface half-width
    y_max = a if z_s >= 0.0 else y_c
    h_far = max(y_max, depth) / resolution
    h_s = min(h_far, 3.0 * y_c / resolution, 6.0 * depth / resolution)

    def size(z: np.ndarray) -> np.ndarray:
        return np.minimum(h_far, h_s + 0.25 * (z_s - z))

    # Boundary points: wall (A bottom -> C contact), free surface (B centre -> C,
    # excluding C), symmetry line (A -> B, excluding both ends).
    t_wall = _graded_points(lambda t: np.hypot(a * np.cos(t), b * np.sin(t)) / size(-b * np.cos(t)), t_c)
    wall = np.column_stack([a * np.sin(t_wall), -b * np.cos(t_wall)])
    n_surf = max(MAX_MODES, math.ceil(y_c / h_s))  # >= 2*MAX_MODES surface unknowns
    ys = np.linspace(0.0, y_c, n_surf + 1)[:-1]
    surf = np.column_stack([ys, np.full_like(ys, z_s)])
    zs = -b + _graded_points(lambda u: 1.0 / size(-b + u), depth)[1:-1]
    axis = np.column_stack([np.zeros_like(zs), zs])
    boundary = np.vstack([wall, surf, axis])

    # Interior: rows of a (locally) hexagonal lattice at the local size, kept
    # away from the boundary.
    rows = []
    z, k = z_s, 0
    while True:
        z -= 0.5 * math.sqrt(3.0) * float(size(np.array(z)))
        if z <= -b:
            break
        s_row = float(size(np.array(z)))
        yy = np.arange(0.5 * s_row * (k % 2), y_max, s_row)
        rows.append(np.column_stack([yy, np.full_like(yy, z)]))
        k += 1
    lattice = np.vstack(rows) if rows else np.zeros((0, 2))
    lattice = lattice[(lattice[:, 0] / a) ** 2 + (lattice[:, 1] / b) ** 2 < 1.0]
    dense_t = np.linspace(0.0, t_c, 20 * len(t_wall))
    from scipy.spatial import cKDTree

    d_wall, _ = cKDTree(np.column_stack([a * np.sin(dense_t), -b * np.cos(dense_t)])).query(lattice)
    d_min = np.minimum.reduce([d_wall, lattice[:, 0], z_s - lattice[:, 1]])
    interior = lattice[d_min > 0.55 * size(lattice[:, 1])]

    pts = np.vstack([boundary, interior])
    nodes, tri6 = _p2_mesh(pts, len(boundary), t_wall,
                           lambda t: np.column_stack([a * np.sin(t), -b * np.cos(t)]))
    tol = 1e-9 * max(a, b)
    surf_vertices = np.abs(pts[:, 1] - z_s) < tol
    surf_edges = _boundary_edges_where(tri6, lambda i, j: surf_vertices[i] & surf_vertices[j])
    fixed = np.abs(nodes[:, 0]) < tol
    return _Mesh(nodes, tri6, surf_edges, fixed)


def _p2_mesh(pts: np.ndarray, n_boundary: int, t_wall: np.ndarray, wall_at) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, (ne, 6) connectivity) of a convex domain from its points: the first
    ``n_boundary`` on the boundary, of which the first ``len(t_wall)`` on the wall at ellipse
    parameters ``t_wall`` (``wall_at(t) -> (n, 2)`` points), then interior points (moved in
    place by the smoothing)."""
    tri = _delaunay(pts)
    # A few Laplacian smoothing sweeps of the interior points improve element
    # shape near the boundary, where the lattice was cut.
    for _ in range(4):
        adj = _vertex_adjacency(tri, len(pts))
        deg = np.asarray(adj.sum(axis=1)).ravel()
        avg = (adj @ pts) / deg[:, None]
        pts[n_boundary:] = avg[n_boundary:]
        tri = _delaunay(pts)

    # Wall vertices carry their ellipse parameter so that wall-edge mid-nodes
    # can be placed on the exact ellipse (isoparametric curved edges).
    n_w = len(t_wall)
    wall_index = np.full(len(pts), -1)
    wall_index[:n_w] = np.arange(n_w)

    def midpoint(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        mid = 0.5 * (pts[i] + pts[j])
        on_wall = (wall_index[i] >= 0) & (wall_index[j] >= 0) & (np.abs(wall_index[i] - wall_index[j]) == 1)
        tm = 0.5 * (t_wall[wall_index[i[on_wall]]] + t_wall[wall_index[j[on_wall]]])
        mid[on_wall] = wall_at(tm)
        return mid

    return _add_midnodes(pts, tri, midpoint)


def _rect_mesh(width: float, depth: float, n_y: int, n_z: int) -> _Mesh:
    """Structured P2 mesh of the half rectangle [0, W/2] x [-h, 0] (free surface at z = 0).

    Private verification path: the rectangular tank has closed-form modes.
    """
    yv = np.linspace(0.0, width / 2, n_y + 1)
    zv = np.linspace(-depth, 0.0, n_z + 1)
    Y, Z = np.meshgrid(yv, zv, indexing="ij")
    pts = np.column_stack([Y.ravel(), Z.ravel()])
    idx = np.arange(pts.shape[0]).reshape(n_y + 1, n_z + 1)
    p00, p10, p01, p11 = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()
    tri = np.vstack([np.column_stack([p00, p10, p11]), np.column_stack([p00, p11, p01])])
    nodes, tri6 = _add_midnodes(pts, tri, lambda i, j: 0.5 * (pts[i] + pts[j]))
    tol = 1e-9 * max(width, depth)
    top = np.abs(pts[:, 1]) < tol
    surf_edges = _boundary_edges_where(tri6, lambda i, j: top[i] & top[j])
    return _Mesh(nodes, tri6, surf_edges, np.abs(nodes[:, 0]) < tol)


def _delaunay(pts: np.ndarray) -> np.ndarray:
    from scipy.spatial import Delaunay

    tri = Delaunay(pts).simplices
    p = pts[tri]
    area2 = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    # The domain is convex, so the hull is the domain; drop only the
    # zero-area slivers Qhull may leave along the straight boundary lines.
    scale = np.max(np.ptp(pts, axis=0)) ** 2
    keep = np.abs(area2) > 1e-10 * scale
    tri = tri[keep]
    flip = area2[keep] < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return tri


def _vertex_adjacency(tri: np.ndarray, n: int) -> sp.csr_matrix:
    import scipy.sparse as sp

    e = np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e = np.vstack([e, e[:, ::-1]])
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    adj.data[:] = 1.0
    return adj


def _add_midnodes(pts: np.ndarray, tri: np.ndarray, midpoint) -> tuple[np.ndarray, np.ndarray]:
    """Append one mid-edge node per unique edge; returns nodes and (ne, 6) connectivity."""
    edges = np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    mids = midpoint(uniq[:, 0], uniq[:, 1])
    nodes = np.vstack([pts, mids])
    m = len(pts) + inv.reshape(3, -1).T
    return nodes, np.column_stack([tri, m])


def _boundary_edges_where(tri6: np.ndarray, predicate) -> np.ndarray:
    """(end, mid, end) triples of element edges whose end vertices satisfy predicate."""
    local = ((0, 1, 3), (1, 2, 4), (2, 0, 5))
    out = [tri6[:, [i, m, j]][predicate(tri6[:, i], tri6[:, j])] for i, j, m in local]
    e = np.vstack(out)
    _, first = np.unique(np.sort(e[:, [0, 2]], axis=1), axis=0, return_index=True)
    return e[np.sort(first)]


# ----------------------------------------------------------------------------
# P2 isoparametric assembly
# ----------------------------------------------------------------------------

# Dunavant degree-4 rule on the reference triangle (weights sum to 1).
_QA, _QB = 0.445948490915965, 0.091576213509771
_QW1, _QW2 = 0.223381589678011, 0.109951743655322
_QP = np.array([[_QA, _QA], [1 - 2 * _QA, _QA], [_QA, 1 - 2 * _QA],
                [_QB, _QB], [1 - 2 * _QB, _QB], [_QB, 1 - 2 * _QB]])
_QWT = 0.5 * np.array([_QW1] * 3 + [_QW2] * 3)


def _p2_shape(xi: float, eta: float) -> tuple[np.ndarray, np.ndarray]:
    """P2 shape functions (6,) and reference gradients (6, 2) at (xi, eta)."""
    l0, l1, l2 = 1.0 - xi - eta, xi, eta
    n = np.array([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0])
    # d/dxi and d/deta with dl0 = (-1, -1), dl1 = (1, 0), dl2 = (0, 1)
    dl = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    dn = np.empty((6, 2))
    dn[0] = (4 * l0 - 1) * dl[0]
    dn[1] = (4 * l1 - 1) * dl[1]
    dn[2] = (4 * l2 - 1) * dl[2]
    dn[3] = 4 * (l0 * dl[1] + l1 * dl[0])
    dn[4] = 4 * (l1 * dl[2] + l2 * dl[1])
    dn[5] = 4 * (l2 * dl[0] + l0 * dl[2])
    return n, dn


_SHAPES = [_p2_shape(*q) for q in _QP]


@dataclass(frozen=True)
class _System:
    K: sp.csr_matrix  # stiffness int grad(N_i).grad(N_j) dA
    MF: sp.csr_matrix  # free-surface mass int N_i N_j dy
    f_y: np.ndarray  # int_F y N_j dy  (half surface)
    g_y: np.ndarray  # int_Omega dN_j/dy dA
    r_x: np.ndarray  # int_Omega (y dN_j/dz - z dN_j/dy) dA


def _assemble(mesh: _Mesh) -> _System:
    import scipy.sparse as sp

    nodes, tri = mesh.nodes, mesh.tri
    n = len(nodes)
    X = nodes[tri]  # (ne, 6, 2)
    ne = len(tri)
    Ke = np.zeros((ne, 6, 6))
    gy = np.zeros((ne, 6))
    rx = np.zeros((ne, 6))
    for (shp, dshp), w in zip(_SHAPES, _QWT, strict=True):
        J = np.einsum("eka,kb->eab", X, dshp)  # d(y,z)/d(xi,eta)
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        if np.any(det <= 0.0):
            raise RuntimeError("mesh generation produced an inverted element")
        inv = np.empty_like(J)
        inv[:, 0, 0], inv[:, 1, 1] = J[:, 1, 1] / det, J[:, 0, 0] / det
        inv[:, 0, 1], inv[:, 1, 0] = -J[:, 0, 1] / det, -J[:, 1, 0] / det
        grad = np.einsum("kb,eba->eka", dshp, inv)  # (ne, 6, 2) physical gradients
        wd = w * det
        Ke += wd[:, None, None] * np.einsum("eka,ela->ekl", grad, grad)
        yq, zq = shp @ X[:, :, 0].T, shp @ X[:, :, 1].T
        gy += wd[:, None] * grad[:, :, 0]
        rx += wd[:, None] * (yq[:, None] * grad[:, :, 1] - zq[:, None] * grad[:, :, 0])
    rows = np.repeat(tri, 6, axis=1).ravel()
    cols = np.tile(tri, (1, 6)).ravel()
    K = sp.csr_matrix((Ke.ravel(), (rows, cols)), shape=(n, n))
    g_y = np.bincount(tri.ravel(), gy.ravel(), minlength=n)
    r_x = np.bincount(tri.ravel(), rx.ravel(), minlength=n)

    # Free-surface edges are straight with centred mid-nodes: exact 1-D P2 mass.
    e = mesh.surf_edges
    L = np.abs(nodes[e[:, 2], 0] - nodes[e[:, 0], 0])
    me = np.array([[4.0, 2.0, -1.0], [2.0, 16.0, 2.0], [-1.0, 2.0, 4.0]]) / 30.0
    MF = sp.csr_matrix(((L[:, None, None] * me).ravel(),
                        (np.repeat(e, 3, axis=1).ravel(), np.tile(e, (1, 3)).ravel())), shape=(n, n))
    # int y N_j over an edge; y is linear along it, so use the mass matrix.
    f_y = np.asarray(MF @ nodes[:, 0]).ravel()
    return _System(K, MF, f_y, g_y, r_x)


@dataclass(frozen=True)
class _RawModes:
    lam: np.ndarray  # (m,) eigenvalues lambda = omega^2/g [1/m]
    s_nodes: np.ndarray  # free-surface node indices sorted by y (half, incl. y = 0)
    phi_s: np.ndarray  # (len(s_nodes), m) surface potentials
    int_y_phi: np.ndarray  # (m,) int_F(half) y phi dy
    int_phi2: np.ndarray  # (m,) int_F(half) phi^2 dy
    wall_fy: np.ndarray  # (m,) int_wall(half) phi n_y ds
    wall_mx: np.ndarray  # (m,) int_wall(half) phi (y n_z - z n_y) ds


def _solve(mesh: _Mesh, n_modes: int) -> _RawModes:
    """Lowest antisymmetric Steklov modes on a half-domain mesh."""
    import scipy.linalg
    import scipy.sparse.linalg as spla

    sysm = _assemble(mesh)
    n = len(mesh.nodes)
    on_surf = np.zeros(n, bool)
    on_surf[mesh.surf_edges.ravel()] = True
    S = np.flatnonzero(on_surf & ~mesh.fixed)
    I = np.flatnonzero(~on_surf & ~mesh.fixed)
    K = sysm.K
    K_II = K[I][:, I].tocsc()
    K_IS = K[I][:, S].toarray()
    lu = spla.splu(K_II)
    X = lu.solve(K_IS)  # interior response to unit surface potentials
    schur = K[S][:, S].toarray() - K_IS.T @ X
    schur = 0.5 * (schur + schur.T)
    M_SS = sysm.MF[S][:, S].toarray()
    lam, vec = scipy.linalg.eigh(schur, M_SS, subset_by_index=[0, n_modes - 1])
    phi = np.zeros((n, n_modes))
    phi[S] = vec
    phi[I] = -X @ vec

    # Free-surface integrals, and wall integrals by the divergence theorem over
    # the half domain (phi = 0 on y = 0; on the flat surface n = (0, 1)):
    #   int_wall phi n_y           = int_Omega phi_y dA
    #   int_wall phi (y n_z - z n_y) = int_Omega (y phi_z - z phi_y) dA - int_F y phi dy
    int_y_phi = sysm.f_y @ phi
    int_phi2 = np.einsum("ik,ik->k", phi, sysm.MF @ phi)
    wall_fy = sysm.g_y @ phi
    wall_mx = sysm.r_x @ phi - int_y_phi

    s_nodes = np.flatnonzero(on_surf)
    s_nodes = s_nodes[np.argsort(mesh.nodes[s_nodes, 0])]
    return _RawModes(lam, s_nodes, phi[s_nodes], int_y_phi, int_phi2, wall_fy, wall_mx)


def _to_modes(mesh: _Mesh, raw: _RawModes, g: float, rho: float, liquid_mass: float) -> tuple[LateralMode, ...]:
    y_half = mesh.nodes[raw.s_nodes, 0]
    y_full = np.concatenate([-y_half[:0:-1], y_half])  # y = 0 node appears once
    modes = []
    for k, lam in enumerate(raw.lam):
        eta_half = raw.phi_s[:, k]  # linear kinematics: eta ~ d(phi)/dz = lambda * phi on z = z_s
        eta_half = eta_half / np.max(np.abs(eta_half))
        if eta_half[-1] < 0:
            eta_half = -eta_half
        eta_full = np.concatenate([-eta_half[:0:-1], eta_half])
        omega = math.sqrt(g * float(lam))
        # Full-width integrals are twice the half-width ones for an odd phi.
        mass = rho * lam * (2.0 * raw.int_y_phi[k]) ** 2 / (2.0 * raw.int_phi2[k])
        y_full.setflags(write=False)
        eta_full.setflags(write=False)
        modes.append(LateralMode(
            omega_radps=omega,
            freq_Hz=omega / (2.0 * math.pi),
            mass_kg_per_m=float(mass),
            mass_fraction=float(mass / liquid_mass),
            pendulum_length_m=g / omega**2,
            # Lateral force F_y and roll moment M_x share the factor -rho*phi_t;
            # a force F_y acting at height z gives M_x = -z F_y.
            hinge_z_m=float(-raw.wall_mx[k] / raw.wall_fy[k]),
            surface_y_m=y_full,
            surface_shape=eta_full,
        ))
    return tuple(modes)


# ----------------------------------------------------------------------------
# Public entry point
# ----------------------------------------------------------------------------


def lateral_modes(
    a_m: float,
    b_m: float,
    depth_m: float,
    n_modes: int = 3,
    *,
    g_mps2: float = 9.81,
    rho_kgpm3: float = 1000.0,
    resolution: int = DEFAULT_RESOLUTION,
) -> ModalResult:
    """Antisymmetric (lateral) linear sloshing modes of a horizontal elliptical tank.

    Args:
        a_m: horizontal (lateral, y) semi-axis [m], > 0.
        b_m: vertical (z) semi-axis [m], > 0.
        depth_m: liquid depth above the tank bottom [m]; supported range is
            MIN_DEPTH_RATIO..MAX_DEPTH_RATIO (2 %..98 %) of the tank height 2*b_m.
        n_modes: number of lateral modes to return, 1..MAX_MODES.
        g_mps2: gravitational acceleration [m/s^2], > 0.
        rho_kgpm3: liquid density [kg/m^3], > 0.
        resolution: mesh resolution (8..200): the far-field element size is
            max(depth, liquid half-width)/resolution, refined towards the free
            surface.  At the default, f1, m1 and the hinge height are converged
            to ~1e-5 at mid fills and ~2e-4 near the 2 %/98 % limits; modes
            2-3 to ~1e-4 (up to ~1 % in frequency near full, where their
            masses are negligible).

    Returns:
        ModalResult with modes in ascending frequency; lengths in the tank frame
        (origin at the tank centre, y lateral, z up).

    Results are cached on the rounded arguments, so repeated calls are cheap.
    """
    _check_axes(a_m, b_m)
    if not (isinstance(depth_m, (int, float, np.floating, np.integer)) and math.isfinite(depth_m)
            and 0.0 < depth_m < 2.0 * b_m):
        raise ValueError(f"depth_m must lie in (0, 2*b_m) = (0, {2 * b_m:g}) m, got {depth_m!r}")
    ratio = depth_m / (2.0 * b_m)
    if not MIN_DEPTH_RATIO <= ratio <= MAX_DEPTH_RATIO:
        raise ValueError(
            f"depth_m = {depth_m:g} m is {100 * ratio:.3g} % of the tank height 2*b_m; the sloshing problem "
            f"degenerates near empty/full, supported range is {100 * MIN_DEPTH_RATIO:g} %..{100 * MAX_DEPTH_RATIO:g} % "
            f"of 2*b_m, i.e. depth_m in [{MIN_DEPTH_RATIO * 2 * b_m:g}, {MAX_DEPTH_RATIO * 2 * b_m:g}] m")
    if not (isinstance(n_modes, (int, np.integer)) and 1 <= n_modes <= MAX_MODES):
        raise ValueError(f"n_modes must be an integer in 1..{MAX_MODES}, got {n_modes!r}")
    for name, v in (("g_mps2", g_mps2), ("rho_kgpm3", rho_kgpm3)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    if not (isinstance(resolution, (int, np.integer)) and 8 <= resolution <= 200):
        raise ValueError(f"resolution must be an integer in 8..200, got {resolution!r}")

    def r(x: float) -> float:
        return float(f"{float(x):.12g}")

    return _lateral_modes_cached(r(a_m), r(b_m), r(depth_m), int(n_modes), r(g_mps2), r(rho_kgpm3), int(resolution))


def _encode(r: ModalResult) -> dict[str, Any]:
    head = {k: getattr(r, k) for k in ("a_m", "b_m", "depth_m", "g_mps2", "rho_kgpm3", "liquid_mass_kg_per_m")}
    modes = [{**{k: getattr(m, k) for k in ("omega_radps", "freq_Hz", "mass_kg_per_m", "mass_fraction",
                                             "pendulum_length_m", "hinge_z_m")},
              "surface_y_m": m.surface_y_m.tolist(), "surface_shape": m.surface_shape.tolist()} for m in r.modes]
    return {**head, "modes": modes}


def _decode(d: dict[str, Any]) -> ModalResult:
    modes = []
    for m in d["modes"]:
        y, eta = np.array(m["surface_y_m"], float), np.array(m["surface_shape"], float)
        y.setflags(write=False)
        eta.setflags(write=False)
        modes.append(LateralMode(**{**m, "surface_y_m": y, "surface_shape": eta}))
    return ModalResult(**{**d, "modes": tuple(modes)})


@functools.lru_cache(maxsize=256)
@disk_memo("modes", (Path(__file__), Path(__file__).with_name("tank.py")), _encode, _decode)
def _lateral_modes_cached(a: float, b: float, depth: float, n_modes: int, g: float, rho: float,
                          resolution: int) -> ModalResult:
    mesh = _ellipse_mesh(a, b, depth, resolution)
    raw = _solve(mesh, n_modes)
    liquid_mass = rho * EllipticalTank(a_m=a, b_m=b).fill_from_depth(depth) * math.pi * a * b
    modes = _to_modes(mesh, raw, g, rho, liquid_mass)
    return ModalResult(a_m=a, b_m=b, depth_m=depth, g_mps2=g, rho_kgpm3=rho,
                       liquid_mass_kg_per_m=liquid_mass, modes=modes)
