"""Checkpoints on disk: every stateful stage saves and restores its state, and a run killed
at any moment resumes to results bit-identical to an uninterrupted run."""

from __future__ import annotations

import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cosim.api import RunOptions, run_loaded
from cosim.cli import EXIT_BAD_INPUT, main
from cosim.common.state import from_disk, to_disk
from cosim.config.scenario import parse_scenario
from cosim.observers import ObserverInputs, create
from cosim.observers.base import _REGISTRY, available, register
from cosim.physics.tank import EllipticalTank
from cosim.run import checkpoint
from cosim.run.record import read_timeseries
from cosim.sensing.config import SensingConfig
from cosim.sensing.stage import SensingStage
from cosim.sensing.surface import SurfaceLine
from tests.conftest import REPO
from tests.test_observation import STEP as STEP_WITH_FRAMES

TANK = EllipticalTank(a_m=1.24, b_m=0.90, length_m=11.0)
FILL = 0.5


def _inputs(n: int, h: float = 0.01) -> list[ObserverInputs]:
    """A lane-change-like excitation with a board reading that is sometimes missing or flagged."""
    out = []
    for k in range(n):
        t = k * h
        ay = 3.0 * math.sin(1.7 * t) * (t > 0.2)
        theta = 0.12 * math.sin(2.9 * t)
        flagged = 120 <= k < 135
        out.append(ObserverInputs(t, h if k else 0.0, ay + 0.01 * math.cos(37 * t), 0.05 * math.cos(1.7 * t),
                                  None if k % 7 == 3 else theta, not flagged, theta + 0.002 * math.sin(53 * t)))
    return out


def _through_disk(state: dict[str, Any]) -> dict[str, Any]:
    """What a resumed run gets back: the JSON tree through text, the arrays through npz."""
    tree, arrays = to_disk(state)
    return from_disk(json.loads(json.dumps(tree)), {k: np.array(v) for k, v in arrays.items()})


def _estimate(e: Any) -> tuple:
    return (e.theta_sp_rad, *e.loads, tuple(sorted(e.extra.items())))


OBSERVER_CASES = [(name, {}) for name in sorted(available())] + [
    ("modal-kf", {"reading": "smoothed"}),
    ("ukf-dmtp-full", {"reading": "smoothed"}),
    ("ukf-dmtp-full", {"model": "linear-sp", "q": [1e-2]}),
    ("ukf-dmtp-paper", {"reading": "raw"}),
    ("open-loop-dmtp", {"fusion": "cg"}),
]


@pytest.mark.parametrize("name,options", OBSERVER_CASES, ids=[f"{n}{o or ''}" for n, o in OBSERVER_CASES])
def test_every_observer_continues_bit_for_bit_from_its_saved_state(name: str, options: dict) -> None:
    inputs = _inputs(300)
    ref = create(name, tank=TANK, fill=FILL, options=options)
    expected = [_estimate(ref.update(i)) for i in inputs]
    first = create(name, tank=TANK, fill=FILL, options=options)
    for i in inputs[:150]:
        first.update(i)
    saved = _through_disk(first.state())  # type: ignore[attr-defined]
    second = create(name, tank=TANK, fill=FILL, options=options)
    second.set_state(saved)  # type: ignore[attr-defined]
    got = [_estimate(second.update(i)) for i in inputs[150:]]
    assert got == expected[150:]


MEMORY_DMTP = {"dmtp": {"km1_s": 2.0, "wm_radps": 0.05, "tm_s": 2.0}}
"""A DMTP whose memory damping the test excitation drives (its onset set low)."""


