"""modal-kf: an exact linear Kalman filter on the modal liquid, checked against filterpy's KF,
the smoother model, saturation handling and its open loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from cosim.common.errors import ParameterError
from cosim.contract import SensorContext
from cosim.observers import ObserverInputs, create
from cosim.observers.modal_kf import ModalKF
from cosim.physics.tank import EllipticalTank
from cosim.sensing.smoother import LuenbergerSmoother

TANK = EllipticalTank()
FILL = 0.5
SENSOR = SensorContext.default(TANK, FILL)


def _inputs(n: int, seed: int = 3, board: str = "raw") -> list[ObserverInputs]:
    """A lateral sine of 1.5 m/s^2 at 0.45 Hz, IMU noise, and a board reading with noise."""
    rng = np.random.default_rng(seed)
    out, sm = [], LuenbergerSmoother(SENSOR.smoother_poles_radps, 0.01)
    for k in range(n):
        t = 0.01 * k
        ay = 1.5 * math.sin(2 * math.pi * 0.45 * t)
        raw = -0.9 * ay / 9.81 * math.cos(0.3 * t) + 0.002 * rng.standard_normal()
        smoothed, _ = sm.update(raw)
        out.append(ObserverInputs(t, 0.0 if k == 0 else 0.01, ay + 0.03 * rng.standard_normal(),
                                  0.03 * rng.standard_normal(), smoothed, True, raw))
    return out


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_equals_filterpy_kalman_filter(compiled: bool) -> None:
    """The same linear problem through filterpy's KalmanFilter: x and P to 1e-9, for the
    compiled filter steps (_filters.c) and their NumPy twin."""
    ob = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR)
    assert isinstance(ob, ModalKF)
    if compiled and ob._lib is None:
        pytest.skip("no C compiler: the compiled filter steps are unavailable (NumPy path tested)")
    if not compiled:
        ob._lib = None  # force the NumPy steps
        ob.reset()
    liq, n = ob.liquid, ob.nx
    kf = KalmanFilter(dim_x=n, dim_z=1, dim_u=2 * ob.opt.n_modes)
    kf.R = np.array([[ob.opt.R]])
    started = False
    for inp in _inputs(600):
        ob.update(inp)
        if not started:  # the filter starts at the static state of its first inputs
            kf.x, kf.P, started = ob.x.copy(), ob.P.copy(), True
            continue
        Phi, G0, G1 = liq.discrete(inp.dt_s, liq.frequency_key(ob.track.u))
        kf.F, kf.B, kf.Q = Phi, np.hstack([G0, G1]), ob._process_noise(inp.dt_s)
        kf.predict(u=np.concatenate([liq.equilibrium(ob.track.u_prev), liq.equilibrium(ob.track.u)]))
        kf.H = ob.h[None, :]
        z = inp.theta_surf_raw_rad - ob.k_rest * liq.quasi_static_angle(ob.track.u)
        kf.update(np.array([z]))
        np.testing.assert_allclose(ob.x, kf.x, atol=1e-9)
        np.testing.assert_allclose(ob.P, kf.P, atol=1e-9)


@pytest.mark.parametrize("name", ["modal-kf", "open-loop-modal"])
def test_the_one_call_compiled_update_equals_the_python_update(name: str) -> None:
    """modal_kf_packed (_filters.c: equilibrium, predict, correct or censor at the stop, loads
    with the tilted-c.g. moment) against ModalKF.update in Python, on a stream with clean,
    rejected and stop-saturated samples and roll: SP angle and loads to 1e-9 (relative)."""
    fast, ref = (create(name, tank=TANK, fill=FILL, sensor=SENSOR) for _ in range(2))
    if fast._lib is None:
        pytest.skip("no C compiler: the compiled update is unavailable")
    ref._lib = None
    ref.reset()
    stop = SENSOR.range_rad
    for k, inp in enumerate(_inputs(900)):
        if k % 37 == 5:  # at the board's stop
            inp = dataclasses.replace(inp, sensor_ok=False, theta_surf_raw_rad=stop, theta_surf_rad=stop)
        elif k % 53 == 7:  # rejected by the image pipeline
            inp = dataclasses.replace(inp, sensor_ok=False)
        inp = dataclasses.replace(inp, imu_roll_rate_radps=inp.imu_roll_rate_radps + 0.05 * math.sin(0.02 * k))
        a, b = fast.update(inp), ref.update(inp)
        got, want = np.array([a.theta_sp_rad, *a.loads]), np.array([b.theta_sp_rad, *b.loads])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max(), err_msg=f"update {k}")
        assert a.extra.keys() == b.extra.keys()
        for key in a.extra:
            assert a.extra[key] == pytest.approx(b.extra[key], rel=1e-9, abs=1e-12), (k, key)
        assert fast.observed == ref.observed
    sa, sb = fast.state(), ref.state()
    assert sa.keys() == sb.keys()
    for key in ("x", "P", "_eq"):
        np.testing.assert_allclose(sa[key], sb[key], rtol=1e-9, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("law", ["tilted", "fixed"])
def test_the_compiled_update_asks_for_the_matrices_python_would_pick(law: str) -> None:
    """modal_kf_packed computes the step matrices' key itself (_filters.c modal_key): for
    inputs from rest to past the tilt table's last angle and steps of 1-20 ms it asks for
    exactly (step in ns, ModalLiquid.frequency_key) of the Python model, or matrices would
    differ between the compiled and the Python path."""
    ob = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR, options={"frequency_law": law})
    assert isinstance(ob, ModalKF)
    if ob._lib is None:
        pytest.skip("no C compiler: the compiled update is unavailable")
    rng = np.random.default_rng(7)
    fn, addr, scalars = ob._call
    keys = set()
    for _ in range(3000):
        u = np.array([rng.uniform(-12.0, 12.0), rng.uniform(-3.0, 3.0), rng.uniform(-0.3, 0.3), 0.0, 0.0])
        dt = float(rng.choice([0.001, 0.005, 0.01, 0.02])) * (1.0 + 1e-12 * rng.standard_normal())
        ob._u[...] = u
        ob._scalars[3:8] = (1.0, dt, math.nan, math.nan, math.nan)  # stepped, no matrices held
        assert fn(addr, scalars) == 1
        got = tuple(int(v) for v in ob._scalars[5:8])
        want = (round(dt * 1e9), *ob.liquid.frequency_key(u))
        assert got == want, (u, dt)
        keys.add(got[1:])
    assert (len(keys) > 100) == (law == "tilted")


def test_a_bad_step_is_named_on_the_compiled_path() -> None:
    ob = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR)
    stream = _inputs(3)
    ob.update(stream[0])
    with pytest.raises(ParameterError, match="dt_s"):
        ob.update(dataclasses.replace(stream[1], dt_s=0.0))


def test_a_compiled_filter_resumed_from_its_state_continues_exactly() -> None:
    """The compiled update works in place on its buffers (state, covariance, equilibrium angles):
    a filter given another's saved state continues bit for bit."""
    stream = _inputs(400)
    a, b = (create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR) for _ in range(2))
    for inp in stream[:250]:
        a.update(inp)
    b.set_state(a.state())
    for inp in stream[250:]:
        ea, eb = a.update(inp), b.update(inp)
        assert (ea.theta_sp_rad, ea.loads) == (eb.theta_sp_rad, eb.loads)


