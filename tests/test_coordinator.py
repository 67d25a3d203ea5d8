"""The lockstep coordinator: coupling modes, rigid-liquid equivalence, events, gates,
multirate, interrupted and failed runs, and the CDLC on the default tank."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim.adapters.surrogate import SurrogateFluid
from cosim.api import RunOptions, run_loaded, run_scenario
from cosim.cli import main as main_cli
from cosim.common.errors import ScenarioError
from cosim.config.scenario import load_scenario, parse_scenario
from cosim.run.coordinator import Coordinator, CoordinatorError
from cosim.run.record import read_timeseries
from cosim.vehicle.stage import VehicleError, VehicleFMU
from tests.conftest import REPO

STEP = """name: {name}
stop_time_s: {stop}
manoeuvre: {{type: step_steer, speed_kmh: 60, steering_wheel_deg: 40, start_s: 0.5, ramp_s: 0.3}}
coupling: {{mode: {mode}, macro_step_s: {h}, implicit: {{tolerance_N: 0.1}}}}
fluid: {{backend: {backend}}}
"""


def run(text: str) -> dict[str, np.ndarray]:
    c = Coordinator(parse_scenario(text))
    try:
        c.run()
    finally:
        c.close()
    return c.recorder.as_dict()


def step_text(mode: str, h: float = 0.01, backend: str = "dmtp", stop: float = 6.0) -> str:
    return STEP.format(name="coupling", stop=stop, mode=mode, h=h, backend=backend)


def test_liquid_outweighs_the_trailer_body_at_half_fill() -> None:
    c = Coordinator(parse_scenario(step_text("added-mass")))
    c.setup()
    try:
        assert c.m_liq > 2.0 * float(c.vehicle.get("trailer_sprung_mass_kg"))
    finally:
        c.close()


@pytest.mark.parametrize("h", [0.01, 0.002])
def test_raw_explicit_exchange_is_unstable_whatever_the_step(h: float) -> None:
    with pytest.raises((CoordinatorError, VehicleError), match="non-finite|doStep"):
        run(step_text("explicit", h=h, stop=4.0))


def test_fmu_error_message_after_fmpy_simulate_in_the_same_process() -> None:
    """fmpy.simulate_fmu leaves fmpy's process-wide logger proxy pointing at a logger it frees;
    the vehicle FMU's first error message must still reach stderr, not crash the process
    (cosim.vehicle.stage._callbacks). Own process: a crash would take the test session with it."""
    code = """
import fmpy
from cosim.vehicle.stage import VehicleError, builtin_fmu_path
from tests.test_coordinator import run, step_text
fmpy.simulate_fmu(str(builtin_fmu_path()), stop_time=0.05, output_interval=0.01,
                  logger=lambda *args: None)
try:
    run(step_text("explicit", h=0.01, stop=4.0))
except VehicleError as exc:
    print("VehicleError:", exc)
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "VehicleError: vehicle: doStep" in r.stdout
    assert "[ERROR] non-finite state" in r.stdout + r.stderr  # the FMU's own message, logged


def test_added_mass_is_stable_and_agrees_with_implicit() -> None:
    """Stated tolerance: 2 % of the peak at a 10 ms macro step; the difference is the one-step
    lag of the sloshing part only, so it halves with the step (first order)."""
    diffs = {}
    for h in (0.01, 0.005):
        a, b = run(step_text("added-mass", h)), run(step_text("implicit", h))
        assert np.all(np.isfinite(a["trailer_roll_rad"]))
        d = {k: np.max(np.abs(a[k] - b[k])) / np.max(np.abs(b[k]))
             for k in ("trailer_roll_rad", "liquid_Fy_N", "liquid_Mx_Nm", "trailer_yaw_rate_radps")}
        diffs[h] = d
        assert max(d.values()) < 0.02, d
        assert np.max(b["implicit_iterations"]) >= 2  # it really iterated
    for k in diffs[0.01]:
        # first order: ratio ~ 0.5 (0 order would give ~1, second order ~0.25)
        assert 0.35 < diffs[0.005][k] / diffs[0.01][k] < 0.7, (k, diffs)


