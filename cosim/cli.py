"""``slosh-cosim``: a thin command line over the library (parse, call, exit code).

Exit codes: 0 success; 1 run failed or interrupted during the simulation (what was computed is
kept, resumable); 2 bad input (scenario, arguments); 3 the run completed but an ``expect``
bound was violated; 130 interrupted (Ctrl-C) outside the simulation, e.g. while the results
were written (which finishes first: they are complete).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

# One BLAS / OpenMP thread: the loop's matrices are tiny, and on a busy 2-core machine the
# threads of a small product fight for the cores (the main command ran 18 % faster). Set
# before NumPy loads; a value the user exported wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from cosim.common.errors import ParameterError, ScenarioError  # noqa: E402

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_EXPECT = 0, 1, 2, 3


class _Progress:
    """Progress on stderr with the simulated-time rate: a one-line bar redrawn every 0.2 s on a
    terminal; a plain line every 5 s (and at the end) when stderr is a file or a pipe (CI logs)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.last = -1.0
        self.tty = sys.stderr.isatty()

    def __call__(self, t: float, stop: float, wall: float) -> None:
        if wall - self.last < (0.2 if self.tty else 5.0) and t < stop:
            return
        self.last = wall
        frac = min(1.0, t / stop) if stop else 1.0
        rate = t / wall if wall > 0 else 0.0
        eta = (stop - t) / rate if rate > 0 else float("inf")
        if not self.tty:
            sys.stderr.write(f"{self.name}: {t:.2f}/{stop:.2f} s simulated ({100 * frac:.0f} %), {rate:.1f}x real "
                             f"time, ETA {eta:.1f} s\n")
            sys.stderr.flush()
            return
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.name} [{bar:<30s}] {t:7.2f}/{stop:.2f} s  {rate:6.1f}x real time  ETA {eta:5.1f} s")
        if t >= stop:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _cmd_run(a: argparse.Namespace) -> int:
    from cosim.api import RunOptions, resume_run, run_scenario
    from cosim.common.errors import ScenarioError
    from cosim.config.scenario import load_scenario, parse_scenario, read_text_file

    if a.resume:
        if a.scenario or a.out:
            raise argparse.ArgumentTypeError("--resume RUN_DIR takes no scenario file and no --out")
        copy = Path(a.resume) / "scenario.yaml"  # its files are checked by resume_run, from the original's folder
        sc = parse_scenario(read_text_file(copy, ScenarioError), str(copy))
    elif not a.scenario:
        raise argparse.ArgumentTypeError("run: give a scenario file (or --resume RUN_DIR)")
    else:
        sc = load_scenario(a.scenario)
    opts = RunOptions(out_dir=Path(a.out) if a.out else None, plot=not a.no_plot,
                      progress=None if a.quiet else _Progress(sc.name), overwrite=a.overwrite,
                      one_process=a.one_process)
    res = resume_run(a.resume, opts) if a.resume else run_scenario(a.scenario, opts, loaded=sc)
    if not a.quiet and sys.stderr.isatty():
        sys.stderr.write("\n")
    if a.junit:
        from cosim.analysis.junit import write_junit

        write_junit(Path(a.junit), sc.name, res.status, res.message, res.expectations, res.wall_time_s)
    print(f"run directory: {res.run_dir}")
    if res.status != "complete":
        print(f"run {res.status}: {res.message}", file=sys.stderr)
        print(f"recorded up to t = {res.metrics.get('simulated_time_s', 0.0):.3f} s is kept in {res.run_dir}",
              file=sys.stderr)
        if res.resume:
            print(f"to resume: {res.resume}", file=sys.stderr)
        return EXIT_FAILED
    if not a.quiet:
        for key in ("max_path_error_m", "peak_ay_tractor_mps2", "peak_ay_trailer_mps2", "rearward_amplification",
                    "peak_LTR_trailer", "peak_liquid_Mx_Nm", "real_time_factor"):
            if res.metrics.get(key) is not None:
                print(f"  {key:28s} {res.metrics[key]:.4g}")
    if res.message:
        print(f"  note: {res.message}", file=sys.stderr)
    bad = [m for _, ok, m in res.expectations if not ok]
    for _, ok, m in res.expectations:
        print(f"  expect {'ok  ' if ok else 'FAIL'} {m}")
    return EXIT_EXPECT if bad else EXIT_OK


