"""Pendulum models checked against physics: energy, statics, linear frequencies, symmetry,
momentum balance, and the two kernel implementations against each other."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from cosim.common.errors import ParameterError
from cosim.pendulum import DMTPParams, SPParams, TPParams, TPSPParams, make_model, params_from_dict
from cosim.pendulum.defaults import default_params, dmtp_linear_modes, linear_frequencies_Hz, modes
from cosim.pendulum.models import PendulumModel, QuasiStaticModel, RigidLiquidModel
from cosim.physics.tank import SMALL_TANK, EllipticalTank
from tests.conftest import REFERENCE_JSON

TANK = EllipticalTank()
FILL = 0.5
PENDULUMS = ["sp", "linear-sp", "tp", "dmtp", "tpsp"]
G = 9.81


def with_damping(kind: str, c: float, tank: EllipticalTank = TANK, fill: float = FILL,
                 **fields: float) -> PendulumModel:
    """The default model of ``kind`` with linear damping ``c`` [1/s] on every DOF and ``fields``
    (other parameter fields) set."""
    p = default_params(kind, tank, fill)
    changes = {"c1_1ps": c, **fields}
    if hasattr(p, "c2_1ps"):
        changes["c2_1ps"] = c
    return PendulumModel(kind, dataclasses.replace(p, **changes), tank, fill)


def u_of(ay: float = 0.0, az: float = 0.0, phi: float = 0.0, dphi: float = 0.0, ddphi: float = 0.0) -> np.ndarray:
    return np.array([ay, az, phi, dphi, ddphi])


def zero_crossing_period(t: np.ndarray, y: np.ndarray) -> float:
    idx = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    return float(np.mean(np.diff(tc)))


@pytest.mark.parametrize("kind", PENDULUMS)
def test_energy_conserved_without_damping(kind: str) -> None:
    m = with_damping(kind, 0.0)
    x = np.zeros(m.state_size)
    x[0] = 0.35
    if m.n_dof == 2:
        x[1] = -0.25
    periods = 100
    f_low = modes(TANK, FILL).modes[0].freq_Hz
    dt = 1.0 / (f_low * 800.0)
    n = int(periods / f_low / dt)
    st = m.stepper(x)
    e_rest = m.energy(np.zeros(m.state_size))
    e0 = m.energy(x) - e_rest
    worst = 0.0
    for k in range(n):
        st.step(np.zeros(5), None, dt)
        if k % 50 == 0:
            worst = max(worst, abs(m.energy(st.x[0]) - e_rest - e0))
    worst = max(worst, abs(m.energy(st.x[0]) - e_rest - e0))
    assert e0 > 0
    assert worst / e0 < 1e-6


@pytest.mark.parametrize("kind", PENDULUMS + ["quasi-static", "rigid"])
@pytest.mark.parametrize("ay,phi", [(2.0, 0.0), (-3.5, 0.0), (1.5, 0.04)])
def test_statics_under_constant_lateral_acceleration(kind: str, ay: float, phi: float) -> None:
    if kind in ("quasi-static", "rigid"):
        m = make_model(kind, TANK, FILL)
    else:
        m = with_damping(kind, 1.0)
    u = u_of(ay=ay, phi=phi)
    mass = m.liquid_mass_kg
    x = m.rest_state()
    dt, t_end = 0.005, 45.0
    fy = []
    for k in range(int(t_end / dt)):
        x = m.step(x, u, dt)
        if k * dt > t_end - 5.0:
            fy.append(m.loads(x, u))
    loads = np.array(fy)
    # loads in tank axes: the specific force is rotated by -phi
    fy_expect = -mass * (ay * math.cos(phi) + G * math.sin(phi))
    fz_expect = -mass * (-ay * math.sin(phi) + G * math.cos(phi))
    assert loads[:, 0].mean() == pytest.approx(fy_expect, rel=1e-3)
    assert loads[:, 1].mean() == pytest.approx(fz_expect, rel=1e-3)
    if kind == "rigid":
        return
    theta = m.surface_angle(x, u)
    if kind == "linear-sp":
        assert theta == pytest.approx(-phi - ay / G, abs=1e-6)  # its own (linear) equilibrium
    else:
        assert math.tan(theta + phi) == pytest.approx(-ay / G, abs=1e-6)
    if kind != "quasi-static":
        assert np.allclose(m.accel(x, u), 0.0, atol=1e-7)
        assert np.allclose(x, m.static_state(u), atol=1e-6)


@pytest.mark.parametrize("kind", PENDULUMS + ["quasi-static", "rigid"])
def test_at_rest_fz_is_weight(kind: str) -> None:
    m = make_model(kind, TANK, FILL)
    loads = m.loads(m.rest_state(), np.zeros(5))
    assert loads[1] == pytest.approx(-m.liquid_mass_kg * G, rel=1e-12)
    assert loads[0] == pytest.approx(0.0, abs=1e-9)
    assert loads[2] == pytest.approx(0.0, abs=1e-6)


def test_quasi_static_moment_matches_exact_cg() -> None:
    m = QuasiStaticModel(TANK, FILL)
    ay = 2.0
    theta = math.atan(-ay / G)
    y, z = TANK.cg_tilted(FILL, theta)
    fy, fz, mx = m.loads(np.zeros(0), u_of(ay=ay))
    assert mx == pytest.approx(y * fz - z * fy, rel=1e-12)
    assert fy / fz == pytest.approx(ay / G, rel=1e-12)


def test_sp_small_angle_frequency_is_sqrt_g_over_l() -> None:
    p = SPParams(m1_kg=5000.0, L_m=0.8, H_m=0.1, c1_1ps=0.0)
    for kind in ("sp", "linear-sp"):
        m = PendulumModel(kind, p, TANK, FILL)
        x = np.array([1e-3, 0.0])
        dt = 0.002
        st = m.stepper(x)
        t, y = [], []
        for k in range(8000):
            st.step(np.zeros(5), None, dt)
            t.append((k + 1) * dt)
            y.append(st.x[0, 0])
        period = zero_crossing_period(np.array(t), np.array(y))
        assert period == pytest.approx(2 * math.pi * math.sqrt(0.8 / G), rel=1e-4)


@pytest.mark.parametrize("kind", ["sp", "tp", "linear-sp"])
def test_quadratic_damping_decays_as_harmonic_balance_says(kind: str) -> None:
    """th'' = -w^2 th - d |th'| th': equal energy lost per cycle gives the envelope
    dA/dt = -(4 / 3 pi) d w A^2, so 1/A grows linearly in time (a damping ratio (4 / 3 pi) d A
    that falls as the amplitude does) - unlike linear damping's exponential."""
    d, A0 = 2.0, 0.05
    p = (SPParams(m1_kg=5000.0, L_m=1.0, H_m=0.5, c1_1ps=0.0, d1_1prad=d) if kind != "tp" else
         TPParams(m1_kg=5000.0, ap_m=0.6, bp_m=0.4, zc_m=0.0, c1_1ps=0.0, d1_1prad=d))
    m = PendulumModel(kind, p, TANK, FILL)
    w = 2 * math.pi * linear_frequencies_Hz(kind if kind != "linear-sp" else "sp", p, G)[0]
    x0 = m.rest_state()
    x0[0] = A0 if kind != "tp" else math.atan2(p.ap_m * math.sin(A0), p.bp_m * math.cos(A0))
    st = m.stepper(x0)
    dt, t, y = 0.002, [], []
    for k in range(6000):
        st.step(np.zeros(5), None, dt)
        t.append((k + 1) * dt)
        y.append(float(st.x[0, 0]))
    t_arr, y_arr = np.array(t), np.array(y)
    peaks = [i for i in range(1, len(y) - 1) if y[i - 1] < y[i] >= y[i + 1] and y[i] > 0]
    amp0 = x0[0]
    for i in peaks[2:]:
        predicted = 1.0 / (1.0 / amp0 + 4.0 / (3.0 * math.pi) * d * w * t_arr[i])
        assert y_arr[i] == pytest.approx(predicted, rel=0.02), (kind, t_arr[i])
    assert y_arr[peaks[-1]] < 0.5 * amp0  # it did decay


