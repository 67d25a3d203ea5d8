"""A run directory belongs to one run: a second run into it, a live lock, a file or an
unwritable path are bad input (exit 2, nothing written); --overwrite replaces, never mixes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.api import LOCK, RunOptions, run_loaded
from cosim.common.errors import ParameterError
from cosim.config.scenario import parse_scenario

SHORT = "name: {name}\nstop_time_s: 0.05\n"


def _run(out: Path, name: str = "a", **kw: object) -> object:
    text = SHORT.format(name=name)
    return run_loaded(parse_scenario(text), text, out.parent, RunOptions(out_dir=out, plot=False, **kw))


def test_a_finished_directory_is_refused_unless_overwritten(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert _run(out, "first").status == "complete"
    with pytest.raises(ParameterError, match="holds an earlier run"):
        _run(out, "second")
    assert json.loads((out / "run.json").read_text())["scenario"] == "first"  # untouched
    assert _run(out, "second", overwrite=True).status == "complete"
    assert json.loads((out / "run.json").read_text())["scenario"] == "second"
    assert "name: second" in (out / "scenario.yaml").read_text()
    assert not (out / LOCK).exists()


def test_a_live_lock_refuses_and_a_stale_one_is_taken_over(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (out / LOCK).write_text(f"{holder.pid}\n")
        with pytest.raises(ParameterError, match=f"pid {holder.pid} holds"):
            _run(out)
        assert not (out / "scenario.yaml").exists()
    finally:
        holder.kill()
        holder.wait()
    assert _run(out).status == "complete"  # the holder is gone: its lock is stale


def test_bad_out_paths_exit_2(tmp_path: Path) -> None:
    afile = tmp_path / "file"
    afile.write_text("x")
    with pytest.raises(ParameterError, match="this is a file"):
        _run(afile)
    sc = tmp_path / "s.yaml"
    sc.write_text(SHORT.format(name="cli"))
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    cli = [sys.executable, "-m", "cosim.cli", "run", str(sc), "--no-plot", "--quiet", "--out"]
    assert subprocess.run([*cli, str(afile)], env=env, capture_output=True).returncode == 2
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        assert subprocess.run([*cli, str(ro / "run")], env=env, capture_output=True).returncode == 2


def test_ctrl_c_while_writing_results_finishes_them_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SIGINT arriving while the results are written: every file is still written, then the
    interrupt is raised (the CLI exits 130)."""
    import signal

    import cosim.api as api

    real = api.write_json
    sent = []

    def write_json(path: Path, obj: object) -> None:
        if not sent and path.name != "run.json":  # not the "running" note written at the start
            sent.append(path.name)
            os.kill(os.getpid(), signal.SIGINT)  # the user presses Ctrl-C now
        real(path, obj)

    monkeypatch.setattr(api, "write_json", write_json)
    out = tmp_path / "run"
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN in a shell's background job, else Python's
    with pytest.raises(KeyboardInterrupt, match="they are complete"):
        _run(out)
    assert sent == ["metrics.json"]
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "complete" and (out / "timeseries.h5").exists()
    assert signal.getsignal(signal.SIGINT) is before  # restored


def test_the_parameter_files_a_run_read_are_kept_with_it(tmp_path: Path) -> None:
    """A fitted file (or family) can change after the run: the run directory keeps a copy of
    each parameter file the scenario names, and run.json its SHA-256."""
    import hashlib
    import shutil

    from tests.conftest import REPO

    fit = tmp_path / "sp_fit.yaml"
    shutil.copyfile(REPO / "data" / "fits" / "no1_step" / "sp" / "fill_50.yaml", fit)
    text = (f"name: kept\nstop_time_s: 0.05\nfluid: {{backend: sp, params_file: {fit.name}}}\n"
            f"observer: {{model_params_files: {{linear-sp: {fit.name}}}, run: [{{name: open-loop-sp}}]}}\n")
    out = tmp_path / "run"
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=out, plot=False))
    assert res.status == "complete", res.message
    info = json.loads((out / "run.json").read_text())["input_files"]
    assert set(info) == {"fluid.params_file", "observer.model_params_files.linear-sp"}
    for rec in info.values():
        copy = out / rec["copy"]
        assert copy.read_bytes() == fit.read_bytes()
        assert rec["sha256"] == hashlib.sha256(fit.read_bytes()).hexdigest()
    fit.write_text("kind: sp\n")  # the original changes later; the run's copy does not
    assert (out / info["fluid.params_file"]["copy"]).read_bytes() != fit.read_bytes()


def test_the_recorder_refuses_a_row_of_the_wrong_length() -> None:
    """A row must hold one value per signal: one more or one less would shift every later
    column under the wrong name."""
    import numpy as np

    from cosim.run.record import Recorder, SignalInfo

    rec = Recorder([SignalInfo("a", "m", "first"), SignalInfo("b", "s", "second")])
    rec.append(np.array([1.0, 2.0]))
    for bad in (np.array([1.0]), np.array([1.0, 2.0, 3.0]), np.zeros((1, 2))):
        with pytest.raises(ValueError, match="2 signals"):
            rec.append(bad)
    np.testing.assert_array_equal(rec.array(), [[1.0, 2.0]])
