"""Sloshing models bound to a tank and fill: the pendulums, the quasi-static and the rigid liquid.

All models share one small interface (:class:`SloshModel`): a state vector, a fixed-step
integrator, and the loads of the liquid ON the tank, ``(Fy, Fz, Mx)`` in rolled tank
(trailer-body) axes, Mx about the tank centre, ISO signs (DESIGN section 2). At rest
``Fz = -m g``.

Inputs ``u`` are the tank-centre kinematics ``[Y'', Z'', phi, phi', phi'']``: inertial lateral
and vertical acceleration [m/s^2] in the road-plane frame (not rolled), roll angle [rad],
rate [rad/s] and acceleration [rad/s^2].
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from cosim.common.errors import check_range
from cosim.pendulum.kernels import N_DOF, Kernels, Stepper, kernel_params
from cosim.pendulum.params import (
    DMTPParams,
    PendulumParams,
    SPParams,
    TPParams,
    TPSPParams,
    rest_angle_of_mass,
)
from cosim.physics.tank import EllipticalTank

KINDS: tuple[str, ...] = ("sp", "linear-sp", "tp", "dmtp", "tpsp", "quasi-static", "rigid")
"""Every sloshing-model kind, by the name used in scenarios."""


def surface_angle_of_inputs(u: np.ndarray, g_mps2: float) -> float:
    """Free-surface angle [rad] in tank axes at equilibrium under the inputs ``u``.

    The surface is normal to the specific force ``A = R(-phi) (Y'', Z'' + g)`` (tank axes),
    so ``theta = atan2(-A_y, A_z)``: for a level tank ``tan(theta) = -Y''/g``.
    """
    ay, az, phi = float(u[0]), float(u[1]), float(u[2])
    c, s = math.cos(phi), math.sin(phi)
    a_y = ay * c + (az + g_mps2) * s
    a_z = -ay * s + (az + g_mps2) * c
    return math.atan2(-a_y, a_z)


class SloshModel(Protocol):
    """What the co-simulation, the observers and the fitting need from a sloshing model.

    Call order: construct (validates) -> ``rest_state`` or ``static_state`` -> ``step``* with
    ``loads`` at any time. Models hold no state: states are plain arrays.
    """

    kind: str
    tank: EllipticalTank
    fill: float
    state_size: int

    @property
    def liquid_mass_kg(self) -> float: ...

    def rest_state(self) -> np.ndarray: ...

    def static_state(self, u: np.ndarray) -> np.ndarray: ...

    def step(self, x: np.ndarray, u0: np.ndarray, dt: float, u1: np.ndarray | None = None,
             nsub: int = 1) -> np.ndarray: ...

    def loads(self, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def surface_angle(self, x: np.ndarray, u: np.ndarray) -> float: ...


_KERNEL_OF = {"sp": "sp", "linear-sp": "lsp", "tp": "tp", "dmtp": "dmtp", "tpsp": "tpsp"}
_PARAMS_OF = {"sp": SPParams, "linear-sp": SPParams, "tp": TPParams, "dmtp": DMTPParams, "tpsp": TPSPParams}
_KERNELS: dict[tuple[str, bool], Kernels] = {}


def kernels_for(kind: str, native: bool = True) -> Kernels:
    """The (shared, cached) kernels of a pendulum kind."""
    key = (_KERNEL_OF[kind], native)
    if key not in _KERNELS:
        _KERNELS[key] = Kernels(key[0], len(kernel_params(key[0])), N_DOF[key[0]], prefer_native=native)
    return _KERNELS[key]


class PendulumModel:
    """A pendulum model (SP, linearised SP, TP, DMTP or TPSP) of the liquid in a tank.

    State ``x = [theta_1 .. theta_n, theta_1' .. theta_n']`` [rad, rad/s], angles relative to
    tank axes (positive counter-clockwise about +x, like roll).

    Args:
        kind: one of ``sp``, ``linear-sp``, ``tp``, ``dmtp``, ``tpsp``.
        params: the matching parameter set (``SPParams`` for both SP kinds).
        tank: the tank; fill: area fill ratio (0, 1).
        native: use the compiled C kernels when available (default) or force NumPy.
    """

    def __init__(self, kind: str, params: PendulumParams, tank: EllipticalTank, fill: float,
                 *, native: bool = True) -> None:
        if kind not in _KERNEL_OF:
            raise ValueError(f"kind: got {kind!r}; allowed: {sorted(_KERNEL_OF)}")
        if not isinstance(params, _PARAMS_OF[kind]):
            raise TypeError(f"{kind}: params must be {_PARAMS_OF[kind].__name__}, got {type(params).__name__}")
        self.kind = kind
        self.params = params
        self.tank = tank
        self.fill = check_range("fill", fill, gt=0.0, lt=1.0, why="area fill ratio")
        self.p = params.kernel_vector(tank, self.fill)
        self.kernels = kernels_for(kind, native)
        self.n_dof = self.kernels.n_dof
        self.state_size = self.kernels.state_size
        names = kernel_params(_KERNEL_OF[kind])
        self._pindex = {n: i for i, n in enumerate(names)}

    def param(self, name: str) -> float:
        """Value of one kernel parameter (e.g. ``m0_kg``, ``z0_m`` as derived)."""
        return float(self.p[self._pindex[name]])

    @property
    def liquid_mass_kg(self) -> float:
        return self.tank.liquid_mass_kg(self.fill)

    def rest_state(self) -> np.ndarray:
        return np.zeros(self.state_size)

    def static_state(self, u: np.ndarray) -> np.ndarray:
        """Equilibrium state under constant inputs ``u`` (zero rates).

        Every mass hangs along the specific force: the rod angles equal the surface angle
        and the trammel parameter satisfies ``atan2(bp sin th, ap cos th) = surface angle``.
        """
        th = surface_angle_of_inputs(np.asarray(u, float), self.tank.g_mps2)
        x = np.zeros(self.state_size)
        if self.kind in ("sp", "linear-sp"):
            x[0] = th
        else:
            ap, bp = self.param("ap_m"), self.param("bp_m")
            x[0] = math.atan2(ap * math.sin(th), bp * math.cos(th))
            if self.kind == "dmtp":
                x[1] = th - x[0]
            elif self.kind == "tpsp":
                x[1] = th
        if self.kind == "linear-sp":
            # linear equilibrium: theta = -phi - Y''/g (small-angle)
            x[0] = -float(u[2]) - float(u[0]) / self.tank.g_mps2
        return x

    def step(self, x: np.ndarray, u0: np.ndarray, dt: float, u1: np.ndarray | None = None,
             nsub: int = 1) -> np.ndarray:
        """State after ``dt`` [s] of classical RK4 (``nsub`` sub-steps), inputs u0 -> u1 linear.

        A model with memory damping has a state beyond ``x`` (its breaking intensities): step it
        with :meth:`stepper`."""
        if self.params.has_memory:
            raise ValueError(f"{self.kind}: a model with memory damping (km*_s) keeps its breaking intensities "
                             "in a stepper: use model.stepper() instead of model.step()")
        return self.kernels.step(self.p, x, u0, u0 if u1 is None else u1, dt, nsub)[0]

    def accel(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Swing accelerations [rad/s^2] including damping."""
        return self.kernels.accel_loads(self.p, x, u)[0]

    def loads(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(Fy [N], Fz [N], Mx [N m]) of the liquid on the tank, tank axes, about the centre."""
        return self.kernels.accel_loads(self.p, x, u)[1]

    def energy(self, x: np.ndarray, phi: float = 0.0) -> float | np.ndarray:
        """Energy [J] of the swinging masses with the tank still at roll ``phi`` [rad]."""
        return self.kernels.energy(self.p, x, phi)

    def stepper(self, x0: np.ndarray | None = None, n: int = 1, params: np.ndarray | None = None,
                shared_inputs: bool = True) -> Stepper:
        """A :class:`Stepper` over ``n`` instances (states ``x0`` (n, S) or rest).

        ``params`` (n, P) gives one kernel parameter vector per instance (for fitting);
        default: this model's parameters shared by all.
        """
        if x0 is None:
            x0 = np.zeros((n, self.state_size))
        return Stepper(self.kernels, self.p if params is None else params, x0, shared_inputs)

    def mass_angles(self, x: np.ndarray) -> list[tuple[float, float]]:
        """(mass [kg], equilibrium-equivalent angle [rad]) of each swinging mass at state ``x``.

        The angle is the direction the mass's support force would have at equilibrium: the rod
        angle for pendulum masses, the track-normal angle for trammel masses.
        """
        p = self.param
        if self.kind in ("sp", "linear-sp"):
            return [(p("m1_kg"), float(x[0]))]
        t1 = rest_angle_of_mass(p("ap_m"), p("bp_m"), float(x[0]))
        if self.kind == "tp":
            return [(p("m1_kg"), t1)]
        if self.kind == "dmtp":
            return [(p("m1_kg"), t1), (p("m2_kg"), float(x[0] + x[1]))]
        return [(p("m1_kg"), t1), (p("m2_kg"), float(x[1]))]

    def surface_angle(self, x: np.ndarray, u: np.ndarray | None = None) -> float:
        """Equivalent free-surface angle [rad] of the state: mass-weighted mean of the masses'
        equilibrium-equivalent angles (exact at equilibrium, where all of them coincide)."""
        ma = self.mass_angles(x)
        return sum(m * a for m, a in ma) / sum(m for m, _ in ma)


class QuasiStaticModel:
    """Quasi-static liquid: the c.g. sits instantly where a level surface normal to the
    specific force puts it (exact elliptical-tank geometry), no sloshing dynamics.

    Loads: ``F = -m (A + relative acceleration of the c.g. from roll rate and acceleration)``
    in tank axes, ``Mx = r_cg x F - I0 phi''``. The state is empty.

    Args:
        roll_inertia_kgm2: rotational inertia about the c.g. that follows the tank's roll
            (default 0: an inviscid liquid does not spin with the tank).
    """

    kind = "quasi-static"
    state_size = 0

    def __init__(self, tank: EllipticalTank, fill: float, roll_inertia_kgm2: float = 0.0) -> None:
        self.tank = tank
        self.fill = check_range("fill", fill, gt=0.0, lt=1.0, why="area fill ratio")
        self.I0 = check_range("quasi-static.roll_inertia_kgm2", roll_inertia_kgm2, ge=0.0, unit="kg m^2")
        self._m = tank.liquid_mass_kg(self.fill)

    @property
    def liquid_mass_kg(self) -> float:
        return self._m

    def rest_state(self) -> np.ndarray:
        return np.zeros(0)

    def static_state(self, u: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def step(self, x: np.ndarray, u0: np.ndarray, dt: float, u1: np.ndarray | None = None,
             nsub: int = 1) -> np.ndarray:
        return x

    def cg(self, u: np.ndarray) -> tuple[float, float]:
        """c.g. (y, z) [m] in tank axes for the inputs ``u``."""
        return self.tank.cg_tilted(self.fill, surface_angle_of_inputs(u, self.tank.g_mps2))

    def surface_angle(self, x: np.ndarray, u: np.ndarray) -> float:
        return surface_angle_of_inputs(u, self.tank.g_mps2)

    def loads(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        ry, rz = self.cg(u)
        return _point_mass_loads(self.liquid_mass_kg, ry, rz, self.I0, u, self.tank.g_mps2)


class RigidLiquidModel(QuasiStaticModel):
    """The liquid frozen as a rigid body at its rest c.g., with its frozen roll inertia.

    The reference for the FMU's rigid payload and the ``rigid`` backend.
    """

    kind = "rigid"

    def __init__(self, tank: EllipticalTank, fill: float) -> None:
        super().__init__(tank, fill, tank.frozen_roll_inertia_kgm2(fill))

    def cg(self, u: np.ndarray) -> tuple[float, float]:
        return 0.0, self.tank.cg_upright_z_m(self.fill)

    def surface_angle(self, x: np.ndarray, u: np.ndarray) -> float:
        return 0.0


def _point_mass_loads(m: float, ry: float, rz: float, inertia: float, u: np.ndarray, g: float) -> np.ndarray:
    """Loads on the tank of a mass m at (ry, rz) in tank axes moving with the tank."""
    ay, az, phi, dphi, ddphi = (float(v) for v in u[:5])
    c, s = math.cos(phi), math.sin(phi)
    a_y = ay * c + (az + g) * s - ddphi * rz - dphi * dphi * ry
    a_z = -ay * s + (az + g) * c + ddphi * ry - dphi * dphi * rz
    fy, fz = -m * a_y, -m * a_z
    return np.array([fy, fz, ry * fz - rz * fy - inertia * ddphi])


def make_model(kind: str, tank: EllipticalTank, fill: float, params: PendulumParams | None = None,
               *, native: bool = True) -> SloshModel:
    """Build a sloshing model by kind name; pendulums without ``params`` get the
    physically based defaults of :mod:`cosim.pendulum.defaults`."""
    if kind == "quasi-static":
        return QuasiStaticModel(tank, fill)
    if kind == "rigid":
        return RigidLiquidModel(tank, fill)
    if kind not in _KERNEL_OF:
        raise ValueError(f"kind: got {kind!r}; allowed: {list(KINDS)}")
    if params is None:
        from cosim.pendulum.defaults import default_params

        params = default_params(kind, tank, fill)
    return PendulumModel(kind, params, tank, fill, native=native)