def _free_decay(m: PendulumModel, x0: np.ndarray, dt: float, n: int) -> np.ndarray:
    st = m.stepper(x0)
    out = [st.x[0].copy()]
    for _ in range(n):
        st.step(np.zeros(5), None, dt)
        out.append(st.x[0].copy())
    return np.array(out)


def _swinging(kind: str, **damping: float) -> PendulumModel:
    """A 5000 kg SP (L = 1 m) or TP (trammel 0.6 x 0.4 m) with the ``damping`` fields set."""
    p = (SPParams(m1_kg=5000.0, L_m=1.0, H_m=0.5, **damping) if kind == "sp" else
         TPParams(m1_kg=5000.0, ap_m=0.6, bp_m=0.4, zc_m=0.0, **damping))
    return PendulumModel(kind, p, TANK, FILL)


def _swing_inertia(kind: str, th: np.ndarray) -> np.ndarray:
    """M00 [kg m^2] of :func:`_swinging`'s swing angle ``th``: m1 L^2 (SP), m1 (ap^2 cos^2 + bp^2
    sin^2) (trammel)."""
    return 5000.0 * (np.ones_like(th) if kind == "sp" else 0.36 * np.cos(th) ** 2 + 0.16 * np.sin(th) ** 2)


@pytest.mark.parametrize("kind", ["sp", "tp"])
def test_breaking_damping_removes_the_energy_it_says(kind: str) -> None:
    """th'' = ... - (c + d |th'| + kb max(0, |th'| - wb)) th': the swing energy lost in a free
    decay from 0.6 rad equals the integral of the damping's power M00 (c + d |w| + kb max(0,
    |w| - wb)) w^2 (to 1e-4), and the breaking part takes energy only while |th'| > wb."""
    m = _swinging(kind, c1_1ps=0.02, d1_1prad=0.3, kb1_1prad=2.0, wb1_radps=0.5)
    p = m.params
    x0 = m.rest_state()
    x0[0] = 0.6
    dt, n = 1e-3, 8000
    X = _free_decay(m, x0, dt, n)
    th, w = X[:, 0], X[:, 1]
    M00 = _swing_inertia(kind, th)
    power = M00 * (0.02 + 0.3 * np.abs(w) + 2.0 * np.maximum(0.0, np.abs(w) - 0.5)) * w * w
    lost = m.energy(X[0]) - np.array([m.energy(x) for x in X])
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    assert lost[-1] > 0.5 * lost.max() > 0
    np.testing.assert_allclose(lost, dissipated, atol=1e-4 * lost[-1])
    assert np.abs(w).max() > 1.0 and np.abs(w[-500:]).max() < 0.5  # it broke, then rang below the onset
    without = _free_decay(PendulumModel(kind, dataclasses.replace(p, kb1_1prad=0.0), TANK, FILL), x0, dt, n)
    assert m.energy(X[-1]) < 0.8 * m.energy(without[-1])


