"""A read-only stage of the loop stepped in a second process, beside the coordinator.

The observation chain (sensing and observers) only reads: the fluid's free surface and two
vehicle outputs go in, readings and estimates come out, and nothing in the loop waits for
them until a row is written out. So on a machine with a second core it runs there while the
loop goes on (:class:`cosim.run.observation.ObservationChain`): the coordinator hands each step's
work over and carries on, the results come back in order and are written into the rows
recorded meanwhile. The child is a fork of the parent after set-up: the same code on the same
numbers, so the results are identical to running the stage inline (tested).

Protocol: frames ``<cI`` (kind, payload length) + payload, in order both ways.

- to the child: ``W`` up to :data:`BATCH` work items (a pickled list), ``Q`` send the stage's
  state after every item before it (the parent waits for it, :meth:`StageProcess.state`, or
  goes on and takes it when it comes, :meth:`StageProcess.request_state`), ``E`` finish;
- to the parent: ``R`` those items' results (a pickled list), ``S`` the state (pickle), ``X``
  the work raised (pickle: its type and message, and the traceback), after which the child ends.

Pickle is safe here: both ends are one program, parent and its own forked child, over pipes no
one else holds. Nothing can block for good: the parent writes without blocking and, when the
pipe to the child is full, reads results meanwhile (the child only ever blocks writing a
result, which the parent then reads); it reads at the latest when :data:`BACKLOG` items
are in flight, by :meth:`StageProcess.wait`, :meth:`StageProcess.state` and
:meth:`StageProcess.close`. The child ignores SIGINT and SIGTERM (the parent decides when a run
ends, and checkpoints first), gets SIGKILL when the parent dies (Linux), and keeps none of the
parent's other file descriptors.
"""

from __future__ import annotations

import fcntl
import os
import pickle
import select
import signal
import struct
import sys
import traceback
from collections.abc import Callable
from typing import Any

from cosim.adapters.solver_process import die_with_parent
from cosim.common.errors import SloshCosimError

HEADER = struct.Struct("<cI")
PIPE_BYTES = 1 << 20
"""Buffer asked for each pipe (Linux allows up to 1 MiB unprivileged; the kernel may give less)."""
BACKLOG = 256
"""Work items in flight at most: how far the loop may run ahead of the stage."""
BATCH = 8
"""Work items sent (and their results returned) together: one pickle and one write for eight
steps instead of each (the loop's side is the longer one)."""


def available() -> bool:
    """Whether this machine can step a stage beside the loop: Linux (fork, sized pipes, the
    parent-death signal) and at least two cores for this process."""
    return sys.platform.startswith("linux") and len(os.sched_getaffinity(0)) >= 2


def _read_exact(fd: int, n: int) -> bytes:
    """``n`` bytes from ``fd`` (blocking); fewer only at end of file."""
    parts, got = [], 0
    while got < n:
        b = os.read(fd, n - got)
        if not b:
            break
        parts.append(b)
        got += len(b)
    return b"".join(parts)


def _frame(kind: bytes, payload: bytes = b"") -> bytes:
    return HEADER.pack(kind, len(payload)) + payload


def _read_frame(fd: int) -> tuple[bytes, bytes] | None:
    """One whole frame from ``fd``; None at end of file (also in the middle of a frame)."""
    head = _read_exact(fd, HEADER.size)
    if len(head) < HEADER.size:
        return None
    kind, n = HEADER.unpack(head)
    payload = _read_exact(fd, n)
    return None if len(payload) < n else (kind, payload)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _pipe() -> tuple[int, int]:
    r, w = os.pipe()
    try:
        fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except OSError:  # a lower system limit: only means fewer bytes in flight
        pass
    return r, w