@pytest.mark.parametrize("name", ["open-loop-dmtp", "ukf-dmtp-paper", "ukf-dmtp-full"])
def test_an_observer_on_a_memory_damped_model_uses_saves_and_forgets_its_memory(name: str) -> None:
    """With memory damping in its DMTP an observer's estimates differ from the same model's
    without it (the compiled whole update, which would skip the intensities, is not taken), it
    continues bit for bit from its saved state, and after reset() it runs as a new one."""
    inputs = _inputs(300)

    def run(ob, part):  # type: ignore[no-untyped-def]
        return [_estimate(ob.update(i)) for i in part]

    ref = create(name, tank=TANK, fill=FILL, model_params=MEMORY_DMTP)
    expected = run(ref, inputs)
    off = create(name, tank=TANK, fill=FILL, model_params={"dmtp": {**MEMORY_DMTP["dmtp"], "km1_s": 0.0}})
    assert run(off, inputs) != expected
    first = create(name, tank=TANK, fill=FILL, model_params=MEMORY_DMTP)
    run(first, inputs[:150])
    saved = _through_disk(first.state())  # type: ignore[attr-defined]
    second = create(name, tank=TANK, fill=FILL, model_params=MEMORY_DMTP)
    second.set_state(saved)  # type: ignore[attr-defined]
    assert run(second, inputs[150:]) == expected[150:]
    first.reset()
    assert run(first, inputs) == expected


def test_the_sensing_stage_continues_bit_for_bit_with_camera_noise() -> None:
    cfg = SensingConfig(rate_Hz=100, use_images=True)
    surfaces = [SurfaceLine(0.2 * math.sin(0.03 * k), 0.002 * math.cos(0.05 * k)) for k in range(80)]

    def run(stage: SensingStage, rng: np.random.Generator, ks: range) -> list[tuple]:
        out = []
        for k in ks:
            r = stage.update(k * 0.01, surfaces[k], rng)
            out.append((r.theta_surf_measured_rad, r.theta_surf_smoothed_rad, r.theta_surf_rate_radps, r.flags))
        return out

    expected = run(SensingStage(cfg, TANK, FILL), np.random.default_rng(5), range(80))
    first, rng = SensingStage(cfg, TANK, FILL), np.random.default_rng(5)
    run(first, rng, range(40))
    saved, rng_state = _through_disk(first.state()), rng.bit_generator.state
    second, rng2 = SensingStage(cfg, TANK, FILL), np.random.default_rng(999)
    second.set_state(saved)
    rng2.bit_generator.state = rng_state
    assert run(second, rng2, range(40, 80)) == expected[40:]


# test_observation's step steer with images and stored frames, one observer more, checkpoints every 0.5 s
STEP = STEP_WITH_FRAMES.replace("{name: ukf-dmtp-full, label: full}]",
                                "{name: ukf-dmtp-full, label: full}, {name: modal-kf}]") + \
    "outputs: {checkpoint_every_s: 0.5, surface_rate_Hz: 50}\n"
assert "modal-kf" in STEP


def _interrupt_at(t_stop: float):  # type: ignore[no-untyped-def]
    def progress(t: float, stop: float, wall: float) -> None:
        if t >= t_stop:
            raise KeyboardInterrupt
    return progress


def _same_runs(a: Path, b: Path) -> None:
    sa, sb = read_timeseries(a), read_timeseries(b)
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    for m in ("wall_time_s", "real_time_factor"):
        ma.pop(m), mb.pop(m)
    assert ma == mb


def test_a_run_with_images_frames_and_observers_resumes_bit_for_bit(tmp_path: Path) -> None:
    sc = parse_scenario(STEP)
    full = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False))
    assert full.status == "complete"
    cut = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False,
                                                    progress=_interrupt_at(1.27)))
    assert cut.status == "incomplete"
    assert "--resume" in json.loads((tmp_path / "cut" / "run.json").read_text())["resume"]
    # the frames are appended to their own file, not rewritten into every snapshot
    frames_bytes = (tmp_path / "cut" / checkpoint.FRAMES).stat().st_size
    assert frames_bytes > 0 and (tmp_path / "cut" / checkpoint.CHECKPOINT).stat().st_size < frames_bytes / 4
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", tmp_path / "cut")
    import h5py

    with h5py.File(tmp_path / "full" / "timeseries.h5") as f, h5py.File(tmp_path / "cut" / "timeseries.h5") as g:
        np.testing.assert_array_equal(f["frames/frames"][()], g["frames/frames"][()])
        for name in ("surface/t_s", "surface/lengths", "surface/points"):  # the recorded free surface too
            assert f[name].shape[0] > 50
            np.testing.assert_array_equal(f[name][()], g[name][()])
    assert not any((tmp_path / "cut" / n).exists() for n in checkpoint.FILES)


