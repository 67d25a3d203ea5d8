"""Sweep throughput with 1 vs 2 Dask LocalCluster workers: cases per minute and the ratio.

12 smoke cases (6 fills x 2 lane-change offsets, 6 s simulated each) into fresh directories;
the wall time includes starting the LocalCluster (reported separately too).

Run:  python benchmarks/bench_sweep.py [N_FILLS]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from cosim.sweep import run_sweep

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    n_fills = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench_sweep.yaml"
        sweep.write_text(f"name: bench\nbase: {REPO / 'scenarios' / 'smoke.yaml'}\nset: {{expect: {{}}}}\n"
                         f"axes:\n  tank.fill: {{start: 0.3, stop: 0.8, num: {n_fills}}}\n"
                         "  manoeuvre.offset_m: [2.5, 3.5]\n")
        from distributed import Client, LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as c, \
                Client(c):
            pass
        start_s = time.perf_counter() - t0
        print(f"LocalCluster(2 workers) start + stop: {start_s:.2f} s")
        rate = {}
        for n in (1, 2):
            res = run_sweep(sweep, Path(tmp) / f"out{n}", n_workers=n, progress=False, plot=False)
            assert not res.failed and res.n_ran == 2 * n_fills, res.failed
            per_case = sum(r["case_wall_s"] for r in res.rows) / len(res.rows)
            rate[n] = 60.0 * res.n_ran / res.wall_s
            print(f"{n} worker(s): {res.n_ran} cases in {res.wall_s:6.2f} s -> {rate[n]:6.1f} cases/min "
                  f"(mean case run {per_case:.2f} s on a worker)")
        print(f"ratio 2/1 workers: {rate[2] / rate[1]:.2f}x (machine: 2 cores)")
        t0 = time.perf_counter()
        res = run_sweep(sweep, Path(tmp) / "out2", n_workers=2, progress=False, plot=False)
        print(f"rerun (all finished): {res.n_ran} ran, {res.n_skipped} skipped in {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
