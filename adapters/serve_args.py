"""The command-line options of the fluid solver end (``slosh-cosim fluid-serve`` and
``python -m cosim.adapters.serve``), apart from the server so that building the CLI's parser is cheap."""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``fluid-serve`` (shared by ``python -m cosim.adapters.serve`` and the CLI)."""
    p.add_argument("--backend", required=True, help="registered backend to serve (slosh-cosim list)")
    p.add_argument("--transport", choices=("files", "zmq"), required=True)
    p.add_argument("--exchange-dir", help="files: the exchange directory")
    p.add_argument("--endpoint", help="zmq: endpoint, e.g. tcp://127.0.0.1:5555 or ipc:///tmp/fluid.sock")
    p.add_argument("--connect", action="store_true", help="zmq: connect to the endpoint instead of binding it")
    p.add_argument("--run-id", help="accept only this run (default: the run id of the first hello)")
    p.add_argument("--parent-pid", type=int, help="exit when this process is no longer our parent")
    p.add_argument("--idle-timeout", type=float, default=0.0, help="exit after this long without a request [s]")
