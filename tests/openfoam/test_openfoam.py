"""OpenFOAM backend checks on the small section (20 mm cells, one core), DESIGN section 8.

Whole module: ~1-2 min on two cores. Figures measured at 20 mm are in the asserts' comments.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from cosim import adapters
from cosim.adapters.openfoam import OpenFOAMFluid, OpenFOAMOptions
from cosim.common.errors import SloshCosimError
from cosim.sensing.surface import SurfacePolyline
from tests.conftest import REFERENCE_JSON, REPO
from tests.openfoam.helpers import (
    FILL,
    TANK,
    H,
    const,
    f1_linear_hz,
    make,
    mass_kg,
    run,
)

G = TANK.g_mps2


# --- registration, options, case ------------------------------------------------------------
def test_registered_with_options_model() -> None:
    assert "openfoam" in adapters.available()
    assert adapters.registry.options_model("openfoam") is OpenFOAMOptions
    with pytest.raises(ValueError, match="cell_siz"):
        OpenFOAMOptions(cell_siz=0.01)
    f = adapters.create("openfoam", options={"cell_size_m": 0.03}, base_dir=Path("."))
    assert isinstance(f, OpenFOAMFluid) and f.name == "openfoam"


def test_case_generation_staircase_and_fill() -> None:
    f, reply = make()
    try:
        f._generate()
        h = f.spec.cell_size_m
        area = math.pi * TANK.a_m * TANK.b_m
        assert abs(f.mesh_area_m2 / area - 1.0) < 0.01  # -0.33 % at 20 mm
        assert f.liquid_area_m2 == pytest.approx(FILL * area, rel=1e-9)  # fill by area, exact
        owner = (f.case / "constant" / "polyMesh" / "owner").read_text(errors="replace")
        n_cells = int(re.search(r"nCells:\s*(\d+)", owner).group(1))
        assert n_cells == f.cell_x.size  # subsetMesh kept exactly our cells
        for c in (f.cell_x, f.cell_y):  # square cells on the grid (cell order checked by the rest test)
            q = c / h - 0.5
            assert np.max(np.abs(q - np.round(q))) < 1e-9
        assert reply.loads_end[1] == pytest.approx(-mass_kg() * G, rel=2e-3)  # incl. the gas weight (0.1 %)
    finally:
        f.close()


# --- lockstep ------------------------------------------------------------------------------
def test_lockstep_zero_lag_piecewise_linear_excitation() -> None:
    """Every solver time step inside macro step k sees the kinematics interpolated linearly
    from u0 to u1 of step k (no lag of a solver step, no spline overshoot at the kinks)."""
    f, _ = make()
    vals = [0.0, 0.0, 0.0, 1.3, 1.5, -0.7, -0.7, 2.0, 0.4, 0.4]
    try:
        for k in range(len(vals) - 1):
            u0 = np.array([vals[k], 0.0, 0.0, 0.0, 0.0])
            u1 = np.array([vals[k + 1], 0.0, 0.0, 0.0, 0.0])
            f.step(k, k * H, H, u0, u1)
        log = f.log_path.read_text()
    finally:
        f.close()
    seen = [(float(t), float(ax)) for t, ax in
            re.findall(r"^Time = (\S+) accelerations: \(\((\S+) ", log, re.MULTILINE)]
    assert len(seen) > len(vals)
    tk = np.arange(len(vals)) * H
    for t, ax in seen:
        # tabulated a_x = Y'' (no roll); expected: linear between the macro times
        assert ax == pytest.approx(np.interp(t, tk, vals), abs=1e-9), t


def test_two_mpi_ranks_match_one_and_leave_no_process() -> None:
    from cosim.adapters.openfoam.adapter import _descendants

    out = {}
    for n in (1, 2):
        f, _ = make(n_procs=n)
        try:
            out[n] = run(f, const(1.0), 0.0, 0.3)["end"]
            ranks = _descendants(f.proc.pid) if n == 2 else []
        finally:
            f.close()
        assert f.proc is None
        assert not [p for p in ranks if Path(f"/proc/{p}").exists()]
    assert np.max(np.abs(out[2] - out[1])) < 1e-4 * mass_kg() * G  # measured 0.04 N of 440 N


# --- rest ---------------------------------------------------------------------------------
def test_rest_stays_at_rest() -> None:
    f, _ = make()
    try:
        r = run(f, const(0.0), 0.0, 0.5)
        mg = mass_kg() * G
        print(f"openfoam rest: max |Fy| / m g = {np.max(np.abs(r['end'][:, 0])) / mg:.2g}, "
              f"max |Mx| = {np.max(np.abs(r['end'][:, 2])):.2g} N m")
        assert np.max(np.abs(r["end"][:, 0])) < 1e-6 * mg  # measured ~1e-8 m g
        assert np.max(np.abs(r["end"][:, 2])) < 1e-6 * mg * TANK.a_m
        assert np.allclose(r["end"][:, 1], -mg, rtol=2e-3)  # gas weight 0.1 %
        assert np.ptp(r["end"][:, 1]) < 1e-5 * mg  # measured 1.1e-6 m g
        assert np.max(np.abs(r["angle"])) < 1e-6
        courant = [float(m) for m in re.findall(r"^Courant Number mean: \S+ max: (\S+)",
                                                f.log_path.read_text(), re.MULTILINE)]
        assert max(courant[-10:]) < 1e-5  # |U| < 1e-5 h / dt ~ 1e-7 m/s
        s = f.surface()
        assert isinstance(s, SurfacePolyline)
        z0 = -TANK.b_m + TANK.depth_from_fill(FILL)
        inner = np.abs(s.y_m) < 0.8 * TANK.a_m
        assert np.max(np.abs(s.z_m[inner] - z0)) < 0.25 * f.spec.cell_size_m
        assert f.log_path.is_file() and f.log_path.parent == f.case
    finally:
        f.close()


# --- constant lateral acceleration ------------------------------------------------------------
@pytest.fixture(scope="module")
def steady() -> dict[str, object]:
    """Lateral acceleration to the right (a = -1 m/s^2: the liquid moves left), ramped
    linearly over one linear period (no residual sloshing of mode 1), then held one period."""
    a = -1.0
    T1 = 1.0 / f1_linear_hz(a)
    tr = round(T1 / H) * H

    def u(t: float) -> np.ndarray:
        return np.array([a * min(t / tr, 1.0), 0.0, 0.0, 0.0, 0.0])

    f, _ = make()
    try:
        w0 = time.perf_counter()
        r = run(f, u, 0.0, 2 * tr)
        wall = time.perf_counter() - w0
        surface = f.surface()
    finally:
        f.close()
    return {"a": a, "tr": tr, "r": r, "surface": surface, "wall_per_s": wall / (2 * tr)}


def test_constant_lateral_acceleration_mean_fy(steady: dict) -> None:
    a, tr, r = steady["a"], steady["tr"], steady["r"]
    hold = r["t"] > tr + 1e-9
    fy = np.mean(r["mean"][hold, 0])
    print(f"openfoam constant a_y: mean Fy / (-m a) - 1 = {fy / (-mass_kg() * a) - 1:+.3%}")
    assert fy == pytest.approx(-mass_kg() * a, rel=0.01)  # measured within 0.2 %
    print(f"openfoam cost at 20 mm, 1 core: {steady['wall_per_s']:.2f} wall s per simulated s")


def test_mx_sign_liquid_left_gives_negative_mx(steady: dict) -> None:
    """Liquid offset to the left (+y) must give Mx < 0 (ISO, README); and the held mean
    matches the quasi-static tilted-surface moment."""
    a, tr, r = steady["a"], steady["tr"], steady["r"]
    hold = r["t"] > tr + 1e-9
    mx = np.mean(r["mean"][hold, 2])
    theta = math.atan(-a / G)
    y, z = TANK.cg_tilted(FILL, theta)
    assert y > 0 and mx < 0
    m = mass_kg()
    mx_qs = y * (-m * G) - z * (-m * a)
    print(f"openfoam constant a_y: Mx = {mx:.2f} N m, quasi-static {mx_qs:.2f} N m ({mx / mx_qs - 1:+.2%})")
    assert mx == pytest.approx(mx_qs, rel=0.05)
    assert np.mean(r["angle"][hold]) == pytest.approx(theta, rel=0.1)


def test_surface_polyline_tilted(steady: dict) -> None:
    s = steady["surface"]
    assert isinstance(s, SurfacePolyline)
    theta = math.atan(-steady["a"] / G)
    inner = np.abs(s.y_m) < 0.7 * TANK.a_m
    slope = np.polyfit(s.y_m[inner], s.z_m[inner], 1)[0]
    assert math.atan(slope) == pytest.approx(theta, abs=0.3 * theta)  # some residual mode-2 sloshing


def test_static_roll_gravity_tilt_and_frame_terms() -> None:
    """Roll the tank smoothly to phi = 0.1 rad (right side down) over one period, hold one
    period: the surface stays level in the road frame (angle -phi in tank axes) and the loads
    in tank axes are the weight tilted, Fy = -m g sin(phi), Fz = -m g cos(phi)."""
    phi0 = 0.1
    T1 = 1.0 / f1_linear_hz(0.0)
    tr = round(T1 / H) * H
    w = 2 * math.pi / tr

    def u(t: float) -> np.ndarray:
        if t >= tr:
            return np.array([0.0, 0.0, phi0, 0.0, 0.0])
        return np.array([0.0, 0.0, phi0 * (t / tr - math.sin(w * t) / (w * tr)),
                         phi0 / tr * (1 - math.cos(w * t)), phi0 / tr * w * math.sin(w * t)])

    f, _ = make()
    try:
        r = run(f, u, 0.0, 2 * tr)
    finally:
        f.close()
    hold = r["t"] > tr + 1e-9
    m = mass_kg()
    fy, fz = np.mean(r["mean"][hold, 0]), np.mean(r["mean"][hold, 1])
    print(f"openfoam roll {phi0} rad: Fy {fy / (-m * G * math.sin(phi0)) - 1:+.3%}, "
          f"Fz {fz / (-m * G * math.cos(phi0)) - 1:+.3%}, angle {np.mean(r['angle'][hold]):.4f} rad")
    assert fy < 0  # right side down: the weight leans to the right in tank axes
    assert fy == pytest.approx(-m * G * math.sin(phi0), rel=0.01)
    assert fz == pytest.approx(-m * G * math.cos(phi0), rel=2e-3)
    assert np.mean(r["angle"][hold]) == pytest.approx(-phi0, rel=0.1)


# --- step response frequency ------------------------------------------------------------------
def test_step_response_first_frequency() -> None:
    a = 0.5
    f, _ = make()
    try:
        r = run(f, const(a), 0.0, 4.5)
    finally:
        f.close()
    ref = json.loads(REFERENCE_JSON.read_text())
    case = next(c for c in ref["cases"] if abs(c["fill_area"] - FILL) < 1e-9)
    f_lin = f1_linear_hz(a)
    assert f1_linear_hz(0.0) == pytest.approx(case["f1_lateral_Hz"], rel=1e-4)
    t, fy = r["t"], r["end"][:, 0]
    from cosim.physics.modal import lateral_modes

    f2 = lateral_modes(TANK.a_m, TANK.b_m, TANK.depth_from_fill(FILL), 2).modes[1].freq_Hz

    def model(p: np.ndarray) -> np.ndarray:
        c, a1, w1, z1, p1, a2, w2, z2, p2 = p
        return (c + a1 * np.exp(-z1 * w1 * t) * np.cos(w1 * t + p1)
                + a2 * np.exp(-z2 * w2 * t) * np.cos(w2 * t + p2))

    m = mass_kg()
    p0 = [-m * a, m * a * 0.7, 2 * math.pi * f_lin, 0.01, 0.0, m * a * 0.1, 2 * math.pi * f2, 0.02, 0.0]
    fit = least_squares(lambda p: model(p) - fy, p0)
    f_cfd = fit.x[2] / (2 * math.pi)
    print(f"openfoam step response: f1 = {f_cfd:.4f} Hz, linear {f_lin:.4f} Hz ({f_cfd / f_lin - 1:+.2%})")
    assert f_cfd == pytest.approx(f_lin, rel=0.02)


# --- restart / resume ---------------------------------------------------------------------------
def test_resume_after_killed_run_reproduces_loads() -> None:
    u = const(0.5)
    ref, _ = make(write_interval_s=0.5)
    try:
        full = run(ref, u, 0.0, 1.0)
    finally:
        ref.close()
    a, _ = make(write_interval_s=0.5, keep_case=True)
    try:
        run(a, u, 0.0, 0.5)
        token = a.checkpoint()
        run(a, u, 0.5, 0.7)
        os.killpg(a.proc.pid, signal.SIGKILL)  # the run dies after its last checkpoint
        a.proc.wait()
        b, _ = make(write_interval_s=0.5, keep_case=True)
        try:
            b.restore(token)
            resumed = run(b, u, 0.5, 1.0)
        finally:
            b.close()
    finally:
        a.close()
        import shutil

        shutil.rmtree(str(token["case_dir"]), ignore_errors=True)
    tail = full["t"] > 0.5 + 1e-9
    assert np.allclose(resumed["t"], full["t"][tail])
    err = np.max(np.abs(resumed["end"] - full["end"][tail]))
    print(f"openfoam resume: max load difference {err:.3g} N")
    assert err < 1e-6 * mass_kg() * G


# --- faults -------------------------------------------------------------------------------------
MSG = re.compile(r"^fluid openfoam: step 3 \(t=0\.03 s\): ")


def test_solver_dies_error_names_step_and_log() -> None:
    f, _ = make()
    try:
        run(f, const(0.0), 0.0, 0.03)
        os.killpg(f.proc.pid, signal.SIGKILL)
        with pytest.raises(SloshCosimError) as exc:
            f.step(3, 0.03, H, np.zeros(5), np.zeros(5))
        assert MSG.match(str(exc.value)) and "exited" in str(exc.value)
        assert "log.interFoam" in str(exc.value) and "Time = 0.03" in str(exc.value)
    finally:
        f.close()


def test_solver_hangs_error_within_timeout() -> None:
    f, _ = make(timeout_s=3.0)
    try:
        run(f, const(0.0), 0.0, 0.03)
        os.killpg(f.proc.pid, signal.SIGSTOP)
        t0 = time.monotonic()
        with pytest.raises(SloshCosimError) as exc:
            f.step(3, 0.03, H, np.zeros(5), np.zeros(5))
        assert time.monotonic() - t0 < 10.0
        assert MSG.match(str(exc.value)) and "timeout" in str(exc.value)
    finally:
        f.close()


def test_solver_garbage_error() -> None:
    f, _ = make(timeout_s=20.0)
    try:
        run(f, const(0.0), 0.0, 0.03)
        with pytest.raises(SloshCosimError) as exc:
            f.step(3, 0.03, H, np.full(5, np.nan), np.full(5, np.nan))
        assert MSG.match(str(exc.value)) and "solver log" in str(exc.value)
    finally:
        f.close()


def test_solver_garbage_on_the_barrier_error() -> None:
    f, _ = make(timeout_s=20.0)
    try:
        run(f, const(0.0), 0.0, 0.03)
        os.write(f._to_py, b"g@rbage\n")  # an answer that is not the protocol's
        with pytest.raises(SloshCosimError) as exc:
            f.step(3, 0.03, H, np.zeros(5), np.zeros(5))
        assert MSG.match(str(exc.value)) and "unexpected barrier message" in str(exc.value)
    finally:
        f.close()


# --- end to end through the coordinator --------------------------------------------------------
def test_smoke_scenario_end_to_end(tmp_path: Path) -> None:
    """scenarios/openfoam_smoke.yaml: 1 s of lane change with the CFD liquid, image sensing."""
    from cosim.api import RunOptions, run_scenario

    w0 = time.perf_counter()
    run_scenario(REPO / "scenarios" / "openfoam_smoke.yaml", RunOptions(out_dir=tmp_path / "run", plot=False))
    wall = time.perf_counter() - w0
    run_json = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run_json["status"] == "complete", run_json
    import csv

    with open(tmp_path / "run" / "timeseries.csv") as fh:
        rows = [{k.split(" [")[0]: v for k, v in r.items()} for r in csv.DictReader(fh)]
    fz = np.array([float(r["liquid_Fz_N"]) for r in rows])
    m = TANK.rho_kgpm3 * math.pi * 1.24 * 0.90 * 0.5 * 11.0
    assert float(rows[-1]["time_s"]) == pytest.approx(1.0)
    assert np.allclose(fz, -m * G, rtol=0.02)
    measured = np.array([float(r["sensor_theta_measured_rad"]) for r in rows])
    assert np.isfinite(measured[1:]).mean() > 0.9  # the float board read the rendered CFD surface
    assert np.nanmax(np.abs(measured)) < math.radians(20)
    assert float(rows[-1]["liquid_Fy_N"]) != 0.0
    print(f"openfoam smoke scenario: {wall:.1f} s wall for 1 s")


def test_killed_coordinator_run_resumes_with_the_same_loads(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A run whose solver is killed at t = 1.25 s fails, keeps its checkpoint (t = 1 s: the
    OpenFOAM restart data of the same time) and `resume` reproduces the uninterrupted run."""
    import csv
    import shutil

    import yaml

    from cosim.api import RunOptions, resume_run, run_scenario

    doc = yaml.safe_load((REPO / "scenarios" / "openfoam_smoke.yaml").read_text())
    doc.update(stop_time_s=1.5, sensing=None, expect={})
    doc["fluid"].update(keep_case=True, write_interval_s=0.5, max_time_s=2.0)
    doc["outputs"] = {"rate_Hz": 100, "checkpoint_every_s": 0.5, "formats": ["csv"]}
    doc.pop("sensing")
    path = tmp_path / "sc.yaml"
    path.write_text(yaml.safe_dump(doc))

    cases: list[Path] = []
    orig_start = OpenFOAMFluid.start

    def start(self, init):  # type: ignore[no-untyped-def]
        reply = orig_start(self, init)
        cases.append(self.case)
        return reply

    monkeypatch.setattr(OpenFOAMFluid, "start", start)

    def loads(run_dir: Path) -> np.ndarray:
        with open(run_dir / "timeseries.csv") as fh:
            rows = [{k.split(" [")[0]: v for k, v in r.items()} for r in csv.DictReader(fh)]
        return np.array([[float(r[k]) for k in ("time_s", "liquid_Fy_N", "liquid_Fz_N", "liquid_Mx_Nm")] for r in rows])

    try:
        run_scenario(path, RunOptions(out_dir=tmp_path / "full", plot=False))
        assert json.loads((tmp_path / "full" / "run.json").read_text())["status"] == "complete"
        orig_step = OpenFOAMFluid.step

        def dying_step(self, k, t_s, dt_s, u0, u1):  # type: ignore[no-untyped-def]
            if k == 125 and self.proc is not None:
                os.killpg(self.proc.pid, signal.SIGKILL)
            return orig_step(self, k, t_s, dt_s, u0, u1)

        monkeypatch.setattr(OpenFOAMFluid, "step", dying_step)
        run_scenario(path, RunOptions(out_dir=tmp_path / "killed", plot=False))
        meta = json.loads((tmp_path / "killed" / "run.json").read_text())
        assert meta["status"] == "failed" and "fluid openfoam: step 125" in json.dumps(meta)
        monkeypatch.setattr(OpenFOAMFluid, "step", orig_step)
        resume_run(tmp_path / "killed", RunOptions(plot=False))
        assert json.loads((tmp_path / "killed" / "run.json").read_text())["status"] == "complete"
        a, b = loads(tmp_path / "full"), loads(tmp_path / "killed")
        assert a.shape == b.shape and np.array_equal(a[:, 0], b[:, 0])
        err = np.max(np.abs(a[:, 1:] - b[:, 1:]))
        print(f"openfoam coordinator resume: max load difference {err:.3g} N")
        m = TANK.rho_kgpm3 * math.pi * 1.24 * 0.90 * 0.5 * 11.0
        assert err < 1e-6 * m * G
    finally:
        for c in cases:
            shutil.rmtree(c, ignore_errors=True)


