"""``slosh-cosim errormap``: normalised errors of fitted models over the datasets' conditions (the seed's Fig. 8).

For every fill, model (fitted parameter file ``<fits>/<kind>/fill_XX.yaml``) and case of the
given datasets, the case loss J_c of :mod:`cosim.fitting.loss` per channel and the normalised
error ``E = sqrt(J_c)`` (root of the summed mean squared normalised errors of Fy, Fz, Mx; the
normalisation is the time mean for steps and the RMS for sines). Outputs in ``out``::

    errormap.csv         one row per (case, model): fill, excitation, A, T, J_Fy, J_Fz, J_Mx, E
    errormap.md          per fill: a table of E over (A, excitation) per model, the best model per
                         condition, and each model's share of conditions won
    errormap.png         heat maps in the seed's layout: a row per model, a column per fill,
                         amplitude A up, excitation across (step, then periods T descending);
                         darker blue = smaller error, one colour scale for all panels
    errormap_best.png    the best model per condition, a panel per fill
    errormap_inputs.json the fits, datasets, command and versions (written by the CLI)
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.common.yamlio import load_yaml
from cosim.dataset.store import CaseData, Dataset
from cosim.fitting.ga import fill_tag, loss_of
from cosim.fitting.space import FIT_KINDS
from cosim.pendulum.params import params_from_dict
from cosim.run.record import write_atomic


@dataclass(frozen=True)
class ErrorRow:
    """Error of one model on one case."""

    dataset: str
    case: str
    fill: float
    excitation: str  # "step" or "T=6"
    amplitude_mps2: float
    period_s: float
    model: str
    J: tuple[float, float, float]

    @property
    def E(self) -> float:
        return math.sqrt(sum(self.J))


def _excitation(c: CaseData) -> str:
    return "step" if c.kind == "step" else f"T={c.period_s:g}"


def load_fitted(fits: Path, kind: str, fill: float):
    """The fitted parameter set of ``kind`` at ``fill`` from a fit output directory: the fit at
    that fill, else the family (``<kind>/family.yaml``) when it covers the fill; None if neither."""
    from cosim.pendulum.params_file import read_params_file

    p = fits / kind / f"{fill_tag(fill)}.yaml"
    if not p.is_file():
        p = fits / kind / "family.yaml"
        if not p.is_file():
            return None
        fills = ((load_yaml(p.read_text()) or {}).get("family") or {}).get("fills") or []
        if not fills or not min(fills) - 1e-9 <= fill <= max(fills) + 1e-9:
            return None
    return params_from_dict(kind, read_params_file(p, str(p), kind, fill), where=f"{p}: params.")


def compute_errors(fits: Path, datasets: list[Dataset], kinds: list[str] | None = None) -> list[ErrorRow]:
    """Errors of every fitted model on every case of ``datasets`` (fills without a fit are skipped)."""
    kinds = kinds or [k for k in FIT_KINDS if (fits / k).is_dir()]
    if not kinds:
        raise ValueError(f"{fits}: no fitted models (sp/, tp/, dmtp/, tpsp/); run slosh-cosim fit first")
    rows: list[ErrorRow] = []
    tank = datasets[0].tank
    for ds in datasets:
        if (ds.tank.a_m, ds.tank.b_m, ds.tank.length_m) != (tank.a_m, tank.b_m, tank.length_m):
            raise ValueError(f"{ds.path}: another tank than {datasets[0].path}")
        for fill in ds.fills:
            cases = ds.select(fill)
            for kind in kinds:
                params = load_fitted(fits, kind, fill)
                if params is None:
                    continue
                _, cl = loss_of(kind, params, ds.tank, fill, cases)
                for c, j in zip(cases, cl, strict=True):
                    rows.append(ErrorRow(ds.name, c.name, fill, _excitation(c), c.amplitude_mps2, c.period_s, kind,
                                         (float(j[0]), float(j[1]), float(j[2]))))
    if not rows:
        raise ValueError(f"{fits}: no fitted parameter file matches a fill of the datasets")
    return rows


def _columns(rows: list[ErrorRow]) -> list[str]:
    cols = sorted({r.excitation for r in rows}, key=lambda e: (e != "step", -float(e[2:]) if e != "step" else 0))
    return cols


def best_models(rows: list[ErrorRow]) -> dict[tuple[float, str, float], str]:
    """(fill, excitation, A) -> model with the smallest E."""
    best: dict[tuple[float, str, float], tuple[float, str]] = {}
    for r in rows:
        k = (r.fill, r.excitation, r.amplitude_mps2)
        if k not in best or r.E < best[k][0]:
            best[k] = (r.E, r.model)
    return {k: v[1] for k, v in best.items()}


def write_errormap(rows: list[ErrorRow], out: Path) -> dict[str, Path]:
    """Write the table, the markdown summary and the figures; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["dataset", "case", "fill", "excitation", "amplitude_mps2", "period_s", "model", "J_Fy", "J_Fz", "J_Mx",
                "E"])
    for r in rows:
        w.writerow([r.dataset, r.case, r.fill, r.excitation, r.amplitude_mps2, r.period_s, r.model,
                    *(f"{v:.6g}" for v in r.J), f"{r.E:.6g}"])
    write_atomic(out / "errormap.csv", buf.getvalue())
    best = best_models(rows)
    models = [k for k in FIT_KINDS if any(r.model == k for r in rows)]
    cols = _columns(rows)
    lines = ["# Error map", "", ("E = sqrt(J_c): normalised error of Fy, Fz, Mx combined "
                                 "(see cosim/fitting/errormap.py); rows: amplitude A [m/s^2], "
                                 "columns: excitation."), ""]
    for fill in sorted({r.fill for r in rows}):
        sel = [r for r in rows if r.fill == fill]
        amps = sorted({r.amplitude_mps2 for r in sel})
        lines += [f"## fill {fill:g}", ""]
        wins = {m: 0 for m in models}
        n = 0
        for (f, _e, _a), m in best.items():
            if f == fill:
                wins[m] += 1
                n += 1
        lines.append("conditions won: " + ", ".join(f"{m} {wins[m]}/{n}" for m in models) + "; mean E: "
                     + ", ".join(f"{m} {np.mean([r.E for r in sel if r.model == m]):.3g}" for m in models))
        lines.append("")
        for m in models + ["best"]:
            lines += [f"{m}:", "", "| A | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
            for a in amps:
                cells = []
                for e in cols:
                    if m == "best":
                        cells.append(best.get((fill, e, a), ""))
                    else:
                        v = [r.E for r in sel if r.model == m and r.excitation == e and r.amplitude_mps2 == a]
                        cells.append(f"{v[0]:.3g}" if v else "")
                lines.append(f"| {a:g} | " + " | ".join(cells) + " |")
            lines.append("")
    write_atomic(out / "errormap.md", "\n".join(lines) + "\n")
    paths = {"csv": out / "errormap.csv", "md": out / "errormap.md"}
    paths["png"] = plot_errormap(rows, models, cols, out / "errormap.png")
    paths["best_png"] = plot_best(rows, best, models, cols, out / "errormap_best.png")
    return paths


def _grid(rows: list[ErrorRow], fill: float, model: str, cols: list[str], amps: list[float]) -> np.ndarray:
    g = np.full((len(amps), len(cols)), np.nan)
    for r in rows:
        if r.fill == fill and r.model == model:
            g[amps.index(r.amplitude_mps2), cols.index(r.excitation)] = r.E
    return g


def plot_errormap(rows: list[ErrorRow], models: list[str], cols: list[str], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fills = sorted({r.fill for r in rows})
    amps = sorted({r.amplitude_mps2 for r in rows})
    Es = np.array([r.E for r in rows if r.E > 0])
    norm = LogNorm(vmin=max(Es.min(), 1e-6), vmax=Es.max()) if Es.size else None
    fig, axes = plt.subplots(len(models), len(fills), figsize=(2.3 * len(fills) + 1, 2.1 * len(models) + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    im = None
    for i, m in enumerate(models):
        for j, f in enumerate(fills):
            ax = axes[i][j]
            im = ax.imshow(_grid(rows, f, m, cols, amps), origin="lower", cmap="Blues_r", norm=norm, aspect="auto")
            ax.set_xticks(range(len(cols)), cols, rotation=60, fontsize=7)
            ax.set_yticks(range(len(amps)), [f"{a:g}" for a in amps], fontsize=7)
            if i == 0:
                ax.set_title(f"fill {f * 100:g} %", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"{m.upper()}\nA [m/s$^2$]", fontsize=8)
    if im is not None:
        fig.colorbar(im, ax=axes, shrink=0.8, label="normalised error E")
    fig.suptitle("error maps (darker = smaller error)", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_best(rows: list[ErrorRow], best: dict[tuple[float, str, float], str], models: list[str], cols: list[str],
              path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    fills = sorted({r.fill for r in rows})
    amps = sorted({r.amplitude_mps2 for r in rows})
    cmap = ListedColormap([f"C{i}" for i in range(len(models))])
    fig, axes = plt.subplots(1, len(fills), figsize=(2.3 * len(fills) + 1, 2.8), squeeze=False, sharey=True)
    for j, f in enumerate(fills):
        g = np.full((len(amps), len(cols)), np.nan)
        for (ff, e, a), m in best.items():
            if ff == f:
                g[amps.index(a), cols.index(e)] = models.index(m)
        ax = axes[0][j]
        ax.imshow(g, origin="lower", cmap=cmap, vmin=-0.5, vmax=len(models) - 0.5, aspect="auto")
        ax.set_xticks(range(len(cols)), cols, rotation=60, fontsize=7)
        ax.set_yticks(range(len(amps)), [f"{a:g}" for a in amps], fontsize=7)
        ax.set_title(f"fill {f * 100:g} %", fontsize=9)
    axes[0][0].set_ylabel("A [m/s$^2$]")
    fig.legend(handles=[Patch(color=f"C{i}", label=m.upper()) for i, m in enumerate(models)], loc="upper right",
               fontsize=8)
    fig.suptitle("best model per condition", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path
