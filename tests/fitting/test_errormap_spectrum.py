"""Error maps over conditions and load spectra."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.analysis.spectrum import free_sloshing_frequency, load_spectrum
from cosim.dataset.store import Dataset
from cosim.fitting.errormap import best_models, compute_errors, write_errormap
from cosim.fitting.report import fill_tag
from cosim.pendulum.defaults import default_params, modes
from tests.fitting.conftest import TRUTH_FREQUENCY_SCALE, truth_params


def _fit_dir(tmp: Path, ds: Dataset) -> Path:
    """A fit output directory holding the truth DMTP and the linear-theory SP and TP."""
    fits = tmp / "fits"
    truth = truth_params()
    for kind, p in (("dmtp", truth), ("sp", default_params("sp", ds.tank, 0.5)),
                    ("tp", default_params("tp", ds.tank, 0.5))):
        (fits / kind).mkdir(parents=True)
        doc = {"kind": kind, "fill": 0.5, "params": {k: v for k, v in p.as_dict().items() if v is not None}}
        (fits / kind / f"{fill_tag(0.5)}.yaml").write_text(yaml.safe_dump(doc))
    return fits


def test_errormap_finds_the_generating_model_best_everywhere(truth_dataset: Dataset, tmp_path: Path) -> None:
    rows = compute_errors(_fit_dir(tmp_path, truth_dataset), [truth_dataset])
    assert {r.model for r in rows} == {"sp", "tp", "dmtp"} and len(rows) == 3 * len(truth_dataset.cases)
    for r in rows:
        if r.model == "dmtp":
            assert r.E < 1e-4
        else:
            assert r.E > 1e-2
    best = best_models(rows)
    assert set(best.values()) == {"dmtp"} and len(best) == len(truth_dataset.cases)
    paths = write_errormap(rows, tmp_path / "map")
    table = list(csv.DictReader(paths["csv"].open()))
    assert len(table) == len(rows) and {"J_Fy", "J_Fz", "J_Mx", "E"} <= set(table[0])
    md = paths["md"].read_text()
    assert "conditions won: sp 0/5, tp 0/5, dmtp 5/5" in md and "| step | T=4 | T=2 |" in md
    assert paths["png"].stat().st_size > 10_000 and paths["best_png"].stat().st_size > 5_000


def test_errormap_without_fits_is_a_clear_error(truth_dataset: Dataset, tmp_path: Path) -> None:
    from cosim.cli import main

    with pytest.raises(ValueError, match="no fitted models"):
        compute_errors(tmp_path, [truth_dataset])
    assert main(["errormap", str(tmp_path), str(truth_dataset.path)]) == 2
    fits = _fit_dir(tmp_path, truth_dataset)
    assert main(["errormap", str(fits), str(truth_dataset.path), "--out", str(tmp_path / "m")]) == 0
    assert (tmp_path / "m" / "errormap.png").is_file() and (tmp_path / "m" / "errormap_inputs.json").is_file()


def test_spectrum_peaks_and_free_frequency_of_known_signals() -> None:
    t = np.arange(0, 20, 0.02)
    f1, f2, zeta = 0.49, 0.96, 0.02
    w = 2 * math.pi * f1
    fy = -3000.0 + 800.0 * np.exp(-zeta * w * t) * np.cos(w * t + 0.3) + 50.0 * np.sin(2 * math.pi * f2 * t)
    loads = np.column_stack([fy, 0.5 * fy, 2.0 * fy])
    spec = load_spectrum(t, loads)
    assert spec.peak_Hz(0) == pytest.approx(f1, abs=0.01)
    assert spec.amplitude[:, 2].max() == pytest.approx(2 * spec.amplitude[:, 0].max())
    f, z = free_sloshing_frequency(t, fy)
    assert f == pytest.approx(f1, rel=2e-3) and z == pytest.approx(zeta, rel=0.1)


def test_cli_spectrum_of_a_dataset_and_a_run(truth_dataset: Dataset, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str], cdlc_runs: dict) -> None:
    from cosim.cli import main

    assert main(["spectrum", str(truth_dataset.path), "--case", "f50_step_a1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    f_peak = float(out.split("Fy peak ")[1].split(" Hz")[0])
    f_truth = modes(truth_dataset.tank, 0.5).modes[0].freq_Hz * TRUTH_FREQUENCY_SCALE
    assert f_peak == pytest.approx(f_truth, abs=0.02)
    assert (tmp_path / "f50_step_a1.png").stat().st_size > 10_000
    run_dir = cdlc_runs["dmtp"].run_dir
    assert main(["spectrum", str(run_dir), "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "spectrum.png").is_file()
    assert main(["spectrum", str(truth_dataset.path), "--case", "nosuch"]) == 2
