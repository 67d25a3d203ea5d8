"""Cost of one observer update, every observer side by side (not a test).

    python benchmarks/bench_observers.py

Each observer gets the same stream of ObserverInputs (dt = 10 ms, noisy IMU-like signals, a
sine float-board reading); the figure is the best of 3 timed runs of 2000 updates, in
microseconds per update (IMU conditioning + model / sigma-point propagation + filter +
SP force formula, or the modal loads). Target (issue "observer"): <= 200 us for the UKFs; the
modal Kalman filter (linear, 4 states) should be far below them. The last lines: the part every
observer's update shares, the IMU conditioning (InputTrack.advance, Python) that feeds the models,
and the compiled call alone of the observers that make one (their filter's arithmetic; reached
through the observers' private call tuples, as only a benchmark should).
"""

from __future__ import annotations

import time

import numpy as np

from cosim.observers import ObserverInputs, create
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.physics.tank import EllipticalTank

CASES: list[tuple[str, str, dict]] = [
    ("open-loop-sp", "open-loop-sp", {}),
    ("open-loop-dmtp", "open-loop-dmtp", {}),
    ("ukf-dmtp-paper", "ukf-dmtp-paper", {}),
    ("ukf-dmtp-full", "ukf-dmtp-full", {}),
    ("ukf-dmtp-full (smoothed, smoother modelled)", "ukf-dmtp-full", {"reading": "smoothed"}),
    ("ukf-dmtp-full (smoothed, direct)", "ukf-dmtp-full", {"reading": "smoothed", "smoother_poles": None}),
    ("open-loop-modal", "open-loop-modal", {}),
    ("modal-kf", "modal-kf", {}),
    ("modal-kf (smoothed, smoother modelled)", "modal-kf", {"reading": "smoothed"}),
]


def inputs(n: int, dt: float = 0.01, seed: int = 0) -> list[ObserverInputs]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    ay = 1.5 * np.sin(2 * np.pi * 0.3 * t) + rng.normal(0, 0.0316, n)
    rate = 0.05 * np.cos(2 * np.pi * 0.3 * t) + rng.normal(0, 0.0316, n)
    th = -0.1 * np.sin(2 * np.pi * 0.45 * t)
    return [ObserverInputs(float(t[k]), dt, float(ay[k]), float(rate[k]), float(th[k]), True, float(th[k]))
            for k in range(n)]


def cost_us(name: str, options: dict, stream: list[ObserverInputs], tank: EllipticalTank) -> float:
    best = float("inf")
    for _ in range(3):
        obs = create(name, tank=tank, fill=0.5, model_params=None, options=options)
        obs.update(stream[0])
        t0 = time.perf_counter()
        for inp in stream[1:]:
            obs.update(inp)
        best = min(best, (time.perf_counter() - t0) / (len(stream) - 1) * 1e6)
    return best


def conditioning_us(stream: list[ObserverInputs]) -> float:
    """IMU conditioning alone per update (a_y Kalman filter on, as the modal observers have it)."""
    best = float("inf")
    for _ in range(3):
        track = InputTrack(ImuOptions(use_roll_acc=False, ay_jerk_psd=30.0), 9.81)
        t0 = time.perf_counter()
        for inp in stream:
            track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s)
        best = min(best, (time.perf_counter() - t0) / len(stream) * 1e6)
    return best


def compiled_call_us(name: str, stream: list[ObserverInputs], tank: EllipticalTank) -> float | None:
    """The observer's one compiled call per update alone (repeated on the state after 50
    updates, a board reading given), or None when it makes none (no C compiler)."""
    obs = create(name, tank=tank, fill=0.5, model_params=None, options={})
    for inp in stream[:50]:
        obs.update(inp)
    if getattr(obs, "_call", None) is not None:  # modal-kf: (function, addresses, scalars)
        fn, addr, scalars = obs._call
        def call() -> object:
            return fn(addr, scalars)
    elif getattr(obs, "_compiled", None) is not None:  # the UKFs: (function, leading, trailing arguments)
        fn, head, tail = obs._compiled
        def call() -> object:
            return fn(*head, 1, 0.01, *tail)
    else:
        return None
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(2000):
            call()
        best = min(best, (time.perf_counter() - t0) / 2000 * 1e6)
    return best


def main() -> None:
    tank = EllipticalTank()
    stream = inputs(2001)
    print(f"{'observer':40s} {'us/update':>10s}")
    for label, name, opts in CASES:
        print(f"{label:40s} {cost_us(name, opts, stream, tank):10.1f}")
    print(f"{'(shared: IMU conditioning alone)':40s} {conditioning_us(stream):10.1f}")
    for name in ("ukf-dmtp-paper", "ukf-dmtp-full", "modal-kf"):
        us = compiled_call_us(name, stream, tank)
        if us is not None:
            print(f"{'(' + name + ': its compiled call alone)':40s} {us:10.1f}")


if __name__ == "__main__":
    main()
