"""The liquid as its first N linear lateral sloshing modes over the exact quasi-static liquid.

Each of the first ``N`` lateral modes of the tank section (:func:`cosim.physics.modal.lateral_modes`)
is its equivalent linear pendulum: modal mass ``m_n`` (per metre times the tank length),
length ``L_n = g / omega_n^2``, hinged at ``H_n`` above the tank centre (where the mode's
lateral wall force acts), bob at ``z_bn = H_n - L_n``. Its angle ``theta_n`` is the mode angle
of :mod:`cosim.sensing.board_modes` (what the float board sees of it is ``k_n theta_n``).
Higher modes, and the rest of the liquid, follow the exact quasi-static surface.

Equations (tank axes, y left, z up; angles positive counter-clockwise about +x; inputs
``u = [Y'', Z'', phi, phi', phi'']`` as everywhere, README Conventions)::

    f_y = Y'' cos(phi) + (Z'' + g) sin(phi)        specific force at the tank centre
    f_z = -Y'' sin(phi) + (Z'' + g) cos(phi)
    theta_eq,n = atan2(-(f_y - phi'' z_bn), f_z)   where the pendulum would hang (exact)
    theta_n'' = -omega_n^2 (theta_n - theta_eq,n) - 2 zeta_n omega_n theta_n'

A pendulum hinged at the rotation centre of a circular tank gives zero response to roll
about it, as an ideal liquid in a circle does (the ``phi'' z_bn`` term). Loads of the liquid on
the tank (Fy, Fz, Mx about the tank centre, Fz with the weight)::

    loads = loads_qs(u) + sum_n [ m_n g d_n + c_n m_n L_n theta_n',
                                  0,
                                  -m_n g H_n d_n - z_bn c_n m_n L_n theta_n' ]
    d_n = theta_n - theta_eq,n,  c_n = 2 zeta_n omega_n

with ``loads_qs`` the exact quasi-static liquid (:class:`cosim.pendulum.models.QuasiStaticModel`:
the whole liquid at the c.g. of the tilted level surface), so a liquid at rest under any
steady specific force has exactly the quasi-static loads, and each mode adds the momentum
its bob carries away from equilibrium (first order in ``d_n``).

``mode1_moment = "tilted-cg"`` (default) replaces mode 1's first-order moment
``-m_1 g H_1 d_1`` by the same share of the exact moment the whole liquid's c.g. would give at
the mode's angle: ``alpha_1 [M(theta_1) - M(theta_eq,1)]`` with
``M(theta) = m (z_cg(theta) f_y - y_cg(theta) f_z)`` (tilted-surface c.g., exact) and
``alpha_1 = -m_1 g H_1 / M'(0)``: identical for small angles, it follows the c.g. locus's
curvature at the 10-20 deg the first mode reaches in lane changes (on the one-way CFD truth
runs it takes 2-11 % off the modal observer's Mx error, on every tuning case).

``frequency_law = "tilted"`` lets the frequencies follow the specific force: linearised about
the tilted quasi-static state the liquid has ``omega_n^2 = |f| lambda_n(alpha)``
(:mod:`cosim.physics.modal_tilted`), so every mode's frequency is scaled by ``sqrt(|f| / g)`` and mode
1's also by ``sqrt(lambda_1(alpha) / lambda_1(0))`` at the quasi-static tilt
``alpha = atan2(f_y, f_z)`` (the higher modes' tilt factors are left at 1: the modes of the
tilted domain are no longer symmetric or antisymmetric and would need tracking; their
loads are small). The load matrix keeps the untilted frequencies (they only enter its
damping terms). ``fixed`` keeps ``omega_n`` constant.

Time stepping: exact for inputs linear in time over the step (first-order hold of
``theta_eq``) and frequencies constant over it, one 2N x 2N transition matrix per distinct
step and frequency factor, keyed by the step in nanoseconds and the factors in steps of
:data:`FACTOR_STEP`. State order ``[theta_1..theta_N, theta_1'..theta_N']`` [rad, rad/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cosim.common.errors import check_range
from cosim.common.linalg import expm
from cosim.pendulum.models import QuasiStaticModel
from cosim.physics.modal import MAX_MODES
from cosim.physics.tank import EllipticalTank

if TYPE_CHECKING:  # imported where used (frequency_law: tilted only)
    from cosim.physics.modal_tilted import TiltFactor

MODE1_MOMENTS = ("tilted-cg", "linear")
FREQUENCY_LAWS = ("fixed", "tilted")
FACTOR_STEP = 1e-3
"""Quantum of the frequency factors of ``frequency_law: tilted`` [-], so that a run reuses a
bounded set of transition matrices (about 50 per modal observer over the one-way CFD CDLC
instead of one per update): a phase error below 0.005 of a cycle over 10 cycles; modal-kf's
CDLC Mx error differs by 0.01 % from a quantum of 2e-4, which made ~10 times as many matrices
(0.3 s of the main run)."""


@dataclass(frozen=True)
class ModalOptions:
    """How the modal liquid is built.

    Attributes:
        n_modes: modes with dynamics (1..10); the others are quasi-static.
        damping_ratio: modal damping ratio zeta of every mode [-].
        frequency_scale: multiplies every omega_n [-] (CFD sloshing at finite amplitude runs a
            few per cent above linear theory).
        mode1_moment: ``tilted-cg`` or ``linear`` (module docstring).
        frequency_law: ``fixed`` or ``tilted`` (frequencies follow the specific force, module
            docstring).
    """

    n_modes: int = 2
    damping_ratio: float = 0.03
    frequency_scale: float = 1.0
    mode1_moment: str = "tilted-cg"
    frequency_law: str = "fixed"

    def __post_init__(self) -> None:
        check_range("n_modes", self.n_modes, ge=1, le=MAX_MODES)
        check_range("damping_ratio", self.damping_ratio, ge=0.0, le=1.0)
        check_range("frequency_scale", self.frequency_scale, gt=0.5, lt=2.0)
        if self.mode1_moment not in MODE1_MOMENTS:
            raise ValueError(f"mode1_moment: got {self.mode1_moment!r}; allowed: {list(MODE1_MOMENTS)}")
        if self.frequency_law not in FREQUENCY_LAWS:
            raise ValueError(f"frequency_law: got {self.frequency_law!r}; allowed: {list(FREQUENCY_LAWS)}")


def _ns(dt_s: float) -> int:
    return round(dt_s * 1e9)


class ModalLiquid:
    """First N lateral modes as linear pendulums over the quasi-static liquid (module docstring)."""

    def __init__(self, tank: EllipticalTank, fill: float, options: ModalOptions | None = None) -> None:
        from cosim.pendulum.defaults import modes

        self.tank, self.fill = tank, fill
        self.opt = options or ModalOptions()
        n = self.opt.n_modes
        res = modes(tank, fill, n)
        self.g = tank.g_mps2
        self.omega = np.array([m.omega_radps for m in res.modes]) * self.opt.frequency_scale
        self.mass_kg = np.array([m.mass_kg_per_m for m in res.modes]) * tank.length_m
        self.length_m = self.g / self.omega**2
        self.hinge_z_m = np.array([m.hinge_z_m for m in res.modes])
        self.bob_z_m = self.hinge_z_m - np.array([m.pendulum_length_m for m in res.modes])
        self.c = 2.0 * self.opt.damping_ratio * self.omega
        self.n = n
        self.qs = QuasiStaticModel(tank, fill)
        eps = 1e-4
        dy_cg = tank.cg_tilted(fill, eps)[0] - tank.cg_tilted(fill, -eps)[0]
        slope = -self.qs.liquid_mass_kg * self.g * dy_cg / (2 * eps)
        self.alpha1 = -self.mass_kg[0] * self.g * self.hinge_z_m[0] / slope
        """Mode 1's share of the whole liquid's c.g. moment per angle [-] (``tilted-cg``)."""
        self.J = self._load_matrix()
        """(3, 2N) loads per unit (theta - theta_eq, theta') of each mode (first order)."""
        self._disc: dict[tuple[int, tuple[int, int]], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.tilt: TiltFactor | None = None
        """Mode 1's tilted-surface factor (``frequency_law: tilted``), else None."""
        if self.opt.frequency_law == "tilted":
            from cosim.physics.modal_tilted import TiltFactor

            self.tilt = TiltFactor(tank.a_m, tank.b_m, tank.depth_from_fill(fill))

    # --- inputs -----------------------------------------------------------------------------
    def specific_force(self, u: np.ndarray) -> tuple[float, float]:
        """(f_y, f_z) [m/s^2] at the tank centre, tank axes."""
        ay, az, phi = float(u[0]), float(u[1]), float(u[2])
        c, s = math.cos(phi), math.sin(phi)
        return ay * c + (az + self.g) * s, -ay * s + (az + self.g) * c

    def equilibrium(self, u: np.ndarray) -> np.ndarray:
        """theta_eq,n (n,) [rad]: where each mode's pendulum would hang under ``u``."""
        fy, fz = self.specific_force(u)
        return np.arctan2(-(fy - float(u[4]) * self.bob_z_m), fz)


    def rest_state(self) -> np.ndarray:
        return np.zeros(2 * self.n)

    def static_state(self, u: np.ndarray) -> np.ndarray:
        """At rest relative to the tank under steady inputs ``u``."""
        return np.concatenate([self.equilibrium(u), np.zeros(self.n)])

    # --- dynamics ---------------------------------------------------------------------------
    def frequency_key(self, u: np.ndarray) -> tuple[int, int]:
        """The frequency factors under inputs ``u`` in steps of :data:`FACTOR_STEP`: (all
        modes' effective-gravity factor, mode 1's tilt factor); (0, 0) for ``fixed``."""
        if self.tilt is None:
            return (0, 0)
        fy, fz = self.specific_force(u)
        # sqrt(fy^2 + fz^2), not hypot: modal-kf's compiled twin (_filters.c) does the same arithmetic
        gravity = math.sqrt(math.sqrt(fy * fy + fz * fz) / self.g)
        tilt = math.sqrt(self.tilt(math.atan2(fy, fz)))
        return (round((gravity - 1.0) / FACTOR_STEP), round((tilt - 1.0) / FACTOR_STEP))

    def discrete(self, dt_s: float, key: tuple[int, int] = (0, 0)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Phi, G0, G1): ``x_{k+1} = Phi x_k + G0 w_k + G1 w_{k+1}`` exact for ``w = theta_eq``
        linear over the step ``dt_s`` [s], with the frequencies of :meth:`frequency_key`
        ``key`` (cached per step in ns and key, and computed from that rounded step: the
        matrices must not depend on which rounding of it came first, or a resumed run would
        differ from an uninterrupted one)."""
        ck = (_ns(dt_s), key)
        if ck not in self._disc:
            dt_s = ck[0] * 1e-9
            n2, n = 2 * self.n, self.n
            omega = self.omega * (1.0 + FACTOR_STEP * key[0])
            omega[0] *= 1.0 + FACTOR_STEP * key[1]
            A = np.zeros((n2, n2))
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -np.diag(omega**2)
            A[n:, n:] = -np.diag(self.c * omega / self.omega)  # the same damping ratio
            B = np.vstack([np.zeros((n, n)), np.diag(omega**2)])  # input: theta_eq
            M = np.zeros((n2 + 2 * n, n2 + 2 * n))
            M[:n2, :n2] = A * dt_s
            M[:n2, n2:n2 + n] = B * dt_s
            M[n2:n2 + n, n2 + n:] = np.eye(n)
            E = expm(M)
            Phi, Ga, Gb = E[:n2, :n2], E[:n2, n2:n2 + n], E[:n2, n2 + n:]
            self._disc[ck] = (Phi, Ga - Gb, Gb)
        return self._disc[ck]

    def step(self, x: np.ndarray, u0: np.ndarray, u1: np.ndarray, dt_s: float) -> np.ndarray:
        """State after ``dt_s`` [s] from ``x`` with inputs linear from ``u0`` to ``u1`` (the
        frequencies of ``u1``)."""
        return self.step_eq(x, self.equilibrium(u0), self.equilibrium(u1), dt_s, self.frequency_key(u1))

    def step_eq(self, x: np.ndarray, eq0: np.ndarray, eq1: np.ndarray, dt_s: float,
                key: tuple[int, int] = (0, 0)) -> np.ndarray:
        """:meth:`step` with the equilibrium angles of ``u0`` and ``u1`` and the frequency key given."""
        Phi, G0, G1 = self.discrete(dt_s, key)
        return Phi @ x + G0 @ eq0 + G1 @ eq1

    # --- outputs ----------------------------------------------------------------------------
    def _load_matrix(self) -> np.ndarray:
        n, m, L, c = self.n, self.mass_kg, self.length_m, self.c
        J = np.zeros((3, 2 * n))
        J[0, :n] = m * self.g
        J[0, n:] = c * m * L
        J[2, :n] = -m * self.g * self.hinge_z_m
        J[2, n:] = -self.bob_z_m * c * m * L
        return J

    def loads(self, x: np.ndarray, u: np.ndarray, eq: np.ndarray | None = None) -> np.ndarray:
        """(Fy [N], Fz [N], Mx [N m]) of the liquid on the tank, tank axes, Mx about the tank
        centre (module docstring); ``eq``: ``equilibrium(u)`` if the caller has it."""
        if eq is None:
            eq = self.equilibrium(u)
        d = np.array(x, float)
        d[:self.n] -= eq
        out = self.qs.loads(np.zeros(0), u) + self.J @ d
        if self.opt.mode1_moment == "tilted-cg":
            fy, fz = self.specific_force(u)
            out[2] += (self.alpha1 * (self._cg_moment(float(x[0]), fy, fz) - self._cg_moment(float(eq[0]), fy, fz))
                       - self.J[2, 0] * d[0])
        return out

    def _cg_moment(self, theta: float, fy: float, fz: float) -> float:
        """Moment [N m] about the tank centre of the whole liquid at the c.g. of a surface
        tilted by ``theta``, under the specific force (fy, fz) [m/s^2]."""
        y, z = self.tank.cg_tilted(self.fill, theta)
        return self.qs.liquid_mass_kg * (z * fy - y * fz)

    def quasi_static_angle(self, u: np.ndarray) -> float:
        """Exact quasi-static free-surface angle [rad] under ``u`` (what the higher modes follow)."""
        fy, fz = self.specific_force(u)
        return math.atan2(-fy, fz)


class ModalSloshModel:
    """The modal liquid as a :class:`cosim.pendulum.models.SloshModel` (kind ``modal``): what the
    ``modal`` fluid backend steps and the sensing chain renders (no fitting: linear theory at
    any fill, :class:`ModalOptions`). State ``[theta_1..theta_N, theta_1'..theta_N']``, stepped
    exactly (``nsub`` is not needed); its free surface
    (:func:`cosim.sensing.surface.surface_from_model`) is the quasi-static plane plus each mode's
    shape, ``(theta_n - theta_qs) c_n eta_n`` across it, so an ideal float board reads the
    modal observers' measurement model (:mod:`cosim.sensing.board_modes`)."""

    kind = "modal"

    def __init__(self, tank: EllipticalTank, fill: float, options: ModalOptions | None = None) -> None:
        self.tank, self.fill = tank, check_range("fill", fill, gt=0.0, lt=1.0, why="area fill ratio")
        self.liquid = ModalLiquid(tank, fill, options)
        self.state_size = 2 * self.liquid.n

    @property
    def liquid_mass_kg(self) -> float:
        return float(self.liquid.qs.liquid_mass_kg)

    def rest_state(self) -> np.ndarray:
        return self.liquid.rest_state()

    def static_state(self, u: np.ndarray) -> np.ndarray:
        return self.liquid.static_state(u)

    def step(self, x: np.ndarray, u0: np.ndarray, dt: float, u1: np.ndarray | None = None,
             nsub: int = 1) -> np.ndarray:
        return self.liquid.step(np.asarray(x, float), u0, u0 if u1 is None else u1, dt)

    def loads(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self.liquid.loads(x, u)

    def surface_angle(self, x: np.ndarray, u: np.ndarray) -> float:
        """The quasi-static surface angle [rad] (the plane the modes' shapes are drawn across)."""
        return self.liquid.quasi_static_angle(u)
