"""The observers of a run stepped in a second process, beside the coordinator's loop.

Observers only read (:class:`cosim.observers.ObserverInputs`: the noisy IMU and the board
reading) and nothing in the loop waits for their estimates until a row is written out, so
on a machine with a second core they can run there while the loop goes on: the coordinator
hands each update over and carries on, their estimates come back in order and are written
into the rows recorded meanwhile (:class:`cosim.observation.ObservationChain`). The
arithmetic is the same code on the same numbers in a copy of the same process, so the
results are identical to running them inline (tested).

Protocol (two pipes, both directions in order):

- to the child, fixed records ``<c7d``: ``U`` one observer update (t, dt, a_y, roll rate,
  smoothed and raw reading, flags: bit 0 smoothed given, bit 1 raw given, bit 2 sensor ok),
  ``Q`` send the observers' state, ``E`` finish;
- to the parent, frames ``<cI`` (kind, payload length) + payload: ``R`` one update's values
  (per observer: SP angle, Fy, Fz, Mx, reading used), ``F`` an observer failed (JSON: label,
  t, error), ``S`` the observers' states (pickle: parent and child are one program),
  ``X`` the child itself failed (its traceback).

No deadlock by construction: the parent never has more than :attr:`ObserverProcess.backlog`
updates in flight, and that many records and their results fit in the pipes' buffers, so
neither side ever blocks on a write. The child ignores SIGINT and SIGTERM (the parent decides
when a run ends, and checkpoints first) and gets SIGKILL when the parent dies (Linux).
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import pickle
import signal
import struct
import sys
import traceback
from collections.abc import Callable
from typing import Any

from adapters.solver_process import die_with_parent
from cosim.errors import SloshCosimError
from cosim.observers import ObserverInputs
from cosim.observers.base import Observer

RECORD = struct.Struct("<c7d")
HEADER = struct.Struct("<cI")
PIPE_BYTES = 1 << 20
"""Buffer asked for each pipe (Linux allows up to 1 MiB unprivileged; the kernel may give less)."""

Values = tuple[float, float, float, float, float]
"""One observer's values of one update: SP angle [rad], Fy [N], Fz [N], Mx [N m], reading used (0/1)."""
FAILED: Values = (math.nan, math.nan, math.nan, math.nan, 0.0)


def available() -> bool:
    """Whether this machine can run the observers beside the loop: Linux (fork, pipes that
    can be sized, parent-death signal) and at least two cores for this process."""
    return sys.platform.startswith("linux") and len(os.sched_getaffinity(0)) >= 2


def step_observers(observers: dict[str, Observer], inp: ObserverInputs,
                   failures: dict[str, tuple[float, str]]) -> list[Values]:
    """One update of every observer that has not failed, in order; an observer that raises is
    entered in ``failures`` (label -> (t [s], first line of the error)) and gives NaN from then
    on (one diverging observer must not end the run). The one loop of both the inline chain and
    the child process."""
    out: list[Values] = []
    for label, ob in observers.items():
        if label in failures:
            out.append(FAILED)
            continue
        try:
            est = ob.update(inp)
        except Exception as exc:  # noqa: BLE001 - one diverging observer must not end the run
            first = str(exc).splitlines()[0] if str(exc) else ""
            failures[label] = (inp.t_s, f"{type(exc).__name__}: {first[:300]}")
            out.append(FAILED)
            continue
        out.append((est.theta_sp_rad, *est.loads, est.extra.get("sensor_used", 0.0)))
    return out


def _encode(inp: ObserverInputs) -> bytes:
    flags = ((inp.theta_surf_rad is not None) | (inp.theta_surf_raw_rad is not None) << 1
             | bool(inp.sensor_ok) << 2)
    return RECORD.pack(b"U", inp.t_s, inp.dt_s, inp.imu_ay_mps2, inp.imu_roll_rate_radps,
                       math.nan if inp.theta_surf_rad is None else inp.theta_surf_rad,
                       math.nan if inp.theta_surf_raw_rad is None else inp.theta_surf_raw_rad, float(flags))


def _decode(rec: tuple[Any, ...]) -> ObserverInputs:
    _, t, dt, ay, rate, th, raw, f = rec
    flags = int(f)
    return ObserverInputs(t_s=t, dt_s=dt, imu_ay_mps2=ay, imu_roll_rate_radps=rate,
                          theta_surf_rad=th if flags & 1 else None, sensor_ok=bool(flags & 4),
                          theta_surf_raw_rad=raw if flags & 2 else None)


def _read_exact(fd: int, n: int) -> bytes:
    """``n`` bytes from ``fd``; fewer only at end of file."""
    parts, got = [], 0
    while got < n:
        b = os.read(fd, n - got)
        if not b:
            break
        parts.append(b)
        got += len(b)
    return b"".join(parts)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _frame(kind: bytes, payload: bytes) -> bytes:
    return HEADER.pack(kind, len(payload)) + payload


def _pipe() -> tuple[int, int]:
    r, w = os.pipe()
    try:
        fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except OSError:  # a lower system limit: the backlog follows the size actually given
        pass
    return r, w