class StageProcess:
    """``work`` applied to every submitted item, in order, in a forked child (module docstring).

    ``work(item)`` runs in the child and returns the item's result; ``on_result(result)`` runs
    here for each, in submit order, whenever results are read; ``state()`` (in the child)
    gives the stage's state for :meth:`state`. Build it when the stage holds the state to
    continue from: the child starts as a copy of this process.
    """

    def __init__(self, work: Callable[[Any], Any], state: Callable[[], Any],
                 on_result: Callable[[Any], None], on_state: Callable[[Any], None] | None = None) -> None:
        self.on_result, self.on_state = on_result, on_state
        self._asked = 0
        """States asked for with :meth:`request_state` and not arrived yet."""
        self.submitted = self.received = 0
        self._batch: list[Any] = []
        """Items submitted but not sent yet (at most :data:`BATCH`)."""
        self._closed = False
        to_child, self._to_child = _pipe()
        self._from_child, from_child = _pipe()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the child: never returns
            os.close(self._to_child)
            os.close(self._from_child)
            _child(work, state, to_child, from_child, parent)
        self.pid: int | None = pid
        os.close(to_child)
        os.close(from_child)
        os.set_blocking(self._to_child, False)

    def submit(self, item: Any) -> None:
        while self.submitted - self.received >= BACKLOG:
            self._flush()
            self._receive()
        self._batch.append(item)
        self.submitted += 1
        if len(self._batch) >= BATCH:
            self._flush()

    def wait(self) -> None:
        """Read the results of everything submitted."""
        self._flush()
        while self.received < self.submitted:
            self._receive()

    def state(self) -> Any:
        """The stage's state after every submitted item (the child's ``state()``)."""
        self._flush()
        self._send(_frame(b"Q"))
        while True:
            kind, payload = self._receive()
            if kind == b"S":
                return pickle.loads(payload)

    def request_state(self) -> None:
        """Ask for the stage's state after every submitted item without waiting for it: it goes
        to ``on_state`` when it arrives (read by :meth:`poll` or any later read)."""
        self._flush()
        self._send(_frame(b"Q"))
        self._asked += 1

    def poll(self, wait: bool = False) -> None:
        """Read whatever the child has sent so far, without waiting for more (``wait``: until
        every state asked for with :meth:`request_state` has come)."""
        if wait:
            self._flush()
            while self._asked:
                self._receive()
        while select.select([self._from_child], [], [], 0.0)[0]:
            self._receive()

    def close(self) -> None:
        """Read what is still to come, end the child and reap it (safe to call twice; after a
        failure whatever did not arrive is lost)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.pid is not None:
                self._flush()
                self._send(_frame(b"E"))
                self.wait()
        except (OSError, SloshCosimError):
            pass
        finally:
            os.close(self._to_child)
            os.close(self._from_child)
            self._reap(block=True)

    def _flush(self) -> None:
        """Send the items of the batch so far (one frame)."""
        if self._batch:
            batch, self._batch = self._batch, []
            self._send(_frame(b"W", pickle.dumps(batch, pickle.HIGHEST_PROTOCOL)))

    def _send(self, data: bytes) -> None:
        """Write ``data`` to the child; while its pipe is full, read results (so that a child
        blocked writing one goes on)."""
        view = memoryview(data)
        while view:
            try:
                view = view[os.write(self._to_child, view):]
            except BlockingIOError:
                readable, _, _ = select.select([self._from_child], [self._to_child], [])
                if readable:
                    self._receive()
            except BrokenPipeError:
                self._died()

    def _receive(self) -> tuple[bytes, bytes]:
        got = _read_frame(self._from_child)
        if got is None:
            self._died()
        kind, payload = got  # type: ignore[misc]  # _died raised
        if kind == b"R":
            for result in pickle.loads(payload):
                self.received += 1
                self.on_result(result)
        elif kind == b"S" and self._asked:  # the answer to request_state, not to state()
            self._asked -= 1
            if self.on_state is not None:
                self.on_state(pickle.loads(payload))
            return b"s", payload
        elif kind == b"X":
            what, trace = pickle.loads(payload)
            err = SloshCosimError(f"{what} (in the observation chain's process)")
            err.add_note(f"the chain process's traceback:\n{trace}")
            raise err
        return kind, payload

    def _reap(self, block: bool) -> str:
        """Collect the child if it has ended (``block``: wait for it); how it ended, or ""."""
        if self.pid is None:
            return ""
        pid, code = os.waitpid(self.pid, 0 if block else os.WNOHANG)
        if not pid:
            return ""
        self.pid = None
        return f"signal {os.WTERMSIG(code)}" if os.WIFSIGNALED(code) else f"exit code {os.WEXITSTATUS(code)}"

    def _died(self) -> None:
        how = self._reap(block=False)
        raise SloshCosimError(f"the observation chain's process ended unexpectedly{f' ({how})' if how else ''}; "
                              "the run keeps its last checkpoint (slosh-cosim run --resume continues it; "
                              "--one-process keeps it in the loop's own process)")


def _close_inherited(keep: set[int]) -> None:
    """Close every file descriptor the fork copied but the child does not use (a fluid
    solver's pipes, sockets, the run's files), so that the parent's closing them means what it
    says (a solver sees its end of file, a peer its connection close)."""
    try:
        fds = [int(n) for n in os.listdir("/proc/self/fd")]
    except OSError:
        return
    for fd in fds:
        if fd not in keep:
            try:
                os.close(fd)
            except OSError:  # the directory listing's own descriptor, already gone
                pass


def _child(work: Callable[[Any], Any], state: Callable[[], Any], rfd: int, wfd: int, parent: int) -> None:
    """The child's loop (never returns: ``os._exit``, so that none of the parent's clean-up runs twice)."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        die_with_parent()
        if os.getppid() != parent:  # the parent died before the signal was set
            os._exit(1)
        _close_inherited(keep={0, 1, 2, rfd, wfd})
        while (got := _read_frame(rfd)) is not None:
            kind, payload = got
            if kind == b"W":
                results = [work(item) for item in pickle.loads(payload)]
                _write_all(wfd, _frame(b"R", pickle.dumps(results, pickle.HIGHEST_PROTOCOL)))
            elif kind == b"Q":
                _write_all(wfd, _frame(b"S", pickle.dumps(state(), pickle.HIGHEST_PROTOCOL)))
            else:
                break
    except BaseException as exc:  # noqa: BLE001 - report anything to the parent, then end
        code = 1
        first = str(exc).splitlines()[0] if str(exc) else ""
        try:
            _write_all(wfd, _frame(b"X", pickle.dumps((f"{type(exc).__name__}: {first}", traceback.format_exc()))))
        except OSError:
            pass
    os._exit(code)
