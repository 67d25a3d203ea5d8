"""Cost of the GA fit, side by side in one run (not a test).

    python benchmarks/bench_fit.py [DATASET] [--no-full-fit]

DATASET defaults to the shipped data/no1_step.h5 (30 OpenFOAM step cases, 10 s at 50 Hz).
Prints DMTP loss evaluations per second on all 30 cases (one evaluation = one parameter set
simulated on every case, loss (15) summed):

- scalar: one parameter set at a time, each case stepped by ``PendulumModel.step`` in Python;
- one set, cases batched: the 30 cases as one batch of the C kernels;
- a generation batched: 80 sets x 30 cases in one batch (what the GA does per generation);

then the wall time of one full DMTP fit at fill 50 % (the 5 cases of that fill, 8 restarts,
default settings, 2 worker processes). Target (issue 8): one fill fitted in < 10 minutes.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout's cosim first

from cosim.dataset.store import load_dataset
from cosim.fitting.ga import GASettings, fit_model
from cosim.fitting.loss import CaseBatch
from cosim.fitting.space import search_space
from cosim.pendulum.defaults import default_params
from cosim.pendulum.models import make_model

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    path = Path(args[0]) if args else REPO / "data" / "no1_step.h5"
    ds = load_dataset(path)
    cases = ds.cases
    tank = ds.tank
    fills = [c.fill for c in cases]
    w = tank.liquid_mass_kg(0.5) * tank.g_mps2
    batch = CaseBatch.build(cases, w)

    # scalar: Python loop over cases and samples
    models = [make_model("dmtp", tank, f, default_params("dmtp", tank, f)) for f in fills]
    t0 = time.perf_counter()
    n_scalar = 0
    while time.perf_counter() - t0 < 3.0:
        J = 0.0
        for m, c in zip(models, cases, strict=True):
            x = m.rest_state()
            for k in range(c.t_s.size - 1):
                x = m.step(x, c.u[k], batch.dt, c.u[k + 1], nsub=batch.nsub)
                J += float(np.sum((m.loads(x, c.u[k + 1]) - c.loads[k + 1]) ** 2))
        n_scalar += 1
    scalar = n_scalar / (time.perf_counter() - t0)

    # batched: CaseBatch.losses, the GA's own path (one kernel vector per set; the cost does not
    # depend on the values, so the fill-50 % defaults stand in for every case's fill)
    p50 = default_params("dmtp", tank, 0.5).kernel_vector(tank, 0.5)

    def batched(S: int) -> float:
        P = np.tile(p50, (S, 1))
        reps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < 3.0:
            batch.losses("dmtp", P)
            reps += 1
        return reps * S / (time.perf_counter() - t0)

    one = batched(1)
    gen = batched(80)
    print(f"DMTP loss evaluations per second on {len(cases)} cases of {path.name} "
          f"({batch.u.shape[0]} samples, RK4 x{batch.nsub} per sample):")
    print(f"  scalar (Python loop)          {scalar:9.2f} /s   1.0x")
    print(f"  one set, cases batched (C)    {one:9.2f} /s   {one / scalar:6.1f}x")
    print(f"  80 sets x cases batched (C)   {gen:9.2f} /s   {gen / scalar:6.1f}x")
    if "--no-full-fit" in sys.argv:
        return
    fill = 0.5
    workers = min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    r = fit_model("dmtp", tank, fill, ds.select(fill, "step"), GASettings(), workers=workers)
    wall = time.perf_counter() - t0
    sp = search_space("dmtp", tank, fill)
    print(f"full DMTP fit at fill {fill:g}: {GASettings().restarts} restarts, {workers} workers, "
          f"{len(sp.names)} coordinates, {wall:.0f} s wall (target < 600 s); J = {r.loss:.4g} "
          f"(defaults {r.default_loss:.4g}); generations {[x.n_generations for x in r.restarts]}")


if __name__ == "__main__":
    main()
