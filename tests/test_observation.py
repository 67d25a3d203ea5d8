"""Sensing chain and observers as stages of the co-simulation loop."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from cosim.api import RunOptions, run_loaded
from cosim.cli import EXIT_OK, main
from cosim.config.scenario import ScenarioError, parse_scenario

OBSERVERS = ("open-loop-sp", "open-loop-dmtp", "ukf-dmtp-paper", "ukf-dmtp-full")


def test_cdlc_sensor_follows_the_equivalent_angle_and_the_rms_is_reported(cdlc_runs: dict) -> None:
    m = cdlc_runs["dmtp"].metrics
    # the board sees the ideal reading to the meter's accuracy; against the model's
    # equivalent angle it also sees the second-mode wiggle of the surface
    assert m["sensing_rms_error_deg"] < 0.2
    assert m["sensing_rms_error_deg"] < m["sensing_rms_vs_equivalent_angle_deg"] < 1.5
    # the CDLC drives the surface beyond the board's +-20 deg: flagged, not silently wrong
    s = cdlc_runs["dmtp"].signals
    assert 0.0 < m["sensing_saturated_fraction"] < 0.2
    sat = s["sensor_saturated"] > 0.5
    assert np.all(np.abs(np.degrees(s["sensor_theta_measured_rad"][sat])) <= 20.0 + 1e-9)
    assert np.max(np.abs(np.degrees(s["fluid_surface_angle_rad"]))) > 20.0


def test_cdlc_observers_write_metrics_and_both_ukfs_beat_open_loop(cdlc_runs: dict) -> None:
    res = cdlc_runs["dmtp"]
    m = res.metrics
    for lab in OBSERVERS:
        assert m[f"observer_{lab}_Mx_error_Nm"] > 0
        assert f"observer_{lab}_theta_error_deg" in m
    for ukf in ("ukf-dmtp-paper", "ukf-dmtp-full"):
        for base in ("open-loop-sp", "open-loop-dmtp"):
            assert m[f"observer_{ukf}_Mx_ratio_to_{base}"] < 1.0, (ukf, base)
        assert m[f"observer_{ukf}_theta_error_deg"] < m["observer_open-loop-sp_theta_error_deg"]
    assert res.expectations_met
    saved = json.loads((res.run_dir / "metrics.json").read_text())
    assert saved["observer_ukf-dmtp-full_Mx_error_Nm"] == pytest.approx(m["observer_ukf-dmtp-full_Mx_error_Nm"])
    with h5py.File(res.run_dir / "timeseries.h5") as f:
        assert f["signals/obs_ukf-dmtp-full_Mx_Nm"].attrs["unit"] == "N m"


def test_a_runs_metrics_and_signals_are_the_names_checked_before_t0(cdlc_runs: dict) -> None:
    """What `expect:` and events are checked against when a scenario loads (cosim.config.signals) is
    what a run really writes: a run with sensing, six observers and the DMTP liquid."""
    from cosim.config.scenario import load_scenario
    from cosim.config.signals import metric_names, signal_names

    res = cdlc_runs["dmtp"]
    sc = load_scenario(res.run_dir / "scenario.yaml")
    assert set(res.metrics) <= metric_names(sc), sorted(set(res.metrics) - metric_names(sc))
    recorded = {k for k in res.signals if not k.startswith("fluid_") or k == "fluid_surface_angle_rad"}
    known = signal_names(sc)
    assert known is not None and recorded == known, (sorted(recorded ^ known))


STEP = """name: frames
stop_time_s: 2.0
manoeuvre: {type: step_steer, speed_kmh: 60, steering_wheel_deg: 40, start_s: 0.5}
sensing: {rate_Hz: 20, use_images: true, store_frames: true}
observer:
  rate_Hz: 50
  run: [{name: open-loop-sp}, {name: ukf-dmtp-full, label: full}]