def test_rigid_backend_equals_the_fmu_with_the_liquid_as_rigid_payload() -> None:
    sc = parse_scenario(step_text("added-mass", backend="rigid"))
    coord = Coordinator(sc)
    coord.setup()
    params = coord.vehicle_parameters()
    coord.run()
    coord.close()
    sig = coord.recorder.as_dict()
    # the coupling residual is the difference of two rigid-load formulas: tiny
    assert np.max(np.abs(sig["coupling_Fy_N"])) < 1e-3 * np.max(np.abs(sig["liquid_Fy_N"]))

    fmu = VehicleFMU(coord.fmu_path, "direct")
    fmu.setup(params)
    names = ["trailer_roll_rad", "trailer_yaw_rate_radps", "trailer_y_m", "LTR_trailer"]
    fmu.select(["steering_wheel_angle_rad", "target_speed_mps"], names)
    steer = coord.man.steer_sw_rad
    out = [fmu.outputs()]
    for k in range(sc.n_steps):
        fmu.set_inputs([steer(k * 0.01), 60 / 3.6])
        fmu.step(k * 0.01, 0.01)
        out.append(fmu.outputs())
    fmu.close()
    ref = np.array(out)
    for j, n in enumerate(names):
        scale = np.max(np.abs(ref[:, j]))
        assert np.max(np.abs(sig[n] - ref[:, j])) < 1e-3 * scale, n


def test_sloshing_liquid_rolls_the_trailer_more_than_frozen_liquid_in_a_step_steer() -> None:
    dmtp, rigid = run(step_text("added-mass")), run(step_text("added-mass", backend="rigid"))
    assert np.max(np.abs(dmtp["trailer_roll_rad"])) > 1.2 * np.max(np.abs(rigid["trailer_roll_rad"]))


def test_multirate_fluid_and_jacobi_order_stay_close_to_the_default() -> None:
    base = run(step_text("added-mass"))
    two = run(step_text("added-mass").replace("macro_step_s: 0.01,", "macro_step_s: 0.01, fluid_every: 2,"))
    jac = run(step_text("added-mass").replace("macro_step_s: 0.01,", "macro_step_s: 0.01, order: jacobi,"))
    peak = np.max(np.abs(base["trailer_roll_rad"]))
    assert 0 < np.max(np.abs(two["trailer_roll_rad"] - base["trailer_roll_rad"])) < 0.05 * peak
    assert 0 < np.max(np.abs(jac["trailer_roll_rad"] - base["trailer_roll_rad"])) < 0.05 * peak


def test_speed_event_starts_the_manoeuvre_at_the_right_time(tmp_path: Path) -> None:
    res = run_scenario(REPO / "scenarios" / "smoke.yaml", RunOptions(out_dir=tmp_path, plot=False))
    assert res.status == "complete"
    events = json.loads((tmp_path / "events.json").read_text())
    start = [e for e in events if e["action"] == "start_manoeuvre"]
    assert len(start) == 1
    s = res.signals
    first = s["time_s"][np.argmax(s["tractor_speed_mps"] >= 18.06)]
    assert start[0]["time_s"] == pytest.approx(first, abs=1e-9)
    # the path is anchored at the trigger: flat until lead-in (10 m) after the trigger point
    x_trig = s["front_axle_x_m"][np.argmax(s["time_s"] >= first)]
    flat = s["front_axle_x_m"] < x_trig + 10.0
    assert np.all(np.abs(s["path_y_ref_m"][flat]) < 0.2)
    assert np.max(s["path_y_ref_m"]) > 3.0


