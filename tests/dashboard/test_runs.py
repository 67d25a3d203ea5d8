"""What the dashboard reads from run directories: decimation that keeps every peak, full
resolution on zoom, the tank cross-section holding the fill, downloads limited to result files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cosim.dashboard.runs import DOWNLOADS, RunDataError, RunDir, decimate, find_sweeps, sweep_table
from tests.conftest import REPO


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory: pytest.TempPathFactory) -> RunDir:
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import load_scenario

    path = REPO / "scenarios" / "smoke.yaml"
    out = tmp_path_factory.mktemp("smoke")
    run_loaded(load_scenario(path), path.read_text(), path.parent, RunOptions(out_dir=out, plot=False))
    return RunDir(out)


def test_decimation_keeps_every_extreme_of_every_signal() -> None:
    rng = np.random.default_rng(0)
    n = 100_000
    x = np.cumsum(rng.normal(size=(3, n)), axis=1)
    x[1, 54_321] = 1e6  # a one-sample spike
    x[2, 777] = np.nan
    idx = decimate(x, 2000)
    assert idx.size <= 2000 + 8 and np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] == n - 1
    assert 54_321 in idx
    edges = np.linspace(0, n, (2000 // 7) + 1).astype(int)
    for row in x:  # in every bucket the kept samples span the bucket's range
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            seg, kept = row[a:b], row[idx[(idx >= a) & (idx < b)]]
            assert np.nanmax(kept) == np.nanmax(seg) and np.nanmin(kept) == np.nanmin(seg)
    assert np.array_equal(decimate(x[:, :500], 2000), np.arange(500))  # few enough: all


def test_series_is_decimated_for_the_view_and_full_when_zoomed(smoke_run: RunDir) -> None:
    whole = smoke_run.series(["liquid_Mx_Nm", "LTR_trailer"], points=100)
    assert whole["decimated"] and len(whole["t"]) <= 100 + 8 and whole["n_total"] == 601
    peak = max(abs(v) for v in whole["series"]["liquid_Mx_Nm"])
    metrics = json.loads((smoke_run.path / "metrics.json").read_text())
    assert peak == pytest.approx(metrics["peak_liquid_Mx_Nm"], rel=1e-12)  # the peak survives
    zoom = smoke_run.series(["liquid_Mx_Nm"], t0=2.0, t1=3.0, points=200)
    assert not zoom["decimated"] and zoom["t"][0] <= 2.0 and zoom["t"][-1] >= 3.0
    assert np.allclose(np.diff(zoom["t"]), 0.01)  # every sample of the range
    with pytest.raises(RunDataError, match="no signal"):
        smoke_run.series(["no_such_signal"])


def test_animation_surface_holds_the_fill(smoke_run: RunDir) -> None:
    from cosim.physics.tank import EllipticalTank

    a = smoke_run.animation()
    assert a["fps"] == 25.0 and len(a["t"]) == 151 and a["tank"] == {"a_m": 1.24, "b_m": 0.9, "fill": 0.5}
    tank = EllipticalTank(a_m=1.24, b_m=0.9)
    k = int(np.argmax(np.abs(a["theta_rad"])))
    th, off = a["theta_rad"][k], a["offset_m"][k]
    assert abs(th) > math.radians(5.0)
    # the liquid below the drawn line -sin(th) y + cos(th) z = off covers the fill's area
    y, z = np.meshgrid(np.linspace(-1.24, 1.24, 1500), np.linspace(-0.9, 0.9, 1100))
    inside = (y / 1.24) ** 2 + (z / 0.9) ** 2 <= 1.0
    liquid = inside & (-math.sin(th) * y + math.cos(th) * z <= off)
    assert liquid.sum() / inside.sum() == pytest.approx(0.5, abs=2e-3)
    assert tank.surface_offset_m(0.5, th) == pytest.approx(off)


def test_only_result_files_are_served(smoke_run: RunDir) -> None:
    summary = smoke_run.summary()
    names = {f["name"] for f in summary["files"]}
    assert {"timeseries.csv", "timeseries.h5", "metrics.json", "run.json"} <= names <= set(DOWNLOADS)
    assert summary["status"] == "complete" and summary["expectations"] and summary["tank"]["fill"] == 0.5
    assert any(s["name"] == "liquid_Mx_Nm" and s["unit"] == "N m" for s in summary["signals"])
    assert smoke_run.file_path("metrics.json").is_file()
    for bad in ("../token", "checkpoint.snap", "/etc/passwd", "timeseries.h5/../../x"):
        with pytest.raises(RunDataError):
            smoke_run.file_path(bad)


def test_sweeps_are_found_and_link_their_cases(tmp_path) -> None:
    sw = tmp_path / "studies" / "fill_sweep"
    (sw / "abc123").mkdir(parents=True)
    (sw / "summary.json").write_text(json.dumps([{"case": 0, "hash": "abc123", "status": "complete", "x": float("nan")},
                                                 {"case": 1, "hash": "../../etc", "status": "failed"}]))
    (tmp_path / "other").mkdir()
    found = find_sweeps(tmp_path)
    assert found == {"fill_sweep": sw}
    t = sweep_table(sw)
    assert [r["run"] for r in t["rows"]] == ["sweep~fill_sweep~abc123", None] and t["rows"][0]["x"] is None


def test_animation_shows_the_recorded_free_surface(tmp_path) -> None:
    """With ``outputs.surface_rate_Hz`` the run keeps the free surface; the animation sends, per
    frame, the recorded polyline nearest in time (thinned, wall to wall, level at rest)."""
    from cosim.api import RunOptions, run_loaded
    from cosim.config.scenario import parse_scenario
    from cosim.dashboard.runs import SURFACE_POINTS
    from cosim.physics.tank import EllipticalTank

    text = (REPO / "scenarios" / "smoke.yaml").read_text() + "\noutputs:\n  surface_rate_Hz: 50\n"
    if "\noutputs:" in (REPO / "scenarios" / "smoke.yaml").read_text():
        pytest.skip("smoke.yaml has its own outputs section")
    run_loaded(parse_scenario(text, "smoke+surface"), text, REPO / "scenarios",
               RunOptions(out_dir=tmp_path, plot=False))
    a = RunDir(tmp_path).animation()
    assert len(a["surface"]) == len(a["t"]) == 151
    tank = EllipticalTank(a_m=1.24, b_m=0.9)
    first = np.array(a["surface"][0]).reshape(-1, 2)
    assert 2 <= first.shape[0] <= SURFACE_POINTS
    assert np.allclose(first[:, 1], tank.surface_offset_m(0.5, 0.0), atol=1e-3)  # level at rest
    for poly in a["surface"][::10]:
        y, z = np.array(poly).reshape(-1, 2).T
        assert np.all(np.diff(y) > 0)
        for yy, zz in ((y[0], z[0]), (y[-1], z[-1])):  # its ends on the wall
            assert (yy / 1.24) ** 2 + (zz / 0.9) ** 2 == pytest.approx(1.0, abs=0.03)
    moving = np.array(a["surface"][100]).reshape(-1, 2)
    assert np.ptp(moving[:, 1]) > 0.05  # the liquid moves in the lane change