def test_a_run_with_memory_damping_resumes_bit_for_bit(tmp_path: Path) -> None:
    """The shipped memory-damped DMTP, its onset lowered so that a step steer drives its memory, as
    the liquid and as the UKF's model: the breaking intensities (state of the fluid's and the
    observer's steppers) go into the checkpoint, so a run cut off mid-manoeuvre resumes to the
    uninterrupted run's results bit for bit."""
    import yaml

    doc = yaml.safe_load((REPO / "data" / "fits" / "no1_no2_f50_memory" / "dmtp" / "fill_50.yaml").read_text())
    doc["params"]["wm_radps"] = 0.05
    fit = tmp_path / "memory.yaml"
    fit.write_text(yaml.safe_dump(doc))
    text = (f"name: memory\nstop_time_s: 3.0\n"
            f"manoeuvre: {{type: step_steer, speed_kmh: 60, steering_wheel_deg: 60, start_s: 0.3}}\n"
            f"fluid: {{backend: dmtp, params_file: {fit}}}\n"
            f"observer: {{model_params_files: {{dmtp: {fit}}}, run: [{{name: ukf-dmtp-full}}]}}\n")
    sc = parse_scenario(text)
    full = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False))
    cut = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False,
                                                    progress=_interrupt_at(1.83)))
    assert full.status == "complete" and cut.status == "incomplete"
    assert (tmp_path / "cut" / checkpoint.CHECKPOINT).is_file()  # it resumes from 1.8 s, not from 0
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", tmp_path / "cut")


class _Forgetful:
    """An observer with no state()/set_state(): it cannot be checkpointed."""

    def __init__(self, **kw: Any) -> None:
        self.inner = create("open-loop-sp", tank=kw["tank"], fill=kw["fill"])

    def reset(self) -> None:
        self.inner.reset()

    def update(self, inp: ObserverInputs):  # type: ignore[no-untyped-def]
        return self.inner.update(inp)


def test_a_run_whose_fluid_can_neither_checkpoint_nor_restart_says_it_restarts(tmp_path: Path) -> None:
    """No checkpoint is written for a backend without the capability (a checkpoint that cannot
    be restored would only fail at --resume); the run says why it starts again from t = 0."""
    from cosim.adapters.surrogate import SurrogateFluid
    from cosim.contract import Capability

    class Forgetful(SurrogateFluid):
        capabilities: frozenset[str] = frozenset({Capability.SURFACE})

    def factory(name: str, options: dict | None = None, base_dir: Path | None = None) -> SurrogateFluid:
        return Forgetful(name, options, base_dir)

    text = STEP.replace("store_frames: true", "store_frames: false")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False,
                                                                      progress=_interrupt_at(1.27),
                                                                      fluid_factory=factory))
    assert res.status == "incomplete" and res.resume is not None
    assert "fluid backend 'dmtp' can neither checkpoint nor restart: starts again from t = 0" in res.resume
    assert not any((tmp_path / "run" / n).exists() for n in checkpoint.FILES)


def test_a_run_with_an_observer_that_cannot_save_its_state_says_it_restarts(tmp_path: Path) -> None:
    if "test-forgetful" not in _REGISTRY:
        register("test-forgetful")(_Forgetful)
    text = STEP.replace("{name: modal-kf}", "{name: test-forgetful}").replace("store_frames: true",
                                                                            "store_frames: false")
    res = run_loaded(parse_scenario(text), text, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False,
                                                                      progress=_interrupt_at(1.27)))
    assert res.status == "incomplete"
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert "cannot be checkpointed: starts again from t = 0" in info["resume"] and "--overwrite" in info["resume"]
    assert not any((tmp_path / "run" / n).exists() for n in checkpoint.FILES)


def test_a_damaged_checkpoint_is_a_clear_input_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = parse_scenario(STEP)
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False, progress=_interrupt_at(1.27)))
    rows = tmp_path / "cut" / checkpoint.ROWS
    rows.write_bytes(rows.read_bytes()[:-100])  # fewer rows than the snapshot counts
    capsys.readouterr()
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "checkpoint" in err and "Traceback" not in err
    (tmp_path / "cut" / checkpoint.CHECKPOINT).unlink()
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == EXIT_BAD_INPUT
    assert "saved none" in capsys.readouterr().err


