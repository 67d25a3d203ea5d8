"""DMTP <-> linearised-SP angle conversions (seed eqs. 18-29)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.pendulum import FUSION_METHODS, AngleFusion
from cosim.pendulum.defaults import default_dmtp
from cosim.pendulum.fusion import decompose_many, decompose_paper
from cosim.physics.tank import EllipticalTank

PARAMS = default_dmtp(EllipticalTank(), 0.5)
CASES = [(0.1, -0.05), (-0.3, 0.2), (0.02, 0.4), (0.0, 0.0), (-0.25, -0.1)]


@pytest.mark.parametrize("method", FUSION_METHODS)
@pytest.mark.parametrize("th1,th2", CASES)
def test_fusion_then_decomposition_returns_the_angles(method: str, th1: float, th2: float) -> None:
    f = AngleFusion.for_dmtp(PARAMS, method)
    t1, t2 = f.decompose(f.fuse(th1, th2), th1, th2)
    assert t1 == pytest.approx(th1, abs=1e-12)
    assert t2 == pytest.approx(th2, abs=1e-12)


@pytest.mark.parametrize("method", FUSION_METHODS)
@pytest.mark.parametrize("theta", [-0.3, -0.05, 0.1, 0.35])
def test_decomposition_respects_constraint_and_is_the_closest_point(method: str, theta: float) -> None:
    f = AngleFusion.for_dmtp(PARAMS, method)
    prior = (0.12, -0.07)
    t1, t2 = f.decompose(theta, *prior)
    assert f.fuse(t1, t2) == pytest.approx(theta, abs=1e-10)
    best = math.hypot(t1 - prior[0], t2 - prior[1])
    # brute force: along rays from the prior, the first crossing of the constraint; the
    # nearest crossing over all directions is the distance to the closest admissible point
    psi = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)[:, None]
    rho = np.linspace(0.0, 0.6, 3001)[None, :]
    a1, a2 = prior[0] + rho * np.cos(psi), prior[1] + rho * np.sin(psi)
    res = _fuse_vectorised(f, a1, a2) - theta
    crossing = np.sign(res[:, :-1]) != np.sign(res[:, 1:])
    first = np.where(crossing.any(axis=1), crossing.argmax(axis=1), -1)
    rows = np.nonzero(first >= 0)[0]
    j = first[rows]
    r0, r1 = res[rows, j], res[rows, j + 1]
    nearest = np.min(rho[0, j] + (rho[0, j + 1] - rho[0, j]) * r0 / (r0 - r1))
    assert best == pytest.approx(nearest, abs=2e-4)


def _fuse_vectorised(f: AngleFusion, t1: np.ndarray, t2: np.ndarray) -> np.ndarray:
    """Test-local, independent NumPy form of eqs. (19)-(22)."""
    if f.method == "cg":
        km = f.m2_kg / (f.m1_kg + f.m2_kg)
        return np.arctan2(f.ap_m * np.sin(t1) + km * f.r_m * np.sin(t1 + t2),
                          f.bp_m * np.cos(t1) + km * f.r_m * np.cos(t1 + t2))
    k = f.m2_kg / (f.m1_kg + f.m2_kg) if f.method == "conv21" else (f.m1_kg + f.m2_kg) / (f.m1_kg + 2 * f.m2_kg)
    return k * t1 + (1 - k) * t2


@pytest.mark.parametrize("method", ["conv21", "conv22"])
def test_projection_equals_the_papers_closed_form(method: str) -> None:
    f = AngleFusion.for_dmtp(PARAMS, method)
    for theta, p1, p2 in [(0.1, 0.05, 0.02), (-0.2, 0.3, -0.1)]:
        assert f.decompose(theta, p1, p2) == pytest.approx(decompose_paper(theta, p1, p2, f.k_conv), abs=1e-14)


def test_combination_proportions() -> None:
    f = AngleFusion.for_dmtp(PARAMS, "conv22")
    m1, m2 = PARAMS.m1_kg, PARAMS.m2_kg
    assert f.k_m == pytest.approx(m2 / (m1 + m2))
    assert f.k_conv == pytest.approx((m1 + m2) / (m1 + 2 * m2))
    assert AngleFusion.for_dmtp(PARAMS, "conv21").k_conv == pytest.approx(m2 / (m1 + m2))
    assert 0.5 <= f.k_conv <= 1.0


def test_cg_fusion_is_the_angle_of_the_centre_of_mass() -> None:
    f = AngleFusion.for_dmtp(PARAMS, "cg")
    th1, th2 = 0.2, -0.1
    p = PARAMS
    r1 = np.array([p.ap_m * math.sin(th1), -p.bp_m * math.cos(th1)])
    r2 = r1 + p.r_m * np.array([math.sin(th1 + th2), -math.cos(th1 + th2)])
    cg = (p.m1_kg * r1 + p.m2_kg * r2) / (p.m1_kg + p.m2_kg)
    assert f.fuse(th1, th2) == pytest.approx(math.atan2(cg[0], -cg[1]), abs=1e-14)


def test_unknown_method_is_rejected() -> None:
    with pytest.raises(ValueError, match="allowed"):
        AngleFusion.for_dmtp(PARAMS, "mean")


@pytest.mark.parametrize("method", FUSION_METHODS)
def test_vectorised_decomposition_equals_the_scalar_one(method: str) -> None:
    f = AngleFusion.for_dmtp(default_dmtp(EllipticalTank(), 0.5), method)
    theta = np.linspace(-0.4, 0.4, 9)
    a1, a2 = decompose_many(f, theta, 0.05, -0.02)
    for t, b1, b2 in zip(theta, a1, a2, strict=True):
        assert (b1, b2) == pytest.approx(f.decompose(float(t), 0.05, -0.02), abs=1e-15)
