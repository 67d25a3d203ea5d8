"""The offline harness: every observer runs and writes its metrics; on a mismatched-DMTP
CDLC both UKFs beat open loop; the Fig. 12 fusion comparison."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.observers import harness as H
from cosim.observers.base import model_params_for
from cosim.observers.dmtp_angles import calibrate_K
from cosim.pendulum import AngleFusion, make_model
from cosim.pendulum.defaults import linear_frequencies_Hz
from cosim.physics.tank import EllipticalTank

TANK = EllipticalTank()
FILL = 0.5
OBSERVERS = ("open-loop-sp", "open-loop-dmtp", "ukf-dmtp-paper", "ukf-dmtp-full")


@pytest.fixture(scope="module")
def mismatch() -> tuple[dict, object]:
    """Observer model parameters (defaults, 5 % modal damping) and a DMTP truth 3 % higher
    in frequency with 1.5 x the damping."""
    mp = H.damped_model_params(TANK, FILL, 0.05)
    truth = make_model("dmtp", TANK, FILL,
                       H.mismatched_dmtp(TANK, FILL, 1.03, 1.5, base=model_params_for("dmtp", TANK, FILL, mp)))
    return mp, truth


def test_mismatched_dmtp_is_3_percent_off_in_frequency() -> None:
    base = model_params_for("dmtp", TANK, FILL, {})
    p = H.mismatched_dmtp(TANK, FILL, 1.03, 1.5)
    f0 = linear_frequencies_Hz("dmtp", base, TANK.g_mps2)
    f1 = linear_frequencies_Hz("dmtp", p, TANK.g_mps2)
    assert np.allclose(np.array(f1) / np.array(f0), 1.03, rtol=1e-12)
    assert p.c1_1ps == pytest.approx(1.5 * base.c1_1ps)


def test_cdlc_excitation_is_plausible() -> None:
    exc = H.cdlc_excitation()
    assert exc.t_s[-1] == pytest.approx(25.0)
    ay, phi = exc.u[:, 0], exc.u[:, 2]
    assert 1.8 < np.max(np.abs(ay)) < 2.3       # peak a_y ~ 2 m/s^2 (roll arm adds a little)
    assert 0.02 < np.max(np.abs(phi)) < 0.06    # trailer roll ~ 0.02-0.05 rad
    assert np.max(ay[:150]) > 1.0 and np.argmax(ay > 1.0) < np.argmax(ay < -1.0)  # left first
    assert np.allclose(exc.u[:, 1], 0.0)


def test_every_observer_runs_and_writes_its_metrics(tmp_path, mismatch) -> None:
    mp, truth = mismatch
    exc = H.cdlc_excitation(H.ManoeuvreOptions(duration_s=8.0))
    path = tmp_path / "metrics.json"
    ev = H.evaluate(exc, truth, TANK, FILL, model_params=mp, metrics_path=path)
    data = json.loads(path.read_text())
    assert data["Mx_about"].startswith("tank centre")
    assert set(data["observers"]) == set(OBSERVERS)
    for name in OBSERVERS:
        m = data["observers"][name]
        assert m["Mx_Nm"] > 0 and math.isfinite(m["Mx_Nm"])
        assert m["Mx_Nm_ratio_to_open-loop-sp"] == pytest.approx(
            m["Mx_Nm"] / data["observers"]["open-loop-sp"]["Mx_Nm"])
        assert "Mx_Nm_ratio_to_open-loop-dmtp" in m
        assert ev.runs[name].loads.shape == (exc.t_s.size, 3)
    # the curve is Fig. 16g: its last value is the recorded final value
    assert ev.curves["ukf-dmtp-full"][-1] == pytest.approx(data["observers"]["ukf-dmtp-full"]["Mx_Nm"])


def test_both_ukfs_beat_open_loop_on_the_mismatched_cdlc(mismatch) -> None:
    mp, truth = mismatch
    ev = H.evaluate(H.cdlc_excitation(), truth, TANK, FILL, model_params=mp)
    m = ev.metrics["observers"]
    assert ev.metrics["sensor_flagged_fraction"] > 0.0  # the board saturates (DESIGN section 3)
    best_open = min(m["open-loop-sp"]["Mx_Nm"], m["open-loop-dmtp"]["Mx_Nm"])
    for name in ("ukf-dmtp-paper", "ukf-dmtp-full"):
        assert m[name]["Mx_Nm"] < best_open, name
        assert m[name]["theta_sp_rad"] < min(m["open-loop-sp"]["theta_sp_rad"], m["open-loop-dmtp"]["theta_sp_rad"])
    # the SP formula at the truth's own fused angle is a reference, not a floor: an estimate off
    # that angle can give lower load errors (harness._sp_formula_floor)
    assert math.isfinite(ev.metrics["sp_formula_floor"]["Mx_Nm"])


def test_fig12_fusion_comparison_prefers_conv22(mismatch) -> None:
    mp, truth = mismatch
    runs = {}
    for exc in (H.left_cornering_excitation(), H.single_lane_change_excitation(), H.double_lane_change_excitation()):
        runs[exc.name] = (exc, H.simulate_truth(truth, exc).loads)
    res = H.fusion_comparison(runs, TANK, FILL, mp)
    assert set(res) == {"left-cornering", "single-lane-change", "double-lane-change"}
    for name, r in res.items():
        assert {"cg", "conv21", "conv22", "open-loop-sp"} <= set(r)
        mx = {m: r[m]["Mx_Nm"] for m in ("cg", "conv21", "conv22")}
        assert min(mx, key=mx.get) == "conv22", (name, mx)


def test_K_calibration_is_a_least_squares_fit_of_eq17() -> None:
    model = make_model("dmtp", TANK, FILL)
    f = AngleFusion.for_dmtp(model.params, "conv22")
    K = calibrate_K(model, f)
    # at equilibrium every mass hangs along gravity: the trammel parameter leads the surface
    # by about ap/bp, so the fused angle is larger than the surface angle
    x = model.static_state(np.array([0.5, 0.0, 0.0, 0.0, 0.0]))
    static_ratio = f.fuse(x[0], x[1]) / model.surface_angle(x)
    assert 1.0 < K < 1.3 and 1.0 < static_ratio < 1.3
