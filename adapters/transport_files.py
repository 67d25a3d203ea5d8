"""File-flag transport: two data files and two flag files in an exchange directory.

Layout of the exchange directory (spec: PROTOCOL.md, "File transport")::

    request.json  request.flag   written by the coordinator, consumed (deleted) by the solver
    reply.json    reply.flag     written by the solver, consumed (deleted) by the coordinator

A writer writes ``X.json`` then ``X.flag``, each to a temporary name in the same directory
and renamed into place (atomic on POSIX file systems), so a reader never sees half a file.
The flag is a small JSON object ``{"run_id": ..., "seq": ..., "bytes": ...}``: the reader
checks the run id and sequence number (a flag left over from an old run is rejected) and that
the data file has exactly ``bytes`` bytes (a truncated file is rejected), then deletes the
flag and the data file and hands the data on. Readers poll with sleeps growing from 20 us to
0.2 ms (``SPIN_S``, ``NAP_MAX_S``), so a quick peer is noticed within a fraction of a millisecond.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

from cosim.adapters.protocol import MAX_MESSAGE_BYTES, PeerGone, PeerTimeout, ProtocolError

REQUEST, REPLY = "request", "reply"
ALIVE_CHECK_S = 0.02
"""How often a waiting reader asks whether the peer process still lives [s]."""
SPIN_S = 0.0
"""A reader polls without sleeping for this long [s], then with sleeps growing from 20 us to
NAP_MAX_S. 0: sleep at once (best on a busy 2-core machine, where spinning readers steal the CPU
the peer needs); raise it on an idle many-core machine for a lower latency."""
NAP_MAX_S = 2e-4


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Unlike :func:`cosim.run.record.write_atomic` it does not fsync: exchange files live for one
    step and an fsync per message would cost milliseconds on the hot path."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def post(directory: Path, which: str, data: bytes, run_id: str, seq: int) -> None:
    """Publish one message: data file first, then its flag."""
    write_atomic(directory / f"{which}.json", data)
    flag = json.dumps({"run_id": run_id, "seq": seq, "bytes": len(data)}, separators=(",", ":"))
    write_atomic(directory / f"{which}.flag", flag.encode())


def parse_flag(raw: bytes, where: Path) -> tuple[str, int, int]:
    """(run_id, seq, bytes) of a flag file (ProtocolError if malformed)."""
    try:
        obj = json.loads(raw.decode("utf-8"))
        run_id, seq, n = obj["run_id"], obj["seq"], obj["bytes"]
        if not (isinstance(run_id, str) and isinstance(seq, int) and isinstance(n, int)) or seq < 0 or n < 0:
            raise ValueError("field types")
    except Exception as exc:
        raise ProtocolError(f"bad flag file {where}: {type(exc).__name__}: {exc}: {raw[:80]!r}") from None
    return run_id, seq, n


def take(directory: Path, which: str, flag_raw: bytes) -> tuple[str, int, bytes]:
    """Read the data of a present flag, check its size, delete both; (run_id, seq, data)."""
    fpath, dpath = directory / f"{which}.flag", directory / f"{which}.json"
    try:
        run_id, seq, n = parse_flag(flag_raw, fpath)
        if n > MAX_MESSAGE_BYTES:
            raise ProtocolError(f"oversized message: {dpath} flag announces {n} bytes; allowed: at most "
                                f"{MAX_MESSAGE_BYTES}")
        try:
            size = dpath.stat().st_size
            if size > MAX_MESSAGE_BYTES:
                raise ProtocolError(f"oversized message: {dpath} has {size} bytes; allowed: at most "
                                    f"{MAX_MESSAGE_BYTES}")
            data = dpath.read_bytes()
        except FileNotFoundError:
            raise ProtocolError(f"flag {fpath} (run {run_id}, seq {seq}) without its data file {dpath}") from None
        if len(data) != n:
            raise ProtocolError(f"truncated message: {dpath} has {len(data)} bytes, its flag announces {n}")
    finally:
        for p in (fpath, dpath):
            try:
                p.unlink()
            except FileNotFoundError:
                pass
    return run_id, seq, data


def wait_flag(path: Path, timeout_s: float, alive: Callable[[], str | None] | None) -> bytes | None:
    """Poll for ``path``; its content, or None after ``timeout_s``. ``alive()`` returning a reason
    string (the peer died) raises PeerGone."""
    t0 = time.perf_counter()
    deadline = t0 + timeout_s
    next_check = t0 + ALIVE_CHECK_S
    nap = 0.0
    while True:
        try:
            with open(path, "rb") as f:
                return f.read()
        except FileNotFoundError:
            pass
        now = time.perf_counter()
        if now >= deadline:
            return None
        if alive is not None and now >= next_check:
            reason = alive()
            if reason:
                raise PeerGone(reason)
            next_check = now + ALIVE_CHECK_S
        if now - t0 > SPIN_S:
            nap = min(NAP_MAX_S, max(2e-5, nap * 1.5))
            time.sleep(nap)


class FileClient:
    """Coordinator end: posts requests, waits for the matching reply."""

    def __init__(self, directory: Path, run_id: str) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.run_id = run_id
        self.clear()

    def describe(self) -> str:
        return f"exchange directory {self.dir}"

    def clear(self) -> None:
        """Remove any message files left over from an earlier run."""
        for which in (REQUEST, REPLY):
            for ext in ("flag", "json"):
                try:
                    (self.dir / f"{which}.{ext}").unlink()
                except FileNotFoundError:
                    pass

    def send(self, data: bytes, seq: int, timeout_s: float = 30.0,
             alive: Callable[[], str | None] | None = None) -> None:
        """Post one request (never waits: the directory is the queue)."""
        post(self.dir, REQUEST, data, self.run_id, seq)

    def recv(self, seq: int, timeout_s: float, alive: Callable[[], str | None] | None = None) -> bytes:
        raw = wait_flag(self.dir / f"{REPLY}.flag", timeout_s, alive)
        if raw is None:
            raise PeerTimeout(f"no reply within {timeout_s:g} s ({self.dir / (REPLY + '.flag')} never appeared)")
        run_id, got, data = take(self.dir, REPLY, raw)
        if run_id != self.run_id:
            raise ProtocolError(f"stale flag {self.dir / (REPLY + '.flag')}: run id {run_id!r}, this run is "
                                f"{self.run_id!r} (a solver from another run writes into this exchange directory?)")
        if got != seq:
            raise ProtocolError(f"stale flag {self.dir / (REPLY + '.flag')}: sequence number {got}, expected {seq}")
        return data

    def close(self) -> None:
        pass


class FileServer:
    """Solver end: waits for requests, posts replies. With ``run_id`` set, request flags of
    other runs are deleted and reported through ``log`` instead of being answered."""

    def __init__(self, directory: Path, run_id: str | None = None,
                 log: Callable[[str], None] | None = None) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.run_id = run_id
        self.log = log or (lambda s: None)
        self._reply_to: tuple[str, int] = (run_id or "", 0)

    def recv(self, timeout_s: float) -> bytes | None:
        """The next request's data, or None if none arrived within ``timeout_s``."""
        deadline = time.perf_counter() + timeout_s
        while True:
            left = deadline - time.perf_counter()
            raw = wait_flag(self.dir / f"{REQUEST}.flag", max(0.0, left), None)
            if raw is None:
                return None
            try:
                run_id, seq, data = take(self.dir, REQUEST, raw)
            except ProtocolError as exc:
                self.log(f"rejected request: {exc}")
                continue
            if self.run_id is not None and run_id != self.run_id:
                self.log(f"rejected stale request flag of run {run_id!r} (serving run {self.run_id!r})")
                continue
            self._reply_to = (run_id, seq)
            return data

    def send(self, data: bytes) -> None:
        """Post the reply to the last request."""
        post(self.dir, REPLY, data, *self._reply_to)

    def close(self) -> None:
        pass
