"""``slosh-cosim fit``: fit models fill by fill and write parameter files, the report and figures.

Output directory (default ``fits/<dataset name>/``)::

    <kind>/fill_50.yaml        fitted parameters (a ``params:`` mapping a scenario's fluid
                               ``params_file`` can reference) with the loss and provenance
    <kind>/report.json         per fill: loss of every restart, best, per-case losses, the
                               linear-theory default's loss, linear frequencies of the fit,
                               the CFD free-sloshing and modal first-mode frequencies
    <kind>/fill_50_cases.png   reference vs fitted loads of every case at that fill
    fit_report.md              all fitted models: tables (rebuilt from every <kind>/report.json)
    fit_losses.png             loss per fill and model, best restart as a line and the spread of
                               the restarts shaded (the seed's Fig. 6)
    <kind>/family.yaml         the model family over fill (``slosh-cosim fit`` with two fills or
                               more; :mod:`cosim.pendulum.family`)

Several datasets are fitted together as one (:func:`cosim.dataset.store.merge_datasets`); the
fit files record each source.
"""

from __future__ import annotations

import json
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cosim.analysis.spectrum import free_sloshing_frequency
from cosim.dataset.store import CaseData, Dataset
from cosim.fitting.ga import FitResult, GASettings, fill_tag, fit_model
from cosim.fitting.loss import model_loads
from cosim.fitting.space import FIT_KINDS
from cosim.pendulum.defaults import linear_frequencies_Hz, modes
from cosim.pendulum.models import make_model
from cosim.run.record import versions, write_atomic, write_json


def cfd_free_frequency(ds: Dataset, fill: float) -> dict[str, Any] | None:
    """Free-sloshing frequency of the smallest step at ``fill`` (None if the dataset has no step there)."""
    steps = sorted(ds.select(fill, "step"), key=lambda c: abs(c.amplitude_mps2))
    if not steps:
        return None
    c = steps[0]
    f, zeta = free_sloshing_frequency(c.t_s, c.loads[:, 0])
    return {"case": c.name, "amplitude_mps2": c.amplitude_mps2, "freq_Hz": f, "damping_ratio": zeta}


def params_document(r: FitResult, ds: Dataset, settings: GASettings) -> dict[str, Any]:
    return {"kind": r.kind, "fill": r.fill,
            "tank": {"a_m": ds.tank.a_m, "b_m": ds.tank.b_m, "length_m": ds.tank.length_m,
                     "density_kgpm3": ds.tank.rho_kgpm3},
            "loss": r.loss, "default_loss": r.default_loss, "restart_losses": r.restart_losses,
            "dataset": {"name": ds.name, "path": str(ds.path), "created": ds.meta.get("created"),
                        "fluid": ds.fluid, "cases": list(r.case_losses),
                        **({"merged_from": ds.meta["merged_from"]} if "merged_from" in ds.meta else {})},
            "settings": settings.__dict__ | {"mutation": list(settings.mutation)},
            "params": {k: v for k, v in r.params.as_dict().items() if v is not None}}


