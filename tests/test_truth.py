"""Truth files: one-way truth runs through the dataset workflow, the file layout, clear errors."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from cosim.cli import main
from cosim.dataset.generate import generate_dataset
from cosim.dataset.spec import DatasetSpecError, load_dataset_spec
from cosim.observe.truth import FORMAT, TruthError, read_truth, write_truth

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def surrogate_truth(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The kinematics of the 6 s smoke scenario imposed on the embedded DMTP, surfaces at 50 Hz."""
    d = tmp_path_factory.mktemp("truth")
    spec = d / "spec.yaml"
    spec.write_text(f"""name: surrogate_truth
tank: {{a_m: 1.24, b_m: 0.90, length_m: 11.0}}
fills: [0.5]
rate_Hz: 100
surface_rate_Hz: 50
excitation:
  - {{type: scenario, scenario: {REPO / 'scenarios' / 'smoke.yaml'}, name: smoke}}
fluid: {{backend: dmtp}}
""")
    res = generate_dataset(spec, d / "ds.h5", n_workers=1, progress=False)
    assert res.complete, res.failed
    assert main(["dataset", "export", str(d / "ds.h5"), "--out", str(d / "truth")]) == 0
    return d


def test_scenario_kinematics_are_the_vehicle_run(surrogate_truth: Path) -> None:
    """The imposed u is what a run of the same scenario records (tank-centre kinematics)."""
    from cosim.api import RunOptions, run_scenario

    tr = read_truth(surrogate_truth / "truth" / "f50_smoke.h5")
    run = run_scenario(REPO / "scenarios" / "smoke.yaml", RunOptions(out_dir=surrogate_truth / "run", plot=False))
    s = run.signals
    u = np.column_stack([s[k] for k in ("tank_ay_mps2", "tank_az_mps2", "trailer_roll_rad", "trailer_roll_rate_radps",
                                        "trailer_roll_acc_radps2")])
    t = s["time_s"]
    idx = np.searchsorted(np.round(tr.t_s, 9), np.round(t, 9))
    np.testing.assert_allclose(tr.u[idx], u, atol=1e-9)
    assert np.max(np.abs(tr.u[:, 0])) > 0.5  # the smoke manoeuvre really moves the tank


def test_truth_layout_round_trip(surrogate_truth: Path, tmp_path: Path) -> None:
    tr = read_truth(surrogate_truth / "truth" / "f50_smoke.h5")
    assert tr.rate_Hz == pytest.approx(100.0) and tr.surface_rate_Hz == pytest.approx(50.0)
    assert tr.surface_t_s.size == (tr.t_s.size - 1) // 2 + 1
    with h5py.File(surrogate_truth / "truth" / "f50_smoke.h5") as f:
        assert f.attrs["format"] == FORMAT
        assert {"tank_a_m", "tank_b_m", "tank_length_m", "fill", "density_kgpm3"} <= set(f.attrs)
        assert f["u"].shape == (tr.t_s.size, 5) and f["loads"].shape == (tr.t_s.size, 3)
    # at rest the liquid weighs what it should (Fz with weight, tank axes)
    assert tr.loads[0, 1] == pytest.approx(-tr.tank.liquid_mass_kg(0.5) * tr.tank.g_mps2, rel=1e-9)
    surfaces = list(tr.surfaces())
    assert len(surfaces) == tr.surface_t_s.size and np.all(np.diff(surfaces[3][1].y_m) > 0)
    again = read_truth(write_truth(tmp_path / "copy.h5", tr))
    np.testing.assert_array_equal(again.loads, tr.loads)
    np.testing.assert_array_equal(again.surface_points, tr.surface_points)
    same = read_truth(surrogate_truth / "ds.h5", "f50_smoke")  # the dataset file reads as the same truth
    np.testing.assert_array_equal(same.u, tr.u)


def test_bad_truth_files_say_what_is_wrong(surrogate_truth: Path, tmp_path: Path) -> None:
    with pytest.raises(TruthError, match="no such truth file"):
        read_truth(tmp_path / "nope.h5")
    with pytest.raises(TruthError, match="name the case"):
        read_truth(surrogate_truth / "ds.h5")
    bad = tmp_path / "bad.h5"
    tr = read_truth(surrogate_truth / "truth" / "f50_smoke.h5")
    write_truth(bad, tr)
    with h5py.File(bad, "a") as f:
        del f["loads"]
        f["loads"] = np.zeros((5, 3))
    with pytest.raises(TruthError, match=r"loads must be \(\d+, 3\)"):
        read_truth(bad)
    with h5py.File(bad, "a") as f:
        del f.attrs["fill"]
    with pytest.raises(TruthError, match="missing attribute"):
        read_truth(bad)
    assert main(["observe", str(bad)]) == 2


