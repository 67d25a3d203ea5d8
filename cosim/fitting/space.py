"""Search spaces of the pendulum models: a box of normalised coordinates -> valid parameters.

The genetic algorithm searches a box; each coordinate maps onto one physical parameter in a
way that keeps most of the box physically valid (tank semi-axes a, b; liquid mass m at the fill):

- masses: swinging share ``q`` of the liquid mass in [0.02, 1] and, for two masses, the share
  ``s`` of it on mass 1 in [0.001, 0.999] (so m0 = m (1 - q) >= 0 always);
- a single pendulum by its bob's rest height ``zb`` in (-b, b) (inside the tank) and its length
  ``L`` in [0.05 b, 4 b]; the hinge is ``H = zb + L``;
- a trammel by ``ap`` in [0.02 a, a], ``bp`` in [0.02 b, b] and its centre ``zc = sc (b - bp)``,
  ``sc`` in [-1, 1]; whether the whole trammel ellipse fits in the tank is checked by the
  parameter classes (an invalid point gets a penalty loss, see :mod:`cosim.fitting.loss`);
- the DMTP rod as a share ``fr`` in [0.02, 1] of the room below the trammel's lowest point
  down to the lowest rest height the DMTP allows for m2 (b below the tank bottom);
- dampings ``c`` [1/s] in [0, 1.5] (damping ratio up to ~0.25 at 0.5 Hz) and, by the
  damping law (:data:`DAMPINGS`), ``d`` [1/rad] in [0, D_MAX_1PRAD] per DOF (``quadratic``),
  and also the breaking gain ``kb`` [1/rad] in [0, KB_MAX_1PRAD] and onset rate ``wb``
  [rad/s] in WB_RANGE_RADPS per DOF (``breaking``); and with ``memory`` the breaking terms and
  the memory damping: a gain ``km`` [s] in [0, KM_MAX_S] per DOF, its onset rate ``wm`` [rad/s]
  in WM_RANGE_RADPS and time constant ``tm`` [s] in TM_RANGE_S (one each per model);
- with ``hardening``, the hardening ``kh`` [1/rad^2] in [0, KH_MAX_1PRAD2] (one per model: a
  frequency that rises with the swing, :mod:`cosim.pendulum.params`);
- every small-amplitude natural frequency of the model at most ``FREQ_CEILING`` times the
  liquid's third linear lateral mode (:func:`cosim.pendulum.defaults.modes`). Without it the
  DMTP fits to dataset No.1 turned into a 1 % mass on a tiny trammel carrying the rest on a
  long rod: a second mode at 9-19 Hz that no lateral sloshing mode has, which a UKF stepping
  at 100 Hz cannot follow (its covariance blew up in the CDLC against OpenFOAM).

The fixed mass's height is derived (static c.g. consistency: the CFD loads a fit follows
carry the statics themselves) and its roll inertia is 0. The defaults
(:mod:`cosim.pendulum.defaults`) place it for exact linear statics instead; a default maps
into the box without its ``z0_m``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from cosim.common.errors import ParameterError
from cosim.pendulum.defaults import linear_frequencies_Hz, modes
from cosim.pendulum.params import (
    DMTPParams,
    PendulumParams,
    SPParams,
    TPParams,
    TPSPParams,
    dmtp_rod_room,
)
from cosim.physics.tank import EllipticalTank

FIT_KINDS = ("sp", "tp", "dmtp", "tpsp")
FREQ_CEILING = 1.5
C_MAX_1PS = 1.5
D_MAX_1PRAD = 3.0
"""Largest quadratic damping searched [1/rad]: a damping ratio (4 / 3 pi) d A of 0.2 at 0.16 rad
(the CFD's grows by ~0.013 from 1 to 5 m/s^2 steps at 50 %: d ~ 0.1)."""
KB_MAX_1PRAD = 5.0
"""Largest breaking gain searched [1/rad] (the CDLC-relevant fits at 50 % take ~0.5-0.7)."""
WB_RANGE_RADPS = (0.05, 4.0)
"""Onset rates searched [rad/s]: a swing of 0.02-1.3 rad at 0.5 Hz (4 rad/s: off in practice)."""
KM_MAX_S = 10.0
"""Largest memory gain searched [s] (the DMTP at 50 % on No.1 + No.2 takes 3-5)."""
WM_RANGE_RADPS = (0.0, 3.0)
"""Memory onset rates searched [rad/s]."""
TM_RANGE_S = (0.5, 10.0)
"""Memory time constants searched [s]: a quarter to five periods of the liquid's first mode."""
KH_MAX_1PRAD2 = 10.0
"""Largest hardening searched [1/rad^2]: about +45 % on the SP's frequency at a 0.5 rad swing."""
Q_MIN = 0.02
DAMPINGS = ("linear", "quadratic", "breaking", "memory")
"""Damping laws a fit searches (:mod:`cosim.pendulum.params`): ``c`` per DOF; ``c + d |q'|``;
``c + d |q'| + kb max(0, |q'| - wb)``; that with ``c`` raised by ``km e`` (a breaking
intensity ``e`` with a memory of ``tm``)."""
_EXTRAS = ("d1_1prad", "d2_1prad", "kb1_1prad", "wb1_radps", "kb2_1prad", "wb2_radps", "kh_1prad2",
           "km1_s", "km2_s", "wm_radps", "tm_s")
"""Searched fields set on the parameter set as they are (no map)."""


@dataclass(frozen=True)
class SearchSpace:
    """The box and the maps of one model kind at one tank and fill.

    Attributes:
        kind: sp, tp, dmtp or tpsp; names: coordinate names; bounds: (lo, hi) per coordinate.
    """

    kind: str
    tank: EllipticalTank
    fill: float
    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    max_freq_Hz: float = float("inf")

    @property
    def dim(self) -> int:
        return len(self.names)

    def params(self, x: np.ndarray) -> PendulumParams:
        """The parameter set at coordinates ``x``; raises :class:`ParameterError` when invalid."""
        b, m = self.tank.b_m, self.tank.liquid_mass_kg(self.fill)
        v = dict(zip(self.names, (float(t) for t in x), strict=True))
        if self.kind == "sp":
            L = v["L_m"]
            p: PendulumParams = SPParams(m1_kg=v["q"] * m, L_m=L, H_m=v["zb_m"] + L, c1_1ps=v["c1_1ps"])
        elif self.kind == "tp":
            p = TPParams(m1_kg=v["q"] * m, ap_m=v["ap_m"], bp_m=v["bp_m"], zc_m=v["sc"] * (b - v["bp_m"]),
                         c1_1ps=v["c1_1ps"])
        elif self.kind == "dmtp":
            zc = v["sc"] * (b - v["bp_m"])
            room = dmtp_rod_room(zc, v["bp_m"], b)
            p = DMTPParams(m1_kg=v["q"] * v["s"] * m, m2_kg=v["q"] * (1 - v["s"]) * m, ap_m=v["ap_m"],
                           bp_m=v["bp_m"], zc_m=zc, r_m=v["fr"] * room, c1_1ps=v["c1_1ps"], c2_1ps=v["c2_1ps"])
        else:
            L2 = v["L2_m"]
            p = TPSPParams(m1_kg=v["q"] * v["s"] * m, m2_kg=v["q"] * (1 - v["s"]) * m, ap_m=v["ap_m"],
                           bp_m=v["bp_m"], zc_m=v["sc"] * (b - v["bp_m"]), L2_m=L2, H2_m=v["zb2_m"] + L2,
                           c1_1ps=v["c1_1ps"], c2_1ps=v["c2_1ps"])
        extra = {n: v[n] for n in _EXTRAS if n in v}
        if extra:
            p = replace(p, **extra)  # type: ignore[arg-type]  # mypy cannot replace() on a union
        p.kernel_vector(self.tank, self.fill)  # full validation (geometry, fixed mass)
        f = max(linear_frequencies_Hz(self.kind, p, self.tank.g_mps2))
        if not f <= self.max_freq_Hz:
            raise ParameterError(f"{self.kind} (linear frequency)", f, f"<= {self.max_freq_Hz:.4g} Hz "
                                 f"({FREQ_CEILING:g} x the liquid's third lateral mode)")
        return p

    def kernel_vector(self, x: np.ndarray) -> np.ndarray | None:
        """The kernel parameter vector at ``x``, or None when the point is not physical."""
        try:
            return self.params(x).kernel_vector(self.tank, self.fill)
        except ParameterError:
            return None

    def coords(self, p: PendulumParams) -> np.ndarray:
        """Coordinates of a parameter set (clipped into the box), e.g. the linear-theory defaults."""
        b, m = self.tank.b_m, self.tank.liquid_mass_kg(self.fill)
        if isinstance(p, SPParams):
            v = {"q": p.m1_kg / m, "zb_m": p.H_m - p.L_m, "L_m": p.L_m, "c1_1ps": p.c1_1ps}
        elif isinstance(p, TPParams):
            v = {"q": p.m1_kg / m, "ap_m": p.ap_m, "bp_m": p.bp_m, "sc": p.zc_m / (b - p.bp_m), "c1_1ps": p.c1_1ps}
        elif isinstance(p, DMTPParams):
            q = (p.m1_kg + p.m2_kg) / m
            room = dmtp_rod_room(p.zc_m, p.bp_m, b)
            v = {"q": q, "s": p.m1_kg / (q * m), "ap_m": p.ap_m, "bp_m": p.bp_m, "sc": p.zc_m / (b - p.bp_m),
                 "fr": p.r_m / room, "c1_1ps": p.c1_1ps, "c2_1ps": p.c2_1ps}
        else:
            assert isinstance(p, TPSPParams)
            q = (p.m1_kg + p.m2_kg) / m
            v = {"q": q, "s": p.m1_kg / (q * m), "ap_m": p.ap_m, "bp_m": p.bp_m, "sc": p.zc_m / (b - p.bp_m),
                 "zb2_m": p.H2_m - p.L2_m, "L2_m": p.L2_m, "c1_1ps": p.c1_1ps, "c2_1ps": p.c2_1ps}
        v.update({n: getattr(p, n) for n in _EXTRAS if hasattr(p, n)})
        x = np.array([v[n] for n in self.names])
        lo, hi = np.array(self.bounds).T
        return np.clip(x, lo, hi)


def search_space(kind: str, tank: EllipticalTank, fill: float, damping: str = "linear",
                 hardening: bool = False) -> SearchSpace:
    """The search space of ``kind`` for ``tank`` at area ``fill`` (see the module doc);
    ``damping``: the law (:data:`DAMPINGS`) whose parameters are searched besides ``c``;
    ``hardening``: the hardening ``kh`` is searched too."""
    if damping not in DAMPINGS:
        raise ValueError(f"--damping: got {damping!r}; allowed: {', '.join(DAMPINGS)}")
    a, b = tank.a_m, tank.b_m
    q = ("q", (Q_MIN, 1.0))
    s = ("s", (0.001, 0.999))
    trammel = [("ap_m", (0.02 * a, a)), ("bp_m", (0.02 * b, b)), ("sc", (-1.0, 1.0))]
    c1, c2 = ("c1_1ps", (0.0, C_MAX_1PS)), ("c2_1ps", (0.0, C_MAX_1PS))
    rows: dict[str, list[tuple[str, tuple[float, float]]]] = {
        "sp": [q, ("zb_m", (-0.999 * b, 0.999 * b)), ("L_m", (0.05 * b, 4.0 * b)), c1],
        "tp": [q, *trammel, c1],
        "dmtp": [q, s, *trammel, ("fr", (0.02, 1.0)), c1, c2],
        "tpsp": [q, s, *trammel, ("zb2_m", (-0.999 * b, 0.999 * b)), ("L2_m", (0.05 * b, 4.0 * b)), c1, c2],
    }
    if kind not in rows:
        raise ValueError(f"--model: got {kind!r}; allowed: {', '.join(FIT_KINDS)}")
    dofs = range(1, 2 if kind in ("sp", "tp") else 3)
    if damping != "linear":
        rows[kind] += [(f"d{i}_1prad", (0.0, D_MAX_1PRAD)) for i in dofs]
    if damping in ("breaking", "memory"):
        rows[kind] += [row for i in dofs for row in ((f"kb{i}_1prad", (0.0, KB_MAX_1PRAD)),
                                                    (f"wb{i}_radps", WB_RANGE_RADPS))]
    if damping == "memory":
        rows[kind] += [(f"km{i}_s", (0.0, KM_MAX_S)) for i in dofs]
        rows[kind] += [("wm_radps", WM_RANGE_RADPS), ("tm_s", TM_RANGE_S)]
    if hardening:
        rows[kind].append(("kh_1prad2", (0.0, KH_MAX_1PRAD2)))
    names, bounds = zip(*rows[kind], strict=True)
    f_max = FREQ_CEILING * modes(tank, fill, 3).modes[2].freq_Hz
    return SearchSpace(kind, tank, fill, tuple(names), tuple(bounds), f_max)