def _cmd_validate(a: argparse.Namespace) -> int:
    from cosim.config.scenario import load_scenario

    for f in a.scenarios:
        load_scenario(f)
        print(f"{f}: ok")
    return EXIT_OK


def _cmd_schema(a: argparse.Namespace) -> int:
    from cosim.config.scenario import json_schema

    text = json.dumps(json_schema(), indent=2)
    if a.out:
        Path(a.out).write_text(text + "\n")
        print(a.out)
    else:
        print(text)
    return EXIT_OK


def _cmd_list(a: argparse.Namespace) -> int:
    from cosim import adapters
    from cosim.config.scenario import BUILTIN_MANOEUVRES, plugin_manoeuvres

    if a.backend:
        return _list_backend(a.backend)
    if a.roles:
        return _list_roles()

    print("fluid backends:")
    for name, desc in adapters.available().items():
        print(f"  {name:14s} {desc}")
    print("manoeuvres:")
    kinds = [(m.model_fields["type"].default, m) for m in BUILTIN_MANOEUVRES] + sorted(plugin_manoeuvres().items())
    for name, m in kinds:
        print(f"  {name:14s} {(m.__doc__ or '').strip().splitlines()[0]}")
    print("observers:")
    try:
        from cosim.observers import available as observers

        for name, desc in observers().items():
            print(f"  {name:14s} {desc}")
    except ImportError:
        print("  (none yet)")
    return EXIT_OK


def _list_roles() -> int:
    """What the coordinator needs from a vehicle FMU: the roles ``vehicle.variables`` maps."""
    from cosim.vehicle.variable_map import ROLES

    print("vehicle roles (vehicle.variables: role -> the FMU's name, or {name, unit, sign, value}):")
    print(f"  {'role':30s} {'kind':9s} {'unit':6s} {'needed':10s} what")
    for r in ROLES:
        print(f"  {r.name:30s} {r.kind:9s} {r.unit:6s} {r.need:10s} {r.description}")
    return EXIT_OK


def _list_backend(name: str) -> int:
    """The options of fluid backend ``name``: what its ``fluid:`` section may hold."""
    from cosim import adapters
    from cosim.adapters.registry import options_model

    try:
        model = options_model(name)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--backend: {str(exc).split(': ', 1)[1]}") from None
    print(f"fluid backend {name}: {adapters.available()[name]}")
    print(f"  backend: {name}")
    schema = model.model_json_schema()
    for field, prop in schema.get("properties", {}).items():
        kinds = [prop] + list(prop.get("anyOf", []))
        kind = " | ".join(sorted({k.get("type", k.get("$ref", "?").rsplit("/", 1)[-1]) for k in kinds
                                  if "type" in k or "$ref" in k}))
        info = model.model_fields.get(field)
        if "default" in prop:
            default = f"default {prop['default']!r}"
        elif info is not None and not info.is_required():
            default = f"default {info.get_default(call_default_factory=True)!r}"
        else:
            default = "required"
        parts = [kind or "any", default]
        for key, word in (("exclusiveMinimum", ">"), ("minimum", ">="), ("exclusiveMaximum", "<"), ("maximum", "<=")):
            for k in kinds:
                if key in k:
                    parts.append(f"{word} {k[key]}")
        enum = next((k["enum"] for k in kinds if "enum" in k), None)
        if enum:
            parts.append(f"one of {enum}")
        print(f"  {field}: {', '.join(parts)}")
        if prop.get("description"):
            print(f"      {prop['description']}")
    return EXIT_OK


