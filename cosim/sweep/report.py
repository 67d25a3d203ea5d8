"""The sweep's summary table (``summary.csv`` + ``summary.json``) and plot (``summary.png``)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

from cosim.run.record import write_atomic
from cosim.sweep.spec import SweepFile

_FIRST = ["case", "hash", "status", "error", "ran", "case_wall_s"]


def write_table(rows: list[dict[str, Any]], out: Path, axes: list[str], metrics: list[str] | None = None) -> Path:
    """One row per case: case, hash, the axes, status, error, the chosen ``metrics``, then every
    other scalar metric (CSV; the same rows as JSON in summary.json)."""
    cols = ["case", "hash", *axes] + [c for c in _FIRST if c not in ("case", "hash")]
    cols += [m for m in metrics or [] if m not in cols]
    extra = sorted({k for r in rows for k in r} - set(cols))
    cols += extra
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    path = out / "summary.csv"
    write_atomic(path, buf.getvalue())
    write_atomic(out / "summary.json", json.dumps(rows, indent=1, default=str, allow_nan=True))
    return path


def _num(v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def plot_sweep(rows: list[dict[str, Any]], sw: SweepFile, path: Path) -> Path:
    """One panel per metric over ``plot.x`` (default: the first axis), one line per value of
    ``plot.hue`` (default: the combination of the other axes). Failed cases are left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = sw.axis_names()
    x = sw.plot.x or (axes[0] if axes else "case")
    hues = [sw.plot.hue] if sw.plot.hue else [a for a in axes if a != x]
    metrics = sw.plot.metrics or sw.metrics
    ok = [r for r in rows if r.get("status") == "complete"]
    numeric_x = all(not math.isnan(_num(r.get(x))) for r in ok) if ok else True
    xs_cat = sorted({str(r.get(x)) for r in ok})
    fig, axs = plt.subplots(len(metrics), 1, figsize=(7, 2.6 * len(metrics)), squeeze=False)
    for ax, m in zip(axs[:, 0], metrics, strict=True):
        groups: dict[str, list[dict[str, Any]]] = {}
        for r in ok:
            groups.setdefault(", ".join(f"{h}={r.get(h)}" for h in hues) or "all", []).append(r)
        for g, rs in groups.items():
            rs = sorted(rs, key=lambda r: _num(r.get(x)) if numeric_x else xs_cat.index(str(r.get(x))))
            xv = [_num(r.get(x)) if numeric_x else xs_cat.index(str(r.get(x))) for r in rs]
            ax.plot(xv, [_num(r.get(m)) for r in rs], "o-", label=g)
        if not numeric_x:
            ax.set_xticks(range(len(xs_cat)), xs_cat)
        ax.set_ylabel(m)
        ax.grid(True, alpha=0.3)
        if len(groups) > 1:
            ax.legend(fontsize=7)
    axs[-1, 0].set_xlabel(x)
    n_bad = len(rows) - len(ok)
    fig.suptitle(f"sweep {sw.name}: {len(ok)} cases" + (f" ({n_bad} failed, not shown)" if n_bad else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
