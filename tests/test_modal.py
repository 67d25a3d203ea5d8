"""Tests of the linear lateral sloshing eigen-solver (cosim.physics.modal).

Verification layers:
1. independent reference data for an elliptical tank (tests/data);
2. the private rectangular-domain path against closed forms (frequencies,
   modal masses, hinge heights) -- this checks assembly and post-processing;
3. exact/limit physics for curved walls: circular tank (hinge at the centre,
   McIver's half-full eigenvalue), zero-fill pendulum limit, shallow water;
4. geometric similarity, mesh convergence, input validation.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cosim.physics import modal
from cosim.physics.modal import lateral_modes
from cosim.physics.tank import EllipticalTank


def depth_from_fill(a: float, b: float, fill: float) -> float:
    return EllipticalTank(a_m=a, b_m=b).depth_from_fill(fill)

G = 9.81
RHO = 1000.0
REFERENCE = Path(__file__).resolve().parent / "data" / "sloshing_linear_reference.json"


def _reference() -> dict:
    if not REFERENCE.is_file():
        pytest.fail(f"sloshing reference data not found at {REFERENCE} (it ships with the tests)")
    return json.loads(REFERENCE.read_text())


def _ref_cases() -> list[dict]:
    try:
        return _reference()["cases"]
    except BaseException:  # collection must not crash; the test below fails with the message
        return [None]


# ---------------------------------------------------------------------------
# 1. Independent reference data
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("case", _ref_cases(), ids=lambda c: f"fill{c['fill_area']}" if c else "missing")
def test_matches_reference(case: dict | None) -> None:
    ref = _reference()
    assert case is not None
    a, b = ref["semi_axis_horizontal_m"], ref["semi_axis_vertical_m"]
    res = lateral_modes(a, b, case["depth_m"], g_mps2=ref["g"], rho_kgpm3=ref["rho"])
    m1 = res.modes[0]
    # Brief: f1 within 0.5 % (aim 0.1 %), m1 within 1 %; we assert the tighter values.
    assert m1.freq_Hz == pytest.approx(case["f1_lateral_Hz"], rel=1e-3)
    assert m1.mass_fraction == pytest.approx(case["m1_fraction"], rel=5e-3)
    assert m1.pendulum_length_m == pytest.approx(case["L1_m"], rel=2e-3)
    # The reference depth is rounded to 1 um, hence 1e-5.
    assert res.liquid_mass_kg_per_m == pytest.approx(case["liquid_mass_per_m_kg"], rel=1e-5)
    assert depth_from_fill(a, b, case["fill_area"]) == pytest.approx(case["depth_m"], abs=2e-6)


def _rect_modes(width: float, depth: float, n_y: int = 24, n_modes: int = 3):
    n_z = math.ceil(n_y * depth / (width / 2))  # square cells
    mesh = modal._rect_mesh(width, depth, n_y, n_z)
    raw = modal._solve(mesh, n_modes)
    return modal._to_modes(mesh, raw, G, RHO, RHO * width * depth)


@pytest.mark.parametrize("width, depth", [(2.0, 0.6), (1.0, 1.5), (3.0, 0.3)])
def test_rectangular_tank_closed_form(width: float, depth: float) -> None:
    modes = _rect_modes(width, depth)
    for n, m in enumerate(modes, start=1):
        k = (2 * n - 1) * math.pi / width
        omega2 = G * k * math.tanh(k * depth)
        # Classical modal mass: m_n / m_liq = 8 tanh(k_n h) / (k_n^3 W^2 h).
        frac = 8.0 * math.tanh(k * depth) / (k**3 * width**2 * depth)
        # Line of action of the modal wall force including base pressure (the
        # exact-k form of Housner's h_n = h [1 - (cosh kh - 2)/(kh sinh kh)]),
        # here measured from the free surface (origin of the rectangular mesh).
        z_hinge = (2.0 - math.cosh(k * depth)) / (k * math.sinh(k * depth))
        assert m.omega_radps**2 == pytest.approx(omega2, rel=5e-4)
        assert m.mass_fraction == pytest.approx(frac, rel=5e-4)
        assert m.hinge_z_m == pytest.approx(z_hinge, abs=1e-4 * max(width, depth))
        assert m.pendulum_length_m == pytest.approx(G / omega2, rel=5e-4)
        # Antisymmetric surface shape sin(k y), normalised positive at +W/2.
        expected = np.sin(k * m.surface_y_m) / math.sin(k * width / 2)
        assert np.max(np.abs(m.surface_shape - expected)) < 1e-3


def test_rectangular_modal_mass_sum_below_liquid_mass() -> None:
    width, depth = 2.0, 0.6
    modes = _rect_modes(width, depth, n_modes=6)
    fe_sum = sum(m.mass_fraction for m in modes)
    ks = [(2 * n - 1) * math.pi / width for n in range(1, 2000)]
    series = [8.0 * math.tanh(k * depth) / (k**3 * width**2 * depth) for k in ks]
    # Sum of all sloshing masses = liquid mass minus the impulsive (rigid) part.
    assert fe_sum == pytest.approx(sum(series[:6]), rel=1e-3)
    assert sum(series) < 1.0
    assert fe_sum < sum(series)


# ---------------------------------------------------------------------------
# 3. Curved-wall physics
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("depth", [0.3, 1.0, 1.7])
def test_circular_tank_hinge_at_centre(depth: float) -> None:
    # Wall pressure is normal to a circle, so every mode's wall force passes
    # through the centre: M_x = 0 exactly and the hinge is at the tank axis.
    res = lateral_modes(1.0, 1.0, depth)
    for m in res.modes:
        assert abs(m.hinge_z_m) < 1e-5


def test_half_full_circle_eigenvalue() -> None:
    # Half-full horizontal circular cylinder: lambda_1 R = 1.3557 (McIver 1989,
    # J. Fluid Mech. 201, first antisymmetric mode).
    res = lateral_modes(1.0, 1.0, 1.0)
    assert res.modes[0].omega_radps**2 / G == pytest.approx(1.3557, abs=1e-4)


@pytest.mark.parametrize("a, b", [(1.24, 0.9), (2.0, 0.5)])
def test_zero_fill_pendulum_limit(a: float, b: float) -> None:
    # As the fill vanishes the liquid rides in the bottom like a bob on a circle
    # of the bottom's radius of curvature R = a^2/b: L1 -> R and the hinge -> the
    # centre of curvature z = -b + R.  The error is O(depth), so extrapolate
    # linearly from 2 % and 4 % depth.
    r_curv = a * a / b
    m2, m4 = (lateral_modes(a, b, q * 2 * b).modes[0] for q in (0.02, 0.04))
    assert 2 * m2.pendulum_length_m - m4.pendulum_length_m == pytest.approx(r_curv, rel=2e-3)
    assert 2 * m2.hinge_z_m - m4.hinge_z_m == pytest.approx(-b + r_curv, abs=2e-3 * r_curv)
    assert m2.mass_fraction > 0.98


def _shallow_water_mode(a: float, b: float, depth: float) -> tuple[float, float]:
    """First antisymmetric shallow-water mode (lambda, mass fraction) for the elliptical bottom.

    Independent 1-D P1 solution of -(H eta')' = lambda eta on the half surface,
    eta(0) = 0, H(y) the local depth (natural condition at the shore).
    """
    z_s = depth - b
    half = a * math.sqrt(1.0 - (z_s / b) ** 2)
    y = np.linspace(0.0, half, 4001)
    dy = np.diff(y)
    ym = 0.5 * (y[1:] + y[:-1])
    H = z_s + b * np.sqrt(1.0 - (ym / a) ** 2)
    kd = np.zeros(len(y))
    kd[:-1] += H / dy
    kd[1:] += H / dy
    md = np.zeros(len(y))
    md[:-1] += dy / 3
    md[1:] += dy / 3
    K = sp.diags([kd, -H / dy, -H / dy], [0, 1, -1]).tocsc()
    M = sp.diags([md, dy / 6, dy / 6], [0, 1, -1]).tocsc()
    lam, vec = spla.eigsh(K[1:, 1:], 1, M[1:, 1:], sigma=0.0)
    eta = np.concatenate([[0.0], vec[:, 0]])
    int_y_eta = (M @ y) @ eta
    int_eta2 = eta @ (M @ eta)
    mass = RHO * lam[0] * (2 * int_y_eta) ** 2 / (2 * int_eta2)
    return float(lam[0]), float(mass / (RHO * 2 * np.sum(H * dy)))


def test_flat_ellipse_low_fill_matches_shallow_water() -> None:
    # Depth/half-width ~ 0.04: dispersion corrections are O((kh)^2) ~ 1e-3.
    a, b, depth = 1.5, 0.3, 0.024
    lam_sw, frac_sw = _shallow_water_mode(a, b, depth)
    m1 = lateral_modes(a, b, depth).modes[0]
    assert m1.omega_radps**2 / G == pytest.approx(lam_sw, rel=3e-3)
    # Shallow water: the whole liquid sloshes (no impulsive part), fraction -> 1.
    assert m1.mass_fraction == pytest.approx(frac_sw, rel=3e-3)
    assert frac_sw > 0.995


# ---------------------------------------------------------------------------
# 4. Similarity, convergence, result structure, validation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("fill", [0.25, 0.5, 0.9])
def test_geometric_similarity(fill: float) -> None:
    a, b, s = 0.62, 0.45, 2.0
    d = depth_from_fill(a, b, fill)
    r1 = lateral_modes(a, b, d)
    r2 = lateral_modes(s * a, s * b, s * d)
    assert r2.liquid_mass_kg_per_m == pytest.approx(s**2 * r1.liquid_mass_kg_per_m, rel=1e-12)
    for m1, m2 in zip(r1.modes, r2.modes, strict=True):
        assert m2.freq_Hz == pytest.approx(m1.freq_Hz / math.sqrt(s), rel=1e-6)
        assert m2.mass_fraction == pytest.approx(m1.mass_fraction, rel=1e-6)
        assert m2.hinge_z_m == pytest.approx(s * m1.hinge_z_m, abs=1e-6 * s * b)
        assert m2.pendulum_length_m == pytest.approx(s * m1.pendulum_length_m, rel=1e-6)


@pytest.mark.parametrize("fill", [0.1, 0.25, 0.5, 0.75, 0.9, 0.98])
def test_mesh_convergence(fill: float) -> None:
    # Stated accuracy at the default resolution: f1 1e-3 (actual ~1e-4 at
    # worst, near full), m1 and hinge 1e-3.
    a, b = 1.24, 0.9
    d = depth_from_fill(a, b, fill)
    coarse = lateral_modes(a, b, d).modes[0]
    fine = lateral_modes(a, b, d, resolution=2 * modal.DEFAULT_RESOLUTION).modes[0]
    assert coarse.freq_Hz == pytest.approx(fine.freq_Hz, rel=1e-3)
    assert coarse.mass_fraction == pytest.approx(fine.mass_fraction, rel=1e-3)
    assert coarse.hinge_z_m == pytest.approx(fine.hinge_z_m, abs=1e-3 * b)


def test_result_structure_and_cache() -> None:
    res = lateral_modes(1.24, 0.9, 0.9, n_modes=4)
    assert res is lateral_modes(1.24, 0.9, 0.9, n_modes=4)  # cached
    assert len(res.modes) == 4
    freqs = [m.freq_Hz for m in res.modes]
    assert all(f2 > f1 for f1, f2 in zip(freqs, freqs[1:], strict=False))
    assert sum(m.mass_fraction for m in res.modes) < 1.0
    # Default tank, 50 % fill: the brief quotes about 0.49 Hz.
    assert res.modes[0].freq_Hz == pytest.approx(0.49, abs=0.005)
    for m in res.modes:
        y, eta = m.surface_y_m, m.surface_shape
        assert np.all(np.diff(y) > 0)
        assert y[0] == pytest.approx(-1.24) and y[-1] == pytest.approx(1.24)
        assert np.max(np.abs(eta)) == pytest.approx(1.0)
        assert eta[-1] > 0
        assert np.allclose(eta, -eta[::-1])  # antisymmetric
        assert not eta.flags.writeable
        assert m.omega_radps == pytest.approx(2 * math.pi * m.freq_Hz)
        assert m.pendulum_length_m == pytest.approx(G / m.omega_radps**2)
        assert m.mass_kg_per_m == pytest.approx(m.mass_fraction * res.liquid_mass_kg_per_m)
    # The n-th antisymmetric mode has n nodes on the half surface incl. y = 0.
    for n, m in enumerate(res.modes, start=1):
        half = m.surface_shape[m.surface_y_m > 1e-9]
        assert np.count_nonzero(np.diff(np.sign(half)) != 0) == n - 1


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(a_m=0.0, b_m=0.9, depth_m=0.5), "a_m"),
        (dict(a_m=1.2, b_m=-1.0, depth_m=0.5), "b_m"),
        (dict(a_m=1.2, b_m=0.9, depth_m=0.0), "depth_m"),
        (dict(a_m=1.2, b_m=0.9, depth_m=1.8), "depth_m"),
        (dict(a_m=1.2, b_m=0.9, depth_m=float("nan")), "depth_m"),
        (dict(a_m=1.2, b_m=0.9, depth_m=0.01), "depth_m"),  # 0.6 % of 2b: below 2 %
        (dict(a_m=1.2, b_m=0.9, depth_m=1.79), "depth_m"),  # 99.4 %: above 98 %
        (dict(a_m=1.2, b_m=0.9, depth_m=0.9, n_modes=0), "n_modes"),
        (dict(a_m=1.2, b_m=0.9, depth_m=0.9, g_mps2=0.0), "g_mps2"),
        (dict(a_m=1.2, b_m=0.9, depth_m=0.9, rho_kgpm3=-1.0), "rho_kgpm3"),
        (dict(a_m=1.2, b_m=0.9, depth_m=0.9, resolution=2), "resolution"),
    ],
)
def test_bad_input_names_argument(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        lateral_modes(**kwargs)


def test_degenerate_fill_message_states_range() -> None:
    with pytest.raises(ValueError, match=r"2 %\.\.98 %"):
        lateral_modes(1.24, 0.9, 0.01)
