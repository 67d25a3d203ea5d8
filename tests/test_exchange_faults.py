"""Every fault of an external solver (dead, hanging, killed, garbage, wrong version, wrong run
id, stale flag, truncated, oversized, error reply) ends within the timeout in an
ExternalFluidError naming backend, step and time and quoting the solver log; the solver is
``tests/exchange_support.py`` run as a script."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.exchange_support import FAST, REPO, THIS, run_with_fluid


# ================================================================================================
# faults: always a clear error within the timeout, never a hang
# ================================================================================================
def _faulty(transport: str, fault: str, at: int = 2, where: Path | None = None) -> dict[str, Any]:
    """Options of an external backend launching this file as a faulty solver (exchange and
    log directory ``where``; a failed adapter keeps it for the post-mortem)."""
    cmd = ["{python}", str(THIS), "--fault", fault, "--at", str(at), "--backend", "{backend}", "--transport",
           "{transport}", "--run-id", "{run_id}", "--parent-pid", "{parent_pid}"]
    cmd += ["--exchange-dir", "{exchange_dir}"] if transport == "files" else ["--endpoint", "{endpoint}", "--connect"]
    return {"serve": "fake", "command": cmd, **FAST, **({"exchange_dir": str(where)} if where else {})}


def _drive(a: Any, n: int = 6) -> None:
    from cosim.contract import FluidInit
    from cosim.physics.tank import EllipticalTank

    a.start(FluidInit(EllipticalTank(), 0.5, 0.0, 0.01))
    for k in range(n):
        a.step(k, 0.01 * k, 0.01, np.zeros(5), np.full(5, 0.1))


FAULTS = [  # (transport, fault, at, expected text)
    ("files", "die", 2, "died \\(exit code 7\\)"), ("zmq", "die", 2, "died \\(exit code 7\\)|disconnected"),
    ("files", "hang", 2, "no reply within 1 s.*hangs"), ("zmq", "hang", 2, "no reply within 1 s.*hangs"),
    ("files", "garbage", 2, "garbage from the solver: bad reply: not UTF-8"),
    ("zmq", "garbage", 2, "garbage from the solver: bad reply: not UTF-8"),
    ("files", "wrong-version", 2, "wrong protocol version in reply: got 99; allowed: 1"),
    ("zmq", "wrong-version", -1, "wrong protocol version in reply: got 99; allowed: 1"),
    ("files", "wrong-run-id", 2, "stale reply: run id 'another-run'"),
    ("zmq", "wrong-seq", 3, "stale reply: seq 4, expected 5"),
    ("files", "stale-flag", 2, "stale flag .*run id 'old-run-0001'"),
    ("files", "truncated", 2, "truncated message"), ("zmq", "truncated", 2, "not valid JSON .*truncated"),
    ("files", "oversized", 2, "oversized"), ("zmq", "oversized", 2, "oversized"),
    ("zmq", "die", -1, "start \\(t=0.0000 s\\): .*(died|disconnected)"),
    ("zmq", "bad-truth", -1, "truth model is not a valid pendulum .*sp.L_m"),
]


def _one_fault(transport: str, fault: str, at: int, where: Path) -> tuple[str, float]:
    """(error message or "no error: ...", seconds until the error)."""
    import cosim.adapters.external as E

    t0 = time.perf_counter()
    a = None
    try:
        a = E.ExternalFluid(transport, _faulty(transport, fault, at, where))
        _drive(a)
        return "no error: the run went through", time.perf_counter() - t0
    except E.ExternalFluidError as exc:
        return str(exc), time.perf_counter() - t0
    finally:
        if a is not None:
            a.close()


@pytest.fixture(scope="module")
def fault_results(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str, int], tuple[str, float]]:
    """All fault cases at once (a few in parallel: most of the time is solver start-up)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {(t, f, at): pool.submit(_one_fault, t, f, at, tmp_path_factory.mktemp(f"{t}-{f}"))
                   for t, f, at, _ in FAULTS}
        return {key: fut.result(timeout=120) for key, fut in futures.items()}


@pytest.mark.parametrize("transport,fault,at,text", FAULTS)
def test_faults_give_clear_errors(transport: str, fault: str, at: int, text: str,
                                  fault_results: dict[tuple[str, str, int], tuple[str, float]]) -> None:
    msg, seconds = fault_results[(transport, fault, at)]
    where = "start (t=0.0000 s)" if at < 0 else f"step {at} (t={0.01 * at:.4f} s)"
    assert msg.startswith(f"fluid external-{transport}(fake): {where}: "), msg
    assert __import__("re").search(text, msg), msg
    assert "solver.log (last lines)" in msg and f"fault {fault} now" in msg, msg
    assert seconds < 25.0  # start-up (<= start_timeout_s 20 s on a loaded machine) + timeout_s


def test_coordinator_run_with_a_dying_solver_fails_cleanly(tmp_path: Path) -> None:
    """The run directory keeps what was recorded before the failure and says where it failed."""
    import cosim.adapters.external  # noqa: F401

    cmd = json.dumps(_faulty("zmq", "die", 150)["command"])
    res = run_with_fluid(tmp_path, f"{{backend: external-zmq, serve: dmtp, timeout_s: 5, command: {cmd}, "
                         f"exchange_dir: {tmp_path / 'x'}}}", "run")
    assert res.status == "failed"
    assert res.message.startswith("ExternalFluidError: fluid external-zmq(dmtp): step 150 (t=1.5000 s): "), res.message
    assert "fault die now" in res.message
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "failed"
    assert res.signals["time_s"][-1] == pytest.approx(1.5)


