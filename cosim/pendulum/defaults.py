"""Physically based default parameters from linear sloshing theory (no CFD data needed).

From the linear modal solution of the tank section (:func:`cosim.physics.modal.lateral_modes`:
frequency omega_n, modal mass m_n and the height H_n where the mode's lateral force acts):

- SP: m1 = m_1, L = g / omega_1^2, hinge at H_1 (the classical equivalent pendulum).
- TP: m1 = m_1 on a trammel whose shape is similar to the liquid c.g. locus (ap/bp = a/b),
  sized so that its curvature radius at the bottom, ap^2/bp, equals g / omega_1^2 (same
  small-amplitude frequency) and centred so that its effective hinge ``zc - bp + ap^2/bp``
  is at H_1 (same moment arm). Rounder if that trammel would not fit in the tank.
- DMTP: the trammel + hanging mass whose two linear modes have the frequencies and modal
  masses of the liquid's first two lateral modes (least squares over m1, m2, ap, r), with
  the trammel centred so that the first mode's moment arm is H_1 (the hanging mass may then
  lie below the wall: it does below ~65 % fill). Both of its modes act through the trammel,
  so its second mode's arm is H_1, not H_2: what it cannot match (2.7 % of the peak step
  moment at 90 %, where H_1 and H_2 differ most relative to the peak).
- TPSP: the TP default for mode 1 in parallel with a single pendulum for mode 2.

The fixed mass takes the rest of the liquid, at the height that makes the model's static roll
moment exact: under a steady lateral specific force the model's Mx equals the quasi-static
liquid's (whole liquid at the c.g. of the tilted surface), so steady cornering and the
rollover threshold do not depend on the kind. (Placing it for the liquid's rest c.g. instead
would miss the omitted higher modes' share of the metacentric moment, sum_{n>N} m_n L_n: the
TPSP's peak step moment at 90 % was 4.5 % low that way, 3.0 % now.) What no N-mode model holds is the higher modes'
instantaneous moment: its step response starts ``a sum_{n>N} m_n H_n`` off the closed form,
which is the peak at 90 % (3 % for the 2-DOF kinds). Damping is ``c = 2 zeta omega`` with
``zeta = DEFAULT_DAMPING_RATIO`` (a typical value for water in a tank of this size; fit it to
CFD or tests for real work). A default that a geometric bound forces off its target warns.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import TypeVar

import numpy as np

from cosim.common.errors import ParameterError
from cosim.common.linalg import eigh_generalised
from cosim.common.memo import disk_memo
from cosim.pendulum.params import (
    DMTPParams,
    PendulumParams,
    SPParams,
    TPParams,
    TPSPParams,
    params_from_dict,
)
from cosim.physics.modal import ModalResult, lateral_modes
from cosim.physics.tank import EllipticalTank

DEFAULT_DAMPING_RATIO = 0.01
"""Damping ratio of each sloshing mode used by the defaults [-]."""


def modes(tank: EllipticalTank, fill: float, n_modes: int = 3) -> ModalResult:
    """Linear lateral modes of ``tank`` at area ``fill`` (per metre of tank)."""
    return lateral_modes(tank.a_m, tank.b_m, tank.depth_from_fill(fill), n_modes,
                         g_mps2=tank.g_mps2, rho_kgpm3=tank.rho_kgpm3)


def _trammel_for(tank: EllipticalTank, length_m: float, hinge_z_m: float) -> tuple[float, float, float]:
    """Trammel (ap, bp, zc) with bottom curvature ``length_m`` and effective hinge ``hinge_z_m``,
    as close to the tank's shape as fits inside it."""
    k = tank.a_m / tank.b_m
    for _ in range(200):
        ap, bp = length_m / k, length_m / k**2
        zc = hinge_z_m - length_m + bp
        t = np.linspace(0.0, 2.0 * np.pi, 361)
        y, z = ap * np.sin(t), zc - bp * np.cos(t)
        if np.all((y / tank.a_m) ** 2 + (z / tank.b_m) ** 2 <= 1.0 - 1e-6):
            return ap, bp, zc
        k *= 1.02
    raise ParameterError("tp (default)", (length_m, hinge_z_m),
                         "a trammel with this curvature and hinge that fits in the tank")


