"""The observers stepped in a second process (cosim.observer_process): the same results as
inline, a failing observer reported the same way, a dead observer process a clear run error
that the checkpoint survives, and no deadlock however far the loop runs ahead."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cosim import observer_process
from cosim.api import RunOptions, run_loaded
from cosim.cli import main
from cosim.coordinator import Coordinator
from cosim.observer_process import ObserverProcess, step_observers
from cosim.observers import ObserverInputs, create
from cosim.observers.base import _REGISTRY, register
from cosim.record import read_timeseries
from cosim.scenario import parse_scenario
from cosim.state import to_disk
from cosim.tank import EllipticalTank
from tests.test_checkpoint import STEP, _inputs, _same_runs

pytestmark = pytest.mark.skipif(not observer_process.available(),
                                reason="the observers' own process needs Linux and two cores for this process")

TANK = EllipticalTank(a_m=1.24, b_m=0.90, length_m=11.0)


class _Starts:
    """Counts the observer processes started (and keeps the last one)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.made: list[ObserverProcess] = []
        real = ObserverProcess.__init__

        def init(proc: ObserverProcess, *a: Any, **kw: Any) -> None:
            real(proc, *a, **kw)
            self.made.append(proc)

        monkeypatch.setattr(ObserverProcess, "__init__", init)


def test_observers_in_their_process_give_the_inline_run_bit_for_bit(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """Images, stored frames, three observers and checkpoints (which wait for the observers):
    every recorded signal and metric equal, no observer value left out of a row."""
    starts = _Starts(monkeypatch)
    sc = parse_scenario(STEP)
    par = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "par", plot=False))
    assert len(starts.made) == 1 and starts.made[0].pid is None  # started, and reaped at the end
    inline = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "inline", plot=False,
                                                       inline_observers=True))
    assert len(starts.made) == 1
    assert par.status == inline.status == "complete"
    _same_runs(tmp_path / "par", tmp_path / "inline")
    sig = read_timeseries(tmp_path / "par")
    obs = [k for k in sig if k.startswith("obs_")]
    assert len(obs) == 12 and all(np.isfinite(sig[k]).all() for k in obs)


class _Diverging:
    """open-loop-sp that raises from t = 1 s on, like a UKF losing positive definiteness."""

    def __init__(self, **kw: Any) -> None:
        self.inner = create("open-loop-sp", tank=kw["tank"], fill=kw["fill"])

    def reset(self) -> None:
        self.inner.reset()

    def update(self, inp: ObserverInputs):  # type: ignore[no-untyped-def]
        if inp.t_s >= 1.0:
            raise ArithmeticError("covariance not positive definite\nsecond line")
        return self.inner.update(inp)

    def state(self) -> dict[str, Any]:
        return self.inner.state()  # type: ignore[no-any-return]

    def set_state(self, s: dict[str, Any]) -> None:
        self.inner.set_state(s)


def test_an_observer_failing_in_the_process_is_reported_as_inline(tmp_path: Path) -> None:
    if "test-diverging" not in _REGISTRY:
        register("test-diverging")(_Diverging)
    text = STEP.replace("{name: modal-kf}", "{name: test-diverging, label: bad}")
    sc = parse_scenario(text)
    par = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "par", plot=False))
    inline = run_loaded(sc, text, tmp_path, RunOptions(out_dir=tmp_path / "inline", plot=False,
                                                       inline_observers=True))
    assert par.metrics["observer_bad_failed_at_s"] == pytest.approx(1.0)
    assert par.message == inline.message and "observer bad failed at t = 1.000 s (ArithmeticError: covariance " \
        "not positive definite)" in par.message
    _same_runs(tmp_path / "par", tmp_path / "inline")
    t, mx = par.signals["time_s"], par.signals["obs_bad_Mx_Nm"]
    assert np.isfinite(mx[t < 0.99]).all() and np.isnan(mx[t >= 1.0]).all()
    assert np.isfinite(par.signals["obs_full_Mx_Nm"]).all()  # the others go on


def test_a_killed_observer_process_fails_the_run_clearly_and_the_run_resumes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    starts = _Starts(monkeypatch)
    sc = parse_scenario(STEP)
    run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "full", plot=False, inline_observers=True))

    def kill_at(t: float, stop: float, wall: float) -> None:
        if t >= 1.27 and starts.made and starts.made[-1].pid is not None:
            os.kill(starts.made[-1].pid, signal.SIGKILL)  # type: ignore[arg-type]

    cut = run_loaded(sc, STEP, tmp_path, RunOptions(out_dir=tmp_path / "cut", plot=False, progress=kill_at))
    assert cut.status == "failed"
    assert "observer process ended unexpectedly" in cut.message and "--resume" in cut.message
    assert cut.resume is not None and "--resume" in cut.resume
    assert json.loads((tmp_path / "cut" / "run.json").read_text())["status"] == "failed"
    assert main(["run", "--resume", str(tmp_path / "cut"), "--quiet", "--no-plot"]) == 0
    _same_runs(tmp_path / "full", tmp_path / "cut")


def test_an_event_on_an_observer_signal_keeps_the_observers_inline(tmp_path: Path) -> None:
    """Events are checked every step, before the observers' process would have answered."""
    plain = parse_scenario(STEP)
    watched = parse_scenario(STEP + "events:\n  - {when: {signal: obs_full_Mx_Nm, op: '>', value: 1.0e9, abs: true},"
                                    " do: stop}\n")
    for sc, parallel in ((plain, True), (watched, False)):
        coord = Coordinator(sc, tmp_path)
        try:
            coord.setup()
            assert coord.observers_in_parallel() is parallel
        finally:
            coord.close()


def _states_equal(a: dict[str, Any], b: dict[str, Any]) -> None:
    (ta, aa), (tb, ab) = to_disk(a), to_disk(b)
    assert ta == tb and aa.keys() == ab.keys()
    for k in aa:
        np.testing.assert_array_equal(aa[k], ab[k], err_msg=k)


def test_the_loop_runs_far_ahead_of_the_observers_without_a_deadlock_and_sigint_leaves_them_alone() -> None:
    """Many times the backlog submitted without reading in between: the parent reads only
    when it must, neither side blocks for good; the values and the final states are those of
    the same observers stepped inline; a Ctrl-C (SIGINT to the process group) does not end
    the child."""

    def observers() -> dict[str, Any]:
        return {"sp": create("open-loop-sp", tank=TANK, fill=0.5),
                "dmtp": create("open-loop-dmtp", tank=TANK, fill=0.5)}

    inline, got = observers(), []
    proc = ObserverProcess(observers(), got.append, lambda *a: None)
    try:
        n = 12 * proc.backlog
        base = _inputs(200)
        inputs = [dataclasses.replace(base[i % 200], t_s=i * 0.01, dt_s=0.01 if i else 0.0) for i in range(n)]
        failures: dict[str, tuple[float, str]] = {}
        want = [step_observers(inline, inp, failures) for inp in inputs]
        for k, inp in enumerate(inputs):
            proc.submit(inp)
            if k == n // 2:
                assert proc.pid is not None
                os.kill(proc.pid, signal.SIGINT)
            assert proc.submitted - proc.received <= proc.backlog
        states = proc.states()
        assert proc.received == proc.submitted == n
        assert [tuple(tuple(v) for v in u) for u in got] == [tuple(tuple(v) for v in u) for u in want]
        for label, ob in inline.items():
            _states_equal(states[label], ob.state())
        assert not failures and all(math.isfinite(v[3]) for u in want for v in u)
    finally:
        proc.close()
    assert proc.pid is None
    proc.close()  # twice is harmless

