"""Plugins from other packages: the example plugin package (examples/slosh_example_plugin)
made visible to Python the way an installed package is (its code on the path and a
.dist-info with its entry points), then used by a scenario in a fresh process; and a one-off
observer class named as module:Class."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.conftest import REPO

EXAMPLE = REPO / "examples" / "slosh_example_plugin"
SCENARIO = """name: plugin
stop_time_s: 3.0
manoeuvre: {type: step_steer, speed_kmh: 60, steering_wheel_deg: 40, start_s: 0.5}
fluid: {backend: lagged-quasi-static, tau_s: 0.8}
sensing: {rate_Hz: 50}
observer:
  rate_Hz: 50
  run: [{name: open-loop-sp}, {name: lagged-quasi-static, options: {tau_s: 0.8}}]
outputs: {checkpoint_every_s: 0.5}
"""


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder that Python treats as holding the installed example plugin."""
    root = tmp_path_factory.mktemp("site")
    shutil.copytree(EXAMPLE / "slosh_example_plugin", root / "slosh_example_plugin")
    meta = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    info = root / f"slosh_example_plugin-{meta['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {meta['name']}\nVersion: {meta['version']}\n")
    eps = "".join(f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in items.items()) + "\n"
                  for group, items in meta["entry-points"].items())
    (info / "entry_points.txt").write_text(eps)
    return root


def _cli(site: Path, *args: str, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(REPO)])}
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def test_an_installed_plugin_adds_a_backend_and_an_observer_without_touching_the_repo(site: Path,
                                                                                        tmp_path: Path) -> None:
    listing = _cli(site, "list")
    assert listing.returncode == 0, listing.stderr
    assert listing.stdout.count("lagged-quasi-static") == 2  # one fluid backend, one observer
    assert "fishhook       Open-loop fishhook" in listing.stdout  # and a manoeuvre
    options = _cli(site, "list", "--backend", "lagged-quasi-static")
    assert "tau_s: number, default 0.5, > 0.0, <= 60.0" in options.stdout
    schema = json.loads(_cli(site, "schema").stdout)
    assert any(v["properties"]["backend"].get("const") == "lagged-quasi-static"
               for v in schema["$defs"]["FluidSpec"]["oneOf"])
    assert {"$ref": "#/$defs/manoeuvre_fishhook"} in schema["properties"]["manoeuvre"]["oneOf"]
    assert schema["$defs"]["manoeuvre_fishhook"]["properties"]["dwell_s"]["default"] == 0.25
    (tmp_path / "plugin.yaml").write_text(SCENARIO)
    bad = SCENARIO.replace("tau_s: 0.8}\nsensing", "tau_s: -1}\nsensing")
    (tmp_path / "bad.yaml").write_text(bad)
    check = _cli(site, "validate", str(tmp_path / "bad.yaml"))
    assert check.returncode == 2 and "fluid.tau_s" in check.stderr and "greater than 0" in check.stderr
    run = _cli(site, "run", str(tmp_path / "plugin.yaml"), "--out", str(tmp_path / "run"), "--no-plot", "--quiet")
    assert run.returncode == 0, run.stderr[-2000:]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["peak_liquid_Fy_N"] > 1000.0
    assert metrics["observer_lagged-quasi-static_Mx_error_Nm"] >= 0.0
    header = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()[0]
    assert "fluid_theta_rad [rad]" in header and "obs_lagged-quasi-static_Mx_Nm [N m]" in header


def test_a_manoeuvre_plugin_drives_the_vehicle(site: Path, tmp_path: Path) -> None:
    """The example's fishhook: open-loop steering to the left, then through to the right; the
    recorded steering follows it and the trailer rolls both ways."""
    text = ("name: fishhook\nstop_time_s: 4.0\nfluid: {backend: rigid}\n"
            "manoeuvre: {type: fishhook, speed_kmh: 50, steering_wheel_deg: 60, rate_degps: 240, dwell_s: 0.5,"
            " start_s: 0.5}\n")
    (tmp_path / "fishhook.yaml").write_text(text)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("dwell_s: 0.5", "dwell_s: -1"))
    check = _cli(site, "validate", str(bad))
    assert (check.returncode == 2 and "manoeuvre.dwell_s" in check.stderr and
            "greater than or equal to 0" in check.stderr)
    run = _cli(site, "run", str(tmp_path / "fishhook.yaml"), "--out", str(tmp_path / "run"), "--no-plot", "--quiet")
    assert run.returncode == 0, run.stderr[-2000:]
    import numpy as np

    from cosim.run.record import read_timeseries

    s = read_timeseries(tmp_path / "run")
    t, sw = s["time_s"], np.degrees(s["steering_wheel_angle_rad"])
    assert sw[np.searchsorted(t, 0.4)] == pytest.approx(0.0)
    assert sw[np.searchsorted(t, 1.0)] == pytest.approx(60.0)     # 0.5 + 60/240 s: at the first side
    assert sw[np.searchsorted(t, 1.25)] == pytest.approx(60.0)    # dwell
    # through zero at 1.5 s (the row at t holds the command of the step that ended at t: one
    # 10 ms step of the 240 deg/s ramp)
    assert sw[np.searchsorted(t, 1.5)] == pytest.approx(0.0, abs=240.0 * 0.01 + 1e-9)
    assert sw[np.searchsorted(t, 3.0)] == pytest.approx(-60.0)
    roll = s["trailer_roll_rad"]
    # a left turn first rolls the trailer right side down (positive), then the right turn the other way
    assert roll.max() > 0.005 and roll.min() < -0.01 and np.argmax(roll) < np.argmin(roll)
    resolved = (tmp_path / "run" / "scenario.resolved.yaml").read_text()
    assert "dwell_s: 0.5" in resolved and "type: fishhook" in resolved


def test_without_the_plugin_the_names_are_unknown(tmp_path: Path) -> None:
    (tmp_path / "plugin.yaml").write_text(SCENARIO)
    check = subprocess.run([sys.executable, "-m", "cosim.cli", "validate", str(tmp_path / "plugin.yaml")], cwd=REPO,
                           capture_output=True, text=True, timeout=120)
    assert check.returncode == 2 and "fluid.backend" in check.stderr and "lagged-quasi-static" in check.stderr


class OneOff:
    """A one-off observer named module:Class in a scenario (open loop on the linearised SP)."""

    def __init__(self, **kw):  # type: ignore[no-untyped-def]
        from cosim.observers import create

        self.inner = create("open-loop-sp", tank=kw["tank"], fill=kw["fill"])

    def reset(self) -> None:
        self.inner.reset()

    def update(self, inp):  # type: ignore[no-untyped-def]
        return self.inner.update(inp)


def test_a_one_off_observer_class_named_module_colon_class(tmp_path: Path) -> None:
    from cosim.api import RunOptions, run_loaded
    from cosim.common.errors import ScenarioError
    from cosim.config.scenario import parse_scenario

    text = SCENARIO.replace("fluid: {backend: lagged-quasi-static, tau_s: 0.8}\n", "").replace(
        "{name: lagged-quasi-static, options: {tau_s: 0.8}}", "{name: 'tests.test_plugins:OneOff', label: mine}")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete"
    assert res.metrics["observer_mine_Mx_error_Nm"] == pytest.approx(res.metrics["observer_open-loop-sp_Mx_error_Nm"])
    with pytest.raises(ScenarioError, match="or module:Class"):
        parse_scenario(text.replace("tests.test_plugins:OneOff", "not a class spec"))
