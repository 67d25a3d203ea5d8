"""The observation chain (sensing and observers) stepped in a second process
(cosim.run.stage_process): the same results as in one process, a failing observer reported the
same way, a dead chain process a clear run error that the checkpoint survives, and no deadlock
however far the loop runs ahead."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cosim.api import RunOptions, run_loaded
from cosim.cli import main
from cosim.config.scenario import parse_scenario
from cosim.observers import ObserverInputs, create
from cosim.observers.base import _REGISTRY, register
from cosim.physics.tank import EllipticalTank
from cosim.run import checkpoint, stage_process
from cosim.run.coordinator import Coordinator
from cosim.run.observation import step_observers
from cosim.run.record import read_timeseries
from cosim.run.stage_process import BACKLOG, StageProcess
from tests.test_checkpoint import STEP, _Forgetful, _inputs, _same_runs

pytestmark = pytest.mark.skipif(not stage_process.available(),
                                reason="the chain's own process needs Linux and two cores for this process")

TANK = EllipticalTank(a_m=1.24, b_m=0.90, length_m=11.0)


class _Starts:
    """Counts the chain processes started (and keeps them)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.made: list[StageProcess] = []
        real = StageProcess.__init__

        def init(proc: StageProcess, *a: Any, **kw: Any) -> None:
            real(proc, *a, **kw)
            self.made.append(proc)

        monkeypatch.setattr(StageProcess, "__init__", init)


def test_the_chain_in_its_process_gives_the_one_process_run_bit_for_bit(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """Images, stored frames, three observers and checkpoints (which wait for the chain):
    every recorded signal, frame and metric equal, no sensor or observer value left out of a row."""
    starts = _Starts(monkeypatch)
    sc = parse_scenario(STEP)
    par = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "par", plot=False))
    assert len(starts.made) == 1 and starts.made[0].pid is None  # started, and reaped at the end
    inline = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "inline", plot=False,
                                                       one_process=True))
    assert len(starts.made) == 1
    assert par.status == inline.status == "complete"
    _same_runs(tmp_path / "par", tmp_path / "inline")
    sig = read_timeseries(tmp_path / "par")
    deferred = [k for k in sig if k.startswith(("obs_", "sensor_theta_true", "sensor_theta_smoothed"))]
    assert len(deferred) == 14 and all(np.isfinite(sig[k]).all() for k in deferred)
    import h5py

    with h5py.File(tmp_path / "par" / "timeseries.h5") as f, h5py.File(tmp_path / "inline" / "timeseries.h5") as g:
        assert f["frames/frames"].shape[0] == 41
        np.testing.assert_array_equal(f["frames/frames"][()], g["frames/frames"][()])


class _Diverging(_Forgetful):
    """open-loop-sp that raises from t = 1 s on, like a UKF losing positive definiteness (and,
    unlike the forgetful one, can be checkpointed)."""

    def update(self, inp: ObserverInputs):  # type: ignore[no-untyped-def]
        if inp.t_s >= 1.0:
            raise ArithmeticError("covariance not positive definite\nsecond line")
        return self.inner.update(inp)

    def state(self) -> dict[str, Any]:
        return self.inner.state()  # type: ignore[no-any-return]

    def set_state(self, s: dict[str, Any]) -> None:
        self.inner.set_state(s)


def test_an_observer_failing_in_the_chain_process_is_reported_as_in_one_process(tmp_path: Path) -> None:
    if "test-diverging" not in _REGISTRY:
        register("test-diverging")(_Diverging)
    text = STEP.replace("{name: modal-kf}", "{name: test-diverging, label: bad}")
    sc = parse_scenario(text)
    par = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "par", plot=False))
    inline = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "inline", plot=False,
                                                       one_process=True))
    assert par.metrics["observer_bad_failed_at_s"] == pytest.approx(1.0)
    assert par.message == inline.message and "observer bad failed at t = 1.000 s (ArithmeticError: covariance " \
        "not positive definite)" in par.message
    _same_runs(tmp_path / "par", tmp_path / "inline")
    t, mx = par.signals["time_s"], par.signals["obs_bad_Mx_Nm"]
    assert np.isfinite(mx[t < 0.99]).all() and np.isnan(mx[t >= 1.0]).all()
    assert np.isfinite(par.signals["obs_full_Mx_Nm"]).all()  # the others go on


def test_a_killed_chain_process_fails_the_run_clearly_and_the_run_resumes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    starts = _Starts(monkeypatch)
    sc = parse_scenario(STEP)
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False, one_process=True))

    def kill_at(t: float, stop: float, wall: float) -> None:
        # once a checkpoint is on disk (the chain may lag the loop on a busy machine, and its
        # checkpoints with it), and before the end
        on_disk = checkpoint.saved_step(tmp_path / "cut")
        if t < 1.9 and on_disk is not None and starts.made and starts.made[-1].pid is not None:
            os.kill(starts.made[-1].pid, signal.SIGKILL)  # type: ignore[arg-type]

    cut = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False, progress=kill_at))
    assert cut.status == "failed"
    assert "the observation chain's process ended unexpectedly" in cut.message and "--resume" in cut.message
    assert cut.resume is not None and "--resume" in cut.resume
    assert json.loads((tmp_path / "cut" / "run.json").read_text())["status"] == "failed"
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", tmp_path / "cut")


