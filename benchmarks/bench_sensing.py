"""Cost of the sensing chain per frame (not a test).

Prints, for several resolutions, the render and image-pipeline cost per frame and the angle
accuracy with the default noise; then the cost of one ``SensingStage.update`` on the image
path and on the geometric path (``use_images=False``), and what the chain adds to a CDLC
run of 25 s simulated at 100 Hz (2500 samples).

    python benchmarks/bench_sensing.py
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from cosim.pendulum import make_model
from cosim.physics.tank import EllipticalTank
from cosim.sensing import (
    BoardGeometry,
    ImagePipeline,
    RenderConfig,
    Renderer,
    SensingConfig,
    SensingStage,
    SurfaceLine,
    surface_from_model,
)
from cosim.sensing.pipeline import surface_band_m

RESOLUTIONS = ((96, 72), (128, 96), (160, 120), (240, 180), (320, 240))
SAMPLES_PER_RUN = 2500  # CDLC: 25 s at 100 Hz


def per_call_us(fn, n: int = 300, repeats: int = 7) -> float:
    """Best of ``repeats`` blocks of the mean cost of ``fn()`` [us] (the least disturbed by
    other load on the machine, as timeit does)."""
    fn()
    blocks = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        blocks.append((time.perf_counter() - t0) / n * 1e6)
    return min(blocks)


def accuracy_deg(tank: EllipticalTank, cfg: RenderConfig) -> tuple[float, float]:
    r = Renderer(tank, cfg)
    p = ImagePipeline(tank, r.geometry)
    board, rng, errs = BoardGeometry(), np.random.default_rng(0), []
    for fill in (0.25, 0.5, 0.7, 0.9):
        L = board.board_length_m(tank, fill)
        band = surface_band_m(tank, fill, L)
        for a in np.arange(-20.0, 20.01, 1.0):
            res = p.process(r.render(SurfaceLine.level(tank, fill, math.radians(a)), rng), L, band)
            errs.append(math.degrees(res.theta_rad) - a if res.quality_ok else math.inf)
    e = np.abs(errs)
    return float(e.max()), float(np.sqrt(np.mean(e**2)))


def main() -> None:
    tank = EllipticalTank()
    fill = 0.5
    L = BoardGeometry().board_length_m(tank, fill)
    band = surface_band_m(tank, fill, L)
    surface = SurfaceLine.level(tank, fill, math.radians(10.0))
    rng = np.random.default_rng(1)
    print("image path per frame (default noise), default tank at 50 %:")
    print(f"{'resolution':>11} {'render us':>10} {'pipeline us':>12} {'total us':>9} "
          f"{'max err deg':>12} {'rms err deg':>12}")
    for w, h in RESOLUTIONS:
        cfg = RenderConfig(width_px=w, height_px=h)
        r = Renderer(tank, cfg)
        p = ImagePipeline(tank, r.geometry)
        t_r = per_call_us(lambda r=r: r.render(surface, rng))
        # fresh noisy frames: re-processing one frame flatters the pipeline (caches)
        t_p = per_call_us(lambda r=r, p=p: p.process(r.render(surface, rng), L, band)) - t_r
        emax, erms = accuracy_deg(tank, cfg)
        mark = "  <- default" if (w, h) == (160, 120) else ""
        print(f"{w:>5}x{h:<5} {t_r:>10.0f} {t_p:>12.0f} {t_r + t_p:>9.0f} {emax:>12.3f} {erms:>12.3f}{mark}")

    dmtp = make_model("dmtp", tank, fill)
    x = dmtp.static_state(np.array([2.0, 0, 0, 0, 0]))
    for _ in range(50):
        x = dmtp.step(x, np.zeros(5), 0.01, nsub=4)
    u = np.zeros(5)
    poly = surface_from_model(dmtp, x, u)
    print("\nSensingStage.update per sample (includes board, meter, smoother):")
    rows = []
    for label, use_images, surf in (("images, line", True, surface), ("images, DMTP polyline", True, poly),
                                    ("geometric, line", False, surface), ("geometric, DMTP polyline", False, poly)):
        stage = SensingStage(SensingConfig(use_images=use_images), tank, fill)

        def call(stage=stage, surf=surf, k=[0]) -> None:  # noqa: B006 - the mutable default is the step counter
            k[0] += 1
            stage.update(k[0] * 0.01, surf, rng)

        rows.append((label, per_call_us(call)))
    t_surf = per_call_us(lambda: surface_from_model(dmtp, x, u))
    for label, t in rows:
        print(f"  {label:<26} {t:>7.0f} us  -> {t * SAMPLES_PER_RUN / 1e6:5.2f} s per CDLC run (2500 samples)")
    print(f"  surface_from_model (DMTP) {t_surf:>7.0f} us  -> {t_surf * SAMPLES_PER_RUN / 1e6:5.2f} s per CDLC run")
    print("\nbudget: < 50 % of a ~1 s CDLC run = 0.5 s per 2500 samples = 200 us per sample")
    print(f"(os.getloadavg: {os.getloadavg()[0]:.2f}; timings are the best of 7 blocks)")


if __name__ == "__main__":
    main()
