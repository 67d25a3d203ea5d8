"""Pendulum stepping cost, side by side in one run (not a test).

    python benchmarks/bench_pendulum.py

Prints steps per second of one RK4 step (dt = 1 ms, loads evaluated at the end of the step)
for the scalar path (one model through a Stepper) of SP and DMTP, and the per-instance cost
when 1000 DMTP parameter sets / sigma points are stepped at once; the NumPy kernels beside
the C kernels. Targets (issue "physics core"): scalar DMTP step < 10 us, batched < 0.5 us.
"""

from __future__ import annotations

import time

import numpy as np

from cosim.pendulum import make_model
from cosim.physics.tank import EllipticalTank


def rate(stepper, u: np.ndarray, seconds: float = 1.0, loads: bool = True) -> float:
    """Steps per second of ``stepper`` (best of 3 runs)."""
    best = 0.0
    for _ in range(3):
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds / 3:
            for _ in range(200):
                stepper.step(u, None, 1e-3, with_loads=loads)
            n += 200
        best = max(best, n / (time.perf_counter() - t0))
    return best


def main() -> None:
    tank = EllipticalTank()
    u = np.array([1.0, 0.0, 0.02, 0.05, 0.3])
    rows = []
    for native in (True, False):
        label = "C" if native else "NumPy"
        for kind in ("sp", "dmtp"):
            m = make_model(kind, tank, 0.5, native=native)
            st = m.stepper(np.full((1, m.state_size), 0.1))
            r = rate(st, u)
            rows.append((f"{kind.upper():4s} scalar, {label}", r, 1e6 / r))
        m = make_model("dmtp", tank, 0.5, native=native)
        st = m.stepper(np.full((1000, 4), 0.1))
        for loads in (True, False) if native else (True,):
            r = rate(st, u, loads=loads) * 1000
            what = "with loads" if loads else "angles only"
            rows.append((f"DMTP x1000 batch ({what}), {label}", r, 1e6 / r))
    print(f"{'case':44s} {'steps/s (per instance)':>24s} {'us/step':>10s}")
    for name, r, us in rows:
        print(f"{name:44s} {r:24,.0f} {us:10.3f}")
    scalar = rows[1][2]
    batch = rows[2][2]
    print(f"\nDMTP scalar / batched per-instance cost ratio: {scalar / batch:.1f}x")


if __name__ == "__main__":
    main()
