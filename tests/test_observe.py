"""Observers against CFD: the shipped one-way OpenFOAM truth runs replayed by slosh-cosim observe.

The CDLC truth is the headline: the observers were tuned on the SLC, DLC, left-cornering and
step-steer truths only (data/observer_truth.yaml).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.observe.replay import ObserveOptions, replay
from cosim.observe.truth import read_truth

REPO = Path(__file__).resolve().parents[1]
TRUTH = REPO / "data" / "truth"
FITS = REPO / "data" / "fits" / "no1_step"

OPEN_LOOP = [
    {"name": "open-loop-sp"},
    {"name": "open-loop-sp", "label": "open-loop-sp-fitted", "model_params": "sp"},
    {"name": "open-loop-dmtp"},
    {"name": "open-loop-dmtp", "label": "open-loop-dmtp-fitted", "model_params": "dmtp"},
    {"name": "open-loop-modal"},
    {"name": "open-loop-modal", "label": "open-loop-modal-linear-theory",
     "options": {"damping_ratio": 0.03, "frequency_scale": 1.0, "imu": {"use_roll_acc": True, "ay_jerk_psd": None}}},
]


def _fitted(kind: str) -> dict:
    from cosim.run.observation import read_params_files

    key = "linear-sp" if kind == "sp" else kind
    return read_params_files({key: str(FITS / kind / "fill_50.yaml")}, 0.5, REPO)


@pytest.fixture(scope="module")
def cdlc() -> dict:
    run = []
    for item in OPEN_LOOP + [{"name": "ukf-dmtp-paper"}, {"name": "ukf-dmtp-full"}, {"name": "modal-kf"}]:
        item = dict(item)
        if isinstance(item.get("model_params"), str):
            item["model_params"] = _fitted(item["model_params"])
        run.append(item)
    res = replay(read_truth(TRUTH / "f50_cdlc.h5"), ObserveOptions(observers=run, plot=False))
    return res.metrics | {"warnings": res.warnings}


def test_modal_kf_beats_every_open_loop_model(cdlc: dict) -> None:
    """Images of the CFD surface -> float board -> modal-kf: at most half the Mx error of the
    best open-loop model of any kind and parameter set (defaults, CFD-fitted, linear theory)."""
    obs = cdlc["observers"]
    best_open_loop = min(obs[lab["label"] if "label" in lab else lab["name"]]["Mx_error_Nm"] for lab in OPEN_LOOP)
    assert obs["modal-kf"]["Mx_error_Nm"] <= 0.5 * best_open_loop
    # the seed's comparison (observer vs the open-loop SP); measured 0.283 (the seed: 0.259)
    assert obs["modal-kf"]["Mx_ratio_to_open-loop-sp"] <= 0.32
    assert obs["modal-kf"]["Mx_rollcentre_ratio_to_open-loop-sp"] <= 0.4
    assert obs["modal-kf"]["Fy_error_N"] < 0.5 * obs["open-loop-sp"]["Fy_error_N"]


def test_two_way_truth() -> None:
    """The two-way OpenFOAM CDLC (the vehicle carried the CFD liquid), replayed from its run."""
    res = replay(read_truth(TRUTH / "cdlc_70kmh_openfoam.h5"),
                 ObserveOptions(observers=[{"name": "open-loop-sp"}, {"name": "open-loop-modal"}, {"name": "modal-kf"}],
                                plot=False))
    kf = res.metrics["observers"]["modal-kf"]
    assert kf["Mx_ratio_to_open-loop-sp"] <= 0.3  # measured 0.24 (seeds 1-6: 0.24-0.30)
    assert kf["Mx_ratio_to_open-loop-modal"] <= 0.5
    assert kf["max_step_Mx_Nm"] <= 3.0 * res.metrics["truth_max_step_Mx_Nm"]


def test_no_estimate_jumps(cdlc: dict) -> None:
    """Saturation edges (the board saturates ~9 % of the CDLC) cause no jumps: every
    observer's largest one-sample Mx change is at most 3x the truth's own."""
    for lab, m in cdlc["observers"].items():
        assert m["max_step_Mx_Nm"] <= 3.0 * cdlc["truth_max_step_Mx_Nm"], lab


def test_image_pipeline_on_cfd_surfaces(cdlc: dict) -> None:
    sen = cdlc["sensing"]
    assert sen["board_error_rms_deg"] <= 0.3
    assert 0.03 < sen["saturated_fraction"] < 0.2  # the CDLC tilts the surface past 20 deg at times
    assert cdlc["observers"]["modal-kf"]["observed_fraction"] == pytest.approx(sen["observed_fraction"], abs=1e-9)


def test_long_saturation_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The step steer holds the surface past the board's stop most of the time: the replay
    says so, and the observers' observed fractions show it."""
    out = tmp_path / "ss"
    assert main(["observe", str(TRUTH / "f50_step_steer.h5"), "--ideal-board", "--observers",
                 "open-loop-modal,modal-kf", "--out", str(out), "--quiet", "--no-plot"]) == 0
    assert "saturated" in capsys.readouterr().err
    doc = json.loads((out / "observe.json").read_text())
    assert doc["metrics"]["sensing"]["saturated_fraction"] > 0.5
    assert doc["metrics"]["observers"]["modal-kf"]["observed_fraction"] < 0.5
    assert doc["warnings"] and doc["inputs"]["observers"] == [{"name": "open-loop-modal"}, {"name": "modal-kf"}]
    assert (out / "observe.npz").is_file()


