"""Sweeps: overrides and case validation, a 6-case sweep on a 2-worker LocalCluster (table,
plot, rerun skips everything), a failing case that does not stop the others."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.sweep import SweepError, expand_sweep, run_sweep
from cosim.sweep.spec import set_path
from tests.conftest import REPO

SMOKE_SWEEP = REPO / "scenarios" / "sweeps" / "smoke_sweep.yaml"
SMOKE = REPO / "scenarios" / "smoke.yaml"


def _sweep(tmp: Path, body: str) -> Path:
    p = tmp / "sweep.yaml"
    p.write_text(f"name: t\nbase: {SMOKE}\n" + body)
    return p


def test_set_path() -> None:
    d = {"tank": {"fill": 0.5}, "events": [{"when": {"value": 1}}]}
    set_path(d, "tank.fill", 0.7)
    set_path(d, "fluid.backend", "rigid")
    set_path(d, "events.0.when.value", 2)
    assert d["tank"]["fill"] == 0.7 and d["fluid"] == {"backend": "rigid"} and d["events"][0]["when"]["value"] == 2
    with pytest.raises(ValueError, match="tank.fill is a float"):
        set_path(d, "tank.fill.x", 1)
    with pytest.raises(ValueError, match="index"):
        set_path(d, "events.3.when", 1)


def test_bad_axes_are_reported_with_field_paths(tmp_path: Path) -> None:
    p = _sweep(tmp_path, "axes:\n  tank.fill: [0.5, 1.5]\n  tank.fil: [1]\n")
    with pytest.raises(SweepError) as err:
        expand_sweep(p)
    text = str(err.value)
    assert "case 1 (tank.fill=1.5, tank.fil=1): tank.fill:" in text
    assert "tank.fil: unknown key" in text
    p = _sweep(tmp_path, "axes:\n  tank.fill: [0.5, 0.50]\n")
    with pytest.raises(SweepError, match="same resolved scenario as case 0"):
        expand_sweep(p)
    p = _sweep(tmp_path, "axes: {tank.fill: [0.5]}\ncases: [{tank.fill: 0.5}]\n")
    with pytest.raises(SweepError, match="exactly one of axes"):
        expand_sweep(p)
    assert main(["sweep", str(p)]) == 2


def test_smoke_sweep_on_two_workers_then_rerun_runs_nothing(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    res = run_sweep(SMOKE_SWEEP, out, n_workers=2, progress=False)
    assert (res.n_ran, res.n_skipped, res.failed) == (6, 0, [])
    rows = list(csv.DictReader(res.table.open()))  # type: ignore[union-attr]
    assert len(rows) == 6
    assert {(r["tank.fill"], r["manoeuvre.offset_m"]) for r in rows} == \
        {(f, o) for f in ("0.3", "0.5", "0.7") for o in ("2.5", "3.5")}
    assert all(r["status"] == "complete" and float(r["peak_LTR_trailer"]) > 0 for r in rows)
    assert res.plot is not None and res.plot.stat().st_size > 10_000
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(r["hash"] for r in rows)
    page = (out / "report.html").read_text()  # the sweep's own page: table, plot, a link to each case's page
    assert "6 cases" in page and "src='data:image/png;base64," in page
    assert all(f"href='{r['hash']}/report.html'" in page and (out / r["hash"] / "report.html").exists() for r in rows)
    again = run_sweep(SMOKE_SWEEP, out, n_workers=2, progress=False)
    assert (again.n_ran, again.n_skipped) == (0, 6)
    assert [r["peak_LTR_trailer"] for r in again.rows] == [float(r["peak_LTR_trailer"]) for r in rows]


def test_failed_case_is_reported_and_others_finish(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    p = _sweep(tmp_path, "set: {stop_time_s: 2.0, expect: {}, fluid: {backend: rigid}}\n"
                         "cases:\n  - {tank.fill: 0.5}\n  - {outputs.signals: [time_s, no_such_signal]}\n")
    code = main(["sweep", str(p), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet", "--no-plot"])
    assert code == 1
    rows = list(csv.DictReader((tmp_path / "out" / "summary.csv").open()))
    assert [r["status"] for r in rows] == ["complete", "failed"]
    assert "no_such_signal" in rows[1]["error"]
    assert "case 1" in capsys.readouterr().err


def test_an_interrupted_case_continues_from_its_checkpoint(tmp_path: Path) -> None:
    """A case whose run was cut short (a killed worker) resumes from its checkpoint when the
    sweep runs again, and ends with the results of an uninterrupted case."""
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import parse_scenario
    from cosim.sweep.runner import expand_sweep

    p = _sweep(tmp_path, "set: {stop_time_s: 3.0, expect: {}, fluid: {backend: dmtp}}\ncases:\n  - {tank.fill: 0.5}\n")
    _, (case,), scenario_dir = expand_sweep(p)
    out = tmp_path / "out"

    def cut(t: float, stop: float, wall: float) -> None:
        if t >= 2.33:
            raise KeyboardInterrupt

    first = run_loaded(parse_scenario(case.text), case.text, scenario_dir,
                       RunOptions(out_dir=out / case.hash, plot=False, progress=cut))
    assert first.status == "incomplete" and (out / case.hash / "checkpoint.snap").exists()
    res = run_sweep(p, out, n_workers=1, progress=False, plot=False)
    assert res.rows[0]["status"] == "complete"
    ref = run_loaded(parse_scenario(case.text), case.text, scenario_dir,
                     RunOptions(out_dir=tmp_path / "ref", plot=False))
    assert res.rows[0]["peak_LTR_trailer"] == ref.metrics["peak_LTR_trailer"]
    run = json.loads((out / case.hash / "run.json").read_text())
    assert run["status"] == "complete" and not (out / case.hash / "checkpoint.snap").exists()
    assert run["resumed_from_s"] == pytest.approx(2.0)  # the last checkpoint (every 1 s) before the cut