def _children(pid: int, name: str) -> list[int]:
    """Pids of the descendants of ``pid`` whose command is ``name``."""
    out, todo = [], [pid]
    procs = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
                procs[int(d.name)] = (int(stat.rsplit(")", 1)[1].split()[1]), stat.split("(", 1)[1].rsplit(")", 1)[0])
            except (OSError, ValueError):
                continue
    while todo:
        parent = todo.pop()
        for c, (ppid, comm) in procs.items():
            if ppid == parent:
                todo.append(c)
                if comm == name:
                    out.append(c)
    return out


def _running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def test_sigkilled_smoke_run_leaves_no_solver_and_resumes(tmp_path: Path) -> None:
    """The OpenFOAM smoke scenario (images on) is SIGKILLed after its t = 1 s checkpoint: its
    interFoam dies with it, and --resume continues from the CFD restart data to the end.

    Not bit-identical, unlike the embedded backends: OpenFOAM's Time::adjustDeltaT measures
    the time to the next write from the start time, which after a restart is the restart time,
    so the solver's time steps differ in the last bits (0.0050000000000000001 s instead of
    0.0050000000000000044 s, from the logs) and the pressure solves, converged to a tolerance,
    carry that on. Measured: 0.03 N on 47 kN of liquid weight (7e-7).
    """
    import subprocess
    import sys

    import yaml

    from cosim.run import checkpoint
    from cosim.run.record import read_timeseries

    doc = yaml.safe_load((REPO / "scenarios" / "openfoam_smoke.yaml").read_text())
    doc.update(stop_time_s=1.5, expect={})
    doc["fluid"].update(write_interval_s=0.5, max_time_s=2.0)
    doc["outputs"] = {"rate_Hz": 100, "checkpoint_every_s": 0.5, "formats": ["csv"]}
    path = tmp_path / "sc.yaml"
    path.write_text(yaml.safe_dump(doc))

    def start(*args: str) -> subprocess.Popen[bytes]:
        return subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", *args, "--no-plot", "--quiet"], cwd=REPO,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    full = start(str(path), "--out", str(tmp_path / "full"))
    assert full.wait(timeout=600) == 0, full.stderr.read().decode()[-3000:]  # type: ignore[union-attr]
    killed = tmp_path / "killed"
    proc = start(str(path), "--out", str(killed))
    deadline = time.monotonic() + 600
    while (checkpoint.saved_step(killed) or 0) < 100:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()[-3000:]  # type: ignore[union-attr]
        time.sleep(0.05)
    solvers = _children(proc.pid, "interFoam")
    assert solvers, "the run's interFoam was not found"
    barriers = _children(proc.pid, "barrier.sh")  # when the kill finds the solver at its barrier
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(1.0)
    assert not [p for p in solvers if _running(p)], "interFoam outlived the killed run"
    res = start("--resume", str(killed))
    assert res.wait(timeout=600) == 0, json.loads((killed / "run.json").read_text())["message"][:3000]
    time.sleep(1.5)
    assert not [p for p in barriers if _running(p)], "the killed solver's barrier still waits"
    a, b = read_timeseries(tmp_path / "full"), read_timeseries(killed)
    np.testing.assert_array_equal(a["time_s"], b["time_s"])
    before = a["time_s"] <= 1.0 + 1e-9  # up to the checkpoint: the killed run's own rows, kept
    for k in ("liquid_Fy_N", "liquid_Fz_N", "liquid_Mx_Nm", "sensor_theta_measured_rad"):
        np.testing.assert_array_equal(a[k][before], b[k][before], err_msg=k)
    err = max(float(np.max(np.abs(a[k] - b[k]))) for k in ("liquid_Fy_N", "liquid_Fz_N", "liquid_Mx_Nm"))
    print(f"openfoam smoke SIGKILL + resume: max load difference {err:.3g} N")
    m = TANK.rho_kgpm3 * math.pi * 1.24 * 0.90 * 0.5 * 11.0
    assert err < 1e-6 * m * G


