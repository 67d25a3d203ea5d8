"""The ``openfoam`` fluid backend: one live interFoam process in lockstep with the coordinator.

See :mod:`cosim.adapters.openfoam.case` for the case and the lockstep mechanism (DESIGN section 8).
Per macro step k (t_k -> t_k + H) the adapter writes the acceleration table for the step
(linear from u0 to u1, OpenFOAM axes), says ``go`` on the barrier FIFO and waits for the next
``ready`` (within ``timeout_s``), then reads the wall loads of the step from the ``forces``
function object's file (per slab depth, times the tank length) and, when asked, the free
surface (``isoSurfaceTopo`` at alpha 0.5) as a :class:`cosim.sensing.surface.SurfacePolyline`.

Frames and signs: OpenFOAM (x, y, z) = tank (y, z, x); Fy = Fx_OF, Fz = Fy_OF, Mx = Mz_OF
about the tank centre (a cyclic permutation, no sign change). Loads of the fluid on the
walls (pressure + viscous); Fz includes the weight.

Kinematics -> table (tank axes, rolled by phi): with the road-frame inertial acceleration
(Y'', Z'') of the tank centre and gravity (0, -g), the effective gravity in tank axes is
``g_t = R(phi)^T [(0, -g) - (Y'', Z'')]``; the source sets ``g = g0 - a`` with g0 = (0, -g, 0),
hence ``a = g0 - g_t``: ``(g sin phi + Y'' cos phi + Z'' sin phi, -g + g cos phi - Y'' sin phi
+ Z'' cos phi, 0)``; the roll rate and acceleration go to the rotation columns (0, 0, phi')
and (0, 0, phi'') (the roll axis is OpenFOAM z), acting about the mesh origin (tank centre).
"""

from __future__ import annotations

import math
import os
import pwd
import select
import shutil
import signal
import subprocess
import tempfile
import time
import uuid
from pathlib import Path
from typing import IO, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from cosim.adapters.openfoam import case as C
from cosim.adapters.solver_process import die_with_parent
from cosim.common.errors import SloshCosimError
from cosim.contract import Capability, FluidInit, FluidReply, whole_steps
from cosim.physics.tank import EllipticalTank
from cosim.sensing.surface import SurfaceLine, SurfacePolyline

BACKEND = "openfoam"


MIN_CELLS_PER_SEMI_AXIS = 5
"""Coarsest mesh the backend accepts: this many cells across each semi-axis of the tank."""

BARRIER_IDLE_MIN_S = 600.0
BARRIER_IDLE_STEPS = 10.0
"""The solver-side barrier gives up (and the solver exits) after waiting this long for the
coupling: at least BARRIER_IDLE_MIN_S, or BARRIER_IDLE_STEPS macro-step timeouts, so that an
orphaned solver never outlives its coupling by long, but a slow coupled step never kills it."""

FORCES_WAIT_S = 5.0
"""How long to wait for the forces files to reach the end of a macro step after the solver
reported it [s] (the function object's output is flushed a little after the barrier)."""

PLAUSIBLE_LOADS_MG = 1e3
"""Loads above this many times the liquid's weight mean a diverged solver, not sloshing."""


