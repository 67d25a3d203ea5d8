"""DMTP <-> linearised-SP angle conversions (seed section 5.2, eqs. 18-30).

The DMTP has two angles (theta1: trammel parameter, theta2: rod of m2 relative to it); the
linearised SP in an anti-rollover controller, and the float-board sensor, have one. Angles in
radians, tank axes, positive counter-clockwise about +x.

Fusion g2 (theta1, theta2) -> theta:
- ``cg``: the angle of the centre of mass of m1 and m2 seen from the trammel centre,
  eqs. (18)-(19) with the seed's undefined length l replaced by the actual trammel geometry
  (DESIGN section 4): ``atan((ap sin th1 + k_m r sin(th1+th2)) / (bp cos th1 + k_m r cos(th1+th2)))``,
  ``k_m = m2 / (m1 + m2)``.
- ``conv21``: convex combination (20) with k = k_m (21).
- ``conv22``: convex combination (20) with k = (m1 + m2) / (m1 + 2 m2) (22) (the seed's choice).

Decomposition g1 (theta, prior theta10, theta20) -> (theta1, theta2): the point closest to the
prior that satisfies the fusion constraint exactly, eq. (24). For the convex fusions this is
the closed form (28), written as the orthogonal projection onto the line
``k th1 + (1 - k) th2 = theta`` (identical to (28) and also valid at k = 1); for ``cg`` it is
the same problem with the nonlinear constraint, solved by Gauss-Newton projection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.pendulum.params import DMTPParams, PendulumParams

FUSION_METHODS: tuple[str, ...] = ("cg", "conv21", "conv22")


@dataclass(frozen=True)
class AngleFusion:
    """The fusion g2 and decomposition g1 for one DMTP parameter set and method."""

    method: str
    m1_kg: float
    m2_kg: float
    ap_m: float
    bp_m: float
    r_m: float

    def __post_init__(self) -> None:
        if self.method not in FUSION_METHODS:
            raise ValueError(f"fusion method: got {self.method!r}; allowed: {list(FUSION_METHODS)}")

    @classmethod
    def for_dmtp(cls, params: PendulumParams, method: str = "conv22") -> AngleFusion:
        """The fusion of a DMTP's two angles (``params`` of another kind: TypeError)."""
        if not isinstance(params, DMTPParams):
            raise TypeError(f"angle fusion needs DMTP parameters, got {type(params).__name__}")
        return cls(method, params.m1_kg, params.m2_kg, params.ap_m, params.bp_m, params.r_m)

    @property
    def k_m(self) -> float:
        """Eq. (18): m2 / (m1 + m2)."""
        return self.m2_kg / (self.m1_kg + self.m2_kg)

    @property
    def k_conv(self) -> float:
        """Combination proportion of the convex methods, eq. (21) or (22)."""
        if self.method == "conv21":
            return self.k_m
        return (self.m1_kg + self.m2_kg) / (self.m1_kg + 2.0 * self.m2_kg)

    def fuse(self, theta1: float, theta2: float) -> float:
        """g2: the equivalent linearised-SP angle [rad] of the DMTP angles."""
        if self.method == "cg":
            km, r = self.k_m, self.r_m
            num = self.ap_m * math.sin(theta1) + km * r * math.sin(theta1 + theta2)
            den = self.bp_m * math.cos(theta1) + km * r * math.cos(theta1 + theta2)
            return math.atan2(num, den)
        k = self.k_conv
        return k * theta1 + (1.0 - k) * theta2

    def _grad(self, theta1: float, theta2: float) -> tuple[float, float]:
        if self.method != "cg":
            return self.k_conv, 1.0 - self.k_conv
        km, r, ap, bp = self.k_m, self.r_m, self.ap_m, self.bp_m
        s12, c12 = math.sin(theta1 + theta2), math.cos(theta1 + theta2)
        n = ap * math.sin(theta1) + km * r * s12
        d = bp * math.cos(theta1) + km * r * c12
        dn1, dn2 = ap * math.cos(theta1) + km * r * c12, km * r * c12
        dd1, dd2 = -bp * math.sin(theta1) - km * r * s12, -km * r * s12
        q = n * n + d * d
        return (dn1 * d - n * dd1) / q, (dn2 * d - n * dd2) / q

    def decompose(self, theta: float, theta10: float, theta20: float) -> tuple[float, float]:
        """g1: DMTP angles closest to the prior (theta10, theta20) whose fusion is ``theta``."""
        if self.method != "cg":
            k = self.k_conv
            w1, w2 = k, 1.0 - k
            lam = (theta - (w1 * theta10 + w2 * theta20)) / (w1 * w1 + w2 * w2)
            return theta10 + lam * w1, theta20 + lam * w2
        t1, t2 = theta10, theta20
        for _ in range(50):
            g1, g2 = self._grad(t1, t2)
            res = theta - self.fuse(t1, t2)
            # step back to the prior's tangent projection, then onto the constraint
            lam = (res + g1 * (t1 - theta10) + g2 * (t2 - theta20)) / (g1 * g1 + g2 * g2)
            n1, n2 = theta10 + lam * g1, theta20 + lam * g2
            if abs(n1 - t1) + abs(n2 - t2) < 1e-15:
                t1, t2 = n1, n2
                break
            t1, t2 = n1, n2
        if abs(self.fuse(t1, t2) - theta) > 1e-9:
            raise ArithmeticError(f"cg decomposition did not converge for theta={theta!r}")
        return t1, t2


def decompose_many(fusion: AngleFusion, theta: np.ndarray, theta10: float, theta20: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`AngleFusion.decompose` of many angles ``theta`` (n,) from one prior [rad]
    (vectorised for the convex methods, whose g1 is linear)."""
    if fusion.method == "cg":
        pairs = np.array([fusion.decompose(float(t), theta10, theta20) for t in theta])
        return pairs[:, 0], pairs[:, 1]
    k = fusion.k_conv
    w1, w2 = k, 1.0 - k
    lam = (np.asarray(theta, float) - (w1 * theta10 + w2 * theta20)) / (w1 * w1 + w2 * w2)
    return theta10 + lam * w1, theta20 + lam * w2


def decompose_paper(theta: float, theta10: float, theta20: float, k_conv: float) -> tuple[float, float]:
    """Eq. (28) exactly as printed (a = theta/(1-k), b = k/(1-k)); undefined at k = 1."""
    a = theta / (1.0 - k_conv)
    b = k_conv / (1.0 - k_conv)
    t1 = (a * b + theta10 - b * theta20) / (1.0 + b * b)
    return t1, a - b * t1