@pytest.mark.parametrize("kind", ["sp", "tp", "dmtp", "tpsp"])
def test_below_its_onset_breaking_damping_changes_nothing(kind: str) -> None:
    """A free swing whose rates stay below the onset wb: the same trajectory, bit for bit, as
    without breaking damping (the term is exactly zero there)."""
    p = default_params(kind, TANK, FILL)
    brk = {"kb1_1prad": 5.0, "wb1_radps": 2.0} | ({"kb2_1prad": 5.0, "wb2_radps": 2.0} if hasattr(p, "c2_1ps") else {})
    m0, m1 = PendulumModel(kind, p, TANK, FILL), PendulumModel(kind, dataclasses.replace(p, **brk), TANK, FILL)
    x0 = m0.rest_state()
    x0[0] = 0.1
    a, b = _free_decay(m0, x0, 0.01, 600), _free_decay(m1, x0, 0.01, 600)
    assert np.abs(a[:, m0.n_dof:]).max() < 2.0
    assert np.array_equal(a, b)


def _with_memory(kind: str, p=None, **fields: float) -> PendulumModel:  # type: ignore[no-untyped-def]
    """The default model of ``kind`` (or ``p``) with ``fields`` set (e.g. the memory damping)."""
    return PendulumModel(kind, dataclasses.replace(p or default_params(kind, TANK, FILL), **fields), TANK, FILL)


@pytest.mark.parametrize("kind", ["sp", "tp", "dmtp", "tpsp"])
def test_memory_damping_with_its_gains_off_changes_nothing(kind: str) -> None:
    """km = 0 with an onset and time constant set: the trajectory of the model without them, bit
    for bit, intensities zero, and ``model.step`` still serves it (it has no state beyond x)."""
    m0 = with_damping(kind, 0.05)
    m1 = _with_memory(kind, m0.params, wm_radps=0.1, tm_s=2.0)
    x0 = m0.rest_state()
    x0[0] = 0.3
    s0, s1 = m0.stepper(x0), m1.stepper(x0)
    u = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(400):
        s0.step(u, None, 0.01)
        s1.step(u, None, 0.01)
    assert np.array_equal(s1.x, s0.x) and np.array_equal(s1.loads, s0.loads) and not s1.intensity.any()
    np.testing.assert_array_equal(m1.step(x0, u, 0.01), m0.step(x0, u, 0.01))


@pytest.mark.parametrize("kind", ["sp", "tp"])
def test_memory_damping_removes_the_energy_it_says_and_forgets_over_its_time(kind: str) -> None:
    """th'' = ... - (c + km e) th' with e' = (max(0, |th'| - wm)^2 - e) / tm, e held over each
    step: in a free decay from 0.6 rad the swing energy lost equals the integral of the damping's
    power M00 (c + km e) w^2 (to 1e-4); once the swing stays below wm, e falls by exactly
    exp(-dt / tm) per step; and the swing keeps less energy than with the gain off."""
    m = _swinging(kind, c1_1ps=0.3, km1_s=1.0, wm_radps=0.8, tm_s=1.0)
    p = m.params
    x0 = m.rest_state()
    x0[0] = 0.6
    dt, n = 1e-3, 8000
    st = m.stepper(x0)
    X, E = [st.x[0].copy()], [st.intensity[0, 0]]
    for _ in range(n):
        st.step(np.zeros(5), None, dt)
        X.append(st.x[0].copy())
        E.append(st.intensity[0, 0])
    X_arr, e = np.array(X), np.array(E)
    th, w = X_arr[:, 0], X_arr[:, 1]
    M00 = _swing_inertia(kind, th)
    rate = 0.3 + 1.0 * e[:-1]  # the damping of step k -> k + 1 is set by e after step k
    power0, power1 = M00[:-1] * rate * w[:-1] ** 2, M00[1:] * rate * w[1:] ** 2
    lost = m.energy(X_arr[0]) - np.array([m.energy(x) for x in X_arr])
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power0 + power1) * dt)])
    assert e.max() > 0.1
    np.testing.assert_allclose(lost, dissipated, atol=1e-4 * lost[-1])
    below = np.nonzero(np.abs(w) >= 0.8)[0][-1] + 1  # from here on no drive
    assert below < n - 1000
    np.testing.assert_allclose(e[below + 1:] / e[below:-1], math.exp(-dt / 1.0), rtol=1e-12)
    off = _free_decay(PendulumModel(kind, dataclasses.replace(p, km1_s=0.0), TANK, FILL), x0, dt, n)
    rest = m.energy(m.rest_state())
    assert m.energy(X_arr[-1]) - rest < 0.8 * (m.energy(off[-1]) - rest)  # 0.60-0.67


