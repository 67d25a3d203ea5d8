"""The modal liquid (first N lateral modes over the exact quasi-static liquid) against physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.pendulum.defaults import modes
from cosim.pendulum.models import QuasiStaticModel
from cosim.physics.modal_model import ModalLiquid, ModalOptions
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank()


def _u(ay: float = 0.0, phi: float = 0.0, dphi: float = 0.0, ddphi: float = 0.0) -> np.ndarray:
    return np.array([ay, 0.0, phi, dphi, ddphi])


@pytest.mark.parametrize("fill", [0.3, 0.5, 0.8])
def test_statics_are_the_exact_quasi_static_liquid(fill: float) -> None:
    liq = ModalLiquid(TANK, fill)
    qs = QuasiStaticModel(TANK, fill)
    for ay in (-3.0, -1.0, 0.0, 2.0):
        for phi in (0.0, 0.05):
            u = _u(ay, phi)
            np.testing.assert_allclose(liq.loads(liq.static_state(u), u), qs.loads(np.zeros(0), u), rtol=0, atol=1e-6)
    m = TANK.liquid_mass_kg(fill)
    fy, fz, _ = liq.loads(liq.static_state(_u(2.0)), _u(2.0))
    assert fy == pytest.approx(-m * 2.0, rel=1e-12) and fz == pytest.approx(-m * TANK.g_mps2, rel=1e-12)


def test_a_steady_state_stays_put() -> None:
    liq = ModalLiquid(TANK, 0.5, ModalOptions(n_modes=3))
    u = _u(1.5, 0.02)
    x = liq.static_state(u)
    for _ in range(200):
        x = liq.step(x, u, u, 0.01)
    np.testing.assert_allclose(x, liq.static_state(u), atol=1e-12)


@pytest.mark.parametrize("fill", [0.4, 0.75])
def test_free_sloshing_at_the_linear_frequencies(fill: float) -> None:
    """Undamped free motion from a displaced first mode: period 2 pi / omega_1 (modal
    solver), amplitude kept over 50 periods (the exact discretisation conserves energy)."""
    liq = ModalLiquid(TANK, fill, ModalOptions(n_modes=2, damping_ratio=0.0))
    w1 = modes(TANK, fill, 2).modes[0].omega_radps
    x = np.array([0.05, 0.0, 0.0, 0.0])
    dt, n = 0.01, round(50 * 2 * math.pi / w1 / 0.01)
    th = np.empty(n)
    for k in range(n):
        x = liq.step(x, _u(), _u(), dt)
        th[k] = x[0]
    t = dt * (1 + np.arange(n))
    up = np.nonzero((th[:-1] < 0) & (th[1:] >= 0))[0]
    tz = t[up] - th[up] * dt / (th[up + 1] - th[up])
    assert np.mean(np.diff(tz)) == pytest.approx(2 * math.pi / w1, rel=1e-4)
    assert np.max(np.abs(th[-round(2 * math.pi / w1 / dt):])) == pytest.approx(0.05, rel=1e-3)


def test_damping_ratio_sets_the_decay() -> None:
    zeta = 0.04
    liq = ModalLiquid(TANK, 0.5, ModalOptions(n_modes=1, damping_ratio=zeta))
    x, dt = np.array([0.05, 0.0]), 0.005
    peaks, prev = [], 0.05
    for _ in range(4000):
        x = liq.step(x, _u(), _u(), dt)
        if x[1] < 0 <= prev and x[0] > 0:
            peaks.append(x[0])
        prev = x[1]
    delta = math.log(peaks[0] / peaks[1])  # logarithmic decrement
    assert delta / math.sqrt(4 * math.pi**2 + delta**2) == pytest.approx(zeta, rel=2e-3)


def test_exact_step_does_not_depend_on_the_step_size() -> None:
    """Inputs held: one step of 0.1 s equals ten of 0.01 s (the transition is exact)."""
    liq = ModalLiquid(TANK, 0.5)
    u = _u(1.0)
    x0 = np.array([0.01, -0.02, 0.03, 0.0])
    a = liq.step(x0, u, u, 0.1)
    b = x0
    for _ in range(10):
        b = liq.step(b, u, u, 0.01)
    np.testing.assert_allclose(a, b, atol=1e-13)


def test_roll_about_the_centre_of_a_circle_leaves_the_liquid_still() -> None:
    """An ideal liquid in a circular tank does not follow the tank's roll about its centre:
    the surface stays level in space, i.e. at -phi in tank axes (hinges at the centre)."""
    circle = EllipticalTank(1.0, 1.0, 10.0)
    liq = ModalLiquid(circle, 0.5, ModalOptions(n_modes=2, damping_ratio=0.0))
    assert np.all(np.abs(liq.hinge_z_m) < 1e-3)
    amp, w = 0.01, 2.0
    x, dt = liq.rest_state(), 0.002

    def u(t: float) -> np.ndarray:
        # starts with phi = 0, phi' = amp w, as the liquid at rest (in space) expects
        return _u(0.0, amp * math.sin(w * t), amp * w * math.cos(w * t), -amp * w * w * math.sin(w * t))

    x[2:] = -amp * w  # mode rates = -phi' (still in space)
    for k in range(2000):
        x = liq.step(x, u(k * dt), u((k + 1) * dt), dt)
    phi = amp * math.sin(w * 2000 * dt)
    np.testing.assert_allclose(x[:2], -phi, atol=2e-3 * amp + 1e-5)


def test_quasi_static_limit() -> None:
    """Under a slow lateral acceleration (50 s ramp) the loads are the quasi-static ones."""
    liq = ModalLiquid(TANK, 0.5, ModalOptions(damping_ratio=0.05))
    qs = QuasiStaticModel(TANK, 0.5)
    x, dt = liq.rest_state(), 0.05
    for k in range(1000):
        x = liq.step(x, _u(2.0 * k / 1000), _u(2.0 * (k + 1) / 1000), dt)
    u = _u(2.0)
    ref = qs.loads(np.zeros(0), u)
    np.testing.assert_allclose(liq.loads(x, u), ref, rtol=0, atol=2e-3 * abs(ref[2]) + 1.0)


def test_tilted_cg_moment_is_the_linear_one_at_small_angles() -> None:
    """mode1_moment tilted-cg: the first-order moment of mode 1 for small deviations, and the
    c.g. locus's curvature for large ones (it differs from the linear map at 15 deg)."""
    nl = ModalLiquid(TANK, 0.5, ModalOptions(mode1_moment="tilted-cg"))
    lin = ModalLiquid(TANK, 0.5, ModalOptions(mode1_moment="linear"))
    u = _u()
    for dev, rel in ((1e-4, 1e-3), (math.radians(15), None)):
        x = nl.static_state(u)
        x[0] += dev
        a, b = (nl.loads(x, u)[2] - nl.loads(nl.static_state(u), u)[2],
                lin.loads(x, u)[2] - lin.loads(lin.static_state(u), u)[2])
        if rel is None:
            assert abs(a - b) > 0.02 * abs(b)
        else:
            assert a == pytest.approx(b, rel=rel)


