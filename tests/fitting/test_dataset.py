"""Dataset specs, generation (resume, failures) and the HDF5 store."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cosim.dataset.generate import generate_dataset
from cosim.dataset.spec import (
    DatasetSpecError,
    expand_cases,
    load_dataset_spec,
    parse_dataset_spec,
)
from cosim.dataset.store import DatasetError, load_dataset
from cosim.pendulum.defaults import default_params
from cosim.pendulum.models import make_model
from tests.conftest import REPO
from tests.fitting.conftest import write_spec

SMALL = """
name: small
tank: {a_m: 0.62, b_m: 0.45, length_m: 2.0}
fills: [0.4, 0.6]
rate_Hz: 100
excitation:
  - {type: step, amplitudes_mps2: [1, 2], duration_s: 2}
  - {type: sine, amplitudes_mps2: [1], periods_s: [1.5], duration_s: 2, min_periods: 2}
fluid: {backend: sp}
"""


def test_shipped_specs_expand_to_the_seeds_matrices() -> None:
    no1 = expand_cases(load_dataset_spec(REPO / "data" / "no1_step.yaml"))
    no2 = expand_cases(load_dataset_spec(REPO / "data" / "no2_sine.yaml"))
    assert len(no1) == 30 and len(no2) == 150
    assert {c.fill for c in no1} == {0.25, 0.40, 0.50, 0.60, 0.75, 0.90}
    assert {(c.amplitude_mps2, c.period_s) for c in no2} == {(a, T) for a in (1, 2, 3, 4, 5) for T in (10, 8, 6, 4, 2)}
    # a sine lasts 10 s or two periods, whichever is longer
    assert {c.period_s: c.duration_s for c in no2} == {10: 20.0, 8: 16.0, 6: 12.0, 4: 10.0, 2: 10.0}
    assert len({c.name for c in no1 + no2}) == 180


def test_case_kinematics() -> None:
    spec = parse_dataset_spec(SMALL)
    cases = {c.name: c for c in expand_cases(spec)}
    step = cases["f40_step_a2"]
    u = step.kinematics()
    assert u.shape == (201, 5) and u[0, 0] == 0.0 and np.all(u[1:, 0] == 2.0) and np.all(u[:, 1:] == 0.0)
    sine = cases["f60_sine_a1_T1p5"]
    assert sine.duration_s == pytest.approx(3.0)
    t = sine.times()
    assert np.allclose(sine.kinematics()[:, 0], np.sin(2 * math.pi * t / 1.5))


@pytest.mark.parametrize("edit, where, what", [
    ("fills: [0.4, 1.2]", "fills", "outside 0 < fill < 1"),
    ("rate_Hz: 0", "rate_Hz", "greater than or equal to 1"),
    ("fluid: {backend: nosuch}", "fluid.backend", "allowed"),
    ("fluid: {backend: sp, internal_step_s: 5}", "fluid.internal_step_s", "less than or equal"),
    ("bogus: 1", "bogus", "unknown key"),
])
def test_bad_spec_names_line_field_and_range(tmp_path: Path, edit: str, where: str, what: str) -> None:
    key = edit.split(":")[0]
    lines = [ln for ln in SMALL.strip().splitlines() if not ln.startswith(key + ":")]
    text = "\n".join(lines + [edit]) + "\n"
    p = write_spec(tmp_path / "bad.yaml", text)
    with pytest.raises(DatasetSpecError) as e:
        load_dataset_spec(p)
    msg = str(e.value)
    assert f"{p}:{len(lines) + 1}: {where}" in msg and what in msg


def test_sine_without_periods_is_an_error() -> None:
    with pytest.raises(DatasetSpecError, match=r"excitation.0.*periods_s"):
        parse_dataset_spec(SMALL.replace("{type: step, amplitudes_mps2: [1, 2], duration_s: 2}",
                                         "{type: sine, amplitudes_mps2: [1]}"))


def test_generate_store_and_resume(tmp_path: Path) -> None:
    spec = write_spec(tmp_path / "small.yaml", SMALL)
    out = tmp_path / "small.h5"
    res = generate_dataset(spec, out, n_workers=1, progress=False)
    assert res.complete and res.n_ran == 6 and res.n_skipped == 0
    ds = load_dataset(out)
    assert ds.meta["status"] == "complete" and len(ds.cases) == 6 and ds.fills == [0.4, 0.6]
    assert ds.fluid["backend"] == "sp" and "spec_yaml" in ds.meta and ds.meta["versions"]["numpy"]
    c = ds.case("f40_step_a2")
    m = ds.tank.liquid_mass_kg(0.4)
    # at rest: Fz is minus the weight; then exactly what the SP model gives for the same inputs
    assert c.loads[0] == pytest.approx([0.0, -m * ds.tank.g_mps2, 0.0], abs=1e-6 * m)
    model = make_model("sp", ds.tank, 0.4, default_params("sp", ds.tank, 0.4))
    x = model.rest_state()
    for k in range(10):
        x = model.step(x, c.u[k], 0.01, c.u[k + 1], nsub=10)
    assert c.loads[10] == pytest.approx(model.loads(x, c.u[10]), rel=1e-9, abs=1e-9 * m)
    assert c.t_s.size == c.u.shape[0] == c.loads.shape[0] == c.surface_angle_rad.size == 201
    # a second run keeps every finished case
    again = generate_dataset(spec, out, n_workers=1, progress=False)
    assert again.n_ran == 0 and again.n_skipped == 6
    assert np.array_equal(load_dataset(out).case("f40_step_a2").loads, c.loads)
    # changing the fluid settings re-runs every case (content-addressed parts)
    spec.write_text(SMALL.replace("{backend: sp}", "{backend: sp, damping_scale: 2.0}"))
    third = generate_dataset(spec, out, n_workers=1, progress=False)
    assert third.n_ran == 6


def test_failed_case_keeps_the_others_and_says_how_to_resume(tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    from cosim.dataset import spec as spec_mod

    real = spec_mod.CaseDef.kinematics

    def broken(self):  # type: ignore[no-untyped-def]
        u = real(self)
        if self.name == "f60_step_a1":
            u[5, 0] = np.nan
        return u

    monkeypatch.setattr(spec_mod.CaseDef, "kinematics", broken)
    spec = write_spec(tmp_path / "small.yaml", SMALL)
    out = tmp_path / "small.h5"
    res = generate_dataset(spec, out, n_workers=1, progress=False)
    assert [f["case"] for f in res.failed] == ["f60_step_a1"]
    assert "non-finite loads" in res.failed[0]["error"]
    ds = load_dataset(out)
    assert ds.meta["status"] == "incomplete" and len(ds.cases) == 5
    assert "dataset generate" in ds.meta["resume"]
    monkeypatch.setattr(spec_mod.CaseDef, "kinematics", real)
    res2 = generate_dataset(spec, out, n_workers=1, progress=False)
    assert res2.n_ran == 1 and res2.complete and load_dataset(out).meta["status"] == "complete"


def test_generate_on_dask_workers(tmp_path: Path) -> None:
    spec = write_spec(tmp_path / "small.yaml", SMALL)
    res = generate_dataset(spec, tmp_path / "d.h5", n_workers=2, progress=False)
    assert res.complete and res.n_ran == 6
    inline = generate_dataset(spec, tmp_path / "i.h5", n_workers=1, progress=False)
    a, b = load_dataset(tmp_path / "d.h5"), load_dataset(tmp_path / "i.h5")
    assert inline.n_ran == 6
    for ca in a.cases:
        assert np.array_equal(ca.loads, b.case(ca.name).loads)


def test_load_dataset_errors(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no such dataset file"):
        load_dataset(tmp_path / "nope.h5")
    (tmp_path / "x.h5").write_text("not hdf5")
    with pytest.raises(DatasetError, match="not an HDF5 file"):
        load_dataset(tmp_path / "x.h5")


def test_cli_dataset_dry_run_and_bad_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from cosim.cli import main

    spec = write_spec(tmp_path / "small.yaml", SMALL)
    assert main(["dataset", "generate", str(spec), "--out", str(tmp_path / "s.h5"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "f40_step_a1" in out and "6 cases" in out
    bad = write_spec(tmp_path / "bad.yaml", SMALL.replace("fills: [0.4, 0.6]", "fills: []"))
    assert main(["dataset", "generate", str(bad)]) == 2
    assert f"{bad}:" in capsys.readouterr().err
