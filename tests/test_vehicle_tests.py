"""Heavy-vehicle tests as a test engineer runs them: a driver whose steering rate is reported
and can be limited, lane changes on curvature-continuous paths by default, and the
steady-state circular test for the static rollover threshold (scenarios/srt.yaml)."""

from __future__ import annotations

import math

import pytest

from cosim.api import RunOptions, run_loaded
from cosim.config.scenario import load_scenario
from tests.conftest import REPO


def _run(sc, tmp_path, name: str):  # type: ignore[no-untyped-def]
    res = run_loaded(sc, (REPO / "scenarios" / "cdlc_70kmh.yaml").read_text(), REPO / "scenarios",
                     RunOptions(out_dir=tmp_path / name, plot=False))
    assert res.status == "complete", res.message
    return res


@pytest.fixture(scope="module")
def cdlc_loop():  # type: ignore[no-untyped-def]
    """The shipped CDLC without sensing and observers (the vehicle and the liquid only)."""
    sc = load_scenario(REPO / "scenarios" / "cdlc_70kmh.yaml")
    return sc.model_copy(update={"sensing": None, "observer": None, "expect": {}})


def test_the_default_smooth_path_keeps_the_cdlc_in_lane_without_a_steering_jump(cdlc_loop, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The cosine path's curvature steps at each change are fed forward as a jump of the
    steering wheel; the quintic (minimum-jerk, curvature-continuous) default has none."""
    from cosim.config.scenario import CDLCSpec

    assert CDLCSpec().shape == "quintic"
    cosine = _run(cdlc_loop, tmp_path, "cosine").metrics
    smooth = _run(cdlc_loop.model_copy(update={"manoeuvre": cdlc_loop.manoeuvre.model_copy(
        update={"shape": "quintic"})}), tmp_path, "quintic").metrics
    assert smooth["max_path_error_m"] <= 0.5
    assert smooth["peak_steering_rate_degps"] <= 400.0 < cosine["peak_steering_rate_degps"]


def test_a_steering_rate_limit_holds_and_the_driver_still_follows(cdlc_loop, tmp_path) -> None:  # type: ignore[no-untyped-def]
    limited = cdlc_loop.model_copy(update={"driver": cdlc_loop.driver.model_copy(
        update={"max_steering_rate_degps": 250.0})})
    m = _run(limited, tmp_path, "limited").metrics
    assert m["peak_steering_rate_degps"] <= 250.0 * (1 + 1e-9)
    assert m["max_path_error_m"] <= 0.6


@pytest.fixture(scope="module")
def srt(tmp_path_factory):  # type: ignore[no-untyped-def]
    sc = load_scenario(REPO / "scenarios" / "srt.yaml")
    out = {}
    for backend in ("rigid", "quasi-static", "dmtp"):
        s = sc.model_copy(update={"fluid": sc.fluid.model_construct(backend=backend)})
        out[backend] = run_loaded(s, (REPO / "scenarios" / "srt.yaml").read_text(), REPO / "scenarios",
                                  RunOptions(out_dir=tmp_path_factory.mktemp(backend), plot=False))
    return out


def test_the_circular_test_stops_at_the_first_wheel_lift_and_reports_the_threshold(srt) -> None:  # type: ignore[no-untyped-def]
    for backend, res in srt.items():
        m = res.metrics
        assert res.status == "complete" and "first wheel lift" in res.message, backend
        assert m["wheel_lift_time_s"] == pytest.approx(m["simulated_time_s"]), backend  # its final state is recorded
        assert 0.3 < m["ay_at_wheel_lift_g"] < 0.7, backend
        # steady state on the circle: the lateral acceleration at the lift is v^2 / R
        v = res.signals["tractor_speed_mps"][-1]
        assert m["ay_at_wheel_lift_g"] == pytest.approx(v * v / 100.0 / 9.81, rel=0.03), backend


def test_a_liquid_that_shifts_lowers_the_rollover_threshold_and_the_ramp_is_quasi_static(srt) -> None:  # type: ignore[no-untyped-def]
    rigid, qs, dmtp = (srt[k].metrics["ay_at_wheel_lift_g"] for k in ("rigid", "quasi-static", "dmtp"))
    assert dmtp < 0.85 * rigid  # the load's c.g. moves out of the turn
    assert dmtp == pytest.approx(qs, rel=0.02)  # a slow enough ramp: the pendulum sits at its equilibrium
    assert math.isfinite(rigid)


def test_the_sine_path_is_the_j2179_lane_change() -> None:
    """shape: sine gives one sine period of lateral acceleration along the path: at 88 km/h an
    offset of 1.464 m over 61.11 m peaks at 2 pi d v^2 / X^2 = 0.15 g, with zero curvature (no
    steering jump) at both ends."""
    import numpy as np

    from cosim.vehicle.driver import LaneChangeSegment, Path

    v, d, X = 88 / 3.6, 1.464, 61.11
    path = Path.from_offsets([LaneChangeSegment(0.0, X, d)], 200.0, "sine")
    ay = path.curvature * v**2
    assert np.max(np.abs(ay)) == pytest.approx(2 * math.pi * d * v**2 / X**2, rel=0.01)
    assert 2 * math.pi * d * v**2 / X**2 / 9.81 == pytest.approx(0.15, rel=0.01)
    outside = ((path.X > -10) & (path.X <= 0.0)) | ((path.X >= X) & (path.X < X + 10))
    assert np.max(np.abs(ay[outside])) < 0.01 * np.max(np.abs(ay))  # starts and ends straight
    # and never steps (a cosine path's curvature jumps by its end value at each end)
    cosine = Path.from_offsets([LaneChangeSegment(0.0, X, d)], 200.0, "cosine").curvature * v**2
    assert np.max(np.abs(np.diff(ay))) < 0.05 * np.max(np.abs(ay)) < np.max(np.abs(np.diff(cosine)))
    assert path.Y[-1] == pytest.approx(d)
    assert np.argmax(ay) < np.argmin(ay)  # left first: one full sine period


@pytest.mark.parametrize("name", ["iso14791_single_sine", "j2179_rearward_amplification"])
def test_rearward_amplification_tests_reach_their_excitation_level(name: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Both shipped rearward-amplification tests put the tractor at 0.15 g +- 10 % (their
    expect: bounds) and report the ratio."""
    res = _run(load_scenario(REPO / "scenarios" / f"{name}.yaml"), tmp_path, name)
    assert res.expectations and res.expectations_met, res.expectations
    assert 0.8 < res.metrics["rearward_amplification"] < 1.6


def test_a_sloshing_liquid_raises_the_trailer_load_transfer_in_the_single_sine(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Same steering (ISO 14791, 0.4 Hz): the liquid's c.g. shifts outwards with the surface
    (quasi-static) and sloshes near its 0.49 Hz first mode (DMTP), so the trailer's peak load
    transfer exceeds that of the frozen liquid."""
    base = load_scenario(REPO / "scenarios" / "iso14791_single_sine.yaml")
    ltr = {b: _run(base.model_copy(update={"fluid": base.fluid.model_copy(update={"backend": b})}), tmp_path, b)
           .metrics["peak_LTR_trailer"] for b in ("rigid", "quasi-static", "dmtp")}
    assert ltr["rigid"] < ltr["quasi-static"] < ltr["dmtp"], ltr