def test_the_modal_backend_surface_reads_as_the_observers_measurement_model() -> None:
    """ModalSloshModel's free surface (the quasi-static plane plus each mode's shape) under an
    ideal float board reads ``sum k_n theta_n + (1 - sum k_n) theta_qs`` (board_modes), the
    measurement model of the modal observers, to small-angle accuracy."""
    from cosim.physics.modal_model import ModalSloshModel
    from cosim.sensing.board_modes import board_reading, board_slopes
    from cosim.sensing.floatboard import ideal_board_reading
    from cosim.sensing.surface import surface_from_model

    model = ModalSloshModel(TANK, 0.5, ModalOptions(n_modes=2))
    L = 0.6 * TANK.free_surface_width_m(0.5)
    k = board_slopes(TANK, 0.5, L, 2)
    u = _u(0.5)
    th_qs = model.liquid.quasi_static_angle(u)
    for d1, d2 in ((0.0, 0.0), (0.01, 0.0), (0.0, 0.02), (-0.015, 0.01)):
        x = np.array([th_qs + d1, th_qs + d2, 0.0, 0.0])
        seen, _ = ideal_board_reading(surface_from_model(model, x, u), TANK, L)
        assert seen == pytest.approx(float(board_reading(k, x[:2], th_qs)), abs=2e-4 * (1 + 100 * (abs(d1) + abs(d2))))
    assert model.surface_angle(model.static_state(u), u) == pytest.approx(th_qs)


def test_the_modal_backend_runs_a_scenario_and_checks_its_options(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``fluid: {backend: modal}`` in a scenario (images of its surface into the float board,
    modal-kf on it): complete, loads at rest equal the quasi-static liquid's; a bad option is
    a scenario error naming the field."""
    from cosim.api import RunOptions, run_loaded
    from cosim.common.errors import ScenarioError
    from cosim.config.scenario import parse_scenario
    from cosim.run.record import read_timeseries

    text = ("name: modal\nstop_time_s: 1.0\ntank: {fill: 0.5}\nfluid: {backend: modal, damping_ratio: 0.03}\n"
            "manoeuvre: {type: step_steer}\nsensing: {use_images: true}\n"
            "observer: {run: [{name: open-loop-sp}, {name: modal-kf}]}\n")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete", res.message
    ts = read_timeseries(tmp_path / "run")
    fz0 = ts["liquid_Fz_N"][0]
    assert fz0 == pytest.approx(-TANK.liquid_mass_kg(0.5) * TANK.g_mps2, rel=1e-9)
    assert np.all(np.isfinite(ts["liquid_Mx_Nm"]))
    with pytest.raises(ScenarioError, match="fluid.n_modes"):
        parse_scenario(text.replace("damping_ratio: 0.03", "n_modes: 0"))
