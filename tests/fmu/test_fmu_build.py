"""Build output: FMU layout, fmpy validation, CLI contract, cache, rebuild from sources/."""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.build import build_platform_binary
from fmpy.validation import validate_fmu

from cosim.fmu import build as fmu_build
from cosim.fmu.variables import value_references, variables


@pytest.mark.parametrize("name", ["truck_fmu", "noop_fmu"])
def test_fmpy_validate_reports_no_problems(name: str, request: pytest.FixtureRequest) -> None:
    assert validate_fmu(str(request.getfixturevalue(name))) == []


def test_fmu_holds_binary_and_complete_sources(truck_fmu: Path) -> None:
    names = set(zipfile.ZipFile(truck_fmu).namelist())
    assert "modelDescription.xml" in names
    assert "binaries/linux64/TractorSemitrailer.so" in names
    for f in ["fmi2_glue.c", "tractor_semitrailer.c", "model.h", "model_vars.h", "fmi2Functions.h",
              "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"]:
        assert f"sources/{f}" in names
    assert "sources/buildDescription.xml" not in names  # FMI 3.0's: an FMI 2.0 FMU lists <SourceFiles>
    doc = zipfile.ZipFile(truck_fmu).read("documentation/index.html").decode()
    assert "<td><code>trailer_roll_rad</code></td>" in doc and "Yaw-roll" in doc


def test_model_description_declares_units_with_base_units_and_authorship(truck_fmu: Path) -> None:
    import math

    md = read_model_description(str(truck_fmu))
    assert md.author and md.version and md.license == "MIT" and md.copyright
    assert md.generationTool.startswith("slosh-cosim") and md.generationDateAndTime.endswith("Z")
    units = {u.name: u for u in md.unitDefinitions}
    used = {v.unit for v in md.modelVariables if v.type == "Real" and v.unit}
    assert used <= set(units)
    n = units["N.m"].baseUnit
    assert (n.kg, n.m, n.s) == (1, 2, -2)
    assert units["rad/s"].baseUnit.rad == 1 and units["rad/s"].baseUnit.s == -1
    deg = {d.name: d.factor for d in units["rad"].displayUnits}
    assert math.isclose(deg["deg"], 180.0 / math.pi)
    assert {d.name: d.factor for d in units["m/s"].displayUnits} == {"km/h": 3.6}
    roll = next(v for v in md.modelVariables if v.name == "trailer_roll_rad")
    assert roll.unit == "rad" and roll.displayUnit == "deg"


def test_model_description_matches_the_variable_table(truck_fmu: Path) -> None:
    md = read_model_description(str(truck_fmu))
    refs = value_references("TractorSemitrailer")
    table = {v.name: v for v in variables("TractorSemitrailer")}
    assert {v.name for v in md.modelVariables} == set(table)
    for v in md.modelVariables:
        assert v.valueReference == refs[v.name]
        assert v.causality == table[v.name].causality
        if v.type == "Real" and table[v.name].unit:
            assert v.unit == table[v.name].unit


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's source build drives CMake")
def test_binary_rebuilds_from_the_sources_inside_the_fmu(truck_fmu: Path, tmp_path: Path) -> None:
    """Drop the binary, rebuild it from sources/ with fmpy's CMake driver (what another platform
    would do) and check the rebuilt FMU simulates the same trajectory."""
    unzipdir = tmp_path / "unzipped"
    with zipfile.ZipFile(truck_fmu) as zf:
        zf.extractall(unzipdir)
    shutil.rmtree(unzipdir / "binaries")
    build_platform_binary(unzipdir.resolve(), build_dir=None)
    assert (unzipdir / "binaries" / "linux64" / "TractorSemitrailer.so").is_file()
    kwargs = dict(stop_time=3.0, step_size=0.01, output=["trailer_roll_rad", "front_axle_y_m"],
                  start_values={"steering_wheel_angle_rad": 0.3})
    rebuilt = simulate_fmu(str(unzipdir.resolve()), **kwargs)
    original = simulate_fmu(str(truck_fmu), **kwargs)
    assert abs(original["trailer_roll_rad"][-1]) > 1e-3
    np.testing.assert_allclose(rebuilt["trailer_roll_rad"], original["trailer_roll_rad"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rebuilt["front_axle_y_m"], original["front_axle_y_m"], rtol=1e-12, atol=1e-12)


def test_cli_prints_the_fmu_path_as_last_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "cosim.fmu.build", "--model", "Noop", "--out", str(tmp_path)],
                          check=True, capture_output=True, text=True)
    last = proc.stdout.strip().splitlines()[-1]
    assert Path(last) == (tmp_path / "Noop.fmu").resolve()
    assert Path(last).is_file()


def test_ensure_fmu_builds_once_and_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("SLOSH_COSIM_CACHE", str(tmp_path))
    first = fmu_build.ensure_fmu("Noop")
    assert "building Noop.fmu (first use)" in capsys.readouterr().err
    assert first.parent == tmp_path / "fmu" / fmu_build.sources_hash("Noop")
    second = fmu_build.ensure_fmu("Noop")
    assert second == first
    assert capsys.readouterr().err == ""


def test_unknown_model_is_rejected() -> None:
    with pytest.raises(ValueError, match="unknown model"):
        fmu_build.build_fmu("NoSuchModel")
