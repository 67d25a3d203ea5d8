"""Exchange overhead per macro step: in process vs file-flag vs ZeroMQ, side by side (not a test).

    python benchmarks/bench_exchange.py [--steps 3000]

Steps the DMTP backend with a recorded-like excitation (10 ms macro step, 1 ms RK4) three
ways: in process, served out of process over ``external-files`` and over ``external-zmq``
(server launched by the adapter, as in a run). Prints the wall time per step (median and 95th
percentile of single steps, and the mean), and the overhead of each transport over the
in-process step (median difference): the cost of encoding, validating, moving and decoding
one step request and its reply plus the wake-up latency of both ends. Target: < 1 ms per step.
The loads are checked to be identical to the in-process ones (bit for bit).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cosim import adapters
from cosim.adapters import protocol as P
from cosim.contract import FluidInit
from cosim.physics.tank import EllipticalTank


def _inputs(n: int, h: float) -> np.ndarray:
    t = np.arange(n + 1) * h
    ay = 2.0 * np.sin(2 * np.pi * 0.4 * t)
    roll = 0.02 * np.sin(2 * np.pi * 0.4 * t - 0.3)
    return np.stack([ay, 0.05 * np.cos(3 * t), roll, np.gradient(roll, h), np.gradient(np.gradient(roll, h), h)], 1)


def _run(backend: str, u: np.ndarray, h: float, options: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    a = adapters.create(backend, options=options or {})
    try:
        a.start(FluidInit(EllipticalTank(), 0.5, 0.0, h))
        for k in range(50):  # warm up (connection, caches)
            a.step(k, k * h, h, u[k], u[k + 1])
        a.restore(a.checkpoint()) if "checkpoint" in a.capabilities else None
        n = len(u) - 1
        dt = np.empty(n - 50)
        loads = np.empty((n - 50, 3))
        for i, k in enumerate(range(50, n)):
            t0 = time.perf_counter()
            r = a.step(k, k * h, h, u[k], u[k + 1])
            dt[i] = time.perf_counter() - t0
            loads[i] = r.loads_end
        return dt, loads
    finally:
        a.close()


def _codec_cost(n: int = 2000) -> float:
    u = P.Kinematics.from_array(np.arange(5.0) / 3)
    f = P.Loads.from_array(np.arange(3.0) / 7)
    t0 = time.perf_counter()
    for k in range(n):
        req = P.encode(P.Step(run_id="bench", seq=k, k=k, t_s=k * 0.01, dt_s=0.01, u0=u, u1=u))
        P.decode(req, "request")
        rep = P.encode(P.StepReply(run_id="bench", seq=k, k=k, loads_end=f, loads_mean=f, surface_angle_rad=0.1,
                                   state=[0.1, 0.2, 0.3, 0.4]))
        P.decode(rep, "reply")
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    n = ap.parse_args().steps
    h = 0.01
    u = _inputs(n + 50, h)
    runs = {"in process": _run("dmtp", u, h),
            "external-files": _run("external-files", u, h, {"serve": "dmtp"}),
            "external-zmq": _run("external-zmq", u, h, {"serve": "dmtp"})}
    base = np.median(runs["in process"][0])
    print(f"DMTP, {n} macro steps of {h * 1e3:g} ms (1 ms RK4 inside), wall time per step [ms]:")
    print(f"  {'':16s} {'median':>8s} {'p95':>8s} {'mean':>8s} {'overhead':>9s}  loads == in process")
    for name, (dt, loads) in runs.items():
        same = np.array_equal(loads, runs["in process"][1])
        over = np.median(dt) - base
        print(f"  {name:16s} {np.median(dt) * 1e3:8.3f} {np.percentile(dt, 95) * 1e3:8.3f} {dt.mean() * 1e3:8.3f} "
              f"{over * 1e3:9.3f}  {same}")
    print(f"  of which JSON encode + pydantic validate + decode (both messages, both ends): "
          f"{_codec_cost() * 1e3:.3f} ms")
    worst = max(np.median(runs[k][0]) - base for k in ("external-files", "external-zmq"))
    print(f"target < 1 ms overhead per step: {'met' if worst < 1e-3 else 'NOT met'} (worst {worst * 1e3:.3f} ms)")


if __name__ == "__main__":
    main()