def dmtp_linear_modes(m1: float, m2: float, ap: float, bp: float, r: float, g: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear modes of the DMTP with the tank held still (small angles).

    In coordinates (theta1, psi = theta1 + theta2):
    ``M = [[(m1+m2) ap^2, m2 ap r], [m2 ap r, m2 r^2]]``, ``K = diag((m1+m2) g bp, m2 g r)``;
    lateral excitation enters through ``M e`` with ``e = (1/ap, 0)``.

    Returns (omega [rad/s] ascending, modal masses [kg], mode shapes (2, 2) columns).
    """
    M = np.array([[(m1 + m2) * ap**2, m2 * ap * r], [m2 * ap * r, m2 * r**2]])
    K = np.diag([(m1 + m2) * g * bp, m2 * g * r])
    lam, vec = eigh_generalised(K, M)
    b = M @ np.array([1.0 / ap, 0.0])
    gam = vec.T @ b
    mu = np.einsum("in,ij,jn->n", vec, M, vec)
    return np.sqrt(lam), gam**2 / mu, vec


def _damping(omega: float) -> float:
    return 2.0 * DEFAULT_DAMPING_RATIO * omega


def default_sp(tank: EllipticalTank, fill: float) -> SPParams:
    m = modes(tank, fill).modes[0]
    return _with_exact_statics(SPParams(m1_kg=m.mass_kg_per_m * tank.length_m, L_m=m.pendulum_length_m,
                                        H_m=m.hinge_z_m, c1_1ps=_damping(m.omega_radps)), tank, fill)


def default_tp(tank: EllipticalTank, fill: float) -> TPParams:
    m = modes(tank, fill).modes[0]
    ap, bp, zc = _trammel_for(tank, m.pendulum_length_m, m.hinge_z_m)
    return _with_exact_statics(TPParams(m1_kg=m.mass_kg_per_m * tank.length_m, ap_m=ap, bp_m=bp, zc_m=zc,
                                        c1_1ps=_damping(m.omega_radps)), tank, fill)


def default_tpsp(tank: EllipticalTank, fill: float) -> TPSPParams:
    mr = modes(tank, fill)
    m1, m2 = mr.modes[0], mr.modes[1]
    ap, bp, zc = _trammel_for(tank, m1.pendulum_length_m, m1.hinge_z_m)
    return _with_exact_statics(TPSPParams(m1_kg=m1.mass_kg_per_m * tank.length_m,
                                          m2_kg=m2.mass_kg_per_m * tank.length_m, ap_m=ap, bp_m=bp, zc_m=zc,
                                          L2_m=m2.pendulum_length_m, H2_m=m2.hinge_z_m,
                                          c1_1ps=_damping(m1.omega_radps), c2_1ps=_damping(m2.omega_radps)),
                               tank, fill)


def dmtp_with_modes(omega_radps: np.ndarray, modal_mass_kg: np.ndarray, shape: float, g: float,
                    start: tuple[float, float, float, float] | None = None, where: str = "dmtp"
                    ) -> tuple[float, float, float, float]:
    """(m1 [kg], m2 [kg], ap [m], r [m]) of the DMTP with trammel shape ``bp = shape ap`` whose
    two linear modes have the frequencies ``omega_radps`` and modal masses ``modal_mass_kg``
    (least squares in the logarithms; ``start``: a solution nearby, else a trammel for mode 1
    carrying almost all the swinging mass and a short rod for mode 2)."""
    from scipy.optimize import least_squares

    w_t, m_t = np.asarray(omega_radps, float), np.asarray(modal_mass_kg, float)

    def residual(z: np.ndarray) -> np.ndarray:
        m1, m2, ap, r = np.exp(z)
        w, mm, _ = dmtp_linear_modes(m1, m2, ap, ap * shape, r, g)
        return np.concatenate([np.log(w / w_t), (mm - m_t) / m_t.sum()])

    if start is None:
        start = (m_t[0], m_t[1], g / w_t[0] ** 2 * shape, g / w_t[1] ** 2)
    sol = least_squares(residual, np.log(start), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
    if not np.max(np.abs(sol.fun)) < 1e-8:
        raise ParameterError(f"{where} (linear modes)", [float(v) for v in w_t],
                             "frequencies and modal masses a DMTP of this trammel shape can have")
    m1, m2, ap, r = (float(v) for v in np.exp(sol.x))
    return m1, m2, ap, r


def default_dmtp(tank: EllipticalTank, fill: float) -> DMTPParams:
    mr = modes(tank, fill)
    md1, md2 = mr.modes[0], mr.modes[1]
    g = tank.g_mps2
    w_t = np.array([md1.omega_radps, md2.omega_radps])
    m_t = np.array([md1.mass_kg_per_m, md2.mass_kg_per_m]) * tank.length_m
    shape = tank.b_m / tank.a_m  # bp = ap * shape: trammel similar to the c.g. locus
    m1, m2, ap, r = dmtp_with_modes(w_t, m_t, shape, g, where="dmtp (default)")
    bp = ap * shape
    _, _, vec = dmtp_linear_modes(m1, m2, ap, bp, r, g)
    # moment arm of mode 1 about the trammel centre; shift the centre so it lands on H_1
    zc = md1.hinge_z_m - _dmtp_arm(m1, m2, ap, bp, r, g, vec[:, 0])
    params = DMTPParams(m1_kg=float(m1), m2_kg=float(m2), ap_m=float(ap), bp_m=float(bp), r_m=float(r),
                        zc_m=float(zc), c1_1ps=_damping(md1.omega_radps), c2_1ps=_damping(md2.omega_radps))
    try:
        params.check_geometry(tank)
    except ParameterError as exc:
        zc = _fit_zc(tank, params)
        warnings.warn(f"default DMTP at fill {fill:g} in the {tank.a_m:g} x {tank.b_m:g} m tank: {exc}; the "
                      f"trammel centre moved from {params.zc_m:.3f} to {zc:.3f} m, so mode 1's roll-moment arm "
                      f"is {zc - params.zc_m:+.3f} m off H_1 = {md1.hinge_z_m:.3f} m", stacklevel=2)
        params = replace(params, zc_m=zc)
        params.check_geometry(tank)
    return _with_exact_statics(params, tank, fill)


_P = TypeVar("_P", SPParams, TPParams, DMTPParams, TPSPParams)


def _with_exact_statics(params: _P, tank: EllipticalTank, fill: float) -> _P:
    """``params`` with the fixed mass at the height ``z0_m`` that makes the static roll moment
    under a small steady lateral specific force equal the quasi-static liquid's (exact, module
    docstring). The fixed mass's moment is linear in its height, so one correction is exact."""
    from cosim.pendulum.models import PendulumModel, QuasiStaticModel

    ay = 1e-3  # [m/s^2]: small enough to be linear, large enough to be well above rounding
    u = np.array([ay, 0.0, 0.0, 0.0, 0.0])
    model = PendulumModel(params.kind, params, tank, fill)
    mx = float(model.loads(model.static_state(u), u)[2])
    mx_qs = float(QuasiStaticModel(tank, fill).loads(np.zeros(0), u)[2])
    z0 = model.param("z0_m") + (mx_qs - mx) / (model.param("m0_kg") * ay)
    return replace(params, z0_m=float(z0))


