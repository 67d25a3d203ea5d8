"""The README's main command as a user runs it, side by side with its parts (not a test).

    python benchmarks/bench_main.py [--repeats 3]

Measured in one run, best of ``--repeats``, on a cached build (the FMU and the kernels are
built once before timing):

- process start to exit of ``slosh-cosim run scenarios/cdlc_70kmh.yaml --no-plot``: as shipped
  (rendered images into the float board, six observers; sensing and observers on a second
  core where there is one),
  with ``--one-process`` (all in one process), with ``sensing.use_images: false``
  (the ideal board reading), and the loop only (no sensing, no observers); with each run's own
  ``wall_time_s`` and ``real_time_factor`` from metrics.json (setup included);
- a bare fmpy loop of the same FMU over the same 2500 steps (the floor);
- ``slosh-cosim --help``, ``slosh-cosim validate`` and ``python -c "import numpy"``;
- each stage's share of the main command's run (in process with the observers inline, a wall
  clock around each stage's method): vehicle FMU, fluid, driver, sensing (model surface,
  render, pipeline), each observer, recording; and start-up + finish (process time minus the
  run's own).

Targets (issue "25x faster than real time"): real_time_factor >= 25 with images on, its run
<= 2x the loop-only run, the whole process <= 2 s; --help and validate <= 0.5 s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_coordinator import bare_fmpy  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MAIN = REPO / "scenarios" / "cdlc_70kmh.yaml"
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The commands' environment: with their bytecode cached, as after ``pip install`` (a shell
with PYTHONDONTWRITEBYTECODE set would recompile every module on every start: ~0.2-0.4 s)."""