def test_the_modelled_smoother_costs_nothing() -> None:
    """The chain's Luenberger smoother is an invertible filter of the raw reading: modelled
    exactly, the smoothed reading carries the same information (same estimate)."""
    raw = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR)
    smo = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR, options={"reading": "smoothed"})
    th_raw, th_smo = [], []
    for inp in _inputs(3000):
        th_raw.append(raw.update(inp).theta_sp_rad)
        th_smo.append(smo.update(inp).theta_sp_rad)
    a, b = np.array(th_raw[500:]), np.array(th_smo[500:])
    assert np.max(np.abs(a - b)) < 0.02 * np.max(np.abs(a))


def test_unobserved_it_is_its_own_open_loop() -> None:
    """With every reading flagged (and nothing at a stop), modal-kf runs on its model:
    exactly what open-loop-modal gives."""
    ob = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR)
    ol = create("open-loop-modal", tank=TANK, fill=FILL, sensor=SENSOR)
    for inp in _inputs(800):
        flagged = ObserverInputs(inp.t_s, inp.dt_s, inp.imu_ay_mps2, inp.imu_roll_rate_radps, None, False, None)
        a, b = ob.update(flagged), ol.update(inp)
        assert a.loads == b.loads and a.extra["sensor_used"] == 0.0


def test_a_reading_at_the_stop_is_a_bound() -> None:
    """Censored saturation: a stop reading pulls a prediction inside the range towards the
    stop and leaves one beyond it alone; skip mode ignores it."""
    stop = SENSOR.range_rad
    for saturation in ("censored", "skip"):
        ob = create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR, options={"saturation": saturation})
        ob.update(ObserverInputs(0.0, 0.0, 0.0, 0.0, None, False, None))
        th0 = ob.x[0]
        e = ob.update(ObserverInputs(0.01, 0.01, 0.0, 0.0, stop, False, stop))
        assert e.extra["sensor_used"] == 0.0
        if saturation == "censored":
            assert e.theta_sp_rad > th0 + 1e-4
        else:
            assert e.theta_sp_rad == pytest.approx(th0, abs=1e-9)
    ay = -9.81 * math.tan(1.2 * stop)  # the liquid at rest beyond the stop
    a, b = (create("modal-kf", tank=TANK, fill=FILL, sensor=SENSOR) for _ in range(2))
    for ob in (a, b):
        ob.update(ObserverInputs(0.0, 0.0, ay, 0.0, None, False, None))
    at_stop = a.update(ObserverInputs(0.01, 0.01, ay, 0.0, stop, False, stop))
    no_reading = b.update(ObserverInputs(0.01, 0.01, ay, 0.0, None, False, None))
    assert at_stop.theta_sp_rad == no_reading.theta_sp_rad


def test_options_are_checked() -> None:

    for bad in ({"reading": "filtered"}, {"q": [1.0, 2.0, 3.0]}, {"damping_ratio": -1}, {"saturation": "x"},
                {"nope": 1}):
        with pytest.raises(ParameterError):
            create("modal-kf", tank=TANK, fill=FILL, options=bad)
