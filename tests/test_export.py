"""Results where engineers analyse them: Parquet beside CSV/HDF5 (units in the schema), the
export command, and the self-contained HTML report."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from cosim.api import RunOptions, run_loaded
from cosim.cli import EXIT_BAD_INPUT, EXIT_OK, main
from cosim.common.errors import ScenarioError
from cosim.config.scenario import parse_scenario
from cosim.run.record import read_timeseries

pytest.importorskip("pyarrow")

TEXT = """name: pq
stop_time_s: 2.0
manoeuvre: {type: step_steer, speed_kmh: 60, steering_wheel_deg: 40, start_s: 0.5}
outputs: {formats: [parquet, hdf5]}
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pq") / "run"
    res = run_loaded(parse_scenario(TEXT), TEXT, out.parent, RunOptions(out_dir=out, plot=True))
    assert res.status == "complete"
    return out


def test_parquet_reads_in_one_line_in_pandas_and_polars_with_units(run_dir: Path) -> None:
    import pandas as pd
    import polars as pl
    import pyarrow.parquet as pq

    ref = read_timeseries(run_dir)  # the HDF5 file
    df = pd.read_parquet(run_dir / "timeseries.parquet")
    pf = pl.read_parquet(run_dir / "timeseries.parquet")
    assert list(df.columns) == pf.columns and set(df.columns) == set(ref) and df.columns[0] == "time_s"
    for name in ("time_s", "trailer_roll_rad", "liquid_Mx_Nm"):
        np.testing.assert_array_equal(df[name].to_numpy(), ref[name])
        np.testing.assert_array_equal(pf[name].to_numpy(), ref[name])
    field = pq.read_schema(run_dir / "timeseries.parquet").field("trailer_roll_rad")
    assert field.metadata[b"unit"] == b"rad" and b"roll" in field.metadata[b"description"]


def test_export_writes_parquet_or_csv_from_a_run(run_dir: Path, tmp_path: Path) -> None:
    import pandas as pd

    assert main(["export", str(run_dir), "--format", "csv", "--out", str(tmp_path / "t.csv")]) == EXIT_OK
    header = (tmp_path / "t.csv").read_text().splitlines()[0]
    assert "trailer_roll_rad [rad]" in header.split(",")
    assert main(["export", str(run_dir), "--out", str(tmp_path / "t.parquet")]) == EXIT_OK
    again = pd.read_parquet(tmp_path / "t.parquet")
    np.testing.assert_array_equal(again["liquid_Fy_N"].to_numpy(), read_timeseries(run_dir)["liquid_Fy_N"])
    assert main(["export", str(tmp_path / "nothing-here")]) == EXIT_BAD_INPUT


def test_parquet_without_pyarrow_is_an_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pyarrow" else real(name, *a))
    with pytest.raises(ScenarioError, match=r":4: outputs.formats: parquet needs pyarrow"):
        parse_scenario(TEXT)


def test_report_html_stands_alone(tmp_path: Path) -> None:
    """report.html embeds every plot and the frames' animation, and links to nothing."""
    import re

    text = TEXT.replace("outputs: {formats: [parquet, hdf5]}",
                        "sensing: {rate_Hz: 20, use_images: true, store_frames: true}\n"
                        "expect: {max_path_error_m: {max: 0.0001}}")
    out = tmp_path / "run"
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=out, plot=True))
    page = (out / "report.html").read_text()
    plots = sorted(p.stem for p in (out / "plots").glob("*.png"))
    assert plots and all(f"<h3>{p}</h3><img" in page for p in plots)
    assert page.count("src='data:image/png;base64,") == len(plots)
    assert "data:image/gif;base64," in page and "41 of 41 frames" in page
    assert "FAIL" in page and "max_path_error_m" in page and res.status == "complete"
    assert "name: pq" in page and "numpy" in page  # scenario and versions
    # nothing outside the file: no links, scripts or stylesheets to fetch
    assert not re.search(r"""(?:href|src)=['"](?!data:)""", page)
    assert "<script" not in page