def test_two_way_cdlc_observers_against_cfd(tmp_path: Path) -> None:
    """scenarios/cdlc_70kmh_openfoam.yaml (the CDLC with OpenFOAM as the liquid, ~4.5 min):
    its expectations hold, among them modal-kf's Mx error ratio to the open-loop SP (<= 0.4,
    measured 0.27) and to the open-loop modal liquid (<= 0.5)."""
    import yaml

    from cosim.api import RunOptions, run_scenario

    doc = yaml.safe_load((REPO / "scenarios" / "cdlc_70kmh_openfoam.yaml").read_text())
    doc["fluid"]["keep_case"] = False  # the shipped file keeps its case for --resume; a test cleans up
    path = tmp_path / "cdlc_70kmh_openfoam.yaml"
    path.write_text(yaml.safe_dump(doc))
    res = run_scenario(path, RunOptions(out_dir=tmp_path / "run", plot=False))
    assert res.status == "complete", res.message
    names = {n for n, _, _ in res.expectations}
    assert "observer_modal-kf_Mx_ratio_to_open-loop-sp" in names
    assert res.expectations_met, [m for _, ok, m in res.expectations if not ok]
    assert res.metrics["observer_modal-kf_observed_fraction"] > 0.8
    assert res.metrics["sensing_rms_error_deg"] <= 0.3  # image pipeline on the live CFD surface
