"""``slosh-cosim sweep SWEEP.yaml``: exit 0 all cases complete, 1 some failed, 2 bad sweep."""

from __future__ import annotations

import argparse
import os
import sys


def add_sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", help="sweep file (base scenario + axes or cases)")
    p.add_argument("--out", help="sweep output directory (default sweeps/<name>)")
    p.add_argument("--scheduler", help="existing Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1), help="LocalCluster worker processes")
    p.add_argument("--dry-run", action="store_true", help="validate and list the cases; run nothing")
    p.add_argument("--no-plot", action="store_true", help="skip summary.png")
    p.add_argument("--case-plots", action="store_true", help="also write each case's run plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def cmd_sweep(a: argparse.Namespace) -> int:
    from pathlib import Path

    from cosim.sweep.runner import case_finished, run_sweep
    from cosim.sweep.spec import SweepError, expand_sweep

    try:
        if a.dry_run:
            sw, cases, _ = expand_sweep(a.sweep)
            out = Path(a.out) if a.out else Path("sweeps") / sw.name
            for c in cases:
                done = "done" if case_finished(out / c.hash) else "todo"
                print(f"{c.index:4d} {c.hash} {done}  {c.label}")
            return 0
        res = run_sweep(a.sweep, a.out, a.scheduler, a.workers, progress=not a.quiet, plot=not a.no_plot,
                        case_plots=a.case_plots)
    except SweepError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    print(f"sweep {res.sweep.name}: {len(res.rows)} cases, ran {res.n_ran}, skipped {res.n_skipped} (finished), "
          f"failed {len(res.failed)}, {res.wall_s:.1f} s")
    print(f"table: {res.table}")
    if res.plot:
        print(f"plot: {res.plot}")
    for r in res.failed:
        first = str(r.get("error", "")).splitlines()[0] if r.get("error") else ""
        print(f"  case {r['case']} ({r['hash']}) {r['status']}: {first}", file=sys.stderr)
    return 1 if res.failed else 0
