"""A model family refined jointly over fill: its coordinates as polynomials in fill, fitted on
every fill's cases at once.

A family built from per-fill fits (:mod:`cosim.pendulum.family`) interpolates coordinates that
were each fitted alone. Here each normalised coordinate (``q_n``, ``r_n``, ``h_n``, ``shape``,
``zeta_n`` and, by the damping law, the quadratic dampings ``dq_n`` (``quadratic``) and the
breaking dampings ``kb_n``, ``ab_n`` (``breaking``); those not refined are held as the family
has them) is a polynomial of degree
``degree`` in fill, started from the least-squares polynomial through the per-fill values and
refined by trust-region least squares (:func:`scipy.optimize.least_squares`) on the loss (15)
summed over the cases of every fitted fill: ``J = sum_fills sum_c J_c``. Dampings are held at
zero or above, and a member that would leave the tank is held inside it as the family holds
it (:func:`cosim.pendulum.family._inside_the_tank`, with its warnings silenced while
searching). The Jacobian is taken by forward differences, every perturbed parameter set of a
fill simulated in one batched call of the kernels (:class:`cosim.fitting.loss.CaseBatch`).

The result is a family section of the usual format (:func:`cosim.pendulum.family.build_family`):
the polynomial's values at the fitted fills (PCHIP between them, as for every family), the
members there as its ``params``, and a ``joint`` record (degree, damping law, dataset, J per
fill before and after, evaluations). Measured on dataset No.1 (README, Model families): with
the same damping law it generalises to held-out fills as the per-fill family does; with
quadratic damping it takes 7-38 % off E at every fitted and held-out step fill, and 19-48 %
off the held-out sines at 33-67 %.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim.common.errors import ParameterError
from cosim.dataset.store import CaseData, Dataset
from cosim.fitting.loss import PENALTY, CaseBatch
from cosim.fitting.space import DAMPINGS
from cosim.pendulum import family as fam
from cosim.pendulum.params import PendulumParams, params_from_dict
from cosim.physics.tank import EllipticalTank

DIFF_STEP = 1e-4
"""Forward-difference step of the Jacobian, absolute, in the polynomial coefficients (the
coordinates are of order 0.1-10)."""
NONNEGATIVE = ("zeta", "dq", "kb", "ab", "km", "am", "nm")
"""Coordinates that are dampings: held at zero or above."""


@dataclass
class JointResult:
    """A jointly refined family.

    Attributes:
        family: the ``family:`` section (module docstring).
        J_before: J per fitted fill of the family it started from.
        J_after: J per fitted fill of the refined family.
        nfev: loss evaluations of the least-squares search.
        wall_s: time it took [s].
    """

    family: dict[str, Any]
    J_before: dict[float, float]
    J_after: dict[float, float]
    nfev: int
    wall_s: float

    @property
    def worse(self) -> bool:
        """True when the refined family fits the fills worse than the one it started from (J
        summed over the fills): the polynomials in fill cannot hold what the per-fill fits hold."""
        before = sum(self.J_before.values())
        return sum(self.J_after.values()) > before * (1.0 + 1e-9) + 1e-12  # not rounding: exact fits stay exact


class _Problem:
    """The least-squares problem: coefficients (coordinates x degree + 1) -> residuals over every
    fill's cases."""

    def __init__(self, kind: str, family: Mapping[str, Any], tank: EllipticalTank,
                 cases: Mapping[float, list[CaseData]], degree: int, damping: str, weights: str = "case") -> None:
        self.kind, self.tank = kind, tank
        self.fills = np.array([float(f) for f in family["fills"]])
        coords = {n: [float(v) for v in vals] for n, vals in family["coordinates"].items()}
        extra = fam.QUADRATIC[kind] + fam.BREAKING[kind] + fam.HARDENING
        if damping == "memory" and "am" not in coords:
            raise ValueError("--damping memory: this family has no memory damping to refine (fit with "
                             "--damping memory first)")
        extra += fam.MEMORY[kind] if "am" in coords else ()  # a family with memory damping
        for n in extra:
            coords.setdefault(n, [0.0] * self.fills.size)  # a family without that damping
        self.near = coords
        refined = {"linear": (), "quadratic": fam.QUADRATIC[kind],
                   "breaking": fam.QUADRATIC[kind] + fam.BREAKING[kind],
                   "memory": fam.QUADRATIC[kind] + fam.BREAKING[kind] + fam.MEMORY[kind],
                   }[damping]  # the hardening stays as fitted
        self.names = list(fam.COORDINATES[kind]) + list(refined)
        self.fixed = {n: coords[n] for n in extra if n not in refined}
        self.centre = float(self.fills.mean())
        self.shape = (len(self.names), degree + 1)
        self.x0 = np.array([np.polyfit(self.fills - self.centre, coords[n], degree) for n in self.names]).ravel()
        self.starts = [params_from_dict(kind, p, where="family.params.") for p in family.get("params") or []]
        g = tank.g_mps2
        self.batches = {f: CaseBatch.build(list(cases[f]), tank.liquid_mass_kg(f) * g, 2, weights) for f in self.fills}
        self.sizes = {f: b.ref.size for f, b in self.batches.items()}  # residuals per set: samples x cases x 3

    def coordinates(self, v: np.ndarray, i: int) -> dict[str, float]:
        """The coordinates at fitted fill number ``i`` for coefficients ``v``."""
        c = v.reshape(self.shape)
        f = self.fills[i]
        x = {n: float(np.polyval(c[j], f - self.centre)) for j, n in enumerate(self.names)}
        for n in x:
            if n.startswith(NONNEGATIVE):
                x[n] = max(0.0, x[n])
        x.update({n: vals[i] for n, vals in self.fixed.items()})
        return x

    def member(self, v: np.ndarray, i: int) -> PendulumParams:
        f = float(self.fills[i])
        x = self.coordinates(v, i)
        x_near = {n: self.near[n][i] for n in x}
        start = self.starts[i] if self.kind == "dmtp" and len(self.starts) == self.fills.size else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fam._inside_the_tank(self.kind, x, x_near, self.tank, f, start, "joint")

    def _vectors(self, V: list[np.ndarray], i: int) -> tuple[np.ndarray, np.ndarray]:
        """Kernel vectors of the coefficient sets ``V`` at fill ``i`` and which of them are valid."""
        f = float(self.fills[i])
        out, ok = [], []
        for v in V:
            try:
                out.append(self.member(v, i).kernel_vector(self.tank, f))
                ok.append(True)
            except (ParameterError, ValueError, np.linalg.LinAlgError):
                ok.append(False)
        n = len(out[0]) if out else 1
        return (np.array(out) if out else np.zeros((0, n))), np.array(ok)

    def residuals_of(self, V: list[np.ndarray]) -> np.ndarray:
        """Residuals (len(V), M) of several coefficient sets, each fill simulated once for all."""
        blocks = []
        for i, f in enumerate(self.fills):
            P, ok = self._vectors(V, i)
            r = np.full((len(V), self.sizes[f]), np.sqrt(PENALTY / self.sizes[f]))
            if P.shape[0]:
                r[ok] = self.batches[f].residuals(self.kind, P)
            blocks.append(r)
        return np.concatenate(blocks, axis=1)

    def residuals(self, v: np.ndarray) -> np.ndarray:
        return self.residuals_of([v])[0]

    def jacobian(self, v: np.ndarray) -> np.ndarray:
        V = [v] + [v + DIFF_STEP * e for e in np.eye(v.size)]
        R = self.residuals_of(V)
        return ((R[1:] - R[0]) / DIFF_STEP).T

    def J_per_fill(self, members: list[PendulumParams]) -> dict[float, float]:
        return {float(f): float(self.batches[f].losses(self.kind, p.kernel_vector(self.tank, float(f))[None, :])[0])
                for f, p in zip(self.fills, members, strict=True)}