def _dmtp_arm(m1: float, m2: float, ap: float, bp: float, r: float, g: float, v: np.ndarray) -> float:
    """Height above the trammel centre where the lateral force of linear mode ``v`` acts.

    Evaluated with the generated DMTP kernel at a tiny amplitude of mode v (theta1, psi),
    tank still, trammel centred at 0: ``-Mx / Fy`` (no hand-linearised load formulas).
    """
    from cosim.pendulum.kernels import Kernels, kernel_params

    eps = 1e-6
    th1, psi = eps * v[0] / max(abs(v[0]), abs(v[1])), eps * v[1] / max(abs(v[0]), abs(v[1]))
    names = kernel_params("dmtp")
    k = Kernels("dmtp", len(names), 2)
    values = {"m1_kg": m1, "m2_kg": m2, "ap_m": ap, "bp_m": bp, "r_m": r, "g_mps2": g}
    p = np.array([values.get(n, 0.0) for n in names])  # no fixed mass, trammel at 0, no damping
    x = np.array([th1, psi - th1, 0.0, 0.0])
    _, loads = k.accel_loads(p, x, np.zeros(5))
    fy, mx = loads[0], loads[2]
    return float(-mx / fy)


def _fit_zc(tank: EllipticalTank, params: DMTPParams) -> float:
    """Closest trammel centre height that keeps the DMTP inside the tank."""
    best = None
    for zc in np.linspace(-tank.b_m, tank.b_m, 721):
        try:
            replace(params, zc_m=float(zc)).check_geometry(tank)
        except ParameterError:
            continue
        if best is None or abs(zc - params.zc_m) < abs(best - params.zc_m):
            best = float(zc)
    if best is None:
        raise ParameterError("dmtp (default)", params.as_dict(), "a DMTP that fits inside the tank")
    return best


_MAKERS = {"sp": default_sp, "linear-sp": default_sp, "tp": default_tp, "dmtp": default_dmtp, "tpsp": default_tpsp}

