"""Cost of the openfoam backend: wall seconds per simulated second while sloshing.

Small 0.62 x 0.45 m section at 50 %, a lateral step of 1 m/s^2, macro step 10 ms, for each
cell size and rank count given (default: 20 mm and 15 mm, 1 rank; 2 s simulated each).

    python benchmarks/bench_openfoam.py [--cells 0.02 0.015 0.01] [--procs 1 2] [--seconds 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cosim.adapters.openfoam import OpenFOAMFluid, openfoam_available
from cosim.contract import FluidInit
from cosim.physics.tank import EllipticalTank


def bench(cell: float, procs: int, seconds: float, h: float = 0.01) -> tuple[int, float, float]:
    tank = EllipticalTank(a_m=0.62, b_m=0.45, length_m=1.0)
    f = OpenFOAMFluid({"cell_size_m": cell, "n_procs": procs, "keep_case": False, "timeout_s": 300})
    f.start(FluidInit(tank, 0.5, 0.0, h))
    u = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    w0 = time.perf_counter()
    try:
        f.step(0, 0.0, h, u, u)  # includes case generation and solver start
        setup = time.perf_counter() - w0
        w1 = time.perf_counter()
        n = round(seconds / h)
        for k in range(1, n):
            f.step(k, k * h, h, u, u)
        per_s = (time.perf_counter() - w1) / ((n - 1) * h)
    finally:
        f.close()
    return int(f.cell_x.size), setup, per_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", type=float, nargs="+", default=[0.02, 0.015])
    ap.add_argument("--procs", type=int, nargs="+", default=[1])
    ap.add_argument("--seconds", type=float, default=2.0)
    a = ap.parse_args()
    why = openfoam_available()
    if why:
        raise SystemExit(f"OpenFOAM not usable: {why}")
    print(f"{'cell [mm]':>9} {'ranks':>5} {'cells':>7} {'setup [s]':>9} {'wall s / sim s':>15}")
    for c in a.cells:
        for p in a.procs:
            n, setup, per_s = bench(c, p, a.seconds)
            print(f"{c * 1000:9.1f} {p:5d} {n:7d} {setup:9.2f} {per_s:15.2f}", flush=True)


if __name__ == "__main__":
    main()
