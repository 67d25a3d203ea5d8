"""Job service overhead per job: submit -> start (worker spawned) -> first progress (worker
imported and simulating) -> done, for smoke jobs submitted one at a time; against the same
run in-process.

Run:  python benchmarks/bench_service.py [N_JOBS]
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import zmq

from cosim.service.client import ServiceClient

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    smoke = (REPO / "scenarios" / "smoke.yaml").read_text()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        as_root = ["--allow-root"] if os.geteuid() == 0 else []  # a root benchmark machine must say so
        proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "serve", "--dir", str(d), "--port", "0",
                                 "--workers", "2", *as_root], cwd=REPO)
        try:
            deadline = time.monotonic() + 30
            while not (d / "service.json").exists() and time.monotonic() < deadline:
                time.sleep(0.05)
            info = json.loads((d / "service.json").read_text())
            client = ServiceClient(info["endpoint"], token=(d / "token").read_text().strip())
            sub = zmq.Context.instance().socket(zmq.SUB)
            sub.setsockopt(zmq.SUBSCRIBE, b"job.")
            sub.connect(info["events"])
            time.sleep(0.3)
            rt = []
            for _ in range(20):
                t0 = time.perf_counter()
                client.ping()
                rt.append(time.perf_counter() - t0)
            print(f"request round trip (ping, fresh REQ socket): median {1e3 * statistics.median(rt):.2f} ms")
            for plot in (True, False):
                bench_jobs(client, sub, smoke, n, plot)
        finally:
            proc.send_signal(signal.SIGTERM)
            proc.wait(15)


def bench_jobs(client: ServiceClient, sub: zmq.Socket, smoke: str, n: int, plot: bool) -> None:
    """``n`` smoke jobs one after the other; prints the latencies [ms, s]."""
    rows = []
    for _ in range(n):
        t0 = time.perf_counter()
        job = client.submit_yaml(smoke, plot=plot)
        t_sub = time.perf_counter() - t0
        t_start = t_prog = t_done = None
        while t_done is None and time.perf_counter() - t0 < 60:
            if not sub.poll(1000, zmq.POLLIN):
                continue
            _, body = sub.recv_multipart()
            ev = json.loads(body)
            if ev["job_id"] != job["id"]:
                continue
            now = time.perf_counter() - t0
            if ev["type"] == "state" and ev["state"] == "running":
                t_start = now
            elif ev["type"] == "progress" and t_prog is None:
                t_prog = now
            elif ev["type"] == "state" and ev["state"] not in ("queued", "running"):
                t_done = now
        res = client.result(job["id"])
        rows.append((t_sub, t_start, t_prog, t_done, res["metrics"]["wall_time_s"]))
    print(f"plot={plot}")
    print(f"{'submit_ms':>9} {'start_ms':>9} {'1st_progress_s':>14} {'done_s':>7} {'run_wall_s':>10}")
    for r in rows:
        print(f"{1e3 * r[0]:9.1f} {1e3 * (r[1] or float('nan')):9.1f} {r[2] or float('nan'):14.2f} "
              f"{r[3] or float('nan'):7.2f} {r[4]:10.2f}")
    med = [statistics.median(x for x in col if x is not None) for col in zip(*rows, strict=True)]
    print(f"median: submit reply {1e3 * med[0]:.1f} ms, submit->start {1e3 * med[1]:.1f} ms, "
          f"submit->first progress {med[2]:.2f} s, submit->done {med[3]:.2f} s, run itself {med[4]:.2f} s; "
          f"overhead per job {med[3] - med[4]:.2f} s (spawn, imports{', plots' if plot else ''}, result)")


if __name__ == "__main__":
    main()