class OpenFOAMOptions(BaseModel):
    """Options of the ``openfoam`` backend (scenario ``fluid:`` section besides ``backend``)."""

    model_config = ConfigDict(extra="forbid")
    cell_size_m: float = Field(0.02, gt=0.0, le=0.5, description="square cell size of the staircase mesh [m]")
    n_procs: int = Field(1, ge=1, le=64, description="MPI ranks (simple decomposition along y)")
    timeout_s: float = Field(120.0, gt=0.0, description="longest wall time one macro step may take [s]")
    write_interval_s: float = Field(1.0, gt=0.0, description="restart data (fields) every this much simulated "
                                    "time [s]; a whole multiple of the macro step")
    max_time_s: float = Field(60.0, gt=0.0, le=3600.0,
                              description="longest simulated time the case is prepared for [s]")
    case_dir: str | None = Field(None, description="case folder (relative to the scenario); default: a new temp dir "
                                 "slosh-openfoam-* under $TMPDIR")
    keep_case: bool = Field(True, description="keep the case folder after close (needed to resume)")
    nu_liquid_m2ps: float = Field(1.0e-6, gt=0.0, description="liquid kinematic viscosity [m^2/s]")
    rho_gas_kgpm3: float = Field(1.0, gt=0.0, description="gas density [kg/m^3]")
    nu_gas_m2ps: float = Field(1.48e-5, gt=0.0, description="gas kinematic viscosity [m^2/s]")
    max_co: float = Field(1.0, gt=0.0, le=5.0, description="maxCo")
    max_alpha_co: float = Field(0.5, gt=0.0, le=5.0, description="maxAlphaCo")
    surface_every: int = Field(1, ge=1, description="free surface (iso-line) every this many macro steps; "
                               "in between, surface() returns the last one")
    run_as_user: str | None = Field(None, description="user to run the solver as when root (systemCall refuses root); "
                                    "default $SLOSH_OPENFOAM_USER or 'slosh'")

    def scenario_problems(self, tank: EllipticalTank, fill: float, macro_step_s: float) -> list[tuple[str, str]]:
        """Restart data on the macro-step grid and a mesh fine enough for the tank
        (:class:`cosim.contract.ScenarioCheckedOptions`)."""
        out = []
        if whole_steps(macro_step_s, self.write_interval_s) is None:
            out.append(("write_interval_s", f"got {self.write_interval_s:g} s; allowed: a whole multiple of the "
                                            f"macro step {macro_step_s:g} s"))
        coarsest = min(tank.a_m, tank.b_m) / MIN_CELLS_PER_SEMI_AXIS
        if self.cell_size_m > coarsest:
            out.append(("cell_size_m", f"got {self.cell_size_m:g} m; allowed: <= {coarsest:.4g} m (at least "
                                       f"{MIN_CELLS_PER_SEMI_AXIS} cells per semi-axis of the "
                                       f"{tank.a_m:g} x {tank.b_m:g} m tank)"))
        return out


def openfoam_env() -> dict[str, str]:
    """Environment for OpenFOAM commands: WM_PROJECT_DIR from the environment or Debian's path."""
    env = dict(os.environ)
    if not env.get("WM_PROJECT_DIR"):
        for cand in ("/usr/share/openfoam", "/usr/lib/openfoam/openfoam1912"):
            if Path(cand, "etc", "bashrc").is_file():
                env["WM_PROJECT_DIR"] = cand
                break
    env.setdefault("FOAM_SIGFPE", "true")
    env.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")  # ranks waiting at the barrier yield the core
    env.pop("FOAM_ABORT", None)
    return env


def openfoam_available() -> str | None:
    """None if interFoam and blockMesh are found, else why not."""
    for exe in ("interFoam", "blockMesh", "subsetMesh"):
        if shutil.which(exe) is None:
            return f"{exe} not on PATH (apt-get install -y openfoam)"
    if not Path(openfoam_env().get("WM_PROJECT_DIR", "/nonexistent"), "etc", "bashrc").is_file():
        return "WM_PROJECT_DIR not set and no etc/bashrc found"
    return None


def kinematics_to_table(u: np.ndarray, g: float) -> np.ndarray:
    """Tank-centre kinematics u = [Y'', Z'', phi, phi', phi''] -> 9 table values (OF axes)."""
    ay, az, phi, dphi, ddphi = (float(v) for v in u)
    c, s = math.cos(phi), math.sin(phi)
    return np.array([g * s + ay * c + az * s, -g + g * c - ay * s + az * c, 0.0,
                     0.0, 0.0, dphi, 0.0, 0.0, ddphi])


