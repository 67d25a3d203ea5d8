"""Wall-clock time of one uncached lateral-mode solve per fill, default resolution.

Run:  python benchmarks/bench_modal.py
"""

from __future__ import annotations

import time

from cosim.physics.modal import DEFAULT_RESOLUTION, _lateral_modes_cached, lateral_modes
from cosim.physics.tank import EllipticalTank

A_M, B_M = 1.24, 0.9  # default tank semi-axes [m]


def main() -> None:
    print(f"tank a={A_M} m, b={B_M} m, resolution={DEFAULT_RESOLUTION}")
    print(f"{'fill':>5} {'depth_m':>8} {'f1_Hz':>8} {'m1_frac':>8} {'hinge_z_m':>9} {'t_ms':>7}")
    for fill in (0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.98):
        depth = EllipticalTank(a_m=A_M, b_m=B_M).depth_from_fill(fill)
        best = float("inf")
        for _ in range(3):
            _lateral_modes_cached.cache_clear()
            t0 = time.perf_counter()
            res = lateral_modes(A_M, B_M, depth)
            best = min(best, time.perf_counter() - t0)
        m = res.modes[0]
        print(f"{fill:5.2f} {depth:8.4f} {m.freq_Hz:8.4f} {m.mass_fraction:8.4f} {m.hinge_z_m:9.4f} {1e3 * best:7.1f}")


if __name__ == "__main__":
    main()