def test_rows_frames_and_surfaces_appended_after_the_last_snapshot_are_dropped_on_resume(tmp_path: Path) -> None:
    sc = parse_scenario(STEP)
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False))
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False, progress=_interrupt_at(1.27)))
    for name in (checkpoint.ROWS, checkpoint.FRAMES, checkpoint.SURFACES):  # killed half-way through an append
        with open(tmp_path / "cut" / name, "ab") as f:
            f.write(b"\x00" * 1234)
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", tmp_path / "cut")


# --- the headline run, killed with SIGKILL ---------------------------------------------------

def _saved_k(run_dir: Path) -> int:
    k = checkpoint.saved_step(run_dir)
    return -1 if k is None else k


def _start(args: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", *args, "--no-plot", "--quiet"], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _kill_after_checkpoint(proc: subprocess.Popen[bytes], run_dir: Path, k_min: int, extra_s: float) -> int:
    """SIGKILL ``proc`` ``extra_s`` after its checkpoint reached step ``k_min``; returns that step."""
    deadline = time.monotonic() + 120
    while _saved_k(run_dir) < k_min:
        assert proc.poll() is None, f"the run ended before step {k_min}: {proc.stderr.read().decode()[-2000:]}"  # type: ignore[union-attr]
        assert time.monotonic() < deadline
        time.sleep(0.02)
    time.sleep(extra_s)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    return _saved_k(run_dir)


def test_the_headline_cdlc_killed_twice_at_random_times_resumes_bit_for_bit(tmp_path: Path) -> None:
    """scenarios/cdlc_70kmh.yaml (images, six observers) is SIGKILLed at a random moment,
    resumed, SIGKILLed again and resumed to the end: the same results as an uninterrupted run."""
    seed = int(os.environ.get("SLOSH_TEST_SEED", time.time_ns() % 1000))
    print(f"kill times from seed {seed} (SLOSH_TEST_SEED={seed} repeats them)")  # shown when the test fails
    rng = random.Random(seed)
    scenario = str(REPO / "scenarios" / "cdlc_70kmh.yaml")
    full = _start([scenario, "--out", str(tmp_path / "full")])
    killed = tmp_path / "killed"
    proc = _start([scenario, "--out", str(killed)])
    k1 = _kill_after_checkpoint(proc, killed, rng.randrange(100, 1200, 100), rng.uniform(0.0, 0.15))
    assert json.loads((killed / "run.json").read_text())["status"] == "running"  # what a killed run leaves
    proc = _start(["--resume", str(killed)])
    k2 = _kill_after_checkpoint(proc, killed, k1 + rng.randrange(100, 800, 100), rng.uniform(0.0, 0.15))
    assert k2 > k1
    print(f"headline CDLC killed after the checkpoints at steps {k1} and {k2}")
    proc = _start(["--resume", str(killed)])
    assert proc.wait() == 0 and full.wait() == 0, proc.stderr.read().decode()[-2000:]  # type: ignore[union-attr]
    _same_runs(tmp_path / "full", killed)
    assert json.loads((killed / "run.json").read_text())["status"] == "complete"
    assert sorted(p.name for p in killed.iterdir()) == sorted(p.name for p in (tmp_path / "full").iterdir())


def test_a_checkpoint_of_another_scenario_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sc = parse_scenario(STEP)
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False, progress=_interrupt_at(1.27)))
    path = tmp_path / "cut" / "scenario.yaml"
    path.write_text(path.read_text().replace("steering_wheel_deg: 40", "steering_wheel_deg: 45"))
    before = {p.name: p.read_bytes() for p in (tmp_path / "cut").iterdir() if p.is_file()}
    capsys.readouterr()
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == EXIT_BAD_INPUT
    assert "scenario.yaml was changed" in capsys.readouterr().err
    after = {p.name: p.read_bytes() for p in (tmp_path / "cut").iterdir() if p.is_file()}
    assert after == before  # refused before anything changed