def _cmd_export(a: argparse.Namespace) -> int:
    import numpy as np

    from cosim.run.record import Recorder, read_signal_infos, read_timeseries, write_parquet

    run = Path(a.run_dir)
    if not any((run / f).exists() for f in ("timeseries.h5", "timeseries.csv", "timeseries.parquet")):
        raise ParameterError("export RUN_DIR", str(run), "a run directory with a timeseries file")
    out = Path(a.out) if a.out else run / f"timeseries.{a.format}"
    signals, infos = read_timeseries(run), read_signal_infos(run)
    attrs = {}
    if (run / "run.json").exists():
        info = json.loads((run / "run.json").read_text())
        attrs = {"scenario": info.get("scenario"), "status": info.get("status")}
    if a.format == "parquet":
        import importlib.util

        if importlib.util.find_spec("pyarrow") is None:
            raise ParameterError("--format", "parquet",
                                 "csv (parquet needs pyarrow: pip install 'slosh-cosim[parquet]')")
        write_parquet(out, signals, infos, attrs)
    else:
        rec = Recorder([infos[n] for n in signals])
        data = np.column_stack(list(signals.values()))
        rec.rows = list(data)
        rec.write_csv(out)
    print(out)
    return EXIT_OK


def _cmd_fmu_build(a: argparse.Namespace) -> int:
    from cosim.fmu.build import build_fmu

    path = build_fmu(a.model, Path(a.out) if a.out else None)
    print(path)
    return EXIT_OK


def _cmd_plot(a: argparse.Namespace) -> int:
    from cosim.analysis.html_report import write_run_report
    from cosim.analysis.report import plot_run

    for p in plot_run(Path(a.run_dir)):
        print(p)
    print(write_run_report(Path(a.run_dir)))
    return EXIT_OK


def _cmd_animate(a: argparse.Namespace) -> int:
    import h5py

    from cosim.sensing.render import animate, frames_from_hdf5

    run = Path(a.run_dir)
    h5 = run / "timeseries.h5"
    if not h5.exists():
        print(f"{h5}: no such file (animate reads a run directory's timeseries.h5)", file=sys.stderr)
        return EXIT_BAD_INPUT
    with h5py.File(h5, "r") as f:
        if "frames" not in f:
            print(f"{h5}: no frames stored; run with sensing: {{use_images: true, store_frames: true}}",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        frames, times = frames_from_hdf5(f["frames"])
    import numpy as np

    fps = a.fps or (1.0 / float(np.median(np.diff(times))) if len(times) > 1 else 10.0)
    print(animate(frames, fps, Path(a.out) if a.out else run / "sensor.mp4"))
    return EXIT_OK


def _cmd_serve(a: argparse.Namespace) -> int:
    from cosim.service.commands import cmd_serve

    return cmd_serve(a)


def _cmd_submit(a: argparse.Namespace) -> int:
    from cosim.service.commands import cmd_submit

    return cmd_submit(a)


def _cmd_status(a: argparse.Namespace) -> int:
    from cosim.service.commands import cmd_status

    return cmd_status(a)


def _cmd_cancel(a: argparse.Namespace) -> int:
    from cosim.service.commands import cmd_cancel

    return cmd_cancel(a)


def _cmd_jobs(a: argparse.Namespace) -> int:
    from cosim.service.commands import cmd_jobs

    return cmd_jobs(a)


def _cmd_sweep(a: argparse.Namespace) -> int:
    from cosim.sweep.commands import cmd_sweep

    return cmd_sweep(a)


def _cmd_fluid_serve(a: argparse.Namespace) -> int:
    from cosim.adapters.serve import run

    return run(a)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="slosh-cosim", description="Vehicle-fluid co-simulation of tank trucks")
    sub = p.add_subparsers(dest="command", required=True)
    _add_run_commands(sub)
    _add_service_commands(sub)
    _add_observe_command(sub)
    return p


