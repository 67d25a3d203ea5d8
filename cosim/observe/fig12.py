"""The seed's Fig. 12 comparison run: which DMTP -> SP angle fusion reproduces the loads best.

    python -m cosim.observe.fig12 [--out DIR]

Runs left cornering (``steady_turn``), a single lane change (``slc``, 80 km/h) and a double
lane change (``dlc``) with the DMTP liquid, fuses the DMTP's angles by each method (centre
of mass, convex with (21), convex with (22)), evaluates the SP force formula and prints the
time-averaged errors against the DMTP's own loads (tank axes, Mx about the tank centre).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.api import RunOptions, run_scenario
from cosim.pendulum.fusion import FUSION_METHODS

SCENARIOS = (("left cornering", "steady_turn.yaml"), ("single lane change", "slc.yaml"),
             ("double lane change", "dlc.yaml"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cosim.observe.fig12", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/fig12", help="folder for the three run directories")
    ap.add_argument("--scenarios", default=str(Path(__file__).resolve().parents[2] / "scenarios"),
                    help="folder with steady_turn.yaml, slc.yaml and dlc.yaml (default: the repository's scenarios/)")
    a = ap.parse_args(argv)
    missing = [f for _, f in SCENARIOS if not (Path(a.scenarios) / f).is_file()]
    if missing:  # e.g. a non-editable install: the shipped scenarios live in the repository, not the package
        print(f"--scenarios: {a.scenarios} has no {', '.join(missing)}; pass the scenarios/ folder of a "
              "slosh-cosim clone", file=sys.stderr)
        return 2
    print(f"{'manoeuvre':20s} {'method':8s} {'Fy [N]':>10s} {'Fz [N]':>10s} {'Mx [N m]':>10s}")
    for label, file in SCENARIOS:
        res = run_scenario(Path(a.scenarios) / file, RunOptions(out_dir=Path(a.out) / Path(file).stem, plot=False))
        if res.status != "complete":
            print(f"{label}: run {res.status}: {res.message}", file=sys.stderr)
            return 1
        m = res.metrics
        best = min(FUSION_METHODS, key=lambda k: m[f"fusion_{k}_Mx_error_Nm"])
        for method in FUSION_METHODS:
            print(f"{label:20s} {method:8s} {m[f'fusion_{method}_Fy_error_N']:10.0f} "
                  f"{m[f'fusion_{method}_Fz_error_N']:10.0f} {m[f'fusion_{method}_Mx_error_Nm']:10.0f}"
                  + ("   <- lowest Mx" if method == best else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
