"""Command lines of the dataset workflow: ``dataset generate|info``, ``fit``, ``family``, ``errormap``, ``spectrum``.

Exit codes as in :mod:`cosim.cli`: 0 done, 1 some cases failed / interrupted, 2 bad input.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

DAMPINGS = ("linear", "quadratic", "breaking", "memory")
"""cosim.fitting.space.DAMPINGS, not imported from there: building the parser stays light."""


def add_arguments(sub: argparse._SubParsersAction) -> None:
    """The workflow's subcommands, one parser each."""
    for add in (_add_dataset, _add_fit, _add_family, _add_errormap, _add_spectrum):
        add(sub)


def _add_dataset(sub: argparse._SubParsersAction) -> None:
    ds = sub.add_parser("dataset", help="excitation datasets of a fluid backend (CFD) for fitting")
    dss = ds.add_subparsers(dest="dataset_command", required=True)
    g = dss.add_parser("generate", help="run a dataset spec's cases (Dask, resumable) into one HDF5 file")
    g.add_argument("spec", help="dataset spec YAML (see data/no1_step.yaml)")
    g.add_argument("--out", help="dataset file (default datasets/<name>.h5)")
    g.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1), help="LocalCluster worker processes")
    g.add_argument("--scheduler", help="existing Dask scheduler, e.g. tcp://host:8786")
    g.add_argument("--case", action="append", help="run only this case (repeatable)")
    g.add_argument("--dry-run", action="store_true", help="validate and list the cases; run nothing")
    g.add_argument("--quiet", action="store_true")
    g.set_defaults(fn=cmd_dataset_generate)
    i = dss.add_parser("info", help="list a dataset's settings and cases")
    i.add_argument("dataset")
    i.set_defaults(fn=cmd_dataset_info)
    x = dss.add_parser("export", help="write each case that recorded free surfaces (or a run directory that "
                                      "did) as a truth file (cosim/observe/truth.py layout; scored by "
                                      "slosh-cosim observe)")
    x.add_argument("dataset", help="dataset file, or a run directory (outputs.surface_rate_Hz > 0)")
    x.add_argument("--out", required=True, help="folder for the truth files (<case>.h5)")
    x.add_argument("--case", action="append", help="only this case (repeatable)")
    x.set_defaults(fn=cmd_dataset_export)