def _variant(tmp: Path, name: str, edit) -> Path:  # type: ignore[no-untyped-def]
    doc = yaml.safe_load(MAIN.read_text())
    edit(doc)
    doc["name"] = f"{doc['name']}_{name}"
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _process(args: list[str], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        best = min(best, time.perf_counter() - t0)
    return best


def _run(scenario: Path, out: Path, repeats: int, *extra: str) -> tuple[float, float, float]:
    """(process wall [s], run wall_time_s [s], real_time_factor) of the best process run."""
    best = (float("inf"), 0.0, 0.0)
    for i in range(repeats):
        d = out / f"{scenario.stem}{''.join(extra)}-{i}"
        t0 = time.perf_counter()
        subprocess.run(["slosh-cosim", "run", str(scenario), "--out", str(d), "--no-plot", "--quiet", *extra],
                       check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        wall = time.perf_counter() - t0
        m = json.loads((d / "metrics.json").read_text())
        if wall < best[0]:
            best = (wall, float(m["wall_time_s"]), float(m["real_time_factor"]))
    return best


STAGES = (  # (share, module, class, method): wall time inside these calls, in process
    ("vehicle FMU", "cosim.vehicle.stage", "VehicleFMU", "step"),
    ("fluid", "cosim.run.coordinator", "Coordinator", "_fluid_step"),
    ("driver", "cosim.run.coordinator", "Coordinator", "_steer_command"),
    ("sensing: model surface", "cosim.adapters.surrogate", "SurrogateFluid", "surface"),
    ("sensing: render", "cosim.sensing.render", "Renderer", "render"),
    ("sensing: image pipeline", "cosim.sensing.pipeline", "ImagePipeline", "process"),
    ("sensing: stage (all)", "cosim.sensing.stage", "SensingStage", "update"),
    ("sensing + observers (the chain)", "cosim.run.observation", "ObservationChain", "update"),
    ("recording", "cosim.run.coordinator", "Coordinator", "_record"),
)
OBSERVERS = (("cosim.observers.openloop", "OpenLoopSP"), ("cosim.observers.openloop", "OpenLoopDMTP"),
             ("cosim.observers.ukf_paper", "PaperUKF"), ("cosim.observers.ukf_full", "FullUKF"),
             ("cosim.observers.modal_kf", "ModalKF"))


def stage_shares(scenario: Path, out: Path) -> list[tuple[str, float, float]]:
    """(stage, seconds, share of the run) of one run in one process (``--one-process``: in
    the chain's own process its stages' time would not show here), timed by wrapping each stage's method
    with a wall clock (nested stages overlap: "the chain" includes the sensing stage it calls;
    each observer's row is its own update)."""
    import functools
    import importlib

    from cosim.api import RunOptions, run_scenario

    spent: dict[str, float] = {}

    def wrap(label: str, module: str, cls: str, meth: str) -> None:
        owner = getattr(importlib.import_module(module), cls)
        fn = getattr(owner, meth)

        @functools.wraps(fn)
        def timed(*a, **k):  # type: ignore[no-untyped-def]
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[label] = spent.get(label, 0.0) + time.perf_counter() - t0

        setattr(owner, meth, timed)

    for label, module, cls, meth in STAGES:
        wrap(label, module, cls, meth)
    for module, cls in OBSERVERS:
        wrap(f"  observer {cls}", module, cls, "update")
    t0 = time.perf_counter()
    res = run_scenario(scenario, RunOptions(out_dir=out / "timed", plot=False, one_process=True))
    total = time.perf_counter() - t0
    rows = [(k, v, v / res.wall_time_s) for k, v in spent.items()]
    return rows + [("run (wall_time_s)", res.wall_time_s, 1.0), ("run_scenario call (incl. writing results)", total,
                                                          total / res.wall_time_s)]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        no_images = _variant(tmp, "no_images", lambda d: d["sensing"].update({"use_images": False}))
        loop = _variant(tmp, "loop", lambda d: [d.pop(k) for k in ("sensing", "observer", "expect")])
        for scenario in (MAIN, loop):  # builds the FMU and kernels once, caches every module's bytecode
            subprocess.run(["slosh-cosim", "run", str(scenario), "--out", str(tmp / f"warm-{scenario.stem}"),
                            "--no-plot", "--quiet"], check=False, stdout=subprocess.DEVNULL, env=ENV)
        if "PYTHONDONTWRITEBYTECODE" in os.environ:
            print("(PYTHONDONTWRITEBYTECODE is set here: the timed commands run without it, bytecode cached)")
        rows = [("main command (as shipped, images on)", *_run(MAIN, tmp, a.repeats)),
                ("main command, --one-process", *_run(MAIN, tmp, a.repeats, "--one-process")),
                ("main command, images off", *_run(no_images, tmp, a.repeats)),
                ("loop only (no sensing, no observers)", *_run(loop, tmp, a.repeats))]
        bare = bare_fmpy(2500, 0.01, a.repeats)
        print(f"{'case':40s} {'process s':>10s} {'run s':>8s} {'x real time':>12s}")
        for name, wall, run, rtf in rows:
            print(f"{name:40s} {wall:10.2f} {run:8.2f} {rtf:12.1f}")
        print(f"{'bare fmpy loop, 2500 steps':40s} {'':>10s} {bare:8.2f} {25.0 / bare:12.1f}")
        print(f"ratios: images-on run / loop-only run = {rows[0][2] / rows[3][2]:.2f} (target <= 2); "
              f"one process / chain on the second core = {rows[1][2] / rows[0][2]:.2f}; "
              f"loop-only run / bare fmpy = {rows[3][2] / bare:.2f}")
        helps = _process(["slosh-cosim", "--help"], a.repeats)
        val = _process(["slosh-cosim", "validate", str(MAIN)], a.repeats)
        npy = _process([sys.executable, "-c", "import numpy"], a.repeats)
        print(f"slosh-cosim --help {helps:.2f} s, validate {val:.2f} s, python -c 'import numpy' {npy:.2f} s "
              f"(ratios {helps / npy:.2f}, {val / npy:.2f}; target <= 0.5 s and <= 1.5x numpy)")
        print(f"start-up and finish of the main command (process - run): {rows[0][1] - rows[0][2]:.2f} s")
        print("stages of the main command's run (in process, wall clock around each stage):")
        print(f"  {'stage':44s} {'s':>7s} {'share':>7s}")
        for name, sec, share in stage_shares(MAIN, tmp):
            print(f"  {name:44s} {sec:7.2f} {share:7.3f}")


if __name__ == "__main__":
    main()
