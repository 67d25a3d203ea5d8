"""Heavy-vehicle tests as a test engineer runs them: a driver whose steering rate is reported
and can be limited, lane changes on curvature-continuous paths by default, and the
steady-state circular test for the static rollover threshold (scenarios/srt.yaml)."""

from __future__ import annotations

import math

import pytest

from cosim.api import RunOptions, run_loaded
from cosim.scenario import load_scenario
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
    from cosim.scenario import CDLCSpec

    assert CDLCSpec().shape == "quintic"
    cosine = _run(cdlc_loop, tmp_path, "cosine").metrics
    smooth = _run(cdlc_loop.model_copy(update={"manoeuvre": cdlc_loop.manoeuvre.model_copy(update={"shape": "quintic"})}),
                  tmp_path, "quintic").metrics
    assert smooth["max_path_error_m"] <= 0.5
    assert smooth["peak_steering_rate_degps"] <= 400.0 < cosine["peak_steering_rate_degps"]


def test_a_steering_rate_limit_holds_and_the_driver_still_follows(cdlc_loop, tmp_path) -> None:  # type: ignore[no-untyped-def]
    limited = cdlc_loop.model_copy(update={"driver": cdlc_loop.driver.model_copy(update={"max_steering_rate_degps": 250.0})})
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
