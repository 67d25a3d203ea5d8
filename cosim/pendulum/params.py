"""Parameter sets of the pendulum models, with units, validated against the tank.

Geometry is in tank axes (origin at the tank centre, y left, z up). Masses are for the whole
barrel [kg]. The fixed (non-sloshing) mass is what is left of the liquid:
``m0 = m_liquid - sum(swinging masses)``, at height ``z0_m``; if ``z0_m`` is None it is placed
so that the model's c.g. at rest equals the liquid c.g. (static consistency).

Models (seed section 3, Fig. 4; DESIGN section 4 fixes the sign of eq. 3):

- SP: mass m1 on a rod of length L_m hinged at (0, H_m).
- TP: mass m1 on the trammel ellipse of semi-axes (ap_m, bp_m) centred at (0, zc_m),
  position (ap sin th1, zc - bp cos th1). The seed centres it on the tank centre (zc = 0).
- DMTP: TP mass m1 plus m2 hanging from m1 on a rod r_m at angle th1 + th2 to tank axes.
- TPSP: TP mass m1 (th1) in parallel with an SP mass m2 of length L2_m hinged at (0, H2_m) (th2).

Damping: each angular acceleration gets ``th'' -= (c + d |th'|) th'`` with a linear part c [1/s]
and a quadratic part d [1/rad] (default 0). The quadratic part is a damping ratio that grows
with amplitude: by harmonic balance (equal energy lost per cycle of ``th = A sin(w t)``) it
acts as a linear damping ``c_eq = (8 / 3 pi) d w A``, a damping ratio ``(4 / 3 pi) d A`` (the
CFD's free-sloshing damping ratio rises about linearly with amplitude: ``data/README.md``).

Breaking damping (default off): ``th'' -= kb max(0, |th'| - wb) th'`` on top, a gain kb
[1/rad] above an onset rate wb [rad/s]: dissipation that sets in only when the liquid sloshes
fast, as when waves break and run up the walls and roof near resonance (the CFD's resonant
response saturates while free sloshing of the same amplitude rings on). Below the onset the
model is the one without it; above, it adds to the quadratic part; it only removes energy
(``kb max(0, |th'| - wb) th'^2 >= 0``), so energy bookkeeping stays as with c and d.

Hardening (default off): ``kh_1prad2`` [1/rad^2] stiffens the restoring force with the swing,
so that the frequency rises with amplitude as the CFD's does, while the rest position and the
small-swing frequencies stay as they are (exactly) and the model keeps an energy for a steady
excitation: :mod:`cosim.pendulum.derive` gives the force. For the SP swinging by ``A`` the
frequency is ``omega (1 + (3 kh - 1) A^2 / 16)`` (``kh = 1/3`` cancels the pendulum's own
softening).

Memory damping (default off): each swing angle's linear damping rises with a breaking
intensity ``e`` [rad^2/s^2] the model keeps, ``c -> c + km e``, with
``e' = (max(0, |th'| - wm)^2 - e) / tm``: the square of the swing rate above an onset wm
[rad/s], low-passed over a time constant tm [s], times a gain km [s]. Dissipation that builds
up while the liquid keeps sloshing hard and dies away over tm once it stops, as the turbulence
that breaking waves leave does: the CFD's response under resonant forcing saturates, while its
free ringing after a step of larger amplitude, whose breaking is brief, is lightly damped, and no
law of the instantaneous swing (quadratic, breaking) fits both (issue 17). It only removes energy
(``km e th'^2 >= 0``). The intensity is a state of the stepper (:class:`cosim.pendulum.kernels.Stepper`),
updated after each step: the law holds to first order in the step over tm.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

import numpy as np

from cosim.common.errors import ParameterError, check_range
from cosim.pendulum.kernels import kernel_params
from cosim.physics.tank import EllipticalTank

_MAX_DAMPING_1PS = 50.0
_MAX_QUADRATIC_DAMPING_1PRAD = 50.0
_MAX_ONSET_RATE_RADPS = 50.0
_MAX_HARDENING_1PRAD2 = 50.0
_MAX_MEMORY_GAIN_S = 50.0
_MAX_MEMORY_TIME_S = 60.0


def _inside(tank: EllipticalTank, y: float, z: float) -> bool:
    return (y / tank.a_m) ** 2 + (z / tank.b_m) ** 2 <= 1.0 + 1e-9


def _check_trammel(kind: str, tank: EllipticalTank, ap: float, bp: float, zc: float) -> None:
    check_range(f"{kind}.ap_m", ap, gt=0.0, le=tank.a_m, unit="m", why="trammel semi-axis <= tank a_m")
    check_range(f"{kind}.bp_m", bp, gt=0.0, le=tank.b_m, unit="m", why="trammel semi-axis <= tank b_m")
    check_range(f"{kind}.zc_m", zc, ge=-tank.b_m + bp, le=tank.b_m - bp, unit="m",
                why="trammel centre height; the trammel must fit inside the tank")
    t = np.linspace(0.0, 2.0 * np.pi, 361)
    y, z = ap * np.sin(t), zc - bp * np.cos(t)
    if np.any((y / tank.a_m) ** 2 + (z / tank.b_m) ** 2 > 1.0 + 1e-9):
        raise ParameterError(
            f"{kind}.(ap_m, bp_m, zc_m)", (ap, bp, zc),
            f"a trammel ellipse inside the tank section (a_m={tank.a_m:g}, b_m={tank.b_m:g})",
        )


@dataclass(frozen=True)
class _Params:
    """Common part: fixed-mass placement and rigid roll inertia of the non-sloshing liquid."""

    kind: ClassVar[str] = ""

    def swinging(self) -> list[tuple[float, float]]:
        """(mass [kg], rest height z [m]) of each swinging mass."""
        raise NotImplementedError

    def check_geometry(self, tank: EllipticalTank) -> None:
        raise NotImplementedError

    def kernel_values(self) -> dict[str, float]:
        """Kernel parameters other than m0, z0, I0, g."""
        raise NotImplementedError

    def _amplitude_terms(self, n_dof: int) -> dict[str, float]:
        """Kernel values of the terms beyond linear damping: the breaking and memory dampings of
        ``n_dof`` swing angles and the hardening."""
        return {**{f"{k}{i}_{u}": getattr(self, f"{k}{i}_{u}") for i in range(1, n_dof + 1)
                   for k, u in (("kb", "1prad"), ("wb", "radps"), ("km", "s"))},
                **{n: getattr(self, n) for n in ("kh_1prad2", "wm_radps", "tm_s")}}

    @property
    def has_memory(self) -> bool:
        """Whether any memory damping gain is on (the model then needs a stepper)."""
        return any(getattr(self, f.name) for f in fields(self) if f.name.startswith("km"))

    def as_dict(self) -> dict[str, float | None]:
        """Plain dict of the fields (for YAML / metadata)."""
        return asdict(self)

    def kernel_vector(self, tank: EllipticalTank, fill: float) -> np.ndarray:
        """Validate against ``tank`` at ``fill`` and return the kernel parameter vector."""
        self.check_geometry(tank)
        m_liq = tank.liquid_mass_kg(fill)
        swing = self.swinging()
        m_swing = sum(m for m, _ in swing)
        m0 = m_liq - m_swing
        if m0 < -1e-9 * m_liq:
            raise ParameterError(
                f"{self.kind}.(swinging masses)", m_swing,
                f"sum of swinging masses <= liquid mass {m_liq:.1f} kg (fill {fill:g})",
            )
        m0 = max(m0, 0.0)
        z0 = self.z0_m  # type: ignore[attr-defined]  # a field of every kind (after its own)
        if z0 is None:
            zcg = tank.cg_upright_z_m(fill)
            z0 = (m_liq * zcg - sum(m * z for m, z in swing)) / m0 if m0 > 0 else 0.0
            if not -tank.b_m <= z0 <= tank.b_m:
                raise ParameterError(
                    f"{self.kind}.z0_m (derived)", z0,
                    f"-{tank.b_m:g} <= z0_m <= {tank.b_m:g}: the fixed mass {m0:.1f} kg cannot balance "
                    "the swinging masses' rest c.g. inside the tank; give z0_m or change the masses",
                )
        else:
            check_range(f"{self.kind}.z0_m", z0, ge=-tank.b_m, le=tank.b_m, unit="m")
        values = {"m0_kg": m0, "z0_m": z0, "I0_kgm2": self.I0_kgm2,  # type: ignore[attr-defined]  # as z0_m
                  "g_mps2": tank.g_mps2}
        values.update(self.kernel_values())
        return np.array([values[n] for n in kernel_params(self.kind)], dtype=float)

    def _check_common(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "z0_m" and v is None:
                continue
            if f.name.endswith("_kg"):
                check_range(f"{self.kind}.{f.name}", v, gt=0.0, unit="kg")
            elif f.name.endswith("_1ps"):
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, le=_MAX_DAMPING_1PS, unit="1/s")
            elif f.name.endswith("_1prad"):
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, le=_MAX_QUADRATIC_DAMPING_1PRAD, unit="1/rad")
            elif f.name.endswith("_radps"):
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, le=_MAX_ONSET_RATE_RADPS, unit="rad/s")
            elif f.name.endswith("_1prad2"):
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, le=_MAX_HARDENING_1PRAD2, unit="1/rad^2")
            elif f.name.startswith("km"):
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, le=_MAX_MEMORY_GAIN_S, unit="s")
            elif f.name == "tm_s":
                check_range(f"{self.kind}.{f.name}", v, gt=0.0, le=_MAX_MEMORY_TIME_S, unit="s")
            elif f.name == "I0_kgm2":
                check_range(f"{self.kind}.{f.name}", v, ge=0.0, unit="kg m^2")
            else:
                check_range(f"{self.kind}.{f.name}", v, unit="m")


@dataclass(frozen=True)
class SPParams(_Params):
    """Single pendulum: m1 [kg] on a rod L_m [m] hinged at height H_m [m] above the tank centre."""

    kind: ClassVar[str] = "sp"
    m1_kg: float
    L_m: float
    H_m: float
    c1_1ps: float = 0.05
    z0_m: float | None = None
    I0_kgm2: float = 0.0
    d1_1prad: float = 0.0
    kb1_1prad: float = 0.0
    wb1_radps: float = 0.0
    kh_1prad2: float = 0.0
    km1_s: float = 0.0
    wm_radps: float = 0.0
    tm_s: float = 1.0

    def __post_init__(self) -> None:
        self._check_common()
        check_range("sp.L_m", self.L_m, gt=0.0, unit="m")

    def swinging(self) -> list[tuple[float, float]]:
        return [(self.m1_kg, self.H_m - self.L_m)]

    def check_geometry(self, tank: EllipticalTank) -> None:
        check_range("sp.L_m", self.L_m, gt=0.0, unit="m")
        lo, hi = self.H_m - tank.b_m, self.H_m + tank.b_m
        check_range("sp.L_m", self.L_m, gt=lo, lt=hi, unit="m",
                    why=f"the bob at rest (H_m - L_m) must lie inside the tank, |z| < b_m = {tank.b_m:g}")

    def kernel_values(self) -> dict[str, float]:
        return {"m1_kg": self.m1_kg, "L_m": self.L_m, "H_m": self.H_m, "c1_1ps": self.c1_1ps,
                "d1_1prad": self.d1_1prad, **self._amplitude_terms(1)}


@dataclass(frozen=True)
class TPParams(_Params):
    """Trammel pendulum: m1 [kg] on the ellipse (ap_m, bp_m) [m] centred at (0, zc_m)."""

    kind: ClassVar[str] = "tp"
    m1_kg: float
    ap_m: float
    bp_m: float
    zc_m: float = 0.0
    c1_1ps: float = 0.05
    z0_m: float | None = None
    I0_kgm2: float = 0.0
    d1_1prad: float = 0.0
    kb1_1prad: float = 0.0
    wb1_radps: float = 0.0
    kh_1prad2: float = 0.0
    km1_s: float = 0.0
    wm_radps: float = 0.0
    tm_s: float = 1.0

    def __post_init__(self) -> None:
        self._check_common()

    def swinging(self) -> list[tuple[float, float]]:
        return [(self.m1_kg, self.zc_m - self.bp_m)]

    def check_geometry(self, tank: EllipticalTank) -> None:
        _check_trammel("tp", tank, self.ap_m, self.bp_m, self.zc_m)

    def kernel_values(self) -> dict[str, float]:
        return {"m1_kg": self.m1_kg, "ap_m": self.ap_m, "bp_m": self.bp_m, "zc_m": self.zc_m,
                "c1_1ps": self.c1_1ps, "d1_1prad": self.d1_1prad, **self._amplitude_terms(1)}


def dmtp_rod_room(zc_m: float, bp_m: float, b_m: float) -> float:
    """Longest DMTP rod [m] for a trammel centred at ``zc_m`` with semi-axis ``bp_m`` in a tank
    of vertical semi-axis ``b_m``. m2 is an equivalent mass, not a liquid particle: it may hang
    below the wall (the default DMTP's does below ~65 % fill, where an exact first-mode
    moment arm needs it), but at most b_m (half the tank's height) below the bottom."""
    return zc_m - bp_m + 2.0 * b_m


@dataclass(frozen=True)
class DMTPParams(_Params):
    """Double-mass trammel pendulum: trammel mass m1, and m2 on a rod r_m hanging from m1."""

    kind: ClassVar[str] = "dmtp"
    m1_kg: float
    m2_kg: float
    ap_m: float
    bp_m: float
    r_m: float
    zc_m: float = 0.0
    c1_1ps: float = 0.05
    c2_1ps: float = 0.05
    z0_m: float | None = None
    I0_kgm2: float = 0.0
    d1_1prad: float = 0.0
    d2_1prad: float = 0.0
    kb1_1prad: float = 0.0
    wb1_radps: float = 0.0
    kb2_1prad: float = 0.0
    wb2_radps: float = 0.0
    kh_1prad2: float = 0.0
    km1_s: float = 0.0
    km2_s: float = 0.0
    wm_radps: float = 0.0
    tm_s: float = 1.0

    def __post_init__(self) -> None:
        self._check_common()
        check_range("dmtp.r_m", self.r_m, gt=0.0, unit="m")

    def swinging(self) -> list[tuple[float, float]]:
        z1 = self.zc_m - self.bp_m
        return [(self.m1_kg, z1), (self.m2_kg, z1 - self.r_m)]

    def check_geometry(self, tank: EllipticalTank) -> None:
        _check_trammel("dmtp", tank, self.ap_m, self.bp_m, self.zc_m)
        room = dmtp_rod_room(self.zc_m, self.bp_m, tank.b_m)
        check_range("dmtp.r_m", self.r_m, gt=0.0, le=room, unit="m",
                    why=f"m2 at rest (zc_m - bp_m - r_m) at most b_m = {tank.b_m:g} below the tank bottom")

    def kernel_values(self) -> dict[str, float]:
        return {"m1_kg": self.m1_kg, "m2_kg": self.m2_kg, "ap_m": self.ap_m, "bp_m": self.bp_m,
                "zc_m": self.zc_m, "r_m": self.r_m, "c1_1ps": self.c1_1ps, "c2_1ps": self.c2_1ps,
                "d1_1prad": self.d1_1prad, "d2_1prad": self.d2_1prad, **self._amplitude_terms(2)}


@dataclass(frozen=True)
class TPSPParams(_Params):
    """Trammel (m1, th1) and single pendulum (m2, L2_m hinged at H2_m, th2) in parallel."""

    kind: ClassVar[str] = "tpsp"
    m1_kg: float
    m2_kg: float
    ap_m: float
    bp_m: float
    L2_m: float
    H2_m: float
    zc_m: float = 0.0
    c1_1ps: float = 0.05
    c2_1ps: float = 0.05
    z0_m: float | None = None
    I0_kgm2: float = 0.0
    d1_1prad: float = 0.0
    d2_1prad: float = 0.0
    kb1_1prad: float = 0.0
    wb1_radps: float = 0.0
    kb2_1prad: float = 0.0
    wb2_radps: float = 0.0
    kh_1prad2: float = 0.0
    km1_s: float = 0.0
    km2_s: float = 0.0
    wm_radps: float = 0.0
    tm_s: float = 1.0

    def __post_init__(self) -> None:
        self._check_common()
        check_range("tpsp.L2_m", self.L2_m, gt=0.0, unit="m")

    def swinging(self) -> list[tuple[float, float]]:
        return [(self.m1_kg, self.zc_m - self.bp_m), (self.m2_kg, self.H2_m - self.L2_m)]

    def check_geometry(self, tank: EllipticalTank) -> None:
        _check_trammel("tpsp", tank, self.ap_m, self.bp_m, self.zc_m)
        check_range("tpsp.L2_m", self.L2_m, gt=self.H2_m - tank.b_m, lt=self.H2_m + tank.b_m, unit="m",
                    why=f"the SP bob at rest (H2_m - L2_m) must lie inside the tank, |z| < b_m = {tank.b_m:g}")

    def kernel_values(self) -> dict[str, float]:
        return {"m1_kg": self.m1_kg, "m2_kg": self.m2_kg, "ap_m": self.ap_m, "bp_m": self.bp_m,
                "zc_m": self.zc_m, "L2_m": self.L2_m, "H2_m": self.H2_m,
                "c1_1ps": self.c1_1ps, "c2_1ps": self.c2_1ps,
                "d1_1prad": self.d1_1prad, "d2_1prad": self.d2_1prad, **self._amplitude_terms(2)}


PendulumParams = SPParams | TPParams | DMTPParams | TPSPParams

PARAMS_BY_KIND: dict[str, type[PendulumParams]] = {
    c.kind: c for c in (SPParams, TPParams, DMTPParams, TPSPParams)
}
"""Parameter class of each pendulum kind (the linearised SP uses SPParams)."""


def params_from_dict(kind: str, values: dict[str, float | None], where: str = "") -> PendulumParams:
    """Build the parameter set of ``kind`` from a plain dict, with errors naming the field."""
    key = "sp" if kind == "linear-sp" else kind
    if key not in PARAMS_BY_KIND:
        raise ParameterError(f"{where}kind", kind, f"one of {sorted(PARAMS_BY_KIND) + ['linear-sp']}")
    cls = PARAMS_BY_KIND[key]
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ParameterError(f"{where}{key}.{unknown[0]}", values[unknown[0]], f"fields of {key}: {sorted(names)}")
    try:
        return cls(**values)  # type: ignore[arg-type]  # checked by the class
    except TypeError as exc:
        optional = ("c1_1ps", "c2_1ps", "d1_1prad", "d2_1prad", "kb1_1prad", "wb1_radps", "kb2_1prad", "wb2_radps",
                    "kh_1prad2", "km1_s", "km2_s", "wm_radps", "tm_s", "z0_m", "I0_kgm2", "zc_m")
        missing = sorted(n for n in names if n not in values and n not in optional)
        raise ParameterError(f"{where}{key}", values, f"required fields {missing}") from exc


def rest_angle_of_mass(ap: float, bp: float, theta: float) -> float:
    """Direction (angle from straight down) of the trammel track normal at parameter theta.

    At equilibrium under a tilted apparent gravity this equals the free-surface angle:
    ``atan2(bp sin th, ap cos th)``.
    """
    return math.atan2(bp * math.sin(theta), ap * math.cos(theta))