def test_scenario_excitation_errors_name_the_field(tmp_path: Path) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text("name: x\nfills: [0.5]\nrate_Hz: 100\nsurface_rate_Hz: 30\nexcitation:\n"
                    "  - {type: scenario, scenario: missing.yaml}\nfluid: {backend: dmtp}\n")
    with pytest.raises(DatasetSpecError) as e:
        load_dataset_spec(spec)
    assert "surface_rate_Hz" in str(e.value) and "s.yaml:4" in str(e.value)
    spec.write_text("name: x\nfills: [0.5]\nrate_Hz: 100\nexcitation:\n  - {type: scenario, scenario: missing.yaml}\n"
                    "fluid: {backend: dmtp}\n")
    with pytest.raises(DatasetSpecError, match="excitation.0.scenario: no such scenario file"):
        load_dataset_spec(spec)


def test_shipped_truth_spec_lists_the_shipped_files() -> None:
    from cosim.dataset.spec import expand_cases

    spec = load_dataset_spec(REPO / "data" / "observer_truth.yaml")
    names = {c.name for c in expand_cases(spec, REPO / "data")}
    # the one-way runs of the spec, and the two-way run of scenarios/cdlc_70kmh_openfoam.yaml
    assert {p.stem for p in (REPO / "data" / "truth").glob("*.h5")} == names | {"cdlc_70kmh_openfoam"}
    two_way = read_truth(REPO / "data" / "truth" / "cdlc_70kmh_openfoam.h5")
    assert "openfoam" in two_way.attrs["source"] and two_way.t_s[-1] == pytest.approx(25.0)
    for p in (REPO / "data" / "truth").glob("*.h5"):
        tr = read_truth(p)
        assert tr.rate_Hz >= 100 and tr.surface_rate_Hz >= 50 and p.stat().st_size < 4e6


def test_a_run_that_records_surfaces_is_a_truth(tmp_path: Path) -> None:
    """outputs.surface_rate_Hz: the run's timeseries.h5 holds the polylines, survives an
    interruption and --resume unchanged, and reads as a truth file (two-way co-simulation)."""
    import yaml

    from cosim.api import RunOptions, run_scenario

    doc = yaml.safe_load((REPO / "scenarios" / "smoke.yaml").read_text())
    doc.setdefault("outputs", {})["surface_rate_Hz"] = 50
    sc = tmp_path / "smoke_surfaces.yaml"
    sc.write_text(yaml.safe_dump(doc))

    def interrupt(t: float, stop: float, wall: float) -> None:
        if t >= 2.37:
            raise KeyboardInterrupt

    out, full = tmp_path / "interrupted", tmp_path / "full"
    assert run_scenario(sc, RunOptions(out_dir=out, plot=False, progress=interrupt)).status == "incomplete"
    assert main(["run", "--resume", str(out), "--quiet", "--no-plot"]) == 0
    run_scenario(sc, RunOptions(out_dir=full, plot=False))
    with h5py.File(out / "timeseries.h5") as a, h5py.File(full / "timeseries.h5") as b:
        for k in ("t_s", "lengths", "points"):
            np.testing.assert_array_equal(a["surface"][k][()], b["surface"][k][()], err_msg=k)
    tr = read_truth(full)
    assert tr.surface_rate_Hz == pytest.approx(50.0) and tr.t_s[-1] == pytest.approx(doc["stop_time_s"])
    assert tr.attrs["roll_centre_depth_m"] == pytest.approx(1.25, abs=1e-6)  # the builtin FMU's
    assert main(["dataset", "export", str(full), "--out", str(tmp_path / "t")]) == 0
    again = read_truth(tmp_path / "t" / f"{doc['name']}.h5")
    np.testing.assert_array_equal(again.loads, tr.loads)
    with pytest.raises(TruthError, match="not a run directory"):
        read_truth(REPO / "scenarios")