def test_stop_event_ends_the_run_when_ltr_exceeds_a_threshold(tmp_path: Path) -> None:
    text = (step_text("added-mass") +
            "events:\n  - {name: ltr, when: {signal: LTR_trailer, op: '>', value: 0.3, abs: true}, do: stop}\n")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete" and "stopped by event 'ltr'" in res.message
    s = res.signals
    assert abs(s["LTR_trailer"][-1]) > 0.3
    assert np.all(np.abs(s["LTR_trailer"][:-1]) <= 0.3)
    assert s["time_s"][-1] < 6.0


def test_gates_pass_and_fail(tmp_path: Path) -> None:
    text = (REPO / "scenarios" / "dlc.yaml").read_text().replace(
        "{name: exit, x_m: 170, y_min_m: -0.75, y_max_m: 0.75}", "{name: exit, x_m: 170, y_min_m: 1.0, y_max_m: 2.0}")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.metrics["gates_passed"] == 2 and res.metrics["gates_failed"] == 1
    assert not res.expectations_met
    failed = [m for n, ok, m in res.expectations if not ok]
    assert failed == ["gates_failed = 1 outside [-inf, 0.0]"]


def test_interrupted_run_keeps_what_it_recorded(tmp_path: Path) -> None:
    def interrupt(t: float, stop: float, wall: float) -> None:
        if t >= 1.0:
            raise KeyboardInterrupt

    out = tmp_path / "run"
    res = run_scenario(REPO / "scenarios" / "smoke.yaml", RunOptions(out_dir=out, plot=False, progress=interrupt))
    assert res.status == "incomplete"
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "incomplete" and "interrupted" in info["message"]
    # interrupted while recording t = 1.0, before the first checkpoint (taken after that step)
    assert "--out" in info["resume"] and str(out) in info["resume"] and "from t = 0" in info["resume"]
    sig = read_timeseries(out)
    assert sig["time_s"][-1] == pytest.approx(1.0)
    assert json.loads((out / "metrics.json").read_text())["simulated_time_s"] == pytest.approx(1.0)
    assert not list(out.glob(".*tmp*"))  # no half-written files left behind


def test_resumed_run_equals_the_uninterrupted_run_bit_for_bit(tmp_path: Path) -> None:
    def interrupt(t: float, stop: float, wall: float) -> None:
        if t >= 2.37:  # between checkpoints (every 1 s): the resume repeats 0.37 s
            raise KeyboardInterrupt

    out = tmp_path / "interrupted"
    assert run_scenario(REPO / "scenarios" / "smoke.yaml",
                        RunOptions(out_dir=out, plot=False, progress=interrupt)).status == "incomplete"
    assert "t = 2.000 s" in json.loads((out / "run.json").read_text())["resume"]
    assert main_cli(["run", "--resume", str(out), "--quiet", "--no-plot"]) == 0
    full = tmp_path / "full"
    run_scenario(REPO / "scenarios" / "smoke.yaml", RunOptions(out_dir=full, plot=False))
    a, b = read_timeseries(out), read_timeseries(full)
    assert a.keys() == b.keys()
    for k in b:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert json.loads((out / "events.json").read_text()) == json.loads((full / "events.json").read_text())
    assert not (out / "checkpoint.snap").exists()  # a completed run drops its checkpoint


class _FailingFluid(SurrogateFluid):
    def step(self, k, t_s, dt_s, u0, u1):  # type: ignore[no-untyped-def]
        if t_s >= 0.5:
            raise RuntimeError("solver diverged")
        return super().step(k, t_s, dt_s, u0, u1)


def test_failing_component_marks_the_run_failed_with_stage_step_and_time(tmp_path: Path) -> None:
    text = step_text("added-mass", backend="dmtp")

    def failing(name: str, options: dict | None = None, base_dir: Path | None = None) -> _FailingFluid:
        return _FailingFluid(name, options, base_dir)

    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False,
                                                                      fluid_factory=failing))
    assert res.status == "failed"
    assert "fluid dmtp: step 50 (t=0.5000 s): solver diverged" in res.message
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "failed" and "--resume" not in info["resume"]  # failed before the first checkpoint
    assert (tmp_path / "run" / "error.txt").exists()
    assert read_timeseries(tmp_path / "run")["time_s"][-1] == pytest.approx(0.5)