def cases_by_fill(dataset: Dataset, fills: list[float], names: Mapping[float, list[str]] | None = None
                  ) -> dict[float, list[CaseData]]:
    """The cases to refine on at each fill: the named ones (the fits' own) or every case there."""
    out = {}
    for f in fills:
        want = (names or {}).get(f)
        cases = [dataset.case(n) for n in want] if want else dataset.select(fill=f)
        if not cases:
            raise ValueError(f"{dataset.path}: no case at fill {f:g} to refine the family on")
        out[float(f)] = cases
    return out


def refine_jointly(kind: str, family: Mapping[str, Any], dataset: Dataset, *, degree: int = 2,
                   damping: str = "linear", max_nfev: int = 40, names: Mapping[float, list[str]] | None = None,
                   weights: str = "case", progress: Callable[[int], None] | None = None) -> JointResult:
    """Refine the family section ``family`` (of per-fill fits of ``kind``) on ``dataset``'s
    cases at its fills (module docstring); ``names``: the cases per fill the fits used (default:
    every case there); ``weights``: the loss weights of the cases at a fill
    (:func:`cosim.fitting.loss.case_weights`: ``dataset`` weighs merged datasets alike)."""
    from scipy.optimize import least_squares

    fills = [float(f) for f in family["fills"]]
    if not 0 <= degree < len(fills):
        raise ValueError(f"degree: got {degree}; allowed: 0 <= degree < {len(fills)} (the number of fitted fills)")
    t = family["tank"]
    tank = EllipticalTank(a_m=float(t["a_m"]), b_m=float(t["b_m"]), length_m=float(t["length_m"]),
                          rho_kgpm3=float(t.get("density_kgpm3", 1000.0)))
    t0 = time.perf_counter()
    if damping not in DAMPINGS:
        raise ValueError(f"damping: got {damping!r}; allowed: {', '.join(DAMPINGS)}")
    prob = _Problem(kind, family, tank, cases_by_fill(dataset, fills, names), degree, damping, weights)
    with warnings.catch_warnings():  # members of the given family held inside the tank: said when it was built
        warnings.simplefilter("ignore")
        before = prob.J_per_fill([fam.family_params(kind, family, f, "family") for f in fills])
    calls = [0]

    def jac(v: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if progress is not None:
            progress(calls[0])
        return prob.jacobian(v)

    res = least_squares(prob.residuals, prob.x0, jac=jac, method="trf", max_nfev=max_nfev)
    members = [prob.member(res.x, i) for i in range(len(fills))]
    sources = [f"joint, degree {degree}, from {s}" for s in family.get("sources") or [""] * len(fills)]
    out = fam.build_family(kind, tank, list(zip(fills, members, sources, strict=True)))
    after = prob.J_per_fill(members)
    sets = dataset.meta.get("merged_from") or [{"path": str(dataset.path)}]  # several: merge_datasets
    out["joint"] = {"degree": degree, "damping": damping, "weights": weights,
                    "dataset": " + ".join(m["path"] for m in sets),
                    "cases": sum(len(b.cases) for b in prob.batches.values()),
                    "J_before": [before[f] for f in fills],
                    "J_after": [after[f] for f in fills], "nfev": int(res.nfev)}
    return JointResult(out, before, after, int(res.nfev), time.perf_counter() - t0)