def _add_fit(sub: argparse._SubParsersAction) -> None:
    f = sub.add_parser("fit", help="fit pendulum models to datasets with a genetic algorithm (loss (15))")
    f.add_argument("datasets", nargs="+", help="dataset files of one tank, fitted together (e.g. steps and sines)")
    f.add_argument("--model", default="dmtp", help="sp, tp, dmtp, tpsp, comma-separated, or all")
    f.add_argument("--fills", help="comma-separated fills (default: all of the dataset's)")
    f.add_argument("--cases", default="step", choices=("step", "sine", "all"), help="which cases to fit on")
    f.add_argument("--damping", default="linear", choices=DAMPINGS,
                   help="damping law per DOF: linear c; c + d |q'| (grows with amplitude); also "
                        "kb max(0, |q'| - wb) (breaking: sets in above an onset rate); or also c raised by "
                        "km e (memory: e, the breaking intensity, builds up over tm under sustained sloshing)")
    f.add_argument("--start", default="", metavar="FITS_DIR",
                   help="start each restart from an earlier fit (the output directory of slosh-cosim fit, its "
                        "<kind>/fill_<NN>.yaml) instead of the linear-theory defaults: e.g. a memory fit from a "
                        "breaking one")
    f.add_argument("--hardening", action="store_true",
                   help="also fit the hardening kh (a frequency that rises with the swing; rest and small-swing "
                        "frequencies unchanged)")
    f.add_argument("--weights", default="case",
                   help="loss weights: case (every case alike), dataset (every dataset alike), or NAME=F,NAME=F "
                        "(each dataset in proportion to F; several datasets fitted together)")
    f.add_argument("--restarts", type=int, default=8)
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--popsize", type=int, default=10, help="population per parameter (SciPy's popsize)")
    f.add_argument("--maxiter", type=int, default=150, help="generations per restart")
    f.add_argument("--workers", type=int, default=max(1, os.cpu_count() or 1), help="processes for the restarts")
    f.add_argument("--out", help="output directory (default fits/<dataset name>)")
    f.add_argument("--quiet", action="store_true")
    f.set_defaults(fn=cmd_fit)


def _add_family(sub: argparse._SubParsersAction) -> None:
    fm = sub.add_parser("family", help="a fitted model family over fill from the per-fill fits of slosh-cosim fit "
                                       "(<fits>/<kind>/family.yaml, usable at any fill in the fitted range)")
    fm.add_argument("fits", help="output directory of slosh-cosim fit")
    fm.add_argument("--model", help="comma-separated models (default: every kind fitted at two fills or more)")
    fm.add_argument("--dataset", help="the dataset the fits were made on: where neighbouring fits sit on different "
                                      "branches, refit locally from the neighbour (cosim/fitting/continuation.py)")
    fm.add_argument("--joint", action="store_true",
                    help="also refine the family jointly over the dataset's fills (coordinates as polynomials in "
                         "fill, cosim/fitting/joint.py) -> <fits>/<kind>/family_joint.yaml; needs --dataset")
    fm.add_argument("--joint-on", nargs="+", metavar="DATASET",
                    help="--joint on these datasets instead of --dataset (several of one tank, e.g. steps and sines, "
                         "refined together on every case at the fitted fills; implies --joint)")
    fm.add_argument("--weights", default="case",
                    help="--joint: loss weights: case, dataset or NAME=F,NAME=F as for fit (--joint-on A B)")
    fm.add_argument("--degree", type=int, default=2, help="--joint: degree of the polynomials in fill")
    fm.add_argument("--damping", default="linear", choices=DAMPINGS,
                    help="--joint: the damping law refined (quadratic: also d of c + d |q'| per DOF; breaking: also "
                         "kb, wb of kb max(0, |q'| - wb); memory: also the memory damping); the others stay as the "
                         "fits have them")
    fm.add_argument("--max-nfev", type=int, default=40, help="--joint: most loss evaluations of the refinement")
    fm.set_defaults(fn=cmd_family)


def _add_errormap(sub: argparse._SubParsersAction) -> None:
    e = sub.add_parser("errormap", help="normalised errors of fitted models over datasets' conditions (Fig. 8)")
    e.add_argument("fits", help="output directory of slosh-cosim fit")
    e.add_argument("datasets", nargs="+", help="dataset files to evaluate on")
    e.add_argument("--model", help="comma-separated models (default: all fitted)")
    e.add_argument("--out", help="output directory (default <fits>/errormap)")
    e.set_defaults(fn=cmd_errormap)


def _add_spectrum(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("spectrum", help="FFT of the liquid loads of a run directory or dataset case (Fig. 2d)")
    s.add_argument("source", help="run directory or dataset file")
    s.add_argument("--case", action="append", help="dataset case name (repeatable; default: all)")
    s.add_argument("--t-start", type=float, default=0.0, help="analyse from this time on [s]")
    s.add_argument("--f-max", type=float, default=3.0, help="plot up to this frequency [Hz]")
    s.add_argument("--out", help="output folder (default RUN_DIR/plots or <dataset>.spectra)")
    s.set_defaults(fn=cmd_spectrum)


def _bad(msg: str) -> int:
    print(msg, file=sys.stderr)
    return 2


def cmd_dataset_export(a: argparse.Namespace) -> int:
    from cosim.dataset.store import DatasetError, load_dataset
    from cosim.observe.truth import TruthError, read_truth, write_truth

    try:
        if Path(a.dataset).is_dir():
            truth = read_truth(a.dataset)
            path = write_truth(Path(a.out) / f"{truth.name}.h5", truth)
            print(f"{a.dataset} -> {path} ({path.stat().st_size / 1e6:.2f} MB)")
            return 0
        ds = load_dataset(a.dataset)
        names = a.case or [c.name for c in ds.cases if c.surface is not None]
        if not names:
            return _bad(f"{a.dataset}: no case recorded free surfaces (the spec's surface_rate_Hz is 0)")
        for name in names:
            path = write_truth(Path(a.out) / f"{name}.h5", read_truth(a.dataset, name))
            print(f"{name} -> {path} ({path.stat().st_size / 1e6:.2f} MB)")
    except (DatasetError, TruthError) as exc:
        return _bad(str(exc))
    return 0


def cmd_dataset_generate(a: argparse.Namespace) -> int:
    from cosim.dataset.generate import generate_dataset, part_path
    from cosim.dataset.spec import DatasetSpecError, case_key, expand_cases, load_dataset_spec

    try:
        if a.dry_run:
            spec = load_dataset_spec(a.spec)
            out = Path(a.out) if a.out else Path("datasets") / f"{spec.name}.h5"
            parts = out.with_name(out.name + ".parts")
            cases = expand_cases(spec, Path(a.spec).parent)
            for c in cases:
                done = "done" if part_path(parts, c, case_key(spec, c)).is_file() else "todo"
                print(f"{c.name:24s} {done}  {c.duration_s:6.1f} s")
            print(f"{len(cases)} cases, {sum(c.duration_s for c in cases):.0f} s simulated in all; backend "
                  f"{spec.fluid.backend}")
            return 0
        res = generate_dataset(a.spec, a.out, a.workers, a.scheduler, progress=not a.quiet, only=a.case)
    except (DatasetSpecError, ValueError) as exc:
        return _bad(str(exc))
    print(f"dataset {res.spec.name}: {res.n_cases} cases, ran {res.n_ran}, kept {res.n_skipped} finished, "
          f"failed {len(res.failed)}, {res.wall_s:.0f} s -> {res.path}")
    for f in res.failed:
        print(f"  {f['case']}: {str(f.get('error', '')).splitlines()[0] if f.get('error') else ''}", file=sys.stderr)
    if res.failed:
        print(f"finished cases are kept in {res.parts}; run the same command again to resume", file=sys.stderr)
        return 1
    return 0


def cmd_dataset_info(a: argparse.Namespace) -> int:
    from cosim.dataset.store import DatasetError, load_dataset

    try:
        ds = load_dataset(a.dataset)
    except DatasetError as exc:
        return _bad(str(exc))
    m = ds.meta
    print(f"{ds.name}: {m.get('description', '')}\n  status {m.get('status')}, {len(ds.cases)}/"
          f"{m.get('n_cases_planned')} cases, created {m.get('created')}\n  tank a={ds.tank.a_m} b={ds.tank.b_m} "
          f"L={ds.tank.length_m} m, fluid {ds.fluid}")
    for c in ds.cases:
        print(f"  {c.name:24s} fill {c.fill:.2f} {c.label:18s} {c.t_s[-1]:6.1f} s  "
              f"wall {c.attrs.get('wall_s', 0):6.1f} s")
    return 0


def cmd_fit(a: argparse.Namespace) -> int:
    from cosim.dataset.store import DatasetError, load_dataset, merge_datasets
    from cosim.fitting.ga import GASettings
    from cosim.fitting.loss import case_weights
    from cosim.fitting.report import fit_dataset
    from cosim.fitting.space import FIT_KINDS

    try:
        ds = merge_datasets([load_dataset(p) for p in a.datasets])
        case_weights(ds.cases, a.weights, exact=True)  # a bad rule fails now, not in the workers
        kinds = list(FIT_KINDS) if a.model == "all" else [k.strip() for k in a.model.split(",") if k.strip()]
        fills = [float(v) for v in a.fills.split(",")] if a.fills else None
        if a.restarts < 1 or a.popsize < 2 or a.maxiter < 1:
            return _bad("fit: --restarts >= 1, --popsize >= 2 and --maxiter >= 1")
        out = Path(a.out) if a.out else Path("fits") / ds.name
        settings = GASettings(restarts=a.restarts, seed=a.seed, popsize=a.popsize, maxiter=a.maxiter,
                              damping=a.damping, weights=a.weights, hardening=a.hardening,
                              start=a.start)
        fit_dataset(ds, kinds, out, fills, a.cases, settings, a.workers, progress=not a.quiet)
        families = [write_family(out, k)[0] for k in kinds if len(list((out / k).glob("fill_*.yaml"))) >= 2]
    except (DatasetError, ValueError) as exc:
        return _bad(str(exc))
    print(f"fit: parameter files and report in {out} (fit_report.md, fit_losses.png)")
    if families:
        print("fit: model families over fill: " + ", ".join(str(f) for f in families))
    return 0


def write_family(fits: Path, kind: str, dataset=None) -> tuple[Path, dict, dict[float, list[str]]]:
    """(path, ``family:`` section, the fits' case names per fill) of ``<fits>/<kind>/family.yaml``,
    written from the per-fill fits ``<fits>/<kind>/fill_*.yaml``
    (:mod:`cosim.pendulum.family`); every fit must be of one tank. With ``dataset`` (the one
    they were fitted to) the fits are first put on one branch (:mod:`cosim.fitting.continuation`)."""
    from cosim.common.yamlio import load_yaml
    from cosim.pendulum.family import build_family
    from cosim.pendulum.params import params_from_dict
    from cosim.pendulum.params_file import ParamsFileError, read_params_file
    from cosim.physics.tank import EllipticalTank

    members, tanks, case_names = [], set(), {}
    for path in sorted((fits / kind).glob("fill_*.yaml")):
        doc = load_yaml(path.read_text()) or {}
        if not isinstance(doc.get("fill"), (int, float)) or not isinstance(doc.get("tank"), dict):
            raise ValueError(f"{path}: not a fit file of slosh-cosim fit (needs fill: and tank:)")
        t = doc["tank"]
        tanks.add((float(t["a_m"]), float(t["b_m"]), float(t["length_m"]), float(t.get("density_kgpm3", 1000.0))))
        try:
            values = read_params_file(path, str(path), kind, float(doc["fill"]))
        except ParamsFileError as exc:
            raise ValueError(str(exc)) from None
        members.append((float(doc["fill"]), params_from_dict(kind, values, where=f"{path}: params."), path.name))
        names = (doc.get("dataset") or {}).get("cases")
        if isinstance(names, list) and names:
            case_names[float(doc["fill"])] = [str(n) for n in names]
    if len(tanks) > 1:
        raise ValueError(f"{fits / kind}: fits of different tanks {sorted(tanks)}")
    if len(members) < 2:
        raise ValueError(f"{fits / kind}: a family needs fits at two fills at least, found {len(members)}")
    a, b, length, rho = tanks.pop()
    tank = EllipticalTank(a_m=a, b_m=b, length_m=length, rho_kgpm3=rho)
    continued = None
    if dataset is not None:
        from cosim.fitting.continuation import continue_fits

        if (dataset.tank.a_m, dataset.tank.b_m, dataset.tank.length_m) != (a, b, length):
            raise ValueError(f"{dataset.path}: another tank than the fits in {fits / kind}")
        members.sort(key=lambda m: m[0])
        continued = continue_fits(kind, dataset, [(f, p) for f, p, _ in members], case_names)
        members = [(c.fill, c.params, src + (" (continued)" if c.continued else ""))
                   for c, (_, _, src) in zip(continued, members, strict=True)]
    family = build_family(kind, tank, members)
    if continued is not None:
        family["continuation"] = {"dataset": str(dataset.path), "fills": [c.fill for c in continued if c.continued],
                                  "E_global": [c.E_global for c in continued], "E_used": [c.E_used for c in continued]}
    path = _write_family_file(fits / kind / "family.yaml", kind, family, "from the fits in this folder")
    return path, family, case_names


def _write_family_file(out: Path, kind: str, family: dict, how: str) -> Path:
    import yaml

    from cosim.run.record import write_atomic

    head = (f"# {kind} family over fill {family['fills'][0]:g}-{family['fills'][-1]:g} {how}, by slosh-cosim family\n"
            "# use it at any fill in that range: fluid: {backend: "
            f"{kind}, params_file: <this file>}} or observer.model_params_files\n")
    write_atomic(out, (head + yaml.safe_dump({"kind": kind, "family": family}, sort_keys=False)).encode())
    return out


def _joint_family(a: argparse.Namespace, fits: Path, kind: str, family: dict, ds, names: dict | None) -> None:
    """``--joint``: refine ``family`` over the fills of ``ds`` (on the cases ``names`` per fill,
    or on every case there) and write ``family_joint.yaml``."""
    from cosim.fitting.joint import refine_jointly

    def progress(k: int) -> None:
        print(f"\r{kind}: joint refinement, Jacobian {k}", end="", file=sys.stderr, flush=True)

    r = refine_jointly(kind, family, ds, degree=a.degree, damping=a.damping, max_nfev=a.max_nfev,
                       names=names, weights=a.weights, progress=progress)
    print(file=sys.stderr)
    on = " + ".join(Path(m["path"]).name for m in ds.meta["merged_from"]) if "merged_from" in ds.meta else ds.path.name
    path = _write_family_file(fits / kind / "family_joint.yaml", kind, r.family,
                              f"refined jointly on {on} (degree {a.degree}, {a.damping} damping, {a.weights} weights)")
    fmt = " ".join(f"{f:g}: {r.J_before[f]:.4g} -> {r.J_after[f]:.4g}" for f in r.J_before)
    print(f"{kind}: {path} (J per fill {fmt}; {r.nfev} evaluations, {r.wall_s:.0f} s)")
    if r.worse:
        before, after = sum(r.J_before.values()), sum(r.J_after.values())
        print(f"  warning: {kind}: the joint family fits {on} worse than the per-fill family (J summed over "
              f"the fills {before:.4g} -> {after:.4g}; a degree-{a.degree} polynomial in fill does not hold what the "
              "fits hold): keep family.yaml, or try another --degree", file=sys.stderr)


def cmd_family(a: argparse.Namespace) -> int:
    from cosim.dataset.store import DatasetError
    from cosim.fitting.space import FIT_KINDS

    fits = Path(a.fits)
    a.joint = a.joint or bool(a.joint_on)
    if a.joint and not (a.dataset or a.joint_on):
        return _bad("family: --joint needs --dataset (the dataset the fits were made on: it refines on its cases) "
                    "or --joint-on DATASET...")
    kinds = [k.strip() for k in a.model.split(",")] if a.model else [
        k for k in FIT_KINDS if len(list((fits / k).glob("fill_*.yaml"))) >= 2]
    if not kinds:
        return _bad(f"family: {fits}: no kind fitted at two fills or more (<kind>/fill_*.yaml)")
    try:
        from cosim.dataset.store import load_dataset, merge_datasets

        ds = load_dataset(a.dataset) if a.dataset else None
        joint_ds = merge_datasets([load_dataset(p) for p in a.joint_on]) if a.joint_on else ds
        if a.joint and joint_ds is not None:
            from cosim.fitting.loss import case_weights

            case_weights(joint_ds.cases, a.weights, exact=True)  # a bad rule fails before anything is written
        for kind in kinds:
            if kind not in FIT_KINDS:
                return _bad(f"family: --model: got {kind!r}; allowed: {', '.join(FIT_KINDS)}")
            path, family, case_names = write_family(fits, kind, ds)
            cont = family.get("continuation")
            print(f"{kind}: {path}" + (f" (continued at fills {', '.join(f'{f:g}' for f in cont['fills'])})"
                                       if cont and cont["fills"] else ""))
            for jump in family["branch_jumps"]:
                print(f"  warning: {kind} fits on different branches between fills {jump}: the family there "
                      "interpolates across them; check it on held-out data (slosh-cosim errormap)", file=sys.stderr)
            if a.joint:  # on the fits' own cases, or on every case of --joint-on at the fitted fills
                _joint_family(a, fits, kind, family, joint_ds, None if a.joint_on else case_names)
    except (ValueError, DatasetError) as exc:  # ParameterError is a ValueError
        return _bad(f"family: {exc}")
    return 0


def cmd_errormap(a: argparse.Namespace) -> int:
    from cosim.dataset.store import DatasetError, load_dataset
    from cosim.fitting.errormap import compute_errors, write_errormap

    try:
        dss = [load_dataset(p) for p in a.datasets]
        kinds = [k.strip() for k in a.model.split(",")] if a.model else None
        rows = compute_errors(Path(a.fits), dss, kinds)
    except (DatasetError, ValueError) as exc:
        return _bad(str(exc))
    out = Path(a.out) if a.out else Path(a.fits) / "errormap"
    paths = write_errormap(rows, out)
    from datetime import UTC, datetime

    from cosim.run.record import versions, write_json

    paths["inputs"] = out / "errormap_inputs.json"
    write_json(paths["inputs"], {"fits": str(a.fits), "models": sorted({r.model for r in rows}),
                                 "datasets": [{"path": str(d.path), "name": d.name, "created": d.meta.get("created")}
                                              for d in dss],
                                 "command": " ".join(sys.argv),
                                 "created": datetime.now(UTC).isoformat(timespec="seconds"),
                                 "versions": versions()})
    print("\n".join(f"{k}: {v}" for k, v in paths.items()))
    return 0


def cmd_spectrum(a: argparse.Namespace) -> int:
    import numpy as np

    from cosim.analysis.spectrum import load_spectrum, plot_spectrum
    from cosim.dataset.store import DatasetError
    from cosim.pendulum.defaults import modes

    src = Path(a.source)
    written: list[tuple[str, Path, float]] = []
    try:
        if src.is_dir():
            from cosim.common.errors import ScenarioError
            from cosim.config.scenario import parse_scenario, read_text_file
            from cosim.run.record import read_timeseries

            # only the tank is needed: the copy's relative files are not checked from the run directory
            copy = src / "scenario.yaml"
            sc = parse_scenario(read_text_file(copy, ScenarioError), str(copy))
            sig = read_timeseries(src)
            need = ("time_s", "liquid_Fy_N", "liquid_Fz_N", "liquid_Mx_Nm")
            missing = [n for n in need if n not in sig]
            if missing:
                return _bad(f"{src}: the run has no {', '.join(missing)} signal(s)")
            t = np.asarray(sig["time_s"])
            loads = np.column_stack([sig[n] for n in need[1:]])
            tank = sc.tank
            modal = [m.freq_Hz for m in modes(tank.tank(), tank.fill).modes]
            spec = load_spectrum(t, loads, a.t_start)
            out = Path(a.out) if a.out else src / "plots"
            p = plot_spectrum(spec, modal, f"{sc.name}: liquid load spectra (fill {tank.fill:g})",
                              out / "spectrum.png", a.f_max)
            written.append((sc.name, p, spec.peak_Hz(0)))
        else:
            from cosim.dataset.store import load_dataset

            ds = load_dataset(src)
            cases = [ds.case(n) for n in a.case] if a.case else ds.cases
            out = Path(a.out) if a.out else src.with_name(src.name + ".spectra")
            for c in cases:
                modal = [m.freq_Hz for m in modes(ds.tank, c.fill).modes]
                spec = load_spectrum(c.t_s, c.loads, a.t_start)
                p = plot_spectrum(spec, modal, f"{ds.name} {c.name}: {c.label}, fill {c.fill:g}",
                                  out / f"{c.name}.png", a.f_max)
                written.append((c.name, p, spec.peak_Hz(0)))
    except (DatasetError, ValueError, OSError) as exc:
        return _bad(str(exc))
    for name, p, f in written:
        print(f"{name}: Fy peak {f:.3f} Hz -> {p}")
    return 0