def fit_dataset(ds: Dataset, kinds: list[str], out: Path, fills: list[float] | None = None,
                kind_filter: str = "step", settings: GASettings = GASettings(), workers: int = 1,
                progress: bool = True) -> dict[str, list[FitResult]]:
    """Fit every model in ``kinds`` at every fill (default: all the dataset's fills) on the cases of
    ``kind_filter`` (``step``, ``sine`` or ``all``) and write the outputs (see the module doc)."""
    for k in kinds:
        if k not in FIT_KINDS:
            raise ValueError(f"--model: got {k!r}; allowed: {', '.join(FIT_KINDS)}")
    fills = fills or ds.fills
    for f in fills:
        if not ds.select(f):
            raise ValueError(f"--fills: {ds.path} has no cases at fill {f:g}; fills: {ds.fills}")
    results: dict[str, list[FitResult]] = {}
    for kind in kinds:
        results[kind] = []
        rows = []
        for fill in fills:
            cases = ds.select(fill, None if kind_filter == "all" else kind_filter)
            if not cases:
                raise ValueError(f"--cases {kind_filter}: no such cases at fill {fill:g} in {ds.path}")
            t0 = time.perf_counter()

            def bar(done: int, total: int, kind: str = kind, fill: float = fill, t0: float = t0) -> None:
                if progress:
                    sys.stderr.write(f"\rfit {kind} fill {fill:g}: restart {done}/{total}  "
                                     f"{time.perf_counter() - t0:5.0f} s")
                    sys.stderr.flush()

            bar(0, settings.restarts)
            r = fit_model(kind, ds.tank, fill, cases, settings, workers, bar, generations=progress)
            if progress:
                sys.stderr.write(f"  J = {r.loss:.4g} (defaults {r.default_loss:.4g})\n")
            results[kind].append(r)
            d = out / kind
            doc = params_document(r, ds, settings)
            head = (f"# {kind} fitted to {ds.name} at fill {fill:g} by slosh-cosim fit "
                    f"({datetime.now(UTC).isoformat(timespec='seconds')})\n"
                    f"# use it as a fluid backend: fluid: {{backend: {kind}, params_file: <this file>}}\n")
            write_atomic(d / f"{fill_tag(fill)}.yaml", head + yaml.safe_dump(doc, sort_keys=False))
            rows.append(_report_row(r, ds, cases))
            try:
                plot_cases(r, ds, cases, d / f"{fill_tag(fill)}_cases.png")
            except Exception as exc:  # noqa: BLE001 - a figure must not lose the fit
                print(f"fit: case plot failed: {exc}", file=sys.stderr)
        rep = out / kind / "report.json"
        if rep.is_file():  # keep the rows of fills fitted earlier on the same data (a rerun with --fills)
            try:
                old = json.loads(rep.read_text())
                if old.get("dataset") == str(ds.path) and old.get("cases") == kind_filter:
                    done = {round(r["fill"], 9) for r in rows}
                    rows = sorted([r for r in old.get("fills", []) if round(r["fill"], 9) not in done] + rows,
                                  key=lambda r: r["fill"])
            except (OSError, ValueError, KeyError):
                pass
        write_json(rep, {"kind": kind, "dataset": str(ds.path), "cases": kind_filter,
                         "settings": settings.__dict__, "versions": versions(), "fills": rows})
    write_summary(out)
    return results


def _report_row(r: FitResult, ds: Dataset, cases: list[CaseData]) -> dict[str, Any]:
    lin = linear_frequencies_Hz(r.kind, r.params, ds.tank.g_mps2)
    mr = modes(ds.tank, r.fill)
    return {"fill": r.fill, "loss": r.loss, "default_loss": r.default_loss, "restart_losses": r.restart_losses,
            "restart_generations": [x.n_generations for x in r.restarts],
            "restart_evals": [x.n_evals for x in r.restarts], "restart_wall_s": [x.wall_s for x in r.restarts],
            "restart_history": [x.history for x in r.restarts], "wall_s": r.wall_s, "names": list(r.names),
            "params": {k: v for k, v in r.params.as_dict().items() if v is not None},
            "case_losses": r.case_losses, "fit_linear_freq_Hz": lin,
            "modal_freq_Hz": [m.freq_Hz for m in mr.modes[:3]],
            "modal_mass_fraction": [m.mass_fraction for m in mr.modes[:3]],
            "cfd_free_sloshing": cfd_free_frequency(ds, r.fill)}


def _terms_fitted(reports: dict[str, Any]) -> str:
    """What the fit searched besides the geometry and masses, said as the command's options."""
    laws = {(r.get("settings", {}).get("damping", "linear"), bool(r.get("settings", {}).get("hardening")))
            for r in reports.values()}
    if len(laws) != 1:
        return ""
    damping, hardening = laws.pop()
    starts = {r.get("settings", {}).get("start", "") for r in reports.values()}
    start = f", each restart starting from the fit in `{starts.pop()}` (`--start`)" if starts != {""} and len(
        starts) == 1 else ""
    return f" Fitted with `--damping {damping}`" + (" and `--hardening`" if hardening else "") + start + "."


