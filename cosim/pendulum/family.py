"""A pendulum kind's parameters as smooth functions of fill: the fitted model family.

A fit (``slosh-cosim fit``) gives one parameter set per fill. Between fills the physical
parameters do not interpolate well (a trammel fitted at 40 % keeps ringing at 0.46 Hz where the
liquid at 45 % rings at 0.49 Hz), so each fit is mapped to coordinates normalised by the
liquid's own linear lateral modes at its fill (:func:`cosim.pendulum.defaults.modes`), those
are interpolated over fill (monotone piecewise cubic, PCHIP: no overshoot between fits), and
the result is mapped back at the wanted fill. The coordinates, with ``omega_n``, ``M_n`` (modal
mass, whole barrel) and ``H_n`` the liquid's n-th lateral mode at the fill and ``b`` the tank's
vertical semi-axis:

- ``r_n = omega(model's mode n) / omega_n``   frequency ratio;
- ``q_n = modal mass(model's mode n) / M_n``   mass ratio;
- ``h_n = (arm(model's mode n) - H_n) / b``    moment-arm offset (H_1 crosses zero near 88 %:
  an offset, not a ratio);
- ``zeta_n = c_n / (2 omega_n)``               damping per DOF relative to the liquid's mode;
- ``shape = bp / ap``                          the trammel's aspect ratio;
- ``dq_n = d_n``                               quadratic damping [1/rad] (dimensionless already);
- ``kb_n = kb_n``, ``ab_n = wb_n / omega_n``   breaking damping: gain [1/rad] and onset as a
  swing amplitude [rad] at the liquid's frequency (fits with breaking damping only);
- ``kh = kh``                                  hardening [1/rad^2] (dimensionless already;
  fits with hardening only);
- ``km_n = km_n``, ``am = wm / omega_1``,        memory damping: gain [s], onset as a swing
  ``nm = tm omega_1 / 2 pi``                     amplitude [rad] and time constant in periods
                                                 of the liquid's mode 1 (fits with it only).

Per kind (the model's mode n answers the liquid's mode n)::

    sp    q1 r1 h1 zeta1                 arm H, frequency sqrt(g / L)
    tp    q1 r1 h1 shape zeta1           frequency sqrt(g bp) / ap, arm zc - bp + ap^2 / bp
    tpsp  tp's + q2 r2 h2 zeta2          its single pendulum answers mode 2
    dmtp  q1 q2 r1 r2 h1 shape zeta1 zeta2
          its two coupled linear modes (:func:`cosim.pendulum.defaults.dmtp_linear_modes`);
          mode 2's arm follows from the others (both act at the trammel); the inverse solves
          the mode equations as the linear-theory default does, from the nearest fit

Every fit places its fixed mass at the liquid's rest c.g. (``z0_m`` derived), and so does
every member of the family. A family file (YAML, ``slosh-cosim family``)::

    kind: dmtp
    family:
      tank: {a_m: 1.24, b_m: 0.9, length_m: 11.0, density_kgpm3: 1000.0}
      fills: [0.25, 0.4, 0.5, 0.6, 0.75, 0.9]
      coordinates: {q1: [...], ...}     # one value per fill
      params: [{...}, ...]              # the fits themselves (the DMTP inverse starts there)
      branch_jumps: ["0.6 -> 0.75: r1 0.994 -> 1.07, ..."]   # see branch_jumps()
      sources: [fill_25.yaml, ...]

is read by the one parameter-file reader (:mod:`cosim.pendulum.params_file`) wherever a fitted
file is accepted and evaluated at the run's fill, inside the fitted range.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cosim.common.errors import ParameterError
from cosim.pendulum.params import (
    DMTPParams,
    PendulumParams,
    SPParams,
    TPParams,
    TPSPParams,
    params_from_dict,
)
from cosim.physics.tank import EllipticalTank

COORDINATES: dict[str, tuple[str, ...]] = {
    "sp": ("q1", "r1", "h1", "zeta1"),
    "tp": ("q1", "r1", "h1", "shape", "zeta1"),
    "tpsp": ("q1", "r1", "h1", "shape", "zeta1", "q2", "r2", "h2", "zeta2"),
    "dmtp": ("q1", "q2", "r1", "r2", "h1", "shape", "zeta1", "zeta2"),
}
"""Normalised coordinates of each kind (module docstring)."""
QUADRATIC: dict[str, tuple[str, ...]] = {"sp": ("dq1",), "tp": ("dq1",), "tpsp": ("dq1", "dq2"), "dmtp": ("dq1", "dq2")}
"""Quadratic dampings ``d_n`` [1/rad] (already dimensionless), interpolated as they are; a
family section without them (fits with linear damping only) means 0."""
BREAKING: dict[str, tuple[str, ...]] = {"sp": ("kb1", "ab1"), "tp": ("kb1", "ab1"),
                                        "tpsp": ("kb1", "ab1", "kb2", "ab2"), "dmtp": ("kb1", "ab1", "kb2", "ab2")}
"""Breaking dampings (gain, onset amplitude); written only when a fit has them, else 0."""
HARDENING = ("kh",)
"""The hardening (every kind has one); written only when a fit has it, else 0."""
MEMORY: dict[str, tuple[str, ...]] = {"sp": ("km1", "am", "nm"), "tp": ("km1", "am", "nm"),
                                      "tpsp": ("km1", "km2", "am", "nm"), "dmtp": ("km1", "km2", "am", "nm")}
"""The memory damping (gains, onset amplitude, time constant in periods); written only when a
fit has it (a gain on), else off."""


@dataclass(frozen=True)
class _Liquid:
    """The liquid's first two lateral modes at one fill (whole barrel)."""

    omega: tuple[float, float]
    mass: tuple[float, float]
    arm: tuple[float, float]
    b: float
    g: float