def test_an_event_on_a_sensor_or_observer_signal_keeps_the_chain_in_one_process(tmp_path: Path) -> None:
    """Events are checked every step, before the chain's process would have answered."""
    def watching(signal: str) -> Any:
        return parse_scenario(STEP + f"events:\n  - {{when: {{signal: {signal}, op: '>', value: 1.0e9, abs: true}}, "
                                     "do: stop}\n")

    cases = ((parse_scenario(STEP), True), (watching("liquid_Mx_Nm"), True), (watching("obs_full_Mx_Nm"), False),
             (watching("sensor_theta_measured_rad"), False))
    for sc, parallel in cases:
        coord = Coordinator(sc, tmp_path)
        try:
            coord.setup()
            assert coord.chain_in_parallel() is parallel
        finally:
            coord.close()


class _Counter:
    """A stage that sums what it is given, with a state."""

    def __init__(self) -> None:
        self.total = 0.0

    def work(self, x: float) -> tuple[float, bytes]:
        self.total += x
        return self.total, b"x" * 5000  # results larger than the items: the child blocks writing them

    def state(self) -> float:
        return self.total


def test_the_loop_runs_far_ahead_of_the_stage_without_a_deadlock_and_sigint_leaves_it_alone() -> None:
    """Many times the backlog submitted, results larger than the pipes hold, read only when
    the parent must: nothing blocks for good, every result arrives in order, the state is the
    child's after all items; a Ctrl-C (SIGINT to the process group) does not end the child."""
    counter, got = _Counter(), []
    proc = StageProcess(counter.work, counter.state, got.append)
    try:
        n = 4 * BACKLOG
        for k in range(n):
            proc.submit(float(k))
            if k == n // 2:
                assert proc.pid is not None
                os.kill(proc.pid, signal.SIGINT)
            assert proc.submitted - proc.received <= BACKLOG
        assert proc.state() == n * (n - 1) / 2
        assert proc.received == proc.submitted == n
        assert [r[0] for r in got] == [k * (k + 1) / 2 for k in range(n)]
        assert counter.total == 0.0  # the work ran in the child
    finally:
        proc.close()
    assert proc.pid is None
    proc.close()  # twice is harmless


def test_observer_failures_and_values_in_one_loop() -> None:
    """step_observers: a raising observer gives NaN and no reading from then on, the others go on."""
    if "test-diverging" not in _REGISTRY:
        register("test-diverging")(_Diverging)
    obs = {"sp": create("open-loop-sp", tank=TANK, fill=0.5), "bad": create("test-diverging", tank=TANK, fill=0.5)}
    failures: dict[str, tuple[float, str]] = {}
    base = _inputs(150)
    out = [step_observers(obs, dataclasses.replace(inp, t_s=k * 0.01), failures) for k, inp in enumerate(base)]
    assert failures == {"bad": (1.0, "ArithmeticError: covariance not positive definite")}
    assert all(math.isfinite(v[0][3]) for v in out)
    assert all(math.isfinite(v[1][3]) for v in out[:100]) and all(math.isnan(v[1][3]) and v[1][4] == 0.0
                                                                  for v in out[100:])


def test_the_chain_process_keeps_none_of_the_parents_other_descriptors() -> None:
    """A pipe the parent holds (a fluid solver's stdin, say) sees its end of file when the
    parent closes it, although the chain's process was forked while it was open."""
    import select

    r, w = os.pipe()
    counter = _Counter()
    proc = StageProcess(counter.work, counter.state, lambda _: None)
    try:
        proc.submit(1.0)
        proc.wait()
        os.close(w)
        ready, _, _ = select.select([r], [], [], 5.0)
        assert ready and os.read(r, 1) == b""  # end of file: no one else holds the write end
    finally:
        proc.close()
        os.close(r)


def test_an_error_in_the_chain_process_fails_the_run_with_its_own_message() -> None:
    """What the stage raised, with its type and message first (as in one process) and the
    child's traceback as a note; the child is gone afterwards."""
    from cosim.common.errors import SloshCosimError

    def work(x: float) -> float:
        if x > 2:
            raise ValueError(f"sensing stage at t={x}: off the grid\nsecond line")
        return x

    proc = StageProcess(work, lambda: None, lambda _: None)
    try:
        with pytest.raises(SloshCosimError) as info:
            for k in range(5):
                proc.submit(float(k))
            proc.wait()
        assert str(info.value) == ("ValueError: sensing stage at t=3.0: off the grid "
                                   "(in the observation chain's process)")
        assert "Traceback" in "".join(info.value.__notes__)
    finally:
        proc.close()
    assert proc.pid is None


def test_a_state_asked_for_without_waiting_is_the_state_at_the_request() -> None:
    """request_state between items: the loop goes on submitting; the state that arrives (by
    poll) is the one after the items before the request, and every result before it was read
    first; a state() after it still gets its own answer."""
    counter, got, states = _Counter(), [], []
    proc = StageProcess(counter.work, counter.state, got.append, states.append)
    try:
        for k in range(13):
            proc.submit(float(k))
        proc.request_state()
        for k in range(13, 40):
            proc.submit(float(k))
        deadline = time.monotonic() + 10
        while not states:
            proc.poll()
            assert time.monotonic() < deadline
        assert states == [sum(range(13))] and len(got) >= 13
        assert proc.state() == sum(range(40)) and len(got) == 40 and states == [sum(range(13))]
        proc.submit(100.0)
        proc.request_state()
        proc.poll(wait=True)  # a checkpoint that has waited long enough: the loop waits for it
        assert states == [sum(range(13)), sum(range(40)) + 100.0]
    finally:
        proc.close()
