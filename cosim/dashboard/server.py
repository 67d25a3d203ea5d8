"""``serve --http [HOST:]PORT``: the dashboard's HTTP server (uvicorn) beside the job service.

It runs in a thread of the service's process on its own event loop, bound before the service
starts serving (so ``service.json`` names its address), and stops with the service. The bind
rules are the service's: loopback unless ``allow_remote`` (and then a token of at least 16
characters, which the service already demands).
"""

from __future__ import annotations

import socket
import threading
from dataclasses import dataclass
from typing import Any

from cosim.dashboard.app import DashboardConfig, create_app


class HttpAddressError(ValueError):
    """An unusable ``--http`` value (the message says what is allowed)."""


def parse_http_address(value: str) -> tuple[str, int]:
    """``PORT``, ``HOST:PORT`` or ``[IPv6]:PORT`` -> (host, port); host defaults to loopback."""
    host, _, port_s = value.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_s)
    except ValueError:
        raise HttpAddressError(f"--http {value!r}: expected [HOST:]PORT, e.g. 8080 or 127.0.0.1:8080") from None
    if not 0 <= port <= 65535:
        raise HttpAddressError(f"--http {value!r}: port {port} outside 0..65535")
    return host, port


@dataclass
class DashboardServer:
    """A running dashboard: its URL and how to stop it."""

    url: str
    server: Any  # uvicorn.Server
    thread: threading.Thread

    def stop(self, timeout_s: float = 5.0) -> None:
        self.server.should_exit = True
        self.thread.join(timeout_s)


def bind_http(host: str, port: int) -> socket.socket:
    """A listening socket on ``host:port`` (0: a free port); bound before the service binds its
    own, so that a taken port stops ``serve`` before anything else started."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise HttpAddressError(f"--http {host}:{port}: cannot bind ({exc.strerror or exc})") from None
    sock.listen(128)
    return sock


def start_dashboard(cfg: DashboardConfig, sock: socket.socket) -> DashboardServer:
    """Serve the dashboard on the bound ``sock`` (:func:`bind_http`) from a daemon thread."""
    import uvicorn

    host, bound = sock.getsockname()[:2]
    config = uvicorn.Config(create_app(cfg), log_level="warning", lifespan="off", access_log=False,
                            timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, name="slosh-dashboard", daemon=True)
    thread.start()
    shown = f"[{host}]" if ":" in host else host
    return DashboardServer(f"http://{shown}:{bound}", server, thread)