def test_observe_cli_writes_its_inputs(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert main(["observe", str(TRUTH / "f50_slc.h5"), "--observers", "open-loop-sp,modal-kf",
                 "--params-file", f"dmtp={FITS / 'dmtp' / 'fill_50.yaml'}", "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "observe.json").read_text())
    assert doc["inputs"]["model_params_files"]["dmtp"].endswith("fill_50.yaml")
    assert "versions" in doc and (out / "observe.png").is_file()


def test_bad_observer_or_sensing_settings_name_the_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    truth = str(TRUTH / "f50_slc.h5")
    assert main(["observe", truth, "--observers", "no-such-observer", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "observer.run.0.name: got 'no-such-observer'; allowed: ['modal-kf'" in err and "Traceback" not in err
    assert main(["observe", truth, "--board-length", "-3", "--out", str(tmp_path / "o")]) == 2
    assert "sensing.board_length: got -3.0; allowed: 0 < board_length <= 20 [m]" in capsys.readouterr().err
    # an sp file would be read by no observer (theirs is the linearised SP): refused, not ignored
    assert main(["observe", truth, "--params-file", f"sp={FITS / 'sp' / 'fill_50.yaml'}",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert ("observe: the model kind of --params-file / model_params: got 'sp'; allowed: dmtp, linear-sp, tp, tpsp "
            "(the observers' SP is the linearised one: give an sp fit as linear-sp)") in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_modelled_smoother_at_the_sensor_rate() -> None:
    """The truth's board samples at 50 Hz, the observers at 100 Hz: with the chain's smoother
    modelled exactly (stepped at the sensor's samples), the smoothed reading carries the raw
    reading's information, and the estimates are the raw ones."""
    run = [{"name": "modal-kf"}, {"name": "modal-kf", "label": "modal-smoothed", "options": {"reading": "smoothed"}},
           {"name": "ukf-dmtp-full"},
           {"name": "ukf-dmtp-full", "label": "full-smoothed",
            "options": {"reading": "smoothed", "R": 1e-7, "sensor_var": 4e-3}}]  # the raw R as the raw noise
    m = replay(read_truth(TRUTH / "f50_dlc.h5"),
               ObserveOptions(observers=run, sensing={"use_images": False}, plot=False)).metrics["observers"]
    assert m["modal-smoothed"]["Mx_error_Nm"] == pytest.approx(m["modal-kf"]["Mx_error_Nm"], rel=0.01)
    assert m["full-smoothed"]["Mx_error_Nm"] == pytest.approx(m["ukf-dmtp-full"]["Mx_error_Nm"], rel=0.01)


def test_the_headline_truth_on_a_finer_mesh() -> None:
    """data/truth/10mm/f50_cdlc.h5: the same one-way CDLC on 10 mm cells (data/observer_truth_10mm.yaml).
    The Mx content above the board's reach (1.3-3 Hz, bursts after the large swings) is physics,
    not mesh noise: correlated with the 20 mm truth's (measured 0.91) and no weaker (RMS 356 vs
    335 N m). Replayed itself, modal-kf keeps its place against open loop (measured 0.272 x
    open-loop-sp, 416 N m; 0.283 and 392 at 20 mm)."""
    import numpy as np
    from scipy.signal import butter, sosfiltfilt

    fine, coarse = read_truth(TRUTH / "10mm" / "f50_cdlc.h5"), read_truth(TRUTH / "f50_cdlc.h5")
    assert fine.attrs["fill"] == coarse.attrs["fill"] and fine.t_s.size == coarse.t_s.size
    # the same manoeuvre; the 20 mm truth's kinematics come from an earlier build of the vehicle
    # model (0.6 % RMS apart in a_y), so part of the difference below is not the mesh's
    assert np.sqrt(np.mean((fine.u[:, 0] - coarse.u[:, 0]) ** 2)) <= 0.01 * np.sqrt(np.mean(coarse.u[:, 0] ** 2))
    sos = butter(4, [1.3, 3.0], "band", fs=fine.rate_Hz, output="sos")
    hf_fine, hf_coarse = (sosfiltfilt(sos, t.loads[:, 2]) for t in (fine, coarse))
    assert np.corrcoef(hf_fine, hf_coarse)[0, 1] >= 0.85
    assert np.sqrt(np.mean(hf_fine**2)) >= 0.9 * np.sqrt(np.mean(hf_coarse**2))
    res = replay(fine, ObserveOptions(observers=[{"name": "open-loop-sp"}, {"name": "modal-kf"}], plot=False))
    assert res.metrics["observers"]["modal-kf"]["Mx_ratio_to_open-loop-sp"] <= 0.32