def _add_run_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """run, validate, schema, list, export, fmu build, animate, plot."""
    r = sub.add_parser("run", help="run a scenario into a run directory")
    r.add_argument("scenario", nargs="?")
    r.add_argument("--out", help="run directory (default runs/<name>-<time>)")
    r.add_argument("--resume", metavar="RUN_DIR", help="continue an interrupted or failed run from its checkpoint")
    r.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    r.add_argument("--no-plot", action="store_true", help="skip the PNG plots")
    r.add_argument("--overwrite", action="store_true", help="replace an earlier run's results in --out (refused "
                                                            "otherwise: two runs' files never mix)")
    r.add_argument("--junit", help="write a JUnit XML report of the scenario's expectations")
    r.add_argument("--one-process", action="store_true",
                   help="step the sensing and the observers in the loop's own process (by default a second "
                        "core takes them where there is one: same results)")
    r.set_defaults(fn=_cmd_run)
    v = sub.add_parser("validate", help="check scenario files")
    v.add_argument("scenarios", nargs="+")
    v.set_defaults(fn=_cmd_validate)
    s = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    s.add_argument("--out")
    s.set_defaults(fn=_cmd_schema)
    ls = sub.add_parser("list", help="list fluid backends, manoeuvres and observers")
    ls.add_argument("--backend", metavar="NAME", help="the options of one fluid backend (its fluid: section)")
    ls.add_argument("--roles", action="store_true", help="what a vehicle FMU must provide (vehicle.variables)")
    ls.set_defaults(fn=_cmd_list)
    ex = sub.add_parser("export", help="write a run's time series as Parquet or CSV (units kept)")
    ex.add_argument("run_dir", metavar="RUN_DIR")
    ex.add_argument("--format", choices=["parquet", "csv"], default="parquet")
    ex.add_argument("--out", help="file to write (default RUN_DIR/timeseries.<format>)")
    ex.set_defaults(fn=_cmd_export)
    f = sub.add_parser("fmu", help="vehicle FMU tools")
    fs = f.add_subparsers(dest="fmu_command", required=True)
    fb = fs.add_parser("build", help="build the FMU; prints its path")
    fb.add_argument("--model", default="TractorSemitrailer")
    fb.add_argument("--out")
    fb.set_defaults(fn=_cmd_fmu_build)
    an = sub.add_parser("animate", help="MP4 (or GIF) of the sensor frames stored in a run directory")
    an.add_argument("run_dir")
    an.add_argument("--fps", type=float, help="frames per second (default: real time)")
    an.add_argument("--out", help="output file (default RUN_DIR/sensor.mp4)")
    an.set_defaults(fn=_cmd_animate)
    pl = sub.add_parser("plot", help="write the plots and report.html of a run directory")
    pl.add_argument("run_dir")
    pl.set_defaults(fn=_cmd_plot)


def _add_service_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """serve, submit, status, cancel, jobs, sweep, fluid-serve, and the dataset and fitting commands."""
    from cosim.service.commands import add_connection_args, add_serve_args
    from cosim.sweep.commands import add_sweep_args

    sv = sub.add_parser("serve", help="run the job service (ZeroMQ, loopback by default)")
    add_serve_args(sv)
    sv.set_defaults(fn=_cmd_serve)
    sb = sub.add_parser("submit", help="submit scenario files to the job service")
    sb.add_argument("scenarios", nargs="+")
    sb.add_argument("--name", help="job label (default: the scenario name)")
    sb.add_argument("--by-path", action="store_true",
                    help="send the path (the service reads the file) instead of the text")
    sb.add_argument("--no-plot", action="store_true", help="the jobs skip the PNG plots")
    sb.add_argument("--wait", action="store_true", help="wait for the jobs to finish; exit 1 unless all complete")
    sb.add_argument("--follow", action="store_true", help="with --wait: show streamed progress")
    sb.add_argument("--wait-timeout", type=float, default=3600.0, help="longest wait [s]")
    add_connection_args(sb)
    sb.set_defaults(fn=_cmd_submit)
    st = sub.add_parser("status", help="state, progress, run directory (and metrics) of a job")
    st.add_argument("job_id")
    st.add_argument("--metrics", action="store_true", help="also print the job's metrics")
    add_connection_args(st)
    st.set_defaults(fn=_cmd_status)
    cn = sub.add_parser("cancel", help="cancel a queued or running job")
    cn.add_argument("job_id")
    add_connection_args(cn)
    cn.set_defaults(fn=_cmd_cancel)
    jb = sub.add_parser("jobs", help="list the service's jobs")
    jb.add_argument("--state", help="only jobs in this state")
    jb.add_argument("--limit", type=int, default=50)
    add_connection_args(jb)
    jb.set_defaults(fn=_cmd_jobs)
    sw = sub.add_parser("sweep", help="run a parameter sweep with Dask; summary table and plot")
    add_sweep_args(sw)
    sw.set_defaults(fn=_cmd_sweep)
    from cosim.adapters.serve_args import add_arguments as _fluid_serve_arguments

    fsv = sub.add_parser("fluid-serve", help="serve a registered fluid backend to an external-files / "
                                             "external-zmq coordinator (adapters/PROTOCOL.md)")
    _fluid_serve_arguments(fsv)
    fsv.set_defaults(fn=_cmd_fluid_serve)
    from cosim.fitting.commands import add_arguments as _dataset_arguments

    _dataset_arguments(sub)