class OpenFOAMFluid:
    """A :class:`cosim.contract.FluidAdapter` driving one interFoam process (1 or N MPI ranks)."""

    name = BACKEND
    capabilities: frozenset[str] = frozenset({Capability.SURFACE, Capability.RESTART})
    state_names: tuple[str, ...] = ()  # the CFD state lives in the case folder

    def __init__(self, options: dict[str, Any] | None = None, base_dir: Path | None = None) -> None:
        self.options = OpenFOAMOptions(**(options or {}))
        self.base_dir = Path(base_dir or Path.cwd())
        self.case: Path | None = None
        self.proc: subprocess.Popen | None = None
        self._sync: Path | None = None  # this launch's barrier folder
        self._phase = "created"
        self._k = 0  # next macro step index
        self._t = 0.0
        self._launched_at: float | None = None
        self._surface_cache: tuple[int, Any] | None = None
        self._last_surface: Any = None
        self._last_loads = np.zeros(3)
        self._angle = 0.0
        self._log: IO[str] | None = None
        self.wall_s = 0.0
        self.sim_s = 0.0

    # --- helpers ---------------------------------------------------------------------------
    def _fail(self, what: str, k: int | None = None, t: float | None = None) -> SloshCosimError:
        k = self._k if k is None else k
        t = self._t if t is None else t
        tail = self.log_tail()
        return SloshCosimError(f"fluid {BACKEND}: step {k} (t={t:.6g} s): {what}\n"
                               f"solver log {self.log_path}:\n{tail}")

    @property
    def log_path(self) -> Path:
        assert self.case is not None
        return self.case / "log.interFoam"

    def log_tail(self, n: int = 30) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return "(no log)"
        return "\n".join(lines[-n:])

    def _user(self) -> tuple[int, int] | None:
        if os.geteuid() != 0:
            return None
        name = self.options.run_as_user or os.environ.get("SLOSH_OPENFOAM_USER") or "slosh"
        try:
            pw = pwd.getpwnam(name)
        except KeyError:
            raise SloshCosimError(
                f"fluid {BACKEND}: running as root, but OpenFOAM's systemCall refuses root and user {name!r} "
                f"does not exist (create it: useradd -m {name}; or set run_as_user / $SLOSH_OPENFOAM_USER)") from None
        return pw.pw_uid, pw.pw_gid

    def _chown(self) -> None:
        ug = self._user()
        if ug is None or self.case is None:
            return
        for root, dirs, files in os.walk(self.case):
            for n in dirs + files:
                os.lchown(os.path.join(root, n), *ug)
        os.lchown(self.case, *ug)

    def _run_tool(self, args: list[str], log: str) -> None:
        assert self.case is not None
        with open(self.case / log, "w") as fh:
            r = subprocess.run(args, cwd=self.case, env=openfoam_env(), stdout=fh, stderr=subprocess.STDOUT,
                               check=False, timeout=max(60.0, self.options.timeout_s))
        if r.returncode != 0:
            tail = "\n".join((self.case / log).read_text(errors="replace").splitlines()[-20:])
            raise SloshCosimError(f"fluid {BACKEND}: case generation: {' '.join(args)} failed "
                                  f"(exit {r.returncode}); log {self.case / log}:\n{tail}")

    # --- case ------------------------------------------------------------------------------
    def _prepare(self, init: FluidInit) -> None:
        """Case spec, mesh cells and initial liquid (no files written)."""
        o = self.options
        if self.case is None:
            if o.case_dir:
                self.case = (self.base_dir / o.case_dir).resolve()
            else:
                self.case = Path(tempfile.mkdtemp(prefix="slosh-openfoam-"))
        tank = init.tank
        H = init.macro_step_s
        for name, reason in o.scenario_problems(tank, init.fill, H):
            raise ValueError(f"fluid.{name}: {reason}")
        self.spec = spec = C.CaseSpec(
            a_m=tank.a_m, b_m=tank.b_m, fill=init.fill, rho_liquid=tank.rho_kgpm3, nu_liquid=o.nu_liquid_m2ps,
            rho_gas=o.rho_gas_kgpm3, nu_gas=o.nu_gas_m2ps, g=tank.g_mps2, cell_size_m=o.cell_size_m,
            macro_step_s=H, write_interval_s=o.write_interval_s, max_time_s=o.max_time_s, n_procs=o.n_procs,
            max_co=o.max_co, max_alpha_co=o.max_alpha_co, slab_m=o.cell_size_m)
        x, y = C.block_cell_centres(spec)
        self._keep = keep = np.nonzero(C.inside_mask(spec, x, y))[0]
        h = spec.cell_size_m
        self.cell_x, self.cell_y = x[keep], y[keep]
        self.alpha0, self.level_m = C.alpha_for_fill(spec, self.cell_y)
        self.mesh_area_m2 = keep.size * h * h
        self.liquid_area_m2 = float(self.alpha0.sum()) * h * h
        self.dt0 = min(1e-3, 0.1 * H)

    def _generate(self) -> None:
        """Write the case and run blockMesh / subsetMesh (/ decomposePar)."""
        assert self.case is not None
        case, spec, o, tank = self.case, self.spec, self.options, self.init.tank
        H = spec.macro_step_s
        if case.exists():
            for sub in ("0", "constant", "system", "sync", "postProcessing"):
                shutil.rmtree(case / sub, ignore_errors=True)
            for p in case.iterdir():
                if p.is_dir() and (_is_time(p.name) or p.name.startswith("processor")):
                    shutil.rmtree(p)
        (case / "system").mkdir(parents=True, exist_ok=True)
        (case / "constant").mkdir(exist_ok=True)
        self.log_path.unlink(missing_ok=True)
        self._write_control(0.0)
        C.foam_file(case / "system" / "fvSchemes", "dictionary", "fvSchemes", C.FV_SCHEMES)
        C.foam_file(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", C.block_mesh_dict(spec))
        C.foam_file(case / "system" / "decomposeParDict", "dictionary", "decomposeParDict",
                    C.decompose_par_dict(o.n_procs))
        h = spec.cell_size_m
        pref = (C.snap_to_centre(spec, 0.25 * tank.a_m + (0.5 * h if o.n_procs > 1 else 0.0)),
                C.snap_to_centre(spec, 0.75 * tank.b_m))
        C.foam_file(case / "system" / "fvSolution", "dictionary", "fvSolution", C.fv_solution(pref))
        C.foam_file(case / "constant" / "transportProperties", "dictionary", "transportProperties",
                    C.transport_properties(spec))
        C.foam_file(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
                    "\nsimulationType laminar;\n")
        C.foam_file(case / "constant" / "g", "uniformDimensionedVectorField", "g",
                    f"\ndimensions [0 1 -2 0 0 0 0];\nvalue (0 {-spec.g:.12g} 0);\n")
        self._write_table(0, 0.0, H, np.zeros(5), np.zeros(5), live=True)
        self._run_tool(["blockMesh"], "log.blockMesh")
        keep = self._keep
        sets = case / "constant" / "polyMesh" / "sets"
        sets.mkdir(parents=True, exist_ok=True)
        body = f"\n{keep.size}\n(\n" + "\n".join(str(i) for i in keep) + "\n)\n"
        (sets / "inside").write_text(C.HEADER.format(cls="cellSet", obj="inside") + body)
        self._run_tool(["subsetMesh", "inside", "-patch", "walls", "-overwrite"], "log.subsetMesh")
        alpha = self.alpha0
        zero = case / "0"
        zero.mkdir(exist_ok=True)
        C.foam_file(zero / "alpha.water", "volScalarField", "alpha.water",
                    C.field_body("[0 0 0 0 0 0 0]", C.nonuniform_scalar(alpha), "type zeroGradient;"))
        C.foam_file(zero / "U", "volVectorField", "U",
                    C.field_body("[0 1 -1 0 0 0 0]", "uniform (0 0 0)", "type noSlip;"))
        C.foam_file(zero / "p_rgh", "volScalarField", "p_rgh",
                    C.field_body("[1 -1 -2 0 0 0 0]", "uniform 0", "type fixedFluxPressure; value uniform 0;"))
        C.foam_file(zero / "p", "volScalarField", "p",
                    C.field_body("[1 -1 -2 0 0 0 0]", "uniform 0", "type calculated; value uniform 0;"))
        if o.n_procs > 1:
            self._run_tool(["decomposePar", "-force"], "log.decomposePar")
        (case / "sync").mkdir(exist_ok=True)

    def _new_sync(self) -> Path:
        """A fresh barrier folder for one solver launch (see :mod:`cosim.adapters.openfoam.case`):
        its script and FIFOs; earlier launches' folders are removed."""
        assert self.case is not None
        root = self.case / "sync"
        root.mkdir(exist_ok=True)
        for old in root.iterdir():
            if old.is_dir():
                shutil.rmtree(old, ignore_errors=True)
            else:
                old.unlink(missing_ok=True)
        sync = root / uuid.uuid4().hex[:12]
        sync.mkdir()
        idle = int(max(BARRIER_IDLE_MIN_S, BARRIER_IDLE_STEPS * self.options.timeout_s))
        (sync / "barrier.sh").write_text(C.BARRIER.format(sync=sync, idle=idle))
        (sync / "barrier.sh").chmod(0o755)
        for f in ("to_py", "to_of"):
            os.mkfifo(sync / f)
        return sync

    def _write_control(self, start_time: float) -> None:
        assert self.case is not None
        C.foam_file(self.case / "system" / "controlDict", "dictionary", "controlDict",
                    C.control_dict(self.spec, self.case, start_time, self.dt0,
                                   self.options.surface_every, self._sync))

    def _write_table(self, k: int, t0: float, dt: float, u0: np.ndarray, u1: np.ndarray, live: bool = False) -> None:
        assert self.case is not None
        g = self.spec.g
        table = self.case / "constant" / f"accel{k % 2}.dat"
        tmp = table.with_name(table.name + ".tmp~")
        tmp.write_text(C.accel_table(t0, t0 + dt, kinematics_to_table(u0, g), kinematics_to_table(u1, g)))
        tmp.replace(table)
        # at launch all files of timeActivatedFileUpdate's list must exist (it drops the rest)
        names = [f"fvOptions.{k % 2}"] + ([f"fvOptions.{(k + 1) % 2}", "fvOptions"] if live else [])
        for n in names:
            C.foam_file(self.case / "system" / n, "dictionary", "fvOptions", C.fv_options(table))
        ug = self._user()
        if ug is not None:
            for p in [table] + [self.case / "system" / n for n in names]:
                os.lchown(p, *ug)

    # --- process ---------------------------------------------------------------------------
    def _launch(self, start_time: float) -> None:
        assert self.case is not None
        self._sync = self._new_sync()
        self._write_control(start_time)
        shutil.rmtree(self.case / "postProcessing" / "forces" / f"{start_time:.12g}", ignore_errors=True)
        self._chown()
        if self._user() is not None:
            for parent in self.case.parents:
                if not os.stat(parent).st_mode & 0o001:
                    raise SloshCosimError(f"fluid {BACKEND}: the solver runs as an unprivileged user, who cannot "
                                          f"reach the case {self.case}: {parent} is not traversable (o+x); "
                                          f"choose another case_dir")
        n = self.options.n_procs
        args = ["interFoam"] if n == 1 else ["mpirun", "-np", str(n), "interFoam", "-parallel"]
        self._to_py = os.open(self._sync / "to_py", os.O_RDWR | os.O_NONBLOCK)
        self._to_of = os.open(self._sync / "to_of", os.O_RDWR | os.O_NONBLOCK)
        self._buf = b""
        mode = "a" if self.log_path.exists() else "w"
        self._log = open(self.log_path, mode)  # noqa: SIM115  (open while the solver runs)
        kw: dict[str, Any] = {}
        env = openfoam_env()
        ug = self._user()
        if ug is not None:
            kw.update(user=ug[0], group=ug[1], extra_groups=[])
            pw = pwd.getpwuid(ug[0])
            env.update(HOME=pw.pw_dir, USER=pw.pw_name, LOGNAME=pw.pw_name)
        self.proc = subprocess.Popen(args, cwd=self.case, env=env, stdout=self._log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True,
                                     preexec_fn=die_with_parent, **kw)
        self._launched_at = start_time
        fdir = self.case / "postProcessing" / "forces" / f"{start_time:.12g}"
        self._forces_files = [fdir / "force.dat", fdir / "moment.dat"]
        self._forces_pos = [0, 0]
        self._forces_rows: list[np.ndarray] = []

    def _wait_ready(self, k: int, t: float) -> None:
        deadline = time.monotonic() + self.options.timeout_s
        while b"\n" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                self._kill()
                raise self._fail(f"no answer from interFoam within timeout_s = {self.options.timeout_s:g} s (hung?)",
                                 k, t)
            r, _, _ = select.select([self._to_py], [], [], min(0.2, left))
            if r:
                try:
                    self._buf += os.read(self._to_py, 4096)
                except BlockingIOError:
                    pass
            elif self.proc is not None and self.proc.poll() is not None:
                rc = self.proc.returncode
                self.proc = None
                raise self._fail(f"interFoam exited (code {rc}) before reaching the macro time", k, t)
        line, self._buf = self._buf.split(b"\n", 1)
        if line.strip() != b"ready":
            raise self._fail(f"unexpected barrier message {line!r}", k, t)

    def _read_forces(self, k: int, t_end: float) -> np.ndarray:
        """New rows of force.dat / moment.dat: each (t, Fy, Fz, Mx), whole tank, tank axes."""
        deadline = time.monotonic() + FORCES_WAIT_S
        scale = self._length / self.spec.slab_m
        while True:
            new = []
            for i, f in enumerate(self._forces_files):
                try:
                    with open(f, "rb") as fh:
                        fh.seek(self._forces_pos[i])
                        data = fh.read()
                except FileNotFoundError:
                    data = b""
                new.append(data)
            # use only complete lines present in both files
            lines = [d[: d.rfind(b"\n") + 1].decode(errors="replace").splitlines(keepends=True) for d in new]
            n = min(len(lines[0]), len(lines[1]))
            for i in range(2):
                self._forces_pos[i] += sum(len(x.encode()) for x in lines[i][:n])
            for lf, lm in zip(lines[0][:n], lines[1][:n], strict=True):
                if lf.lstrip().startswith("#") or not lf.strip():
                    continue
                try:
                    vf = [float(v) for v in lf.replace("(", " ").replace(")", " ").split()]
                    vm = [float(v) for v in lm.replace("(", " ").replace(")", " ").split()]
                except ValueError:
                    raise self._fail(f"cannot parse forces line {lf!r}", k, t_end) from None
                if len(vf) < 4 or len(vm) < 4 or vf[0] != vm[0]:
                    raise self._fail(f"cannot parse forces lines {lf!r} / {lm!r}", k, t_end)
                self._forces_rows.append(np.array([vf[0], vf[1] * scale, vf[2] * scale, vm[3] * scale]))
            if self._forces_rows and self._forces_rows[-1][0] >= t_end - 1e-9 * max(1.0, t_end):
                return np.array(self._forces_rows)
            if time.monotonic() > deadline:
                raise self._fail(f"no forces for t = {t_end:.6g} s in {self._forces_files[0]}", k, t_end)
            time.sleep(0.005)

    def _kill(self, polite: bool = False) -> None:
        """Stop the solver: politely (``stop`` on the barrier: the abort function object ends it)
        or by SIGTERM / SIGKILL to it and every descendant (mpirun puts each rank in its own
        process group, so a group kill is not enough)."""
        if polite and self.proc is not None and self.proc.poll() is None and getattr(self, "_to_of", None):
            try:
                os.write(self._to_of, b"stop\n")
                self.proc.wait(10.0)
            except (OSError, subprocess.TimeoutExpired):
                pass
        if self.proc is not None and self.proc.poll() is None:
            pids = [self.proc.pid, *_descendants(self.proc.pid)]
            # SIGCONT after SIGTERM: a stopped (hung) solver must see it; then SIGKILL
            for signals in ((signal.SIGTERM, signal.SIGCONT), (signal.SIGKILL,)):
                for sig in signals:
                    for pid in pids:
                        try:
                            os.kill(pid, sig)
                        except ProcessLookupError:
                            pass
                try:
                    self.proc.wait(5.0)
                except subprocess.TimeoutExpired:
                    pass
        self.proc = None
        for name in ("_to_py", "_to_of"):
            fd = getattr(self, name, None)
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
                setattr(self, name, None)
        if self._log is not None:
            self._log.close()
            self._log = None

    # --- FluidAdapter ----------------------------------------------------------------------
    def start(self, init: FluidInit) -> FluidReply:
        if self._phase != "created":
            raise RuntimeError(f"fluid {BACKEND}: start() called twice")
        why = openfoam_available()
        if why:
            raise SloshCosimError(f"fluid {BACKEND}: OpenFOAM not usable: {why}")
        self.init = init
        self._length = init.tank.length_m
        self._user()  # fail early when root without the solver user
        self._prepare(init)
        self._generated = False
        self.H = init.macro_step_s
        self._k = 0
        self._t = init.start_time_s
        if abs(init.start_time_s) > 0:
            raise ValueError(f"fluid {BACKEND}: start_time_s must be 0 (resume goes through restore())")
        tank, fill = init.tank, init.fill
        # loads at rest: the weight of both phases on the mesh (the forces function object
        # integrates the gas pressure too; the gas adds rho_gas / rho_liquid of its area)
        m = tank.liquid_mass_kg(fill) + self.options.rho_gas_kgpm3 * tank.length_m * (
            self.mesh_area_m2 - self.liquid_area_m2)
        self._last_loads = np.array([0.0, -m * tank.g_mps2, 0.0])
        self._phase = "running"
        return FluidReply(self._last_loads.copy(), self._last_loads.copy(), 0.0, np.zeros(0),
                          {"n_cells": float(self.cell_x.size), "mesh_area_error": self.mesh_area_m2 /
                           (math.pi * tank.a_m * tank.b_m) - 1.0})

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        try:
            return self._step(k, t_s, dt_s, u0, u1)
        except SloshCosimError:
            self._kill()  # the solver is of no use after a failed step
            raise

    def _step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        if self._phase != "running":
            raise RuntimeError(f"fluid {BACKEND}: step() before start() or after close()")
        if abs(dt_s - self.H) > 1e-9 * self.H:
            raise self._fail(f"macro step {dt_s} s differs from the prepared {self.H} s", k, t_s)
        if t_s + dt_s > self.spec.max_time_s + 1e-9:
            raise self._fail(f"t beyond max_time_s = {self.spec.max_time_s} s (raise the option)", k, t_s)
        w0 = time.perf_counter()
        self._k, self._t = k, t_s
        if not (np.all(np.isfinite(u0)) and np.all(np.isfinite(u1))):
            raise self._fail(f"non-finite tank kinematics u0={list(u0)}, u1={list(u1)}", k, t_s)
        kk = round(t_s / self.H)
        if self.proc is None:
            if not self._generated:
                self._generate()
                self._generated = True
            self._write_table(kk, t_s, dt_s, u0, u1, live=True)
            self._launch(t_s)
        else:
            self._write_table(kk, t_s, dt_s, u0, u1)
            os.write(self._to_of, b"go\n")
        t1 = t_s + dt_s
        self._wait_ready(k, t_s)
        rows = self._read_forces(k, t1)
        sel = rows[rows[:, 0] > t_s + 1e-9 * max(1.0, t_s)]
        if sel.shape[0] == 0:
            raise self._fail("no solver time step inside the macro step", k, t_s)
        if not np.all(np.isfinite(sel)):
            raise self._fail("non-finite loads from the forces function object", k, t_s)
        loads = sel[-1, 1:].copy()
        if abs(sel[-1, 0] - t1) > 1e-6 * max(1.0, t1):
            raise self._fail(f"forces ended at t = {sel[-1, 0]:.9g} s, expected {t1:.9g} s", k, t_s)
        m_g = self.init.tank.liquid_mass_kg(self.init.fill) * self.init.tank.g_mps2
        if np.max(np.abs(loads)) > PLAUSIBLE_LOADS_MG * m_g:
            raise self._fail(f"loads {loads} are not plausible (> {PLAUSIBLE_LOADS_MG:g} m g): solver diverged?",
                             k, t_s)
        # step mean: trapezoid over the solver's time steps inside the step
        ts = np.concatenate([[t_s], sel[:, 0]])
        vs = np.vstack([self._last_loads, sel[:, 1:]])
        mean = np.trapezoid(vs, ts, axis=0) / (ts[-1] - ts[0])
        self._forces_rows = self._forces_rows[-1:]
        self._last_loads = loads
        self._k, self._t = k + 1, t1
        self._surface_cache = None
        self._angle = self._surface_angle()
        self._prune_surfaces(t_s)
        self.wall_s += time.perf_counter() - w0
        self.sim_s += dt_s
        return FluidReply(loads, mean, self._angle, np.zeros(0), {"solver_steps": float(len(sel))})

    # --- free surface ----------------------------------------------------------------------
    def _surface_file(self) -> Path | None:
        assert self.case is not None
        d = self.case / "postProcessing" / "surfaces" / f"{self._t:.12g}"
        f = d / "alpha.water_freeSurface.raw"
        if f.is_file():
            return f
        cands = list(d.glob("*freeSurface*.raw")) if d.is_dir() else []
        return cands[0] if cands else None

    def surface_points(self) -> np.ndarray | None:
        """Iso-surface points (y, z) tank axes of the last macro time, front plane, by y."""
        f = self._surface_file()
        if f is None:
            return None
        try:
            data = np.loadtxt(f, comments="#", ndmin=2)
        except (OSError, ValueError):
            return None
        if data.size == 0 or data.shape[1] < 3:
            return None
        zmin = data[:, 2].min()
        pts = data[data[:, 2] < zmin + 0.25 * self.spec.slab_m][:, :2]
        if pts.shape[0] < 2:
            return None
        pts = pts[np.argsort(pts[:, 0], kind="stable")]
        return pts

    def surface(self) -> SurfacePolyline | SurfaceLine:
        """The alpha 0.5 iso-line of the last macro time with one as a polyline z(y), tank axes
        (before the first one: the level surface)."""
        if self._surface_cache is not None:
            return self._surface_cache[1]
        pts = self.surface_points()
        surf: SurfacePolyline | SurfaceLine | None = None
        if pts is not None:
            # merge points closer than a small fraction of a cell in y (a graph z(y))
            tol = 1e-3 * self.spec.cell_size_m
            y, z = pts[:, 0], pts[:, 1]
            groups = np.concatenate([[0], np.cumsum(np.diff(y) > tol)])
            n = groups[-1] + 1
            cnt = np.bincount(groups, minlength=n)
            yy = np.bincount(groups, y, minlength=n) / cnt
            zz = np.bincount(groups, z, minlength=n) / cnt
            if yy.size >= 2:
                surf = SurfacePolyline(yy, zz)
        if surf is None:
            surf = self._last_surface or SurfaceLine.level(self.init.tank, self.init.fill, self._angle)
        self._last_surface = surf
        self._surface_cache = (self._k, surf)
        return surf

    def _prune_surfaces(self, t_old: float) -> None:
        """Drop the iso-line of the previous macro time (one folder per macro step otherwise)."""
        assert self.case is not None
        if self._k % self.options.surface_every == 0 and self.surface_points() is not None:
            d = self.case / "postProcessing" / "surfaces" / f"{t_old - (self.options.surface_every - 1) * self.H:.12g}"
            shutil.rmtree(d, ignore_errors=True)

    def _surface_angle(self) -> float:
        if (self._k % self.options.surface_every) != 0:
            return self._angle
        pts = self.surface_points()
        if pts is None or pts.shape[0] < 3:
            return self._angle
        slope = np.polyfit(pts[:, 0], pts[:, 1], 1)[0]
        return float(math.atan(slope))

    # --- checkpoint / restart --------------------------------------------------------------
    def checkpoint(self) -> dict[str, np.ndarray]:
        """Where a resumed run restarts: the case folder and the macro time (fields must exist
        there: checkpoints at multiples of write_interval_s)."""
        return {"t": np.array(self._t), "k": np.array(self._k), "last_loads": self._last_loads.copy(),
                "angle": np.array(self._angle), "case_dir": np.array(str(self.case))}

    def restore(self, token: dict[str, np.ndarray]) -> None:
        """Continue from a checkpoint: restart interFoam from the fields written at its time
        (in the checkpoint's case folder). Only before the first step or between steps."""
        t = float(token["t"])
        case = Path(str(token["case_dir"]))
        name = f"{t:.12g}"
        src = case / name if self.options.n_procs == 1 else case / "processor0" / name
        if not src.is_dir():
            raise SloshCosimError(f"fluid {BACKEND}: restore at t={t:.6g} s: no restart data {src} "
                                  f"(checkpoints must fall on multiples of write_interval_s "
                                  f"= {self.options.write_interval_s} s, and the case must be kept)")
        self._kill()
        if case != self.case:
            if self.case is not None and not self.options.case_dir and self.case.name.startswith("slosh-openfoam-"):
                shutil.rmtree(self.case, ignore_errors=True)
            self.case = case
        self._generated = True
        self._t, self._k = t, int(token["k"])
        self._last_loads = np.array(token["last_loads"], float)
        self._angle = float(token["angle"])
        self._surface_cache = None

    def truth_model(self) -> None:
        """The CFD's liquid is no pendulum: no truth model."""
        return None

    def close(self) -> None:
        self._kill(polite=True)
        self._copy_logs()
        if self._phase == "running" and not self.options.keep_case and self.case is not None:
            shutil.rmtree(self.case, ignore_errors=True)
        self._phase = "closed"

    def _copy_logs(self) -> None:
        """Copy the solver and tool logs into the run directory (``FluidInit.work_dir``)."""
        work = getattr(getattr(self, "init", None), "work_dir", None)
        if work is None or self.case is None or not self.case.exists():
            return
        Path(work).mkdir(parents=True, exist_ok=True)
        for log in self.case.glob("log.*"):
            shutil.copy2(log, Path(work) / log.name)
        kept = Path(work) / "case_dir.txt"  # where the case is, for --resume and for a look: only if it stays
        if self.options.keep_case or self._phase != "running":
            kept.write_text(f"{self.case}\n")
        else:
            kept.unlink(missing_ok=True)

    def cost(self) -> float:
        """Wall seconds per simulated second so far (stepping only)."""
        return self.wall_s / self.sim_s if self.sim_s else float("nan")


def _descendants(pid: int) -> list[int]:
    """Pids of all descendants of ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _is_time(name: str) -> bool:
    try:
        float(name)
        return True
    except ValueError:
        return False