def test_memory_damping_saturates_resonance_and_holds_to_first_order_in_the_step() -> None:
    """A DMTP with memory damping under 20 s of resonant sine forcing, then 20 s free: its peak
    Fy is a fraction of the same model's without memory, its intensities fade once the forcing
    stops, and stepped at 0.02 s and at 0.005 s its loads agree within dt / tm (the order of
    the intensity's update)."""
    p = dataclasses.replace(default_params("dmtp", TANK, FILL), c1_1ps=0.02, c2_1ps=0.05)
    on = _with_memory("dmtp", p, km1_s=4.0, km2_s=1.0, wm_radps=0.3, tm_s=4.0)
    f = linear_frequencies_Hz("dmtp", p, G)[0]

    def run(m: PendulumModel, dt: float) -> tuple[np.ndarray, np.ndarray]:
        st, out, e = m.stepper(), [], []

        def a(t: float) -> float:
            return math.sin(2 * math.pi * f * t) if t < 20.0 else 0.0

        for k in range(round(40.0 / dt)):
            out.append(st.step(np.array([a(k * dt), 0, 0, 0, 0]), np.array([a((k + 1) * dt), 0, 0, 0, 0]), dt)[0, 0])
            e.append(st.intensity[0, 0])
        return np.array(out), np.array(e)

    (fine, _), (coarse, e), (off, _) = run(on, 0.005), run(on, 0.02), run(_with_memory("dmtp", p), 0.02)
    fine = fine[3::4]
    assert np.abs(coarse).max() < 0.2 * np.abs(off).max()
    assert np.abs(coarse - fine).max() < 0.02 / 4.0 * np.abs(fine).max()
    t = 0.02 * np.arange(1, coarse.size + 1)
    assert e[t > 38.0].max() < 0.05 * e[(t > 10.0) & (t < 20.0)].max()