def test_never_answering_solver_times_out_at_start(tmp_path: Path) -> None:
    import cosim.adapters.external as E

    t0 = time.perf_counter()
    with pytest.raises(E.ExternalFluidError, match=r"^fluid external-zmq\(fake\): start \(t=0.0000 s\): no reply "
                                                   r"within 4 s.*hangs or is too slow for start_timeout_s") as info:
        E.ExternalFluid("zmq", {**_faulty("zmq", "hang", -1, tmp_path), "start_timeout_s": 4.0})
    assert "fault hang now" in str(info.value)
    assert time.perf_counter() - t0 < 12.0


def test_error_reply_and_launch_failures(tmp_path: Path) -> None:
    import cosim.adapters.external as E

    a = E.ExternalFluid("files", _faulty("files", "none", where=tmp_path / "a"))
    try:
        from cosim.contract import FluidInit
        from cosim.physics.tank import EllipticalTank

        a.start(FluidInit(EllipticalTank(), 0.5, 0.0, 0.01))
        with pytest.raises(E.ExternalFluidError, match=r"step 3 \(t=0.0300 s\): the solver reports an error: "
                                                       r"ValueError: non-finite kinematics"):
            a.step(3, 0.03, 0.01, np.zeros(5), np.full(5, np.nan))
    finally:
        a.close()
    with pytest.raises(E.ExternalFluidError, match=r"start .*died \(exit code 2\)"):
        E.ExternalFluid("zmq", {**FAST, "exchange_dir": str(tmp_path / "b"), "serve": "x", "command": ["{python}", "-c",
                                                                                       "import sys; sys.exit(2)"]})
    with pytest.raises(E.ExternalFluidError, match="bad placeholder"):
        E.ExternalFluid("files", {**FAST, "exchange_dir": str(tmp_path / "c"), "command": ["{nope}"]})


def _kill_when_logged(log: Path, kill: Any, text: bytes = b"fault kill-me now", limit_s: float = 20.0) -> None:
    """Call ``kill()`` (in a thread) once ``text`` shows in ``log``: the solver is mid-step."""

    def watch() -> None:
        deadline = time.monotonic() + limit_s
        while time.monotonic() < deadline:
            if log.exists() and text in log.read_bytes():
                break
            time.sleep(0.02)
        kill()

    threading.Thread(target=watch, daemon=True).start()


def test_killed_mid_step_and_process_cleanup(tmp_path: Path) -> None:
    import cosim.adapters.external as E

    a = E.ExternalFluid("zmq", _faulty("zmq", "kill-me", 3, tmp_path))
    pid = a.proc.pid  # type: ignore[union-attr]
    _kill_when_logged(a.dir / "solver.log", lambda: os.kill(pid, signal.SIGKILL))
    with pytest.raises(E.ExternalFluidError, match=r"step 3 \(t=0.0300 s\): .*(killed by signal 9|disconnected)"):
        _drive(a)
    a.close()
    assert a.proc is not None and a.proc.poll() is not None
    assert a.dir.exists() and (a.dir / "solver.log").exists()  # kept after a failure


def test_launch_false_connects_to_a_running_server(tmp_path: Path) -> None:
    """An already running solver (bound endpoint, no run id given): works; then it is killed
    mid-run and the next step fails clearly (socket disconnect or pid check)."""
    import cosim.adapters.external as E

    ep = f"ipc://{tmp_path}/fluid.sock"
    log = tmp_path / "server.log"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    with open(log, "wb") as f:
        proc = subprocess.Popen([sys.executable, str(THIS), "--fault", "kill-me", "--at", "4", "--backend", "fake",
                                 "--transport", "zmq", "--endpoint", ep], stdout=f, stderr=subprocess.STDOUT,
                                cwd=str(REPO), env=env)
    try:
        deadline = time.monotonic() + 20
        while b"fault server" not in log.read_bytes() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        a = E.ExternalFluid("zmq", {"launch": False, "endpoint": ep, "serve": "fake", **FAST,
                                "exchange_dir": str(tmp_path / "x")})
        _kill_when_logged(log, proc.kill)
        with pytest.raises(E.ExternalFluidError, match=r"step 4 \(t=0.0400 s\): .*(disconnected|is gone)") as info:
            _drive(a)
        assert "no solver log" in str(info.value)
        a.close()
    finally:
        proc.kill()
        proc.wait(5)


def test_cli_fluid_serve_is_registered() -> None:
    from cosim.cli import build_parser

    a = build_parser().parse_args(["fluid-serve", "--backend", "dmtp", "--transport", "zmq", "--endpoint",
                                   "tcp://127.0.0.1:5555"])
    assert a.backend == "dmtp" and a.transport == "zmq"


@pytest.mark.parametrize("argv,text", [
    (["--backend", "nope", "--transport", "zmq", "--endpoint", "tcp://127.0.0.1:5599"],
     "--backend: got 'nope'; allowed: dmtp, "),
    (["--backend", "external-zmq", "--transport", "zmq", "--endpoint", "tcp://127.0.0.1:5599"],
     "--backend: got 'external-zmq'"),
    (["--backend", "dmtp", "--transport", "files"], "--transport files needs --exchange-dir"),
])
def test_fluid_serve_refuses_bad_arguments_before_serving(argv: list[str], text: str,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    from cosim.cli import main

    assert main(["fluid-serve", *argv]) == 2
    assert text in capsys.readouterr().err