def _liquid(tank: EllipticalTank, fill: float) -> _Liquid:
    from cosim.pendulum.defaults import modes

    m1, m2 = modes(tank, fill, 2).modes
    L = tank.length_m
    return _Liquid((m1.omega_radps, m2.omega_radps), (m1.mass_kg_per_m * L, m2.mass_kg_per_m * L),
                   (m1.hinge_z_m, m2.hinge_z_m), tank.b_m, tank.g_mps2)


def _trammel_omega_arm(ap: float, bp: float, zc: float, g: float) -> tuple[float, float]:
    return math.sqrt(g * bp) / ap, zc - bp + ap * ap / bp


def coordinates(params: PendulumParams, tank: EllipticalTank, fill: float) -> dict[str, float]:
    """The normalised coordinates of ``params`` at ``fill`` (module docstring)."""
    liq = _liquid(tank, fill)
    out, w = _coordinates(params, liq), liq.omega
    for i in range(1, 1 + len(BREAKING[params.kind]) // 2):
        out[f"kb{i}"] = float(getattr(params, f"kb{i}_1prad"))
        out[f"ab{i}"] = float(getattr(params, f"wb{i}_radps")) / w[i - 1]
    out["kh"] = float(params.kh_1prad2)
    for i in range(1, len(MEMORY[params.kind]) - 1):
        out[f"km{i}"] = float(getattr(params, f"km{i}_s"))
    out["am"] = float(params.wm_radps) / w[0]
    out["nm"] = float(params.tm_s) * w[0] / (2 * math.pi)
    return out


def _coordinates(params: PendulumParams, liq: _Liquid) -> dict[str, float]:
    w, M, H, b, g = liq.omega, liq.mass, liq.arm, liq.b, liq.g
    if isinstance(params, SPParams):
        om = math.sqrt(g / params.L_m)
        return {"q1": params.m1_kg / M[0], "r1": om / w[0], "h1": (params.H_m - H[0]) / b,
                "zeta1": params.c1_1ps / (2 * w[0]), "dq1": params.d1_1prad}
    if isinstance(params, DMTPParams):
        from cosim.pendulum.defaults import _dmtp_arm, dmtp_linear_modes

        p = params
        oms, mu, vec = dmtp_linear_modes(p.m1_kg, p.m2_kg, p.ap_m, p.bp_m, p.r_m, g)
        arm = p.zc_m + _dmtp_arm(p.m1_kg, p.m2_kg, p.ap_m, p.bp_m, p.r_m, g, vec[:, 0])
        return {"q1": mu[0] / M[0], "q2": mu[1] / M[1], "r1": oms[0] / w[0], "r2": oms[1] / w[1],
                "h1": (arm - H[0]) / b, "shape": p.bp_m / p.ap_m,
                "zeta1": p.c1_1ps / (2 * w[0]), "zeta2": p.c2_1ps / (2 * w[1]),
                "dq1": p.d1_1prad, "dq2": p.d2_1prad}
    assert isinstance(params, (TPParams, TPSPParams))
    om, arm = _trammel_omega_arm(params.ap_m, params.bp_m, params.zc_m, g)
    out = {"q1": params.m1_kg / M[0], "r1": om / w[0], "h1": (arm - H[0]) / b,
           "shape": params.bp_m / params.ap_m, "zeta1": params.c1_1ps / (2 * w[0]), "dq1": params.d1_1prad}
    if isinstance(params, TPSPParams):
        om2 = math.sqrt(g / params.L2_m)
        out.update({"q2": params.m2_kg / M[1], "r2": om2 / w[1], "h2": (params.H2_m - H[1]) / b,
                    "zeta2": params.c2_1ps / (2 * w[1]), "dq2": params.d2_1prad})
    return out


def params_at(kind: str, x: Mapping[str, float], tank: EllipticalTank, fill: float,
              start: PendulumParams | None = None) -> PendulumParams:
    """The parameter set of ``kind`` with normalised coordinates ``x`` at ``fill`` (the inverse
    of :func:`coordinates`); ``start``: a DMTP near the answer (the nearest fit)."""
    liq = _liquid(tank, fill)
    p, w = _params_at(kind, x, liq, fill, start), liq.omega
    brk = {f"{k}{i}_{u}": x.get(f"kb{i}", 0.0) if k == "kb" else x.get(f"ab{i}", 0.0) * w[i - 1]
           for i in range(1, 1 + len(BREAKING[kind]) // 2) for k, u in (("kb", "1prad"), ("wb", "radps"))}
    brk["kh_1prad2"] = x.get("kh", 0.0)
    gains = {f"km{i}_s": x.get(f"km{i}", 0.0) for i in range(1, len(MEMORY[kind]) - 1)}
    if any(gains.values()):
        brk.update(gains, wm_radps=x["am"] * w[0], tm_s=x["nm"] * 2 * math.pi / w[0])
    return replace(p, **brk) if any(brk.values()) else p  # type: ignore[arg-type]  # replace() on a union


def _params_at(kind: str, x: Mapping[str, float], liq: _Liquid, fill: float,
               start: PendulumParams | None) -> PendulumParams:
    w, M, H, b, g = liq.omega, liq.mass, liq.arm, liq.b, liq.g
    c1, dq1 = 2 * w[0] * x["zeta1"], x.get("dq1", 0.0)
    if kind == "sp":
        om = x["r1"] * w[0]
        return SPParams(m1_kg=x["q1"] * M[0], L_m=g / om**2, H_m=H[0] + x["h1"] * b, c1_1ps=c1, d1_1prad=dq1)
    if kind == "dmtp":
        from cosim.pendulum.defaults import _dmtp_arm, dmtp_linear_modes, dmtp_with_modes

        om_t = np.array([x["r1"] * w[0], x["r2"] * w[1]])
        mu_t = np.array([x["q1"] * M[0], x["q2"] * M[1]])
        guess = None
        if isinstance(start, DMTPParams):
            guess = (start.m1_kg, start.m2_kg, start.ap_m, start.r_m)
        m1, m2, ap, r = dmtp_with_modes(om_t, mu_t, x["shape"], g, guess, where=f"dmtp family at fill {fill:g}")
        bp = ap * x["shape"]
        _, _, vec = dmtp_linear_modes(m1, m2, ap, bp, r, g)
        zc = H[0] + x["h1"] * b - _dmtp_arm(m1, m2, ap, bp, r, g, vec[:, 0])
        return DMTPParams(m1_kg=m1, m2_kg=m2, ap_m=ap, bp_m=bp, r_m=r, zc_m=zc, c1_1ps=c1,
                          c2_1ps=2 * w[1] * x["zeta2"], d1_1prad=dq1, d2_1prad=x.get("dq2", 0.0))
    om = x["r1"] * w[0]
    ap = g * x["shape"] / om**2  # omega^2 = g bp / ap^2 = g shape / ap
    bp = x["shape"] * ap
    zc = H[0] + x["h1"] * b + bp - ap * ap / bp
    if kind == "tp":
        return TPParams(m1_kg=x["q1"] * M[0], ap_m=ap, bp_m=bp, zc_m=zc, c1_1ps=c1, d1_1prad=dq1)
    if kind != "tpsp":
        raise ValueError(f"kind: got {kind!r}; allowed: {sorted(COORDINATES)}")
    om2 = x["r2"] * w[1]
    return TPSPParams(m1_kg=x["q1"] * M[0], m2_kg=x["q2"] * M[1], ap_m=ap, bp_m=bp, zc_m=zc,
                      L2_m=g / om2**2, H2_m=H[1] + x["h2"] * b, c1_1ps=c1, c2_1ps=2 * w[1] * x["zeta2"],
                      d1_1prad=dq1, d2_1prad=x.get("dq2", 0.0))


JUMP_FREQUENCY = 0.10
"""Relative change of a frequency ratio ``r_n`` between neighbouring fits above which they
are taken to be different solutions (branches) of the fit, e.g. a DOF that answered mode 1
answering mode 2 at the next fill."""
JUMP_DAMPING = 3.0
"""The same for a damping ratio ``zeta_n`` that changes by more than this factor while one of
the two is above 3 % of critical (fits at 1 % of critical next to fits at 10-20 %)."""


def branch_jumps(kind: str, fills: Sequence[float], coords: Mapping[str, Sequence[float]]) -> list[str]:
    """Where neighbouring fits disagree so much that they are different branches of the fit
    rather than one model drifting with fill: the family between them interpolates across
    branches and may be far worse than either fit (a heuristic: check on held-out data)."""

    def jumped(name: str, a: float, b: float) -> bool:
        if name[0] == "r":
            return abs(b - a) > JUMP_FREQUENCY * min(abs(a), abs(b))
        if name.startswith("zeta"):
            lo, hi = sorted((abs(a), abs(b)))
            return hi > 0.03 and hi > JUMP_DAMPING * lo
        return False

    out = []
    for i in range(len(fills) - 1):
        what = [f"{n} {coords[n][i]:.3g} -> {coords[n][i + 1]:.3g}" for n in COORDINATES[kind]
                if jumped(n, coords[n][i], coords[n][i + 1])]
        if what:
            out.append(f"{fills[i]:g} -> {fills[i + 1]:g}: " + ", ".join(what))
    return out


def build_family(kind: str, tank: EllipticalTank, fits: Sequence[tuple[float, PendulumParams, str]]) -> dict[str, Any]:
    """The ``family:`` section of a family file from per-fill fits ``(fill, params, source)``."""
    if kind not in COORDINATES:
        raise ValueError(f"kind: got {kind!r}; allowed: {sorted(COORDINATES)}")
    fits = sorted(fits, key=lambda f: f[0])
    if len(fits) < 2:
        raise ValueError(f"{kind}: a family needs fits at two fills at least, got {len(fits)}")
    coords = [coordinates(p, tank, fill) for fill, p, _ in fits]
    # breaking, hardening and memory only when a fit has them (memory: a gain on)
    extra = tuple(n for group in (BREAKING[kind], HARDENING) if any(c[n] for c in coords for n in group)
                  for n in group)
    if any(c[n] for c in coords for n in MEMORY[kind] if n.startswith("km")):
        extra += MEMORY[kind]
    table = {name: [float(c[name]) for c in coords] for name in COORDINATES[kind] + QUADRATIC[kind] + extra}
    fills = [float(f) for f, _, _ in fits]
    return {
        "tank": {"a_m": tank.a_m, "b_m": tank.b_m, "length_m": tank.length_m, "density_kgpm3": tank.rho_kgpm3},
        "fills": fills,
        "coordinates": table,
        "branch_jumps": branch_jumps(kind, fills, table),
        "params": [{k: float(v) for k, v in p.as_dict().items() if v is not None} for _, p, _ in fits],
        "sources": [s for _, _, s in fits],
    }


def family_params(kind: str, family: Mapping[str, Any], fill: float, where: str) -> PendulumParams:
    """The member of a family section at ``fill`` (PCHIP in each coordinate over fill)."""
    from scipy.interpolate import PchipInterpolator

    try:
        t = family["tank"]
        tank = EllipticalTank(a_m=float(t["a_m"]), b_m=float(t["b_m"]), length_m=float(t["length_m"]),
                              rho_kgpm3=float(t.get("density_kgpm3", 1000.0)))
        fills = np.array([float(f) for f in family["fills"]])
        coords = {n: np.array([float(v) for v in family["coordinates"][n]]) for n in COORDINATES[kind]}
        coords.update({n: np.array([float(v) for v in family["coordinates"][n]])
                       for n in QUADRATIC[kind] + BREAKING[kind] + HARDENING + MEMORY[kind]
                       if n in family["coordinates"]})
        fitted = list(family.get("params") or [])
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"{where} family", type(exc).__name__,
                             f"a family section with tank, fills and coordinates {list(COORDINATES[kind])}") from None
    if fills.size < 2 or np.any(np.diff(fills) <= 0) or any(v.size != fills.size for v in coords.values()):
        raise ParameterError(f"{where} family.fills", list(fills), "two or more increasing fills, one value each")
    if not fills[0] - 1e-9 <= fill <= fills[-1] + 1e-9:
        raise ParameterError(f"{where} (fill)", fill, f"{fills[0]:g} <= fill <= {fills[-1]:g}: the family's "
                             "fitted range (it does not extrapolate)")
    x = {n: float(PchipInterpolator(fills, v)(fill)) for n, v in coords.items()}
    nearest = int(np.argmin(np.abs(fills - fill)))
    start = None
    if kind == "dmtp" and len(fitted) == fills.size:
        start = params_from_dict("dmtp", fitted[nearest], where=f"{where} family.params.")
    return _inside_the_tank(kind, x, {n: float(v[nearest]) for n, v in coords.items()}, tank, fill, start, where)


BLEND_STEPS = 20
"""Bisection steps of :func:`_inside_the_tank` (the blend known to 1e-6)."""


def _inside_the_tank(kind: str, x: dict[str, float], x_near: dict[str, float], tank: EllipticalTank, fill: float,
                     start: PendulumParams | None, where: str) -> PendulumParams:
    """The member with coordinates ``x``, or, where it would not fit the tank (a bob below the
    bottom, a trammel taller than the tank: fits that sit on such a bound, as fits on sines do,
    can have interpolated coordinates a little past it between them), the member nearest to it
    on the way to the nearest fit's coordinates ``x_near`` that does (bisection on the blend),
    or, where not even those fit at this fill, on the way to the linear-theory defaults'
    coordinates (which always fit), with a warning naming how far it had to go."""
    def member(target: dict[str, float], s: float) -> PendulumParams | None:
        xs = {n: (1.0 - s) * x[n] + s * target[n] for n in x}
        try:
            p = params_at(kind, xs, tank, fill, start)
            p.kernel_vector(tank, fill)
        except (ParameterError, ValueError):
            return None
        return p

    p = member(x, 0.0)
    if p is not None:
        return p
    target, what = x_near, "the nearest fit's coordinates"
    best = member(target, 1.0)
    if best is None:  # not even the nearest fit's coordinates fit at this fill
        from cosim.pendulum.defaults import default_params

        defaults = coordinates(default_params(kind, tank, fill), tank, fill)
        target, what = {n: defaults.get(n, 0.0) for n in x}, "the linear-theory defaults' coordinates"
        best = member(target, 1.0)
    if best is None:
        params_at(kind, x, tank, fill, start).kernel_vector(tank, fill)  # raises, naming the bound
        raise ParameterError(f"{where} (fill)", fill, "a family member that fits the tank")
    lo, hi = 0.0, 1.0
    for _ in range(BLEND_STEPS):
        mid = 0.5 * (lo + hi)
        found = member(target, mid)
        if found is not None:
            hi, best = mid, found
        else:
            lo = mid
    warnings.warn(f"{where}: the {kind} family at fill {fill:g} would not fit the tank; held inside it, "
                  f"{100 * hi:.3g} % of the way to {what}", stacklevel=3)
    return best
