"""Any vehicle FMU through ``vehicle.variables``: the roles the coordinator needs, bound to
another FMU's names, units and signs (``cosim.vehicle.variable_map``).

The second FMU is ``TractorSemitrailerTS`` (``fmu/variables.py``): the project's model behind
TruckSim-like names, degrees, km/h, kN, mm, tonnes, accelerations in g and the tank's lateral
acceleration positive to the right, generated from the same variable table."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.fmu.variables import TRUCKSIM_RENAMES
from cosim.vehicle.variable_map import ROLES, FmuInterface, resolve
from tests.conftest import REPO

TS_MAP: dict[str, object] = {role: name for role, (name, _, _) in TRUCKSIM_RENAMES.items()}
TS_MAP["tank_ay_mps2"] = {"name": TRUCKSIM_RENAMES["tank_ay_mps2"][0], "sign": -1}  # positive right in the FMU
"""The map a user writes for that FMU (every role it names differently)."""


@pytest.fixture(scope="module")
def ts_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from cosim.fmu.build import ensure_fmu

    out = tmp_path_factory.mktemp("ts") / "trucksim_style.fmu"
    shutil.copy(ensure_fmu("TractorSemitrailerTS"), out)
    return out


def _scenario(folder: Path, fmu: Path, variables: dict, **edit: object) -> Path:
    doc = yaml.safe_load((REPO / "scenarios" / "cdlc_70kmh.yaml").read_text())
    doc["vehicle"] = {"fmu": fmu.name, "variables": variables}
    doc.update(edit)
    path = folder / "scenario.yaml"
    if fmu.parent != folder:
        shutil.copy(fmu, folder / fmu.name)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _validate(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cosim.cli", "validate", str(path)], capture_output=True, text=True)


def test_builtin_fmu_binds_every_role_to_itself_with_factor_one() -> None:
    roles, problems = resolve({}, FmuInterface.builtin())
    assert problems == {}
    assert set(roles.bound) == {r.name for r in ROLES}
    assert all(b.fmu_name == b.role and b.factor == 1.0 for b in roles.bound.values())


def test_units_convert_from_the_fmu_definitions_and_the_sign_flips(ts_fmu: Path) -> None:
    from fmpy import read_model_description

    roles, problems = resolve(TS_MAP, FmuInterface.of_model_description(read_model_description(str(ts_fmu))))
    assert problems == {}
    b = roles.bound
    assert b["steering_wheel_angle_rad"].factor == pytest.approx(math.pi / 180.0, rel=1e-15)
    assert b["target_speed_mps"].factor == pytest.approx(1 / 3.6, rel=1e-15)
    assert b["liquid_Mx_Nm"].factor == 1e3 and b["tank_centre_height_m"].factor == 1e-3
    assert b["payload_mass_kg"].factor == 1e3
    assert b["tank_ay_mps2"].factor == -9.80665 and b["tank_az_mps2"].factor == 9.80665


def test_cdlc_through_the_map_equals_the_builtin_fmu(ts_fmu: Path, tmp_path: Path, cdlc_runs: dict) -> None:
    """The shipped CDLC (added-mass coupling, DMTP liquid, sensing, six observers) on the other
    FMU through the map: every recorded signal and metric equal to the built-in FMU's run."""
    from cosim.api import RunOptions, run_scenario

    path = _scenario(tmp_path, ts_fmu, TS_MAP)
    res = run_scenario(path, RunOptions(out_dir=tmp_path / "run", plot=False))
    ref = cdlc_runs["dmtp"]
    assert res.status == "complete", res.message
    assert set(res.signals) == set(ref.signals)
    for name, want in ref.signals.items():
        got = res.signals[name]
        scale = max(1.0, float(np.nanmax(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale, err_msg=name)
    for key, want in ref.metrics.items():
        if key in ("wall_time_s", "real_time_factor") or want is None:
            continue
        assert res.metrics[key] == pytest.approx(want, rel=1e-9, abs=1e-9), key


def test_an_fmu_without_the_optional_roles_runs_and_leaves_their_metrics_out(ts_fmu: Path, tmp_path: Path) -> None:
    essentials = {r.name: TS_MAP[r.name] for r in ROLES if r.need == "always" and r.name in TS_MAP}
    essentials["axle2_x_m"] = {"value": 3.2}  # a constant the FMU does not expose, given in SI
    path = _scenario(tmp_path, ts_fmu, essentials, stop_time_s=2.0, coupling={"mode": "implicit"},
                     sensing=None, observer=None, expect={"max_path_error_m": {"max": 0.5}})
    from cosim.api import RunOptions, run_scenario

    res = run_scenario(path, RunOptions(out_dir=tmp_path / "run", plot=True))
    assert res.status == "complete", res.message
    assert all(ok for _, ok, _ in res.expectations)
    assert res.metrics["peak_LTR_tractor"] is None and res.metrics["rearward_amplification"] is None
    assert res.metrics["peak_ay_tank_mps2"] > 0.5  # tank kinematics converted from g (and signed)
    assert np.all(np.isnan(res.signals["wheel_lift"]))
    assert "Ay_1" in res.signals  # an output no role takes: recorded in the FMU's own name and unit
    assert (tmp_path / "run" / "plots" / "ltr.png").is_file()


def test_added_mass_without_payload_roles_is_refused_before_t0(ts_fmu: Path, tmp_path: Path) -> None:
    # the same FMU whose payload variables are something else (what an FMU without them looks
    # like to the map; the model description stays valid)
    stripped = tmp_path / "no_payload.fmu"
    with zipfile.ZipFile(ts_fmu) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                xml = data.decode()
                for i, r in enumerate(r for r in ROLES if r.need == "added-mass"):
                    xml = xml.replace(f'name="{TRUCKSIM_RENAMES[r.name][0]}"', f'name="spare{i}"')
                data = xml.encode()
            dst.writestr(item, data)
    sub = tmp_path / "s"
    sub.mkdir()
    variables = {k: v for k, v in TS_MAP.items() if not k.startswith("payload_") or k == "payload_yaw_inertia_kgm2"}
    r = _validate(_scenario(sub, stripped, variables))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "coupling.mode: added-mass needs the rigid-payload" in r.stderr and "payload_Fx_N" in r.stderr
    assert "coupling.mode: implicit" in r.stderr


def test_bad_maps_are_input_errors_naming_role_variable_and_unit(ts_fmu: Path, tmp_path: Path) -> None:
    variables = dict(TS_MAP)
    variables["trailer_roll_rad"] = "Roll_3"                       # no such variable
    variables["tank_ay_mps2"] = "Roll_2"                            # deg is not an acceleration
    variables["target_speed_mps"] = {"value": 20.0}                 # an input cannot be a constant
    variables["tractor_speed_mps"] = "StrAV_SW"                     # an input is not an output
    variables["tank_az_mps2"] = {"name": "Az_Tank", "unit": "furlong/fortnight"}
    del variables["front_axle_x_m"]                                 # needed, and not under its own name
    r = _validate(_scenario(tmp_path, ts_fmu, variables))
    err = r.stderr
    assert r.returncode == 2 and "Traceback" not in err
    assert "vehicle.variables.trailer_roll_rad: trucksim_style.fmu: no variable 'Roll_3'" in err
    assert "vehicle.variables.tank_ay_mps2" in err and "'Roll_2': unit 'deg'" in err and "not a m/s2" in err
    assert "vehicle.variables.target_speed_mps" in err and "is of kind input" in err
    assert "vehicle.variables.tractor_speed_mps" in err and "causality input" in err
    assert "furlong/fortnight" in err and "give `unit:` in the map" in err
    assert "vehicle.variables.front_axle_x_m" in err and "(the role is not mapped)" in err
    assert "vehicle.fmu: trucksim_style.fmu has inputs: StrAV_SW [deg]" in err  # the FMU's variables, listed
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("name: u\nstop_time_s: 1\nvehicle:\n  variables:\n    steer: StrAV_SW\n")
    r = _validate(unknown)
    assert r.returncode == 2 and "unknown role(s) ['steer']; allowed:" in r.stderr


def test_unit_tables_agree_with_the_fmu_codegen() -> None:
    """A unit named by an FMU without a definition is looked up in KNOWN_UNITS: the same
    factors as the project's own FMU declares for the units both know."""
    from cosim.fmu.codegen import UNIT_FACTORS, UNITS
    from cosim.vehicle.variable_map import KNOWN_UNITS

    for unit, (dims, _) in UNITS.items():
        if unit in KNOWN_UNITS:
            assert KNOWN_UNITS[unit] == (dims, UNIT_FACTORS.get(unit, 1.0)), unit


def test_the_second_fmu_is_a_valid_fmi2_fmu_with_its_units_defined(ts_fmu: Path) -> None:
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(ts_fmu)) == []
    md = read_model_description(str(ts_fmu))
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert units["deg"].rad == 1 and units["deg"].factor == pytest.approx(math.pi / 180.0, rel=1e-15)
    assert units["km/h"].m == 1 and units["km/h"].s == -1 and units["g"].factor == 9.80665
    vx0 = next(v for v in md.modelVariables if v.name == "Vx0")
    assert vx0.unit == "km/h" and float(vx0.start) == pytest.approx(72.0)  # start values in the interface's units


def test_event_signals_of_a_user_fmu_are_checked_before_t0(ts_fmu: Path, tmp_path: Path) -> None:
    """With a user's FMU the recorded names are known once it is read: a misspelt signal, or a
    wheel-lift event on an FMU that gives no wheel lift, is an input error, not a silent run."""
    essentials = {r.name: TS_MAP[r.name] for r in ROLES if r.need == "always" and r.name in TS_MAP}
    essentials["axle2_x_m"] = {"value": 3.2}
    events = [{"when": {"signal": "tank_ay_mps", "op": ">", "value": 2.0}, "do": "mark"},
              {"when": {"signal": "wheel_lift", "op": ">", "value": 0.5}, "do": "stop"},
              {"when": {"signal": "Ay_1", "op": ">", "value": 0.1}, "do": "mark"}]  # unmapped: its own name
    r = _validate(_scenario(tmp_path, ts_fmu, essentials, coupling={"mode": "implicit"}, events=events, expect={}))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert ("events.0.when.signal: 'tank_ay_mps' is not a signal of this scenario's run; "
            "did you mean tank_ay_mps2" in r.stderr)
    assert "events.1.when.signal: trucksim_style.fmu gives no wheel lift" in r.stderr
    assert "events.2" not in r.stderr
