"""Record OpenFOAM free-surface polylines for the image-pipeline accuracy test (not a test).

Drives the ``openfoam`` backend directly (no vehicle) on the default tank (semi-axes
1.24 x 0.90 m), one rank, macro step 1/rate, and records ``fluid.surface()`` (the alpha = 0.5
iso-line as a :class:`cosim.sensing.surface.SurfacePolyline`, tank axes [m]) after every step
of three excitations, each from rest:

- ``sine``: lateral ``Y'' = A sin(2 pi t / T)``, A = 2 m/s^2, T = 2 s (at the first mode,
  ~1.96 s: strong mode 1 plus mode 2; the crests overturn after ~2 s, giving multi-valued
  iso-lines (merged into a zig-zag graph by the adapter) and spray, i.e. broken surfaces);
- ``step``: lateral step of 3 m/s^2 (a tilted surface with wall run-up and mode 2);
- ``roll``: roll ``phi = phi0 sin(2 pi t / T)``, phi0 = 3 deg, T = 2 s (with its rate and
  acceleration), no lateral acceleration.

Output: one compressed npz per fill, ``tests/data/cfd_surfaces_f<NN>.npz`` with the polylines
concatenated (``y_m``, ``z_m`` float32 [m], tank axes), ``start`` (index of each polyline's
first point, one more entry than polylines), ``t_s`` (time of each polyline [s]), ``case``
(excitation index into ``cases``) and ``attrs`` (JSON: tank, fill, cell size, rate, command).
Every ``--keep-every``-th sample is kept (the first second of each case, mostly level, is
dropped) so the file stays well below 1 MB.

    python benchmarks/make_cfd_surfaces.py [--fills 0.5 0.75] [--cell 0.03] [--rate 50]
        [--seconds 5] [--skip 1] [--keep-every 2] [--out tests/data]

Needs OpenFOAM (``WM_PROJECT_DIR``; as root, ``SLOSH_OPENFOAM_USER``, see ``.ci/run``). The
temporary case folders are removed on close (``keep_case: false``). Cost with the defaults:
~2.5 min wall on one core for both fills (6 x 5 s simulated, ~1.7k cells).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cosim import adapters
from cosim.contract import FluidInit
from cosim.physics.tank import EllipticalTank
from cosim.sensing.surface import SurfacePolyline

CASES = ("sine", "step", "roll")


def kinematics(case: str) -> Callable[[float], np.ndarray]:
    """u(t) = [Y'' [m/s^2], Z'' [m/s^2], phi [rad], phi' [rad/s], phi'' [rad/s^2]]."""
    w = 2.0 * math.pi / 2.0
    if case == "sine":
        return lambda t: np.array([2.0 * math.sin(w * t), 0.0, 0.0, 0.0, 0.0])
    if case == "step":
        return lambda t: np.array([3.0, 0.0, 0.0, 0.0, 0.0])
    if case == "roll":
        p0 = math.radians(3.0)
        return lambda t: np.array([0.0, 0.0, p0 * math.sin(w * t), p0 * w * math.cos(w * t),
                                   -p0 * w * w * math.sin(w * t)])
    raise ValueError(f"case: {case!r}, one of {CASES}")


def run_case(tank: EllipticalTank, fill: float, case: str, cell_m: float, rate_Hz: float,
             seconds: float, base_dir: Path) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """(t [s], y [m], z [m]) of the surface polyline after every macro step of one case."""
    dt = 1.0 / rate_Hz
    opts = {"cell_size_m": cell_m, "n_procs": 1, "keep_case": False, "timeout_s": 120.0,
            "max_time_s": seconds + 1.0,
            # restart data are not needed: write fields only once, at the end
            "write_interval_s": round(math.ceil(seconds / dt) * dt, 9)}
    fluid = adapters.create("openfoam", options=opts, base_dir=base_dir)
    u = kinematics(case)
    out: list[tuple[float, np.ndarray, np.ndarray]] = []
    try:
        fluid.start(FluidInit(tank, fill, 0.0, dt, opts))
        n = round(seconds * rate_Hz)
        for k in range(n):
            t = k * dt
            fluid.step(k, t, dt, u(t), u(t + dt))
            s = fluid.surface()
            if isinstance(s, SurfacePolyline):
                out.append((t + dt, s.y_m.copy(), s.z_m.copy()))
    finally:
        fluid.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fills", type=float, nargs="+", default=[0.5, 0.75])
    ap.add_argument("--cell", type=float, default=0.03, help="cell size [m]")
    ap.add_argument("--rate", type=float, default=50.0, help="macro step rate [Hz]")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated time per case [s]")
    ap.add_argument("--skip", type=float, default=1.0, help="drop the first ... s of each case [s]")
    ap.add_argument("--keep-every", type=int, default=2, help="keep every ...-th sample")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "tests" / "data")
    a = ap.parse_args()
    from cosim.adapters.openfoam import openfoam_available

    why = openfoam_available()
    if why:
        raise SystemExit(f"OpenFOAM not usable: {why}")
    tank = EllipticalTank()
    a.out.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/make_cfd_surfaces.py " + shlex.join(sys.argv[1:])
    for fill in a.fills:
        ys, zs, starts, ts, cs = [], [], [0], [], []
        for ci, case in enumerate(CASES):
            w0 = time.perf_counter()
            rec = run_case(tank, fill, case, a.cell, a.rate, a.seconds, a.out)
            kept = [r for i, r in enumerate(rec) if r[0] > a.skip and i % a.keep_every == 0]
            for t, y, z in kept:
                ys.append(y.astype(np.float32))
                zs.append(z.astype(np.float32))
                starts.append(starts[-1] + y.size)
                ts.append(t)
                cs.append(ci)
            print(f"fill {fill:.2f} {case:5s}: {len(rec)} surfaces, kept {len(kept)}, "
                  f"{time.perf_counter() - w0:.1f} s wall", flush=True)
        attrs = {"tank_a_m": tank.a_m, "tank_b_m": tank.b_m, "fill": fill, "cell_size_m": a.cell,
                 "rate_Hz": a.rate, "seconds": a.seconds, "skip_s": a.skip, "keep_every": a.keep_every,
                 "n_procs": 1, "command": command,
                 "cases": {"sine": "Y'' = 2 sin(pi t) m/s^2", "step": "Y'' = 3 m/s^2",
                           "roll": "phi = 3 deg sin(pi t)"}}
        path = a.out / f"cfd_surfaces_f{round(100 * fill):02d}.npz"
        np.savez_compressed(path, y_m=np.concatenate(ys), z_m=np.concatenate(zs),
                            start=np.array(starts, np.int32), t_s=np.array(ts), case=np.array(cs, np.int8),
                            cases=np.array(CASES), attrs=np.array(json.dumps(attrs)))
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} kB, {len(ts)} polylines)", flush=True)


def load_surfaces(path: Path) -> tuple[list[SurfacePolyline], dict]:
    """(polylines, attrs) of a file written by this script."""
    with np.load(path) as d:
        y, z, st = d["y_m"].astype(float), d["z_m"].astype(float), d["start"]
        attrs = json.loads(str(d["attrs"]))
        attrs["t_s"], attrs["case"] = d["t_s"], d["case"]
    return [SurfacePolyline(y[i:j], z[i:j]) for i, j in zip(st[:-1], st[1:], strict=True)], attrs


if __name__ == "__main__":
    main()