"""


def test_image_sensing_stores_frames_and_animates(tmp_path: Path) -> None:
    sc = parse_scenario(STEP)
    res = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete"
    with h5py.File(tmp_path / "run" / "timeseries.h5") as f:
        frames = f["frames/frames"]
        assert frames.shape == (41, 120, 160) and frames.dtype == np.uint8
        assert f["frames/frames_time_s"][-1] == pytest.approx(2.0)
    assert "observer_full_Mx_error_Nm" in res.metrics  # labels name the signals and metrics
    # images at 20 Hz, observer at 50 Hz: the reading is held between frames
    assert np.isfinite(res.signals["sensor_theta_measured_rad"]).all()
    assert main(["animate", str(tmp_path / "run"), "--out", str(tmp_path / "s.mp4")]) == EXIT_OK
    made = list(tmp_path.glob("s.*"))
    assert made and made[0].stat().st_size > 1000


@pytest.mark.parametrize("text,fragment", [
    ("observer: {run: [{name: kalman}]}", "observer.run.0.name: got 'kalman'"),
    ("observer: {run: []}", "at least 1 item"),
    ("observer: {rate_Hz: 30, run: [{name: open-loop-sp}]}", "observer.rate_Hz: 30.0 must divide"),
    ("sensing: {rate_Hz: 0}", "rate_Hz"),
    ("sensing: {board_range_rad: 2}", "range_rad"),
    ("sensing: {use_images: false, store_frames: true}", "store_frames needs use_images"),
    ("observer: {model_params_files: {sp: f.yaml}, run: [{name: open-loop-sp}]}",
     "observer.model_params_files: model kind 'sp'; allowed: dmtp, linear-sp, tp, tpsp (the observers' SP is "
     "the linearised one: give an sp fit as linear-sp)"),
    ("observer: {model_params: {dmpt: {c1_1ps: 0.1}}, run: [{name: open-loop-sp}]}",
     "observer.model_params: model kind 'dmpt'; allowed: dmtp, linear-sp, tp, tpsp"),
    ("observer: {run: [{name: open-loop-sp, model_params: {sp: {c1_1ps: 0.1}}}]}",
     "observer.run.0.model_params: model kind 'sp'"),
])
def test_bad_sensing_and_observer_sections(text: str, fragment: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario("name: x\nstop_time_s: 1\n" + text + "\n", "s.yaml")
    assert fragment in str(err.value)


def test_fig12_fusion_comparison_metrics_reproduce_the_seeds_ranking(cdlc_runs: dict) -> None:
    """Seed Fig. 12: the convex combination with (22) reproduces the DMTP's loads best."""
    m = cdlc_runs["dmtp"].metrics
    for load in ("Fy_error_N", "Mx_error_Nm"):
        assert m[f"fusion_conv22_{load}"] < m[f"fusion_cg_{load}"]
        assert m[f"fusion_conv22_{load}"] < m[f"fusion_conv21_{load}"]


def test_a_diverging_observer_is_reported_and_the_run_goes_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from cosim.observers.ukf import CholeskyError
    from cosim.observers.ukf_full import FullUKF

    real = FullUKF.update

    def update(self, inp):  # type: ignore[no-untyped-def]
        if inp.t_s >= 1.0:
            raise CholeskyError("Cholesky factorisation failed (eq. 35): matrix not positive definite")
        return real(self, inp)

    monkeypatch.setattr(FullUKF, "update", update)
    res = run_loaded(parse_scenario(STEP), STEP, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete"
    assert res.metrics["observer_full_failed_at_s"] == pytest.approx(1.0)
    assert "observer full failed at t = 1.000 s (CholeskyError: Cholesky" in res.message
    t = res.signals["time_s"]
    mx = res.signals["obs_full_Mx_Nm"]
    assert np.isfinite(mx[t < 0.99]).all() and np.isnan(mx[t > 1.01]).all()
    others = [k for k in res.signals if k.startswith("obs_") and k.endswith("_Mx_Nm") and k != "obs_full_Mx_Nm"]
    assert others and all(np.isfinite(res.signals[k][t > 1.01]).all() for k in others)