def test_output_subset_and_formats(tmp_path: Path) -> None:
    text = (step_text("added-mass", stop=1.0) +
            "outputs: {signals: [trailer_roll_rad, liquid_Mx_Nm], rate_Hz: 50, formats: [csv]}\n")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete"
    header = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()[0]
    assert header == "time_s [s],trailer_roll_rad [rad],liquid_Mx_Nm [N m]"
    assert not (tmp_path / "run" / "timeseries.h5").exists()
    assert len(read_timeseries(tmp_path / "run")["time_s"]) == 51


def test_cdlc_stays_on_the_path_with_plausible_accelerations_and_ltr(cdlc_runs: dict) -> None:
    """Plausible ranges (README, 'CDLC plausibility'): trailer peak lateral acceleration
    1.5..3.5 m/s^2, peak trailer LTR 0.2..0.9 (no wheel lift)."""
    res = cdlc_runs["dmtp"]
    m = res.metrics
    assert res.status == "complete" and res.expectations_met
    assert m["max_path_error_m"] < 0.5
    assert 1.5 <= m["peak_ay_trailer_mps2"] <= 3.5
    assert 0.2 <= m["peak_LTR_trailer"] <= 0.9
    assert m["wheel_lift_time_s"] is None
    assert sorted(p.name for p in (res.run_dir / "plots").glob("*.png")) == [
        "driver.png", "lateral_acceleration.png", "liquid_loads.png", "ltr.png", "observers.png", "path.png",
        "roll.png", "sensing.png"]


def test_cdlc_sloshing_liquid_raises_load_transfer_over_frozen_liquid(cdlc_runs: dict) -> None:
    d, r = cdlc_runs["dmtp"].metrics, cdlc_runs["rigid"].metrics
    assert d["peak_LTR_trailer"] > 1.3 * r["peak_LTR_trailer"]
    assert d["peak_roll_trailer_deg"] > r["peak_roll_trailer_deg"]
    # the sloshing lateral force overshoots the rigid m a_y, and with it the moment about the
    # trailer roll centre (about the tank centre the two are similar: the frozen c.g. sits
    # 0.38 m below it, a lever the sloshing liquid loses as it climbs the wall)
    assert d["peak_liquid_Fy_N"] > 1.2 * r["peak_liquid_Fy_N"]
    assert d["peak_liquid_Mx_rollcentre_Nm"] > 1.5 * r["peak_liquid_Mx_rollcentre_Nm"]
    assert math.isfinite(d["rearward_amplification"])


def test_unknown_event_signal_fails_clearly(tmp_path: Path) -> None:
    text = step_text("added-mass", stop=1.0) + "events:\n  - {when: {signal: ltr, op: '>', value: 1}}\n"
    with pytest.raises(ScenarioError, match=r":7: events.0.when.signal: 'ltr' is not a signal"):
        parse_scenario(text)  # before t = 0 (the builtin FMU's outputs are known)
    # a scenario built in code skips that check (and a user's FMU is known only once loaded): the run says
    good = parse_scenario(step_text("added-mass", stop=1.0) +
                          "events:\n  - {when: {signal: LTR_trailer, op: '>', value: 1}}\n")
    bad = good.model_copy(update={"events": [good.events[0].model_copy(update={"when": good.events[0].when.model_copy(
        update={"signal": "ltr"})})]})
    res = run_loaded(bad, text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "failed" and "events[0].when.signal: 'ltr' is not a signal" in res.message


def test_shipped_scenario_files_load() -> None:
    for p in (REPO / "scenarios").glob("*.yaml"):
        assert load_scenario(p).stop_time_s > 0
