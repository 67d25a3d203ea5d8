"""The lowest sloshing frequency about a tilted mean surface (cosim.physics.modal_tilted) against the
untilted solver, the circle's isotropy and the shipped CFD steps; the modal liquid's tilted
frequency law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.pendulum.defaults import modes
from cosim.physics.modal import lateral_modes
from cosim.physics.modal_model import ModalLiquid, ModalOptions
from cosim.physics.modal_tilted import TiltFactor, tilted_lambda1
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank()
G = 9.81


@pytest.mark.parametrize("fill", [0.25, 0.5, 0.75])
def test_untilted_it_is_the_half_domain_solver(fill: float) -> None:
    """The whole section without symmetry, at alpha = 0: the antisymmetric solver's lambda_1."""
    depth = TANK.depth_from_fill(fill)
    want = lateral_modes(TANK.a_m, TANK.b_m, depth, 1).modes[0].omega_radps ** 2 / G
    assert tilted_lambda1(TANK.a_m, TANK.b_m, depth, 0.0) == pytest.approx(want, rel=1e-6)


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
def test_a_circle_does_not_care_about_the_tilt(alpha: float) -> None:
    """A circular section turned is the same section: lambda_1 R = 1.3557 half full (McIver
    1989) at every tilt, and any fill's lambda_1 unchanged."""
    assert tilted_lambda1(1.0, 1.0, 1.0, alpha) == pytest.approx(1.3557, abs=1e-4)
    assert tilted_lambda1(1.0, 1.0, 0.5, alpha) == pytest.approx(tilted_lambda1(1.0, 1.0, 0.5, 0.0), rel=1e-6)


def test_a_wide_ellipse_turned_sloshes_faster_and_the_table_interpolates() -> None:
    """a > b: the tilted surface is narrower, lambda_1 rises (even in alpha); the spline
    between the table's tilts is within 1e-6 of direct solves; beyond the table it is held."""
    depth = TANK.depth_from_fill(0.5)
    lam0 = tilted_lambda1(TANK.a_m, TANK.b_m, depth, 0.0, 16)
    factor = TiltFactor(TANK.a_m, TANK.b_m, depth)
    prev = 1.0
    for alpha in (0.05, 0.15, 0.33, 0.47, 0.75):
        direct = tilted_lambda1(TANK.a_m, TANK.b_m, depth, alpha, 16) / lam0
        assert factor(alpha) == pytest.approx(direct, abs=1e-6)
        assert factor(-alpha) == factor(alpha) and direct > prev
        prev = direct
    assert factor(1.2) == factor(0.8)


@pytest.mark.parametrize("fill", [0.25, 0.40, 0.50, 0.60, 0.75])
def test_the_law_follows_the_cfd_frequency_rise_after_steps(fill: float) -> None:
    """The shipped OpenFOAM steps (data/no1_step.h5): after steps of 3-5 m/s^2 the liquid
    sloshes 4-13 % above linear theory; omega^2 = |f| lambda_1(alpha) at the step's quasi-static
    tilt is closer to the CFD frequency than the untilted one, at every fill and amplitude
    (it over-predicts the rise by 20-50 %: the free oscillation swings between the upright and
    twice the tilt, and at 90 % fill, not tested, the large steps put the surface near the
    top, where it over-predicts by as much as the fixed frequency under-predicts)."""
    from cosim.analysis.spectrum import free_sloshing_frequency
    from cosim.dataset.store import load_dataset
    from tests.conftest import REPO

    ds = load_dataset(REPO / "data" / "no1_step.h5")
    f_lin = modes(ds.tank, fill, 1).modes[0].freq_Hz
    factor = TiltFactor(ds.tank.a_m, ds.tank.b_m, ds.tank.depth_from_fill(fill))
    for a in (3.0, 4.0, 5.0):
        case = ds.case(f"f{round(fill * 100)}_step_a{a:.0f}")
        f_cfd, _ = free_sloshing_frequency(case.t_s, case.loads[:, 0])
        alpha = math.atan2(a, G)
        f_law = f_lin * math.sqrt(math.hypot(a, G) / G * factor(alpha))
        assert f_cfd > f_lin and f_law > f_lin
        assert abs(f_law - f_cfd) < abs(f_lin - f_cfd), (a, f_lin, f_cfd, f_law)


def test_the_modal_liquid_sloshes_at_the_tilted_frequency() -> None:
    """Undamped small motion about the state under a steady 3 m/s^2: period 2 pi / omega_1(f),
    omega_1(f)^2 = |f| lambda_1(alpha) (quantised to FACTOR_STEP), and the steady state stays put."""
    from cosim.physics.modal_model import FACTOR_STEP

    liq = ModalLiquid(TANK, 0.5, ModalOptions(n_modes=2, damping_ratio=0.0, frequency_law="tilted"))
    u = np.array([3.0, 0.0, 0.0, 0.0, 0.0])
    x_static = liq.static_state(u)
    x = liq.step(x_static, u, u, 0.01)
    np.testing.assert_allclose(x, x_static, atol=1e-12)
    depth = TANK.depth_from_fill(0.5)
    fy, fz = liq.specific_force(u)
    w_want = math.sqrt(math.hypot(fy, fz) * tilted_lambda1(TANK.a_m, TANK.b_m, depth, math.atan2(fy, fz), 16))
    x = x_static + np.array([0.02, 0.0, 0.0, 0.0])
    dt, n = 0.01, 3000
    th = np.empty(n)
    for k in range(n):
        x = liq.step(x, u, u, dt)
        th[k] = x[0] - x_static[0]
    t = dt * (1 + np.arange(n))
    up = np.nonzero((th[:-1] < 0) & (th[1:] >= 0))[0]
    tz = t[up] - th[up] * dt / (th[up + 1] - th[up])
    assert 2 * math.pi / np.mean(np.diff(tz)) == pytest.approx(w_want, rel=2 * FACTOR_STEP)
    assert w_want / liq.omega[0] > 1.05  # the law matters here: +6.6 % at 3 m/s^2


def test_fixed_law_ignores_the_specific_force() -> None:
    liq = ModalLiquid(TANK, 0.5, ModalOptions(frequency_law="fixed"))
    assert liq.frequency_key(np.array([4.0, 0.0, 0.1, 0.0, 0.0])) == (0, 0)
    with pytest.raises(ValueError, match="frequency_law"):
        ModalOptions(frequency_law="amplitude")
