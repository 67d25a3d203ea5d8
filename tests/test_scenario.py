"""Scenario schema: shipped files validate, round trip, JSON Schema, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from cosim.config.scenario import ScenarioError, dump_scenario, json_schema, load_scenario, parse_scenario
from tests.conftest import REPO

SHIPPED = sorted((REPO / "scenarios").glob("*.yaml"))


def test_every_required_scenario_is_shipped() -> None:
    names = {p.stem for p in SHIPPED}
    assert {"cdlc_70kmh", "dlc", "slc", "step_steer", "steady_turn", "smoke"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_validate_and_round_trip(path: Path) -> None:
    sc = load_scenario(path)
    again = parse_scenario(dump_scenario(sc), "resolved.yaml")
    assert again == sc


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_satisfy_the_exported_json_schema(path: Path) -> None:
    schema = json_schema()
    jsonschema.validate(yaml.safe_load(path.read_text()), schema)


def test_json_schema_rejects_unknown_keys() -> None:
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"name": "x", "stop_time_s": 1.0, "colour": "red"}, json_schema())


@pytest.mark.parametrize("fluid,ok", [
    ({"frequency_scale": 1.05}, True),  # the default backend's own option
    ({"backend": "openfoam", "cell_size_m": 0.04, "write_interval_s": 0.5}, True),
    ({"backend": "external-zmq", "launch": False, "endpoint": "tcp://127.0.0.1:5555"}, True),
    ({"backend": "sp", "stiffness": 3}, False),  # not an option of sp
    ({"backend": "openfoam", "cell_size_m": "big"}, False),
    ({"backend": "openfoam", "cell_size_m": 0.9}, False),  # above its maximum
    ({"backend": "star-ccm"}, False),
])
def test_json_schema_carries_every_backends_options(fluid: dict, ok: bool) -> None:
    doc = {"name": "x", "stop_time_s": 1.0, "fluid": fluid}
    if ok:
        jsonschema.validate(doc, json_schema())
        parse_scenario(yaml.safe_dump(doc))  # the loader agrees
    else:
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(doc, json_schema())


def test_list_shows_a_backends_options(capsys: pytest.CaptureFixture[str]) -> None:
    from cosim.cli import EXIT_BAD_INPUT, EXIT_OK, main

    assert main(["list", "--backend", "openfoam"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "cell_size_m: number, default 0.02, > 0.0, <= 0.5" in out and "square cell size" in out
    assert main(["list", "--backend", "star-ccm"]) == EXIT_BAD_INPUT
    assert "allowed: ['dmtp'" in capsys.readouterr().err


BASE = "name: bad\nstop_time_s: 5.0\n"

# (scenario text, expected line, expected field path, fragment of the message)
MALFORMED: list[tuple[str, int | None, str, str]] = [
    ("stop_time_s: 5.0\n", None, "name", "required field is missing"),
    ("name: bad\n", None, "stop_time_s", "required field is missing"),
    (BASE + "colour: red\n", 3, "colour", "unknown key; allowed: coupling, description"),
    (BASE + "tank:\n  fill: 1.2\n", 4, "tank.fill", "less than 1"),
    (BASE + "tank:\n  fill: 0\n", 4, "tank.fill", "greater than 0"),
    (BASE + "tank:\n  a_m: -1.24\n", 4, "tank.a_m", "greater than 0"),
    (BASE + "tank:\n  liquid:\n    density_kgpm3: 0\n", 5, "tank.liquid.density_kgpm3", "greater than 0"),
    (BASE + "tank:\n  fil: 0.5\n", 4, "tank.fil", "unknown key; allowed: a_m, b_m, fill"),
    (BASE + "coupling:\n  mode: semi\n", 4, "coupling.mode", "'explicit', 'added-mass' or 'implicit'"),
    (BASE + "coupling:\n  macro_step_s: 0.3\n", 4, "coupling.macro_step_s", "less than or equal to 0.1"),
    (BASE + "coupling:\n  macro_step_s: 0.003\n", 2, "stop_time_s", "whole number of macro steps"),
    (BASE + "coupling:\n  order: random\n", 4, "coupling.order", "'gauss-seidel' or 'jacobi'"),
    (BASE + "coupling:\n  fluid_every: 0\n", 4, "coupling.fluid_every", "greater than or equal to 1"),
    (BASE + "coupling:\n  implicit:\n    max_iterations: 0\n", 5, "coupling.implicit.max_iterations",
     "greater than or equal to 1"),
    (BASE + "fluid:\n  backend: star-ccm\n", 4, "fluid.backend", "allowed: ['dmtp'"),
    (BASE + "fluid:\n  backend: dmtp\n  internal_step_s: -1\n", 5, "fluid.internal_step_s", "greater than 0"),
    (BASE + "fluid:\n  backend: sp\n  stiffness: 3\n", 5, "fluid.stiffness",
     "unknown key; allowed for backend 'sp': backend, damping_scale, frequency_scale, internal_step_s, params, "
     "params_file"),
    (BASE + "manoeuvre:\n  type: figure8\n", 4, "manoeuvre.type", "tag 'figure8'"),
    (BASE + "manoeuvre:\n  type: cdlc\n  offset_m: 0\n", 5, "manoeuvre.offset_m", "greater than 0"),
    (BASE + "manoeuvre:\n  type: slc\n  gap_m: 100\n", 5, "manoeuvre.gap_m", "unknown key; allowed: change_length_m"),
    (BASE + "manoeuvre:\n  type: dlc\n  shape: square\n", 5, "manoeuvre.shape",
     "'cosine', 'quintic', 'sine' or 'linear'"),
    # options that must agree with the macro step or the tank: refused before t = 0, not at start()
    (BASE + "fluid:\n  backend: dmtp\n  internal_step_s: 0.003\n", 5, "fluid.internal_step_s",
     "divides the macro step 0.01 s"),
    (BASE + "fluid:\n  backend: openfoam\n  cell_size_m: 0.5\n", 5, "fluid.cell_size_m",
     "<= 0.18 m (at least 5 cells per semi-axis"),
    (BASE + "fluid:\n  backend: openfoam\n  write_interval_s: 0.015\n", 5, "fluid.write_interval_s",
     "a whole multiple of the macro step 0.01 s"),
    (BASE + "manoeuvre:\n  type: steady_turn\n  radius_m: 2\n", 5, "manoeuvre.radius_m", "greater than or equal to 10"),
    (BASE + "manoeuvre:\n  type: cdlc\n  speed_profile: [[0, 60], [0, 70]]\n", 5, "manoeuvre.speed_profile",
     "strictly increasing times"),
    (BASE + "manoeuvre:\n  type: cdlc\n  speed_kmh: fast\n", 5, "manoeuvre.speed_kmh", "valid number"),
    (BASE + "outputs:\n  rate_Hz: 30\n", 4, "outputs.rate_Hz", "must divide the macro rate"),
    (BASE + "observer:\n  run:\n    - name: kalman\n", 5, "observer.run.0.name", "got 'kalman'; allowed: ['modal-kf'"),
    (BASE + "observer:\n  rate_Hz: 30\n  run: [{name: open-loop-sp}]\n", 4, "observer.rate_Hz", "must divide"),
    (BASE + "expect:\n  max_path_eror_m: {max: 1}\n", 4, "expect.max_path_eror_m", "did you mean max_path_error_m"),
    (BASE + "expect:\n  sensing_rms_error_deg: {max: 1}\n", 4, "expect.sensing_rms_error_deg",
     "not a metric of this scenario's run"),  # no sensing section
    (BASE + "events:\n  - when: {signal: trailer_rol_rad, op: '>', value: 0.1}\n", 4, "events.0.when.signal",
     "did you mean trailer_roll_rad"),
    # what the stages would refuse when built, found before t = 0
    (BASE + "fluid: {backend: openfoam}\ncoupling: {mode: implicit}\n", 4, "coupling.mode",
     "gives no checkpoint / restore"),
    (BASE + "fluid:\n  backend: dmtp\n  params: {c1_1ps: -5}\n", 5, "fluid.params.c1_1ps", "0 <= c1_1ps <= 50"),
    (BASE + "fluid:\n  backend: dmtp\n  params: {bogus: 1}\n", 5, "fluid.params.bogus", "fields of dmtp"),
    (BASE + "fluid:\n  backend: dmtp\n  params: {ap_m: 5.0}\n", 5, "fluid.params.ap_m", "<= tank a_m"),
    (BASE + "observer:\n  model_params: {dmtp: {bogus: 1}}\n  run: [{name: ukf-dmtp-full}]\n", 4,
     "observer.model_params.dmtp.bogus", "fields of dmtp"),
    (BASE + "observer:\n  run:\n    - name: ukf-dmtp-full\n      options: {nsub: 0}\n", 6, "observer.run.0.options",
     "nsub"),
    (BASE + "observer:\n  run:\n    - name: ukf-dmtp-full\n      options: {kappa: -5}\n", 6, "observer.run.0.options",
     "-4 < kappa (N + kappa > 0 for the 4-state filter)"),
    (BASE + "observer:\n  run:\n    - name: ukf-dmtp-full\n      options: {q: [0.1]}\n", 6, "observer.run.0.options",
     "one per DOF of dmtp (2)"),
    (BASE + "observer:\n  run:\n    - name: modal-kf\n      options: {imu: {bogus: 1}}\n", 6,
     "observer.run.0.options.imu.bogus", "options of"),
    (BASE + "outputs:\n  formats: [csv, feather]\n", 4, "outputs.formats.1", "'csv', 'hdf5' or 'parquet'"),
    (BASE + "events:\n  - when: {signal: LTR_trailer, op: '=>', value: 0.8}\n", 4, "events.0.when.op", "'>', '>='"),
    (BASE + "events:\n  - when: {signal: LTR_trailer, op: '>', value: 0.8}\n    do: explode\n", 5, "events.0.do",
     "'start_manoeuvre', 'stop' or 'mark'"),
    (BASE + "gates:\n  - {x_m: 10, y_min_m: 2, y_max_m: 1}\n", 4, "gates.0", "y_max_m must be greater than y_min_m"),
    (BASE + "expect:\n  peak_LTR_trailer: {}\n", 4, "expect.peak_LTR_trailer", "give min, max or both"),
    (BASE + "driver:\n  preview_time_s: 0\n", 4, "driver.preview_time_s", "greater than 0"),
    (BASE + "vehicle:\n  parameters: {payload_mass_kg: heavy}\n", 4, "vehicle.parameters.payload_mass_kg", "valid"),
    (BASE + "observer:\n  rate_Hz: 100\n", None, "observer.run", "required field is missing"),
    (BASE + "sensing:\n  colour: red\n", 4, "sensing.colour", "unknown key; allowed: board_l_m"),
    ("name: bad\nstop_time_s: [5\n", 3, "(yaml)", "expected"),
    ("- just\n- a list\n", 1, "(top level)", "a scenario is a mapping"),
]


@pytest.mark.parametrize("text,line,field,fragment", MALFORMED,
                         ids=[m[2] + ":" + str(i) for i, m in enumerate(MALFORMED)])
def test_malformed_scenarios_give_file_line_field_and_reason(tmp_path: Path, text: str, line: int | None,
                                                             field: str, fragment: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    problems = err.value.problems
    hits = [p for p in problems if p[1] == field]
    assert hits, f"no problem reported for {field}: {problems}"
    got_line, _, msg = hits[0]
    if line is not None:
        assert got_line == line, (problems, str(err.value))
    assert fragment in msg, msg
    assert not msg.startswith("Value error"), msg  # pydantic's wrapping is not the user's business
    first = str(err.value).splitlines()[0]
    assert first.startswith(str(path) + ":")


def test_all_problems_are_reported_at_once(tmp_path: Path) -> None:
    path = tmp_path / "many.yaml"
    path.write_text(BASE + "tank:\n  fill: 2\ncoupling:\n  mode: x\nfluid:\n  backend: dmtp\n  zzz: 1\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    fields = {p[1] for p in err.value.problems}
    assert {"tank.fill", "coupling.mode", "fluid.zzz"} <= fields


def test_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.yaml")


def test_schema_is_json_and_documents_units() -> None:
    text = json.dumps(json_schema())
    assert "macro_step_s" in text and "coupling (macro) step [s]" in text


def test_parameter_files_are_checked_before_t0(tmp_path: Path) -> None:
    """A missing parameter file, one of another kind, one fitted at another fill: each is a
    ScenarioError at the field's line (exit 2), before anything runs or is written."""
    sc = tmp_path / "s.yaml"
    base = "name: pf\nstop_time_s: 1.0\ntank: {fill: 0.5}\nfluid:\n  backend: dmtp\n  params_file: %s\n"
    (tmp_path / "sp.yaml").write_text("kind: sp\nfill: 0.5\nparams: {m1_kg: 1000}\n")
    (tmp_path / "d70.yaml").write_text("kind: dmtp\nfill: 0.7\nparams: {m1_kg: 1000}\n")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    for name, why in (("missing.yaml", "no such file"), ("sp.yaml", "holds sp parameters"),
                      ("d70.yaml", "fitted at fill 0.7"), ("list.yaml", "not a mapping")):
        sc.write_text(base % name)
        with pytest.raises(ScenarioError, match=f"s.yaml:6: fluid.params_file: .*{why}"):
            load_scenario(sc)
    obs = ("name: pf\nstop_time_s: 1.0\nobserver:\n  model_params_files: {dmtp: sp.yaml}\n"
           "  run: [{name: open-loop-dmtp}]\n")
    sc.write_text(obs)
    with pytest.raises(ScenarioError, match="observer.model_params_files.dmtp: .*holds sp parameters"):
        load_scenario(sc)
