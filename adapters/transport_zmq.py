"""ZeroMQ transport: REQ (coordinator) / REP (solver), one frame per message.

Either end may bind; the default when the coordinator launches the solver is that the
coordinator binds ``tcp://127.0.0.1:*`` (a free port) and passes the actual endpoint to the
solver, which connects. A solver started by hand binds its endpoint and the coordinator
connects (``launch: false``). Waits are polls in short slices with a deadline; a socket
monitor turns a disconnect of the peer during a wait into :class:`PeerGone`, and ``alive()``
(the coordinator's check of the launched process) is asked between slices. LINGER is 0:
closing never blocks on undelivered messages.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import zmq
from zmq.utils.monitor import recv_monitor_message

from cosim.adapters.protocol import MAX_MESSAGE_BYTES, PeerGone, PeerTimeout, ProtocolError

SLICE_S = 0.02
"""Poll slice between liveness checks [s]."""


class _End:
    def __init__(self, kind: int, endpoint: str, bind: bool) -> None:
        self.ctx = zmq.Context()
        self.sock = self.ctx.socket(kind)
        self.sock.setsockopt(zmq.LINGER, 0)
        # a hostile peer cannot make us buffer much more than the limit (beyond 2x: zmq drops it)
        self.sock.setsockopt(zmq.MAXMSGSIZE, 2 * MAX_MESSAGE_BYTES)
        self.monitor = self.sock.get_monitor_socket(zmq.EVENT_DISCONNECTED | zmq.EVENT_ACCEPTED |
                                                    zmq.EVENT_CONNECTED)
        try:
            if bind:
                self.sock.bind(endpoint)
                self.endpoint = self.sock.getsockopt_string(zmq.LAST_ENDPOINT)
            else:
                self.sock.connect(endpoint)
                self.endpoint = endpoint
        except zmq.ZMQError as exc:
            self.close()
            raise PeerGone(f"cannot {'bind' if bind else 'connect'} {endpoint}: {exc}") from None
        self.poller = zmq.Poller()
        self.poller.register(self.sock, zmq.POLLIN)
        self.poller.register(self.monitor, zmq.POLLIN)
        self.connected = 0

    def describe(self) -> str:
        return f"endpoint {self.endpoint}"

    def _events(self) -> bool:
        """Drain monitor events; True if the peer disconnected."""
        gone = False
        while self.monitor.poll(0):
            ev = recv_monitor_message(self.monitor)["event"]
            if ev in (zmq.EVENT_ACCEPTED, zmq.EVENT_CONNECTED):
                self.connected += 1
            elif ev == zmq.EVENT_DISCONNECTED:
                self.connected -= 1
                gone = True
        return gone

    def _wait(self, timeout_s: float, alive: Callable[[], str | None] | None, fail_on_disconnect: bool
              ) -> bytes | None:
        deadline = time.perf_counter() + timeout_s
        while True:
            left = deadline - time.perf_counter()
            if left <= 0:
                return None
            ready = dict(self.poller.poll(int(min(left, SLICE_S) * 1000) + 1))
            if self.sock in ready:
                data = self.sock.recv(copy=True)
                if len(data) > MAX_MESSAGE_BYTES:
                    raise ProtocolError(f"oversized message: {len(data)} bytes; allowed: at most {MAX_MESSAGE_BYTES}")
                return data
            if self.monitor in ready and self._events() and fail_on_disconnect:
                raise PeerGone(f"the peer disconnected from {self.endpoint}")
            if alive is not None:
                reason = alive()
                if reason:
                    raise PeerGone(reason)

    def close(self) -> None:
        try:
            self.sock.disable_monitor()
        except (zmq.ZMQError, AttributeError):
            pass
        for s in (getattr(self, "monitor", None), getattr(self, "sock", None)):
            if s is not None:
                try:
                    s.close(linger=0)
                except zmq.ZMQError:
                    pass
        self.ctx.term()


class ZmqClient(_End):
    """Coordinator end (REQ)."""

    def __init__(self, endpoint: str, bind: bool) -> None:
        super().__init__(zmq.REQ, endpoint, bind)

    def send(self, data: bytes, seq: int, timeout_s: float = 30.0,
             alive: Callable[[], str | None] | None = None) -> None:
        """Send one request; waits up to ``timeout_s`` for a peer to be there (a bound REQ
        socket has nowhere to queue before the solver connects)."""
        deadline = time.perf_counter() + timeout_s
        while True:
            try:
                self.sock.send(data, zmq.NOBLOCK)
                return
            except zmq.Again:
                pass
            except zmq.ZMQError as exc:
                raise PeerGone(f"cannot send to {self.endpoint}: {exc}") from None
            if time.perf_counter() >= deadline:
                raise PeerTimeout(f"no solver connected to {self.endpoint} within {timeout_s:g} s")
            self.sock.poll(int(SLICE_S * 1000), zmq.POLLOUT)
            self._events()
            if alive is not None:
                reason = alive()
                if reason:
                    raise PeerGone(reason)

    def recv(self, seq: int, timeout_s: float, alive: Callable[[], str | None] | None = None) -> bytes:
        data = self._wait(timeout_s, alive, fail_on_disconnect=True)
        if data is None:
            raise PeerTimeout(f"no reply within {timeout_s:g} s on {self.endpoint}")
        return data


class ZmqServer(_End):
    """Solver end (REP)."""

    def __init__(self, endpoint: str, bind: bool) -> None:
        super().__init__(zmq.REP, endpoint, bind)

    def recv(self, timeout_s: float) -> bytes | None:
        try:
            return self._wait(timeout_s, None, fail_on_disconnect=False)
        except ProtocolError:
            self.sock.send(b"")  # REP must answer before it can receive again; the client rejects b""
            raise

    def send(self, data: bytes) -> None:
        self.sock.send(data)