def _add_observe_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ob = sub.add_parser("observe", help="score observers against a truth file (CFD loads and free surfaces)")
    ob.add_argument("truth", help="truth file (cosim/observe/truth.py layout) or a dataset file with --case")
    ob.add_argument("--case", help="case of a dataset file")
    ob.add_argument("--observers", help="comma-separated observer names (default: open-loop-sp, open-loop-dmtp, "
                                        "open-loop-modal, ukf-dmtp-paper, ukf-dmtp-full, modal-kf)")
    ob.add_argument("--config", help="YAML with a scenario-style observer: section (run, model_params, "
                                     "model_params_files) and sensing: section")
    ob.add_argument("--params-file", action="append", metavar="KIND=PATH",
                    help="fitted parameters for a model kind (repeatable), "
                         "e.g. dmtp=data/fits/no1_step/dmtp/fill_50.yaml")
    ob.add_argument("--ideal-board", action="store_true", help="ideal board reading of the polylines instead of "
                                                              "rendered images through the image pipeline")
    ob.add_argument("--board-length", help="pulley (default), mode2-blind, or metres")
    ob.add_argument("--seed", type=int, default=1, help="noise seed")
    ob.add_argument("--out", help="output folder (default observe/<truth name>)")
    ob.add_argument("--no-plot", action="store_true")
    ob.add_argument("--quiet", action="store_true")
    ob.set_defaults(fn=_cmd_observe)


def _cmd_observe(a: argparse.Namespace) -> int:
    from cosim.common.errors import SloshCosimError

    try:
        return _observe(a)
    except (ParameterError, ScenarioError):
        raise
    except SloshCosimError as exc:  # truth files, parameter files: bad input, said without a traceback
        print(str(exc), file=sys.stderr)
        return EXIT_BAD_INPUT


def _observe_config(a: argparse.Namespace) -> tuple[dict, dict]:
    """The ``--config`` file's (observer, sensing) sections, checked (empty without one)."""
    import yaml

    from cosim.common.yamlio import load_yaml

    cfg: dict = {}
    if a.config:
        try:
            cfg = load_yaml(Path(a.config).read_text()) or {}
        except yaml.YAMLError as exc:
            raise ParameterError(f"{a.config}", "(YAML)", f"valid YAML ({exc})") from None
        bad = sorted(set(cfg) - {"observer", "sensing"}) if isinstance(cfg, dict) else ["(not a mapping)"]
        if bad:
            raise ParameterError(f"{a.config}: {bad[0]}", None, "a mapping with keys observer (model_params, run, "
                                                                "imu_noise_variance) and sensing")
    obs = dict(cfg.get("observer") or {})
    unknown = sorted(set(obs) - {"model_params", "model_params_files", "run", "imu_noise_variance"})
    if unknown:
        raise ParameterError(f"{a.config}: observer.{unknown[0]}", obs[unknown[0]],
                             "keys model_params, model_params_files, run, imu_noise_variance")
    return obs, dict(cfg.get("sensing") or {})