def write_summary(out: Path) -> Path:
    """``fit_report.md`` and ``fit_losses.png`` from every ``<kind>/report.json`` under ``out``."""
    reports = {}
    for k in FIT_KINDS:
        p = out / k / "report.json"
        if p.is_file():
            reports[k] = json.loads(p.read_text())
    rules = {r.get("settings", {}).get("weights", "case") for r in reports.values()} - {"case"}
    rule = next(iter(rules)) if len(rules) == 1 else None
    how = ("the sum over cases, each dataset weighing alike (`--weights dataset`), of the mean squared normalised "
           "error of Fy, Fz, Mx" if rule == "dataset" else
           f"the sum over cases, each dataset weighing in proportion to its factor (`--weights {rule}`), of the mean "
           "squared normalised error of Fy, Fz, Mx" if rule else
           "sum over cases of the mean squared normalised error of Fy, Fz, Mx")
    lines = ["# Fit report", "", (f"Output of `slosh-cosim fit` in `{out}`; J is loss (15) as in cosim/fitting/loss.py "
                                  f"({how}).{_terms_fitted(reports)}"), ""]
    if reports:
        fills = sorted({row["fill"] for r in reports.values() for row in r["fills"]})
        lines += ["## Best loss J per fill (min - max over restarts)", "",
                  "| fill | " + " | ".join(reports) + " |", "|---" * (len(reports) + 1) + "|"]
        for f in fills:
            cells = []
            for r in reports.values():
                row = next((x for x in r["fills"] if abs(x["fill"] - f) < 1e-9), None)
                cells.append("" if row is None else f"{row['loss']:.4g} ({min(row['restart_losses']):.3g} - "
                             f"{max(row['restart_losses']):.3g}); defaults {row['default_loss']:.3g}")
            lines.append(f"| {f:g} | " + " | ".join(cells) + " |")
        lines += ["", "## First-mode frequency: modal solver vs CFD free sloshing vs fitted models", "",
                  "| fill | modal f1 [Hz] | CFD free sloshing [Hz] (case) | CFD / modal - 1 | "
                  + " | ".join(f"{k} linear f [Hz]" for k in reports) + " |", "|---" * (4 + len(reports)) + "|"]
        for f in fills:
            rows = [next((x for x in r["fills"] if abs(x["fill"] - f) < 1e-9), None) for r in reports.values()]
            any_row = next(x for x in rows if x is not None)
            f1 = any_row["modal_freq_Hz"][0]
            cfd = any_row.get("cfd_free_sloshing")
            c = (f"{cfd['freq_Hz']:.4f} ({cfd['case']})", f"{cfd['freq_Hz'] / f1 - 1:+.2%}") if cfd else ("-", "-")
            lins = ["" if x is None else ", ".join(f"{v:.4f}" for v in x["fit_linear_freq_Hz"]) for x in rows]
            lines.append(f"| {f:g} | {f1:.4f} | {c[0]} | {c[1]} | " + " | ".join(lins) + " |")
        lines += ["", "## Fitted parameters", ""]
        for k, r in reports.items():
            lines += [f"### {k}", ""]
            for row in r["fills"]:
                ps = ", ".join(f"{n}={v:.4g}" for n, v in row["params"].items())
                lines.append(f"- fill {row['fill']:g}: {ps}")
            lines.append("")
    write_atomic(out / "fit_report.md", "\n".join(lines) + "\n")
    if reports:
        try:
            plot_losses(reports, out / "fit_losses.png")
        except Exception as exc:  # noqa: BLE001
            print(f"fit: loss plot failed: {exc}", file=sys.stderr)
    return out / "fit_report.md"


def plot_losses(reports: dict[str, Any], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, (k, r) in enumerate(reports.items()):
        rows = sorted(r["fills"], key=lambda x: x["fill"])
        f = np.array([x["fill"] for x in rows]) * 100
        best = np.array([x["loss"] for x in rows])
        lo = np.array([min(x["restart_losses"]) for x in rows])
        hi = np.array([max(x["restart_losses"]) for x in rows])
        ax.plot(f, best, "-o", color=f"C{i}", label=k.upper())
        ax.fill_between(f, lo, hi, color=f"C{i}", alpha=0.2)
    ax.set_yscale("log")
    ax.set_xlabel("fill [%]")
    ax.set_ylabel("loss J (15)")
    ax.set_title("fitted loss: best of the restarts (line), spread of the restarts (shaded)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_cases(r: FitResult, ds: Dataset, cases: list[CaseData], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = make_model(r.kind, ds.tank, r.fill, r.params)
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for i, c in enumerate(cases):
        F = model_loads(model, c)  # type: ignore[arg-type]
        for j, ax in enumerate(axes):
            ax.plot(c.t_s, c.loads[:, j] / 1e3, color=f"C{i % 10}", lw=1.0,
                    label=f"{c.label} reference" if j == 0 else None)
            ax.plot(c.t_s, F[:, j] / 1e3, color=f"C{i % 10}", lw=1.0, ls="--")
    for ax, lab in zip(axes, ("Fy [kN]", "Fz [kN]", "Mx [kN m]"), strict=True):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title(f"{r.kind.upper()} fit at fill {r.fill:g} (solid: {ds.name}, dashed: model), J = {r.loss:.3g}")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
