"""Image-pipeline board angle on CFD free surfaces vs the ideal board reading (not a test).

For each shipped set of OpenFOAM polylines (``tests/data/cfd_surfaces_f*.npz``, made by
``benchmarks/make_cfd_surfaces.py``) renders every surface with the default sensing render
configuration (160 x 120 px; camera noise on, seed 0, and off), runs the image pipeline with
the board length of ``FloatBoardSensor`` and the stage's surface band, and prints per fill
and noise setting: accepted frames, RMS and max of (pipeline angle - ideal board angle) over
the accepted frames [deg], the per-excitation RMS, RMS / max over the accepted frames whose
ideal angle is within the board's +-20 deg range (beyond it the board saturates), and the
cost of pipeline.process [ms/frame] (process CPU time, best of 5 passes over the frames, so
other load on a shared machine inflates it little).

``--baseline REV`` also runs the project as it is in git revision REV (e.g. HEAD) on the same
frames, from a temporary ``git worktree`` (its Python and its C sources: the compiled paths
differ between revisions), without touching this tree; its rows come first.

    python benchmarks/bench_pipeline_cfd.py [--baseline HEAD] [--data tests/data]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cosim.physics.tank import EllipticalTank
from cosim.sensing import pipeline as pipeline_now
from cosim.sensing import render as render_now
from cosim.sensing.config import SensingConfig
from cosim.sensing.floatboard import FloatBoardSensor, ideal_board_reading
from cosim.sensing.surface import SurfacePolyline

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from make_cfd_surfaces import load_surfaces  # noqa: E402


def run_baseline(rev: str, data: Path) -> None:
    """This benchmark on the project as of git revision ``rev`` (a temporary worktree first on
    the import path), printing its rows labelled ``rev``."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), rev], cwd=ROOT, check=True)
        try:
            env = {**os.environ, "PYTHONPATH": str(tree)}
            subprocess.run([sys.executable, __file__, "--data", str(data), "--label", rev, "--no-header"], env=env,
                           check=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=False)


def evaluate(render_mod, pipe_mod, surfaces: list[SurfacePolyline], cases: np.ndarray, tank: EllipticalTank,
             fill: float, noisy: bool) -> dict:
    """Errors [deg] (NaN for rejected frames), flags and cost [ms/frame] of one pipeline."""
    cfg = SensingConfig(use_images=True)
    rc = cfg.render_config()
    if not noisy:
        rc = render_mod.RenderConfig(**{**rc.__dict__, "noise_sigma": 0.0})
    else:
        rc = render_mod.RenderConfig(**rc.__dict__)
    L = FloatBoardSensor(tank, fill, cfg.board_geometry(tank), cfg.meter()).board_length_m
    renderer = render_mod.Renderer(tank, rc)
    pipe = pipe_mod.ImagePipeline(tank, renderer.geometry)
    band = pipe_mod.surface_band_m(tank, fill, L)
    rng = np.random.default_rng(0)
    frames = [renderer.render(s, rng if noisy else None) for s in surfaces]
    err, flags, in_range = [], [], []
    for s, img in zip(surfaces, frames, strict=True):
        ideal, _ = ideal_board_reading(s, tank, L)
        res = pipe.process(img, L, band)
        err.append(math.degrees(res.theta_rad - ideal) if res.quality_ok else math.nan)
        flags.append(res.flags)
        in_range.append(abs(ideal) <= cfg.board_range_rad)
    passes = []  # best of a few passes of process CPU time: the least disturbed by other load
    for _ in range(5):
        t0 = time.process_time()
        for img in frames:
            pipe.process(img, L, band)
        passes.append(time.process_time() - t0)
    cost = min(passes)
    e = np.array(err)
    ok = np.isfinite(e)
    inr = ok & np.array(in_range)
    by_case = {int(c): float(np.sqrt(np.mean(e[ok & (cases == c)] ** 2))) if np.any(ok & (cases == c)) else math.nan
               for c in np.unique(cases)}
    return {"err": e, "flags": flags, "n_ok": int(ok.sum()), "n": e.size,
            "rms": float(np.sqrt(np.mean(e[ok] ** 2))) if ok.any() else math.nan,
            "max": float(np.max(np.abs(e[ok]))) if ok.any() else math.nan,
            "rms_in_range": float(np.sqrt(np.mean(e[inr] ** 2))) if inr.any() else math.nan,
            "max_in_range": float(np.max(np.abs(e[inr]))) if inr.any() else math.nan,
            "by_case": by_case, "ms": 1e3 * cost / max(e.size, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=ROOT / "tests" / "data")
    ap.add_argument("--baseline", default=None, help="git revision to compare with (e.g. HEAD)")
    ap.add_argument("--label", default="now", help=argparse.SUPPRESS)
    ap.add_argument("--no-header", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if not a.no_header:
        print(f"{'fill':>4} {'noise':>5} {'version':>8} {'ok/n':>9} {'rms [deg]':>9} {'max [deg]':>9} "
              f"{'rms sine/step/roll [deg]':>26} {'rms/max |ideal|<=20 deg':>24} {'ms/frame':>8}", flush=True)
    if a.baseline:
        run_baseline(a.baseline, a.data.resolve())
    variants = [(a.label, render_now, pipeline_now)]
    tank = EllipticalTank()
    for path in sorted(a.data.glob("cfd_surfaces_f*.npz")):
        surfaces, attrs = load_surfaces(path)
        fill, cases = attrs["fill"], np.asarray(attrs["case"])
        for noisy in (True, False):
            for label, rm, pm in variants:
                r = evaluate(rm, pm, surfaces, cases, tank, fill, noisy)
                bc = "/".join(f"{v:.3f}" for v in r["by_case"].values())
                print(f"{fill:4.2f} {'on' if noisy else 'off':>5} {label:>8} {r['n_ok']:4d}/{r['n']:<4d} "
                      f"{r['rms']:9.3f} {r['max']:9.3f} {bc:>26} "
                      f"{r['rms_in_range']:12.3f}/{r['max_in_range']:<11.3f} {r['ms']:8.3f}", flush=True)


if __name__ == "__main__":
    main()