_HERE = Path(__file__).resolve().parent
_SOURCES = (Path(__file__).resolve(), _HERE / "params.py", _HERE / "models.py", _HERE / "_kernels.c",
            _HERE.parent / "physics" / "modal.py",
            _HERE.parent / "physics" / "tank.py")
"""What the defaults are computed from: a change to any of them recomputes the disk copy."""


@lru_cache(maxsize=256)
@disk_memo("pendulum-defaults", _SOURCES, dict, dict)
def _default_values(kind: str, tank: EllipticalTank, fill: float) -> dict:
    return _MAKERS[kind](tank, fill).as_dict()


@lru_cache(maxsize=256)
def default_params(kind: str, tank: EllipticalTank, fill: float) -> PendulumParams:
    """Default parameters of a pendulum ``kind`` (``sp``, ``linear-sp``, ``tp``, ``dmtp``, ``tpsp``)."""
    if kind not in _MAKERS:
        raise ValueError(f"kind: got {kind!r}; allowed: {sorted(_MAKERS)}")
    return params_from_dict(kind, _default_values(kind, tank, float(fill)))



def with_overrides(kind: str, tank: EllipticalTank, fill: float, given: Mapping[str, float | None],
                   where: str = "") -> PendulumParams:
    """``kind``'s defaults with the fields in ``given`` replaced (a fitted file's, a scenario's).

    The defaults' fixed-mass height ``z0_m`` (exact statics) belongs to their own masses and
    lengths: when ``given`` changes any of those and not ``z0_m``, the fixed mass is placed by
    the parameters' own rule (at the liquid's rest c.g., :mod:`cosim.pendulum.params`), as
    every fit places it. Damping-only overrides (linear or quadratic) keep it."""
    values = {**default_params(kind, tank, fill).as_dict(), **given}
    if "z0_m" not in given and any(not name.endswith(("_1ps", "_1prad")) for name in given):
        values["z0_m"] = None
    return params_from_dict(kind, values, where)


def check_overrides(kind: str, given: dict[str, float | None], tank: EllipticalTank, fill: float, where: str) -> None:
    """The ParameterError a run would raise for these overrides of ``kind``'s defaults (unknown
    name, value out of range, geometry outside the tank, swinging mass above the liquid's),
    raised now: before t = 0."""
    with_overrides(kind, tank, fill, given, where).kernel_vector(tank, fill)

def linear_frequencies_Hz(kind: str, params: PendulumParams, g: float) -> list[float]:
    """Small-amplitude natural frequencies [Hz] of a pendulum model, tank held still."""
    if isinstance(params, SPParams):
        return [math.sqrt(g / params.L_m) / (2 * math.pi)]
    if isinstance(params, TPParams):
        return [math.sqrt(g * params.bp_m) / params.ap_m / (2 * math.pi)]
    if isinstance(params, DMTPParams):
        w, _, _ = dmtp_linear_modes(params.m1_kg, params.m2_kg, params.ap_m, params.bp_m, params.r_m, g)
        return [float(x) / (2 * math.pi) for x in w]
    assert isinstance(params, TPSPParams)
    return sorted([math.sqrt(g * params.bp_m) / params.ap_m / (2 * math.pi),
                   math.sqrt(g / params.L2_m) / (2 * math.pi)])


_LENGTHS = ("L_m", "ap_m", "bp_m", "r_m", "L2_m")
"""Pendulum lengths (not positions) that set the natural frequencies."""


def scaled_params(params: PendulumParams, frequency_scale: float = 1.0, damping_scale: float = 1.0
                  ) -> PendulumParams:
    """The same model with natural frequencies ``frequency_scale`` times and dampings
    ``damping_scale`` times: every pendulum length scales by ``1 / frequency_scale^2`` (the
    frequencies of a geometrically similar pendulum go as 1/sqrt(length)); masses, hinge and
    trammel-centre heights stay. Used to make a truth liquid that differs from an observer's
    model on purpose."""
    import dataclasses

    if frequency_scale <= 0 or damping_scale < 0:
        raise ParameterError("frequency_scale / damping_scale", (frequency_scale, damping_scale),
                             "frequency_scale > 0, damping_scale >= 0")
    s = 1.0 / frequency_scale**2
    changes: dict[str, float] = {}
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        if f.name in _LENGTHS:
            changes[f.name] = v * s
        elif f.name.endswith("_1ps") or f.name.endswith("_1prad") or f.name.startswith("km"):
            changes[f.name] = v * damping_scale  # km: the memory damping's gain (it adds to c)
    return dataclasses.replace(params, **changes)  # type: ignore[arg-type]  # mypy cannot replace() on a union