def test_a_failing_checkpoint_does_not_fail_the_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def full_disk(self, snap):  # type: ignore[no-untyped-def]
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(checkpoint.CheckpointWriter, "__call__", full_disk)
    res = run_loaded(parse_scenario(STEP), STEP, tmp_path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete"
    assert "warning: checkpoints stopped at t = 0.500 s: OSError" in res.message and "No space left" in res.message


def test_a_resume_refuses_parameter_files_changed_since_the_run_started(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The resumed part must run the model the first part ran: a parameter file edited (or
    removed) in between is refused before anything is written (exit 2, naming the field and the
    way on); put back as the run's copy, the run resumes and equals the uninterrupted one; and
    ``slosh-cosim spectrum RUN_DIR`` reads such a run."""
    import shutil

    from tests.conftest import REPO

    fit = tmp_path / "sp_fit.yaml"
    shutil.copyfile(REPO / "data" / "fits" / "no1_step" / "sp" / "fill_50.yaml", fit)
    text = (f"name: refit\nstop_time_s: 2.0\nfluid: {{backend: sp, params_file: {fit.name}}}\n"
            "manoeuvre: {type: step_steer}\noutputs: {checkpoint_every_s: 0.5}\n")
    sc = parse_scenario(text)
    assert run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False)).status == "complete"
    cut = tmp_path / "cut"
    assert run_loaded(sc, text, tmp_path, RunOptions(out_dir=cut, plot=False,
                                                     progress=_interrupt_at(1.27))).status == "incomplete"
    original = fit.read_bytes()
    fit.write_text(original.decode().replace("kind: sp", "kind: sp\n# refitted"))
    capsys.readouterr()
    before = sorted(p.name for p in cut.iterdir())
    assert main(["run", "--resume", str(cut), "--quiet", "--no-plot"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "fluid.params_file" in err and "changed since" in err and "inputs/fluid.params_file.yaml" in err
    assert "Traceback" not in err and sorted(p.name for p in cut.iterdir()) == before
    fit.unlink()
    assert main(["run", "--resume", str(cut), "--quiet", "--no-plot"]) == EXIT_BAD_INPUT
    assert "is missing since" in capsys.readouterr().err
    shutil.copyfile(cut / "inputs" / "fluid.params_file.yaml", fit)  # what the message says to do
    assert main(["run", "--resume", str(cut), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", cut)
    # other commands that read a run directory read its scenario copy without its files
    assert main(["spectrum", str(cut), "--out", str(tmp_path / "spectrum")]) == 0


def test_a_snapshot_file_gives_back_every_array_as_it_was() -> None:
    """checkpoint.encode / decode: shapes (0-d, empty, 2-D), dtypes (floats, integers, booleans,
    bytes of an FMU state, text such as a CFD case folder) and the metadata, exactly; objects
    are refused, and so is a file that is not a snapshot."""
    arrays = {"t": np.array(1.25), "k": np.array(100), "loads": np.arange(3.0), "case_dir": np.array("/tmp/case"),
              "empty": np.zeros(0), "grid": np.zeros((2, 0)), "fmu_state": np.frombuffer(b"\x00\xff\x10", np.uint8),
              "flags": np.array([True, False]), "m": np.arange(6, dtype=np.int32).reshape(2, 3)}
    back, meta = checkpoint.decode(checkpoint.encode(arrays, {"k": 7, "events": [{"t": 0.5}]}))
    assert meta == {"k": 7, "events": [{"t": 0.5}]} and back.keys() == arrays.keys()
    for name, a in arrays.items():
        assert back[name].shape == a.shape and back[name].dtype == a.dtype, name
        np.testing.assert_array_equal(back[name], a, err_msg=name)
    assert float(back["t"]) == 1.25 and str(back["case_dir"]) == "/tmp/case"
    with pytest.raises(TypeError, match="numbers and text only"):
        checkpoint.encode({"bad": np.array([object()])}, {})
    with pytest.raises(ValueError, match="not a slosh-cosim snapshot"):
        checkpoint.decode(b"PK\x03\x04 an npz")