def test_memory_damping_state_lives_in_the_stepper() -> None:
    """The intensities are stepper state: a stepper restored from ``state()`` continues bit for
    bit; one started with zero intensities instead does not; ``model.step`` refuses the model."""
    m = _with_memory("dmtp", km1_s=4.0, wm_radps=0.2, tm_s=3.0)
    st = m.stepper()
    u = np.array([3.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(300):
        st.step(u, None, 0.01)
    saved = st.state()
    assert saved["intensity"].shape == (1, 2) and saved["intensity"][0, 0] > 0
    a, b, c = m.stepper(), m.stepper(), m.stepper()
    a.set_state(saved)
    b.set_state({"x": saved["x"], "intensity": np.zeros((1, 2))})
    for _ in range(300):
        ref, ra, rb = st.step(u, None, 0.01).copy(), a.step(u, None, 0.01).copy(), b.step(u, None, 0.01).copy()
    assert np.array_equal(ref, ra) and not np.array_equal(ref, rb)
    c.set_state({"x": saved["x"]})  # saved before memory damping existed: zero intensities
    assert np.array_equal(c.x, saved["x"]) and c.intensity.sum() == 0
    with pytest.raises(ValueError, match="memory damping.*stepper"):
        m.step(m.rest_state(), u, 0.01)


def _swing_period(m: PendulumModel, amp: float, dt: float, n: int) -> float:
    """Period [s] of the first swing angle in a free swing released from ``amp`` [rad]."""
    st = m.stepper(np.r_[amp, np.zeros(m.state_size - 1)])
    y = np.empty(n)
    for k in range(n):
        st.step(np.zeros(5), None, dt)
        y[k] = st.x[0, 0]
    return zero_crossing_period(dt * np.arange(1, n + 1), y)


def _hardened(kind: str, kh: float) -> PendulumModel:
    """The undamped default model of ``kind`` with hardening ``kh``."""
    return with_damping(kind, 0.0, kh_1prad2=kh)


@pytest.mark.parametrize("kind", ["sp", "tp", "dmtp", "tpsp"])
def test_hardening_keeps_energy_rest_position_and_small_swing_frequency(kind: str) -> None:
    """The hardening force comes from a potential: undamped, the tank still at a roll, the
    energy (with the hardening's) is conserved to 1e-6; under a steady lateral acceleration the
    rest position is the one without it (the force vanishes there); a 1e-3 rad swing rings at
    the frequency without it (the force is cubic in the swing)."""
    m = _hardened(kind, 3.0)
    phi = 0.04
    x = m.static_state(u_of(phi=phi))
    x[0] += 0.35
    if m.n_dof == 2:
        x[1] -= 0.25
    f_low = modes(TANK, FILL).modes[0].freq_Hz
    dt = 1.0 / (f_low * 800.0)
    st = m.stepper(x)
    e0 = m.energy(x, phi) - m.energy(m.static_state(u_of(phi=phi)), phi)
    worst = 0.0
    for k in range(int(60 / f_low / dt)):
        st.step(u_of(phi=phi), None, dt)
        if k % 50 == 0:
            worst = max(worst, abs(m.energy(st.x[0], phi) - m.energy(x, phi)))
    assert e0 > 0 and worst / e0 < 1e-6
    assert m.energy(x, phi) > _hardened(kind, 0.0).energy(x, phi)  # the hardening's potential is in it
    for u in (u_of(ay=2.0), u_of(ay=-3.5, phi=0.04), u_of(ay=1.0, az=0.5)):
        np.testing.assert_allclose(m.accel(m.static_state(u), u), 0.0, atol=1e-9)
    periods = []
    for kh in (0.0, 3.0):
        periods.append(_swing_period(_hardened(kind, kh), 1e-3, 0.005, 4000))
    assert periods[1] == pytest.approx(periods[0], rel=1e-5)


@pytest.mark.parametrize("kh", [0.0, 1.0 / 3.0, 3.0])
def test_hardening_raises_the_sp_frequency_as_a_duffing_oscillator(kh: float) -> None:
    """The SP's restoring force becomes ``m g L sin(A) (1 + kh (1 - cos A))``: to order A^2,
    Duffing's ``x'' + w^2 (x + e x^3) = 0`` with ``e = kh / 2 - 1 / 6``, whose frequency is
    ``w (1 + 3 e A^2 / 8)``, i.e. ``w (1 + (3 kh - 1) A^2 / 16)`` (kh = 1/3: as stiff as a
    spring). The measured shift over three amplitudes, fitted as ``c2 A^2 + c4 A^4``, has that
    c2 (to 1 % of 1/16)."""
    p = SPParams(m1_kg=5000.0, L_m=0.8, H_m=0.1, c1_1ps=0.0, kh_1prad2=kh)
    m = PendulumModel("sp", p, TANK, FILL)
    w0 = math.sqrt(G / 0.8)
    amps = np.array([0.05, 0.1, 0.2])
    shift = np.array([2 * math.pi / _swing_period(m, a, 0.002, 6000) / w0 - 1 for a in amps])
    c2, _ = np.linalg.lstsq(np.stack([amps**2, amps**4], axis=-1), shift, rcond=None)[0]
    assert c2 == pytest.approx((3 * kh - 1) / 16, abs=0.01 / 16)


@pytest.mark.parametrize("kind", ["sp", "tp", "dmtp", "tpsp"])
@pytest.mark.parametrize("phi", [0.0, 0.3, -0.6])
def test_hardening_potential_is_least_zero_at_rest(kind: str, phi: float) -> None:
    """The hardening's potential ``kh (W - W_min)^2 / (2 |G| S)`` uses a closed-form least
    potential W_min: over a grid of every swing angle it is >= 0, it is 0 at the rest position
    (to 1e-9 of its range over the grid) and the grid's least value is within 1e-4 of that;
    checked with gravity tilted by a roll (the trammel's a != b)."""
    on, off = _hardened(kind, 1.0), _hardened(kind, 0.0)
    grid = np.linspace(-math.pi, math.pi, 721)
    if on.n_dof == 1:
        X = np.stack([grid, np.zeros_like(grid)], axis=-1)
    else:
        a, b = np.meshgrid(grid[::4], grid[::4])
        X = np.stack([a.ravel(), b.ravel(), np.zeros(a.size), np.zeros(a.size)], axis=-1)
    eh = np.array([on.energy(x, phi) - off.energy(x, phi) for x in X])
    assert eh.min() >= -1e-9 * eh.max()
    x_rest = on.static_state(u_of(phi=phi))
    assert on.energy(x_rest, phi) - off.energy(x_rest, phi) == pytest.approx(0.0, abs=1e-9 * eh.max())
    assert eh.min() <= 1e-4 * eh.max()


def _mode1_initial_state(m: PendulumModel, amp: float) -> np.ndarray:
    x = np.zeros(m.state_size)
    if m.kind == "dmtp":
        p = m.params
        _, _, vec = dmtp_linear_modes(p.m1_kg, p.m2_kg, p.ap_m, p.bp_m, p.r_m, G)
        th1, psi = vec[:, 0] / np.max(np.abs(vec[:, 0])) * amp
        x[0], x[1] = th1, psi - th1
    else:
        x[0] = amp
    return x


@pytest.mark.parametrize("kind", PENDULUMS)
def test_default_models_match_linear_reference_frequency(kind: str) -> None:
    """Geometry-based defaults on the 0.62 x 0.45 m section against the independent solver."""
    ref = json.loads(REFERENCE_JSON.read_text())
    for case in ref["cases"]:
        fill = case["fill_area"]
        base = default_params(kind, SMALL_TANK, fill)
        nodamp = {"c1_1ps": 0.0} | ({"c2_1ps": 0.0} if hasattr(base, "c2_1ps") else {})
        m = PendulumModel(kind, dataclasses.replace(base, **nodamp), SMALL_TANK, fill)
        x = _mode1_initial_state(m, 1e-4)
        dt = 0.002
        st = m.stepper(x)
        t, y = [], []
        for k in range(10000):
            st.step(np.zeros(5), None, dt)
            t.append((k + 1) * dt)
            y.append(st.loads[0, 0])  # lateral force: what the tank feels
        f = 1.0 / zero_crossing_period(np.array(t), np.array(y))
        assert f == pytest.approx(case["f1_lateral_Hz"], rel=0.01), (kind, fill)


def test_higher_modes_carry_the_rest_of_the_metacentric_moment() -> None:
    """Quasi-static limit of linear theory: sum over all modes of m_n L_n is the metacentric
    moment rho I_F (I_F = c^3 / 12 of the free-surface chord c), so a model keeping N modes
    and placing its fixed mass at the liquid's rest c.g. would miss exactly the higher modes'
    share of the static Mx (why the defaults place it for exact statics instead)."""
    mr = modes(TANK, FILL, n_modes=10)
    c = TANK.free_surface_width_m(FILL)
    rho_if = TANK.rho_kgpm3 * c**3 / 12.0
    assert sum(md.mass_kg_per_m * md.pendulum_length_m for md in mr.modes) == pytest.approx(rho_if, rel=0.02)


@pytest.mark.parametrize("kind", PENDULUMS)
@pytest.mark.parametrize("fill", [0.25, 0.5, 0.9])
def test_default_static_moment_is_the_quasi_static_liquids(kind: str, fill: float) -> None:
    """Steady lateral specific force and steady roll: every default holds the exact
    quasi-static moment (whole liquid at the c.g. of the tilted surface) to first order."""
    for u in (u_of(ay=0.05), u_of(phi=0.005)):
        m = make_model(kind, TANK, fill)
        mx = m.loads(m.static_state(u), u)[2]
        qs = QuasiStaticModel(TANK, fill).loads(np.zeros(0), u)[2]
        assert mx == pytest.approx(qs, rel=2e-3), (kind, fill, u)


def _closed_form_step(tank: EllipticalTank, fill: float, a: float, t: np.ndarray, n_modes: int = 10
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Linear theory's response to a lateral acceleration step ``a`` [m/s^2] of the tank
    (whole barrel): Fy = -a [m - sum m_n cos(w_n t)], Mx = a [rho (A z_G + I_F) - sum m_n H_n
    cos(w_n t)], from the modal solver's first ``n_modes`` modes."""
    mr = modes(tank, fill, n_modes)
    length, rho = tank.length_m, tank.rho_kgpm3
    area, c = tank.liquid_area_m2(fill), tank.free_surface_width_m(fill)
    static = rho * (area * tank.cg_upright_z_m(fill) + c**3 / 12.0) * length
    fy = -a * (tank.liquid_mass_kg(fill) - sum(md.mass_kg_per_m * length * np.cos(md.omega_radps * t)
                                               for md in mr.modes))
    mx = a * (static - sum(md.mass_kg_per_m * length * md.hinge_z_m * np.cos(md.omega_radps * t)
                           for md in mr.modes))
    return fy, mx


def _undamped_step(kind: str, tank: EllipticalTank, fill: float, a: float, t: np.ndarray) -> np.ndarray:
    p = default_params(kind, tank, fill)
    nodamp = {"c1_1ps": 0.0} | ({"c2_1ps": 0.0} if hasattr(p, "c2_1ps") else {})
    m = PendulumModel(kind, dataclasses.replace(p, **nodamp), tank, fill)
    u, x, out = u_of(ay=a), m.rest_state(), []
    for _ in t:
        out.append(m.loads(x, u))
        x = m.step(x, u, float(t[1] - t[0]), nsub=2)
    return np.array(out)


def test_closed_form_step_response_holds_its_limits() -> None:
    """The reference checked before it is used: its steady value is the quasi-static
    liquid's moment (an independent route: the tilted surface's c.g.), and at t = 0 only the
    non-sloshing mass m - sum m_n pushes (the modes start at rest)."""
    a = 0.05
    t = np.array([0.0, 1e6])
    for fill in (0.25, 0.5, 0.9):
        fy, mx = _closed_form_step(TANK, fill, a, t, n_modes=10)
        static = mx[0] / a + sum(md.mass_kg_per_m * TANK.length_m * md.hinge_z_m for md in modes(TANK, fill, 10).modes)
        qs = QuasiStaticModel(TANK, fill).loads(np.zeros(0), u_of(ay=a))[2]
        assert static * a == pytest.approx(qs, rel=1e-3)
        assert fy[0] == pytest.approx(-a * (TANK.liquid_mass_kg(fill) - sum(
            md.mass_kg_per_m * TANK.length_m for md in modes(TANK, fill, 10).modes)), rel=1e-12)


@pytest.mark.parametrize("tank", [TANK, SMALL_TANK], ids=["default", "small"])
@pytest.mark.parametrize("kind", ["sp", "tp", "dmtp", "tpsp"])
@pytest.mark.parametrize("fill", [0.25, 0.5, 0.6, 0.75, 0.82, 0.9])
def test_default_step_response_matches_linear_theory(tank: EllipticalTank, kind: str, fill: float) -> None:
    """Peak Mx about the tank centre of each undamped default under a lateral acceleration
    step, over 1.5 periods of mode 1, against the 10-mode closed form: within 2 % at 25-82 %
    (the 2-DOF kinds within 0.9 %, the 1-DOF ones within 1.2 %). At 90 % the peak is the
    instantaneous moment at t = 0 (mode 1's arm is nearly zero there), which holds the modes
    a model leaves out: the peak then misses exactly their sum_{n>N} m_n H_n, and the DMTP,
    whose two modes both act at the trammel (arm H_1), also mode 2's m_2 (H_2 - H_1)."""
    a = 0.05
    mr = modes(tank, fill, 10)
    t = np.arange(0.0, 1.5 * 2.0 * math.pi / mr.modes[0].omega_radps, 2e-3)
    _, mx_ref = _closed_form_step(tank, fill, a, t)
    mx = _undamped_step(kind, tank, fill, a, t)[:, 2]
    peak_ref = np.max(np.abs(mx_ref))
    error = (np.max(np.abs(mx)) - peak_ref) / peak_ref
    n_dof = 1 if kind in ("sp", "tp") else 2
    if fill <= 0.82:
        assert abs(error) <= 0.02, (kind, fill, error)
    else:
        length = tank.length_m
        left_out = sum(md.mass_kg_per_m * length * md.hinge_z_m for md in mr.modes[n_dof:])
        if kind == "dmtp":
            md2 = mr.modes[1]
            p = default_params("dmtp", tank, fill)
            _, mu, _ = dmtp_linear_modes(p.m1_kg, p.m2_kg, p.ap_m, p.bp_m, p.r_m, G)
            left_out += md2.mass_kg_per_m * length * md2.hinge_z_m - mu[1] * mr.modes[0].hinge_z_m
        assert np.argmax(np.abs(mx_ref)) == 0
        assert mx[0] == pytest.approx(mx_ref[0] + a * left_out, rel=2e-3), (kind, fill)


def _mirror(u: np.ndarray) -> np.ndarray:
    return u * np.array([-1.0, 1.0, -1.0, -1.0, -1.0])


@pytest.mark.parametrize("kind", PENDULUMS + ["quasi-static", "rigid"])
def test_mirrored_inputs_give_mirrored_loads(kind: str) -> None:
    m = make_model(kind, TANK, FILL)
    rng = np.random.default_rng(7)
    dt = 0.01
    amps = np.array([3.0, 1.0, 0.05, 0.2, 1.0])
    freqs = rng.uniform(0.2, 1.5, size=5)
    x, xm = m.rest_state(), m.rest_state()
    for k in range(500):
        t0, t1 = k * dt, (k + 1) * dt
        u0, u1 = amps * np.sin(2 * np.pi * freqs * t0), amps * np.sin(2 * np.pi * freqs * t1)
        x = m.step(x, u0, dt, u1)
        xm = m.step(xm, _mirror(u0), dt, _mirror(u1))
        a, b = m.loads(x, u1), m.loads(xm, _mirror(u1))
        scale = m.liquid_mass_kg * G
        assert b[0] == pytest.approx(-a[0], abs=1e-9 * scale)
        assert b[1] == pytest.approx(a[1], abs=1e-9 * scale)
        assert b[2] == pytest.approx(-a[2], abs=1e-9 * scale)


def test_dmtp_loads_equal_momentum_balance_with_moving_tank() -> None:
    """Independent of the generated load formulas: F = -sum m (a + g) from finite differences
    of the masses' inertial positions along a simulated trajectory with lateral and roll motion."""
    m = make_model("dmtp", TANK, FILL)
    p = m.params
    m0, z0 = m.param("m0_kg"), m.param("z0_m")
    A, W, PHI, WR = 1.0, 2.3, 0.04, 3.1

    def tank_motion(t: float) -> tuple[float, float, np.ndarray]:
        Y = A * math.sin(W * t)
        phi = PHI * math.sin(WR * t)
        u = np.array([-A * W * W * math.sin(W * t), 0.0, phi, PHI * WR * math.cos(WR * t),
                      -PHI * WR * WR * math.sin(WR * t)])
        return Y, phi, u

    def positions(t: float, x: np.ndarray) -> np.ndarray:
        Y, phi, _ = tank_motion(t)
        c, s = math.cos(phi), math.sin(phi)
        th1, th2 = x[0], x[1]
        r0 = np.array([0.0, z0])
        r1 = np.array([p.ap_m * math.sin(th1), p.zc_m - p.bp_m * math.cos(th1)])
        r2 = r1 + p.r_m * np.array([math.sin(th1 + th2), -math.cos(th1 + th2)])
        R = np.array([[c, -s], [s, c]])
        return np.array([np.array([Y, 0.0]) + R @ r for r in (r0, r1, r2)])

    dt = 1e-3
    x = m.rest_state()
    x[0] = 0.2
    ts, xs, loads = [], [], []
    for k in range(3000):
        t0, t1 = k * dt, (k + 1) * dt
        x = m.step(x, tank_motion(t0)[2], dt, tank_motion(t1)[2], nsub=4)
        ts.append(t1)
        xs.append(x.copy())
        loads.append(m.loads(x, tank_motion(t1)[2]))
    masses = np.array([m0, p.m1_kg, p.m2_kg])
    for k in range(100, 2900, 250):
        P = [positions(ts[j], xs[j]) for j in (k - 1, k, k + 1)]
        acc = (P[2] - 2 * P[1] + P[0]) / dt**2
        F = -masses[:, None] * (acc + np.array([0.0, G]))
        _, phi, _ = tank_motion(ts[k])
        Rt = np.array([[math.cos(phi), math.sin(phi)], [-math.sin(phi), math.cos(phi)]])  # to tank axes
        Fb = F @ Rt.T
        rel = (P[1] - np.array([tank_motion(ts[k])[0], 0.0])) @ Rt.T
        Mx = np.sum(rel[:, 0] * Fb[:, 1] - rel[:, 1] * Fb[:, 0])
        scale = masses.sum() * G
        assert Fb[:, 0].sum() == pytest.approx(loads[k][0], abs=2e-5 * scale)
        assert Fb[:, 1].sum() == pytest.approx(loads[k][1], abs=2e-5 * scale)
        assert Mx == pytest.approx(loads[k][2], abs=2e-5 * scale)


@pytest.mark.parametrize(("kind", "kh"), [(k, 0.0) for k in PENDULUMS] +
                         [(k, 2.0) for k in PENDULUMS if k != "linear-sp"])  # the linear SP has no hardening
def test_c_and_numpy_kernels_agree(kind: str, kh: float) -> None:
    mc = make_model(kind, TANK, FILL, params=dataclasses.replace(default_params(kind, TANK, FILL), kh_1prad2=kh))
    mp = make_model(kind, TANK, FILL, native=False,
                    params=dataclasses.replace(default_params(kind, TANK, FILL), kh_1prad2=kh))
    if not mc.kernels.native:
        pytest.skip("C kernels unavailable on this machine (NumPy fallback in use)")
    rng = np.random.default_rng(3)
    X = rng.uniform(-0.5, 0.5, size=(20, mc.state_size))
    U0 = rng.uniform(-1, 1, size=(20, 5))
    U1 = rng.uniform(-1, 1, size=(20, 5))
    for x, u0, u1 in zip(X, U0, U1, strict=True):
        np.testing.assert_allclose(mc.loads(x, u0), mp.loads(x, u0), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(mc.step(x, u0, 0.01, u1, 3), mp.step(x, u0, 0.01, u1, 3), rtol=1e-12, atol=1e-14)
        assert mc.energy(x, 0.1) == pytest.approx(mp.energy(x, 0.1), rel=1e-12)


def test_vectorised_stepping_equals_scalar_stepping() -> None:
    m = make_model("dmtp", TANK, FILL)
    rng = np.random.default_rng(11)
    n = 64
    P = np.tile(m.p, (n, 1)) * rng.uniform(0.9, 1.1, size=(n, m.p.size))
    X0 = rng.uniform(-0.3, 0.3, size=(n, 4))
    st = m.stepper(X0, params=P)
    u0, u1 = u_of(ay=1.0, phi=0.02), u_of(ay=1.3, phi=0.025, ddphi=0.3)
    for _ in range(20):
        st.step(u0, u1, 0.01, 2)
    for i in range(0, n, 7):
        x = X0[i]
        for _ in range(20):
            x = m.kernels.step(P[i], x, u0, u1, 0.01, 2)[0]
        np.testing.assert_allclose(st.x[i], x, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(st.loads[i], m.kernels.loads(P[i], x, u1), rtol=1e-12)


@pytest.mark.parametrize(
    "kind,values,field",
    [
        ("sp", {"m1_kg": -1.0, "L_m": 1.0, "H_m": 0.3}, "sp.m1_kg"),
        ("sp", {"m1_kg": 1000.0, "L_m": 2.5, "H_m": 0.3}, "sp.L_m"),
        ("tp", {"m1_kg": 1000.0, "ap_m": 1.5, "bp_m": 0.5}, "tp.ap_m"),
        ("tp", {"m1_kg": 1000.0, "ap_m": 1.0, "bp_m": 0.5, "zc_m": 0.6}, "tp.zc_m"),
        ("dmtp", {"m1_kg": 1000.0, "m2_kg": 500.0, "ap_m": 0.7, "bp_m": 0.5, "r_m": 1.4}, "dmtp.r_m"),
        ("dmtp", {"m1_kg": 1e6, "m2_kg": 500.0, "ap_m": 0.7, "bp_m": 0.5, "r_m": 0.2}, "dmtp.(swinging masses)"),
        ("tpsp", {"m1_kg": 1000.0, "m2_kg": 50.0, "ap_m": 0.7, "bp_m": 0.5, "L2_m": 0.3, "H2_m": 0.1,
                  "c2_1ps": -0.1}, "tpsp.c2_1ps"),
        ("dmtp", {"m1_kg": 1000.0, "m2_kg": 500.0, "ap_m": 0.7, "bp_m": 0.5, "r_m": 0.2, "q_m": 1.0}, "dmtp.q_m"),
        ("sp", {"m1_kg": 1000.0, "L_m": 1.0, "H_m": 0.3, "km1_s": -1.0}, "sp.km1_s"),
        ("dmtp", {"m1_kg": 1000.0, "m2_kg": 500.0, "ap_m": 0.7, "bp_m": 0.5, "r_m": 0.2, "km2_s": 60.0}, "dmtp.km2_s"),
        ("tp", {"m1_kg": 1000.0, "ap_m": 1.0, "bp_m": 0.5, "tm_s": 0.0}, "tp.tm_s"),
    ],
)
def test_bad_parameters_name_field_and_range(kind: str, values: dict, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        params = params_from_dict(kind, values)
        make_model(kind, TANK, FILL, params)
    assert err.value.field == field
    assert "allowed" in str(err.value)


def test_trammel_must_fit_inside_tank_shape() -> None:
    # within the semi-axes and the vertical range, but the ellipse pokes through the wall
    with pytest.raises(ParameterError, match="inside the tank section"):
        TPParams(m1_kg=1000.0, ap_m=1.2, bp_m=0.3, zc_m=-0.55).check_geometry(TANK)


def test_param_classes_round_trip_through_dicts() -> None:
    for p in (default_params(k, TANK, FILL) for k in ("sp", "tp", "dmtp", "tpsp")):
        assert params_from_dict(p.kind, p.as_dict()) == p
    assert isinstance(params_from_dict("linear-sp", default_params("sp", TANK, FILL).as_dict()), SPParams)
    assert DMTPParams.kind == "dmtp" and TPSPParams.kind == "tpsp"


def test_rigid_liquid_is_frozen() -> None:
    m = RigidLiquidModel(TANK, FILL)
    u = u_of(ay=2.0, ddphi=0.5)
    fy, fz, mx = m.loads(np.zeros(0), u)
    zcg = TANK.cg_upright_z_m(FILL)
    mass = m.liquid_mass_kg
    assert fy == pytest.approx(-mass * (2.0 - 0.5 * zcg), rel=1e-12)
    assert mx == pytest.approx(-zcg * fy - TANK.frozen_roll_inertia_kgm2(FILL) * 0.5, rel=1e-12)