class ObserverProcess:
    """The observers of one run in a forked child (module docstring).

    ``submit`` hands one update over; results are read as they come (``on_values(values)``
    per update, in submit order; ``on_failure(label, t_s, error)``), at the latest by
    :meth:`wait` (everything submitted), :meth:`states` and :meth:`close`. Build it when
    the observers hold the state to continue from: the child starts as a copy of them.
    """

    def __init__(self, observers: dict[str, Observer], on_values: Callable[[list[Values]], None],
                 on_failure: Callable[[str, float, str], None]) -> None:
        self.labels = list(observers)
        self.on_values, self.on_failure = on_values, on_failure
        self._values = struct.Struct(f"<{5 * len(self.labels)}d")
        to_child, self._to_child = _pipe()
        self._from_child, from_child = _pipe()
        room = min(fcntl.fcntl(self._to_child, fcntl.F_GETPIPE_SZ), fcntl.fcntl(from_child, fcntl.F_GETPIPE_SZ))
        frame = HEADER.size + self._values.size + 400  # a failure frame may ride along
        self.backlog = max(1, room // (2 * max(frame, RECORD.size)))
        """Updates in flight at most (half the smaller pipe's buffer holds their records or results)."""
        self.submitted = self.received = 0
        self._closed = False
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the child: never returns
            os.close(self._to_child)
            os.close(self._from_child)
            _child(observers, to_child, from_child, self._values, parent)
        self.pid: int | None = pid
        os.close(to_child)
        os.close(from_child)

    def submit(self, inp: ObserverInputs) -> None:
        while self.submitted - self.received >= self.backlog:
            self._read_frame()
        try:
            _write_all(self._to_child, _encode(inp))
        except BrokenPipeError:
            self._died()
        self.submitted += 1

    def wait(self) -> None:
        """Read the results of everything submitted."""
        while self.received < self.submitted:
            self._read_frame()

    def states(self) -> dict[str, Any]:
        """Every observer's :meth:`state` after all submitted updates (label -> state)."""
        try:
            _write_all(self._to_child, RECORD.pack(b"Q", *([0.0] * 7)))
        except BrokenPipeError:
            self._died()
        while True:
            kind, payload = self._read_frame()
            if kind == b"S":
                states: dict[str, Any] = pickle.loads(payload)  # from our own forked child, never from outside
                return states

    def close(self) -> None:
        """Read what is still to come, end the child and reap it (safe to call twice; after a
        failure whatever did not arrive is lost)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.pid is not None:
                _write_all(self._to_child, RECORD.pack(b"E", *([0.0] * 7)))
                self.wait()
        except (OSError, SloshCosimError):
            pass
        finally:
            os.close(self._to_child)
            os.close(self._from_child)
            self._reap(block=True)

    def _reap(self, block: bool) -> str:
        """Collect the child if it has ended (``block``: wait for it); how it ended, or ""."""
        if self.pid is None:
            return ""
        pid, code = os.waitpid(self.pid, 0 if block else os.WNOHANG)
        if not pid:
            return ""
        self.pid = None
        return f"signal {os.WTERMSIG(code)}" if os.WIFSIGNALED(code) else f"exit code {os.WEXITSTATUS(code)}"

    def _read_frame(self) -> tuple[bytes, bytes]:
        head = _read_exact(self._from_child, HEADER.size)
        if len(head) < HEADER.size:
            self._died()
        kind, n = HEADER.unpack(head)
        payload = _read_exact(self._from_child, n)
        if len(payload) < n:
            self._died()
        if kind == b"R":
            v = self._values.unpack(payload)
            self.received += 1
            self.on_values([v[5 * i:5 * i + 5] for i in range(len(self.labels))])
        elif kind == b"F":
            f = json.loads(payload)
            self.on_failure(f["label"], float(f["t"]), f["error"])
        elif kind == b"X":
            raise SloshCosimError(f"observers: the observer process failed:\n{payload.decode(errors='replace')}")
        return kind, payload

    def _died(self) -> None:
        how = self._reap(block=False)
        raise SloshCosimError(f"observers: the observer process ended unexpectedly{f' ({how})' if how else ''}; "
                              "the run keeps its last checkpoint (slosh-cosim run --resume continues it; "
                              "--observers-inline runs them in the loop's own process)")


def _child(observers: dict[str, Observer], rfd: int, wfd: int, values: struct.Struct, parent: int) -> None:
    """The child's loop (never returns: ``os._exit``, so that none of the parent's clean-up runs twice)."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        die_with_parent()
        if os.getppid() != parent:  # the parent died before the signal was set
            os._exit(1)
        failures: dict[str, tuple[float, str]] = {}
        while True:
            rec = _read_exact(rfd, RECORD.size)
            if len(rec) < RECORD.size:
                break
            fields = RECORD.unpack(rec)
            kind = fields[0]
            if kind == b"U":
                before = set(failures)
                vals = step_observers(observers, _decode(fields), failures)
                out = b"".join(_frame(b"F", json.dumps({"label": label, "t": failures[label][0],
                                                        "error": failures[label][1]}).encode())
                               for label in failures if label not in before)
                _write_all(wfd, out + _frame(b"R", values.pack(*(x for v in vals for x in v))))
            elif kind == b"Q":
                _write_all(wfd, _frame(b"S", pickle.dumps({label: ob.state()  # type: ignore[attr-defined]
                                                           for label, ob in observers.items()})))
            else:
                break
    except BaseException:  # noqa: BLE001 - report anything to the parent, then end
        code = 1
        try:
            _write_all(wfd, _frame(b"X", traceback.format_exc().encode()))
        except OSError:
            pass
    os._exit(code)