def _observe(a: argparse.Namespace) -> int:
    from cosim.config.scenario import observer_model_kinds_allowed
    from cosim.observe.replay import DEFAULT_OBSERVERS, ObserveOptions, progress_bar, replay, write_outputs
    from cosim.observe.truth import read_truth
    from cosim.run.observation import read_params_files

    truth = read_truth(a.truth, a.case)
    obs, sensing_cfg = _observe_config(a)
    run = obs.get("run") or [{"name": n} for n in (a.observers.split(",") if a.observers else DEFAULT_OBSERVERS)]
    files = dict(obs.get("model_params_files") or {})
    for item in a.params_file or []:
        kind, sep, path = item.partition("=")
        if not sep:
            raise ParameterError("--params-file", item, "KIND=PATH, e.g. dmtp=data/fits/no1_step/dmtp/fill_50.yaml")
        files[kind] = str(Path(path).resolve())
    for kind in [*files, *(obs.get("model_params") or {})]:
        allowed = observer_model_kinds_allowed(kind)
        if allowed:
            raise ParameterError("observe: the model kind of --params-file / model_params", kind, allowed)
    base = Path(a.config).parent if a.config else Path.cwd()
    params = read_params_files(files, truth.fill, base)
    for kind, values in (obs.get("model_params") or {}).items():
        params[kind] = {**params.get(kind, {}), **values}
    sensing = {"use_images": not a.ideal_board, **sensing_cfg}
    if a.board_length:
        named = a.board_length in ("pulley", "mode2-blind")
        sensing["board_length"] = a.board_length if named else float(a.board_length)
    opt = ObserveOptions(observers=run, model_params=params, sensing=sensing,
                         imu_noise_variance=float(obs.get("imu_noise_variance", 0.001)), seed=a.seed,
                         progress=None if a.quiet else progress_bar(f"observe {truth.name}"))
    res = replay(truth, opt)
    out = Path(a.out) if a.out else Path("observe") / truth.name
    inputs = {"truth": str(a.truth), "case": a.case, "truth_attrs": {k: str(v) for k, v in truth.attrs.items()},
              "observers": run, "model_params": params, "model_params_files": files, "sensing": sensing,
              "seed": a.seed, "imu_noise_variance": opt.imu_noise_variance,
              "command": " ".join(sys.argv)}
    write_outputs(res, out, inputs, plot=not a.no_plot)
    _print_observe(res.metrics)
    for w in res.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(f"-> {out}")
    return EXIT_OK


def _print_observe(metrics: dict) -> None:
    """The replay's table: per observer its errors and ratios, then the sensing chain's figures."""
    print(f"{'observer':22s} {'Mx err':>9s} {'Mx rc err':>9s} {'Fy err':>9s} {'/ol-sp':>7s} {'/ol-dmtp':>8s} "
          f"{'/ol-modal':>9s} {'observed':>8s}")
    for lab, v in metrics["observers"].items():
        if "failed" in v:
            print(f"{lab:22s} failed: {v['failed']}")
            continue
        sp, dmtp, modal = (v.get(f"Mx_ratio_to_open-loop-{b}", float("nan")) for b in ("sp", "dmtp", "modal"))
        print(f"{lab:22s} {v['Mx_error_Nm']:9.0f} {v['Mx_rollcentre_error_Nm']:9.0f} {v['Fy_error_N']:9.0f} "
              f"{sp:7.3f} {dmtp:8.3f} {modal:9.3f} {v['observed_fraction']:8.2f}")
    sen = metrics["sensing"]
    print(f"sensing: board {sen['board_length_m']:.3f} m, saturated {100 * sen['saturated_fraction']:.1f} %, "
          f"rejected {100 * sen['rejected_fraction']:.1f} %, "
          f"board error vs ideal {sen['board_error_rms_deg']:.3f} deg RMS")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.fn(args))
    except (ScenarioError, ParameterError, argparse.ArgumentTypeError) as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileNotFoundError as exc:
        print(f"{exc.filename}: no such file", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        print(f"interrupted{': ' + str(exc) if str(exc) else ''}", file=sys.stderr)
        return 130  # the shell's code for SIGINT
    except BrokenPipeError:  # the reader went away (`... | head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
