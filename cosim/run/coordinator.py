"""The lockstep co-simulation master: vehicle FMU and fluid adapter, coupled at a fixed macro step.

Call order (enforced): ``Coordinator(scenario, ...)`` -> ``setup()`` -> ``step()`` * (or
``run()``) -> ``close()``. Time is an integer step index k; ``t = k * h``.

Coupling of the liquid loads F (Fx, Fy, Fz, Mx on the tank) to the vehicle:

- ``explicit``: the FMU gets the full liquid loads of the previous step (one-step lag). The
  liquid's rigid part reacts to the tank acceleration instantly, so when it outweighs the
  trailer body this exchange is unstable whatever the step (added-mass instability).
- ``added-mass`` (default): the FMU carries the frozen liquid as rigid payload (mass, c.g.,
  roll and yaw inertia) and gets ``F_liquid - F_payload`` (its payload outputs), so only the
  small sloshing difference lags.
- ``implicit``: per macro step, iterate vehicle and fluid to a fixed point of the step-mean
  loads with FMU state rollback and Aitken relaxation.

Order: Gauss-Seidel (vehicle first, the fluid sees the vehicle's end-of-step kinematics) or
Jacobi (both from the start-of-step values). The fluid may step every k macro steps.
The longitudinal liquid load is rigid (baffled tank): ``Fx = -m a_x`` at the tank.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim import adapters
from cosim.common.errors import SloshCosimError
from cosim.common.state import State, from_disk, to_disk
from cosim.config.scenario import Scenario
from cosim.config.signals import COORDINATOR_SIGNALS, in_table_order
from cosim.contract import RESUMABLE, Capability, FluidAdapter, FluidInit, FluidReply
from cosim.run import stage_process
from cosim.run.checkpoint import Snapshot
from cosim.run.manoeuvres import build_manoeuvre
from cosim.run.observation import ObservationChain
from cosim.run.record import Recorder, SignalInfo
from cosim.sensing.surface import SurfaceTrack
from cosim.vehicle.driver import DriverParams, Manoeuvre, PreviewDriver
from cosim.vehicle.driver import Path as RefPath
from cosim.vehicle.stage import VehicleFMU, builtin_fmu_path
from cosim.vehicle.variable_map import FmuInterface, RoleMap, resolve

CHECKPOINT_LAG_STEPS = 25
"""Macro steps a checkpoint may wait for the observation chain's state before the loop waits
for it (:meth:`Coordinator.run`)."""


class _OutputsView(Mapping[str, float]):
    """The vehicle's latest outputs by name, read from the output array when asked (the stages
    read two of some forty)."""

    __slots__ = ("_y", "_index")

    def __init__(self, y: np.ndarray, index: dict[str, int]) -> None:
        self._y, self._index = y, index

    def __getitem__(self, name: str) -> float:
        return float(self._y[self._index[name]])

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)


VEHICLE_INPUTS = ("steering_wheel_angle_rad", "target_speed_mps", "liquid_Fx_N", "liquid_Fy_N", "liquid_Fz_N",
                  "liquid_Mx_Nm")
KINEMATICS = ("tank_ay_mps2", "tank_az_mps2", "trailer_roll_rad", "trailer_roll_rate_radps", "trailer_roll_acc_radps2")
PAYLOAD_OUT = ("payload_Fx_N", "payload_Fy_N", "payload_Fz_N", "payload_Mx_Nm")
STRAIGHT_PATH_X_M = (-50.0, 1e5)
"""Ends [m] of the straight path the driver follows before a manoeuvre starts (from behind
the start to beyond any run's reach)."""

_OPS: dict[str, Callable[[float, float], bool]] = {">": operator.gt, ">=": operator.ge, "<": operator.lt,
                                                    "<=": operator.le, "==": operator.eq, "!=": operator.ne}


FluidFactory = Callable[..., FluidAdapter]
"""Builds the fluid backend: ``factory(backend_name, options=dict, base_dir=Path)`` (default
:func:`cosim.adapters.create`, the registry)."""


class CoordinatorError(SloshCosimError):
    """A stage failed during the run; the message starts with the stage, step and time."""


@dataclass
class FiredEvent:
    name: str
    time_s: float
    action: str
    detail: str = ""


@dataclass
class RunState:
    """What the coordinator knows at the end of the last completed step."""

    k: int = 0
    stopped_by: str | None = None
    events: list[FiredEvent] = field(default_factory=list)
    implicit_iterations: int = 0
    checkpoint_error: str | None = None
    """Why checkpoints stopped (the run went on without them), None while they work."""


@dataclass(frozen=True)
class RunOutputs:
    """What a run has recorded so far: the views its finishing step (metrics, files, plots)
    reads. The objects are the run's own and keep growing while it steps."""

    recorder: Recorder
    chain: ObservationChain
    surfaces: SurfaceTrack | None
    """Free-surface polylines (None unless ``outputs.surface_rate_Hz``)."""
    path_start_s: float | None
    """Simulated time [s] at which the manoeuvre's path started (None: no path, or never started)."""
    checkpointable: bool
    """Whether a snapshot captures the whole run (:attr:`Coordinator.checkpointable`)."""


_LOOP_STATE = ("y", "u", "u_window", "F", "F_applied", "steer", "path_error", "y_ref")
"""The coordinator's own loop variables a checkpoint carries as they are (arrays, floats)."""


class Coordinator:
    """Lockstep master for one scenario.

    Args:
        scenario: the validated scenario.
        scenario_dir: folder of the scenario file (relative paths resolve against it).
        progress: called as ``progress(t_s, stop_time_s)`` after each recorded step.
        run_dir: the run directory (backends keep their logs in ``run_dir/fluid``).
        fluid_factory: builds the fluid backend the scenario names (default: the registry's
            :func:`cosim.adapters.create`; embedding code and tests pass their own).
    """

    # --- set by setup() (each group by one step of it); read by step(), snapshot(), outputs()
    # _setup_vehicle
    out_names: list[str]
    """The FMU outputs the run records, in the order of :attr:`y`."""
    steering_ratio: float
    """Steering-wheel angle over road-wheel angle [-] (the FMU's parameter)."""
    _out_units: dict[str, tuple[str, str]]
    _oi: dict[str, int]
    _kin: list[int]
    _pay: list[int]
    _ax: int
    _has_lift: bool
    _d_rollcentre: float
    # _setup_fluid
    every: int
    """Macro steps per fluid step (``coupling.fluid_every``)."""
    y: np.ndarray
    """The FMU outputs after the last step (:attr:`out_names`; SI)."""
    u: np.ndarray
    """Tank-centre kinematics (Y'', Z'' [m/s^2], roll [rad], rate [rad/s], acceleration [rad/s^2])."""
    u_window: np.ndarray
    """The kinematics at the start of the current fluid step (multirate coupling)."""
    reply: FluidReply
    """The fluid backend's last reply."""
    F: np.ndarray
    """Liquid loads on the tank (Fx, Fy, Fz [N], Mx [N m] about the tank centre, tank axes)."""
    F_applied: np.ndarray
    """The loads given to the FMU (F less the rigid payload the FMU models itself, added-mass)."""
    # _setup_driver
    man: Manoeuvre
    straight: RefPath
    """The straight path the driver follows until the manoeuvre starts."""
    driver: PreviewDriver
    steer: float
    """Steering-wheel angle command [rad]."""
    path_error: float
    """Lateral distance of the front axle from the reference path [m], + left."""
    y_ref: float
    """Reference path Y at the front axle [m]."""
    _gate_names: list[str]
    _gates_done: set[int]
    _fired: set[int]
    # _setup_recording
    chain: ObservationChain
    recorder: Recorder
    rec_every: int
    """Macro steps per recorded row (``outputs.rate_Hz``)."""

    def __init__(self, scenario: Scenario, scenario_dir: Path | None = None,
                 progress: Callable[[float, float], None] | None = None, run_dir: Path | None = None,
                 fluid_factory: FluidFactory | None = None, one_process: bool = False) -> None:
        self.sc = scenario
        self.one_process = one_process
        """Keep the observation chain in this process even where a second core could take it
        (:meth:`chain_in_parallel`)."""
        self._create_fluid: FluidFactory = fluid_factory or adapters.create
        self.dir = Path(scenario_dir or Path.cwd())
        self.run_dir = run_dir
        self.progress = progress
        self.h = scenario.coupling.macro_step_s
        self.mode = scenario.coupling.mode
        t = scenario.tank
        self.tank = t.tank()
        self.fill = t.fill
        self.m_liq = self.tank.liquid_mass_kg(self.fill)
        self.state = RunState()
        self._phase = "created"
        self.vehicle: VehicleFMU | None = None
        self.fluid: FluidAdapter | None = None
        self.fmu_path: Path | None = None
        self.surfaces: SurfaceTrack | None = None
        """Free-surface polylines recorded at ``outputs.surface_rate_Hz`` (None when off)."""
        self.surface_every = 0
        self.resumed_from_s: float | None = None
        """Simulated time [s] of the checkpoint this run continued from (None: from t = 0)."""
        self._recording = False

    # --- setup -----------------------------------------------------------------------------
    def vehicle_parameters(self) -> dict[str, float]:
        """The coordinator's FMU parameters by role (SI): speed and the liquid payload (the
        scenario's ``vehicle.parameters`` are set after them, in the FMU's own names)."""
        man = self.sc.manoeuvre
        v0 = (man.speed_profile[0][1] if man.speed_profile else man.speed_kmh) / 3.6
        params: dict[str, float | int | bool] = {"initial_speed_mps": v0}
        # the 2-D fluid models give no yaw moment: the liquid turns with the (baffled) tank
        params["payload_yaw_inertia_kgm2"] = self.m_liq * (self.tank.length_m**2 / 12.0 + self.tank.a_m**2 / 4.0)
        if self.mode == "added-mass":
            params["payload_mass_kg"] = self.m_liq
            params["payload_cg_z_rel_tank_m"] = self.tank.cg_upright_z_m(self.fill)
            params["payload_roll_inertia_kgm2"] = self.tank.frozen_roll_inertia_kgm2(self.fill)
        return params

    def setup(self) -> None:
        """Build every stage before t = 0: the vehicle FMU, the fluid backend (started), the
        driver and manoeuvre, the observation chain and the recorder (its first row)."""
        if self._phase != "created":
            raise CoordinatorError("coordinator: setup() called twice")
        self._setup_vehicle()
        self._setup_fluid()
        self._setup_driver()
        self._setup_recording()
        self._phase = "running"
        self._record(0.0)

    def _setup_vehicle(self) -> None:
        """The FMU instantiated with the scenario's parameters, its roles bound, the outputs the
        coordinator reads selected."""
        sc = self.sc
        if sc.vehicle.fmu == "builtin":
            self.fmu_path = builtin_fmu_path()
        else:
            self.fmu_path = (self.dir / sc.vehicle.fmu).resolve()
        self.vehicle = VehicleFMU(self.fmu_path)
        self.vehicle.roles = self._roles(FmuInterface.of_model_description(self.vehicle.model_description))
        self.vehicle.setup(dict(sc.vehicle.parameters), role_parameters=self.vehicle_parameters())
        # diagnostics that measure this machine's CPU time are left out: results must repeat
        recorded = self.vehicle.recorded_outputs()
        self.out_names = [name for name, _, _ in recorded]
        self._out_units = {name: (fmu_name, unit) for name, fmu_name, unit in recorded}
        self._has_lift = self.vehicle.roles.has("wheel_lift")
        self.vehicle.select(list(VEHICLE_INPUTS), [fmu_name for _, fmu_name, _ in recorded])
        self._oi = {n: i for i, n in enumerate(self.out_names)}
        self._kin = [self._oi[n] for n in KINEMATICS]
        self._pay = [self._oi[n] for n in PAYLOAD_OUT] if self.mode == "added-mass" else []
        self._ax = self._oi["tank_ax_mps2"]
        self.steering_ratio = float(self.vehicle.get("steering_ratio"))
        self._d_rollcentre = float(self.vehicle.get("tank_centre_height_m") -
                                   self.vehicle.get("trailer_roll_centre_height_m"))

    def _setup_fluid(self) -> None:
        """The fluid backend created and started at the FMU's initial kinematics; the first
        loads (and the first recorded free surface)."""
        sc = self.sc
        assert self.vehicle is not None
        self.fluid = self._create_fluid(sc.fluid.backend, options=sc.fluid.options(), base_dir=self.dir)
        if self.mode == "implicit" and Capability.CHECKPOINT not in self.fluid.capabilities:
            raise CoordinatorError(f"coupling.mode implicit: backend {sc.fluid.backend!r} cannot checkpoint")
        self.every = sc.coupling.fluid_every
        work = self.run_dir / "fluid" if self.run_dir is not None else None
        reply = self.fluid.start(FluidInit(self.tank, self.fill, 0.0, self.h * self.every, sc.fluid.options(), work))
        self.y = self.vehicle.outputs()
        self.u = self.y[self._kin].copy()
        self.u_window = self.u.copy()
        self.reply = reply
        self.F = self._full_loads(reply.loads_end, self.y)
        self.F_applied = self._applied(self.F, self.y)
        if sc.outputs.surface_rate_Hz:
            if Capability.SURFACE not in self.fluid.capabilities:
                raise CoordinatorError(f"outputs.surface_rate_Hz: fluid backend {sc.fluid.backend!r} "
                                       "gives no free surface")
            self.surface_every = sc.steps_in(1.0 / sc.outputs.surface_rate_Hz, "outputs.surface_rate_Hz")
            self.surfaces = SurfaceTrack(self.tank, self.fill)
            self.surfaces.add(0.0, self.fluid.surface())

    def _setup_driver(self) -> None:
        """The manoeuvre (its path or steering law, gates) and the preview driver."""
        sc = self.sc
        assert self.vehicle is not None
        self.man = build_manoeuvre(sc.manoeuvre)
        if any(e.do == "start_manoeuvre" for e in sc.events):
            self.man.started_at_s = None
        self.man.gates = [(g.x_m, g.y_min_m, g.y_max_m) for g in sc.gates]
        self._gate_names = [g.name or f"gate{i + 1}" for i, g in enumerate(sc.gates)]
        self._gates_done = set()
        self.straight = RefPath(np.array(STRAIGHT_PATH_X_M), np.array([float(self.y[self._oi["front_axle_y_m"]])] * 2))
        d = sc.driver
        wb = float(self.vehicle.get("axle2_x_m") + self.vehicle.get("axle3_x_m")) / 2.0
        rate = (None if d.max_steering_rate_degps is None
                else math.radians(d.max_steering_rate_degps) / self.steering_ratio)
        self.driver = PreviewDriver(DriverParams(d.preview_time_s, d.min_preview_m, wb, d.gain, d.lag_s,
                                                 d.feedforward_time_s, d.understeer_gain_s2pm,
                                                 max_road_wheel_rate_radps=rate))
        self._fired = set()
        self.steer = 0.0
        self.path_error = 0.0
        self.y_ref = 0.0

    def _setup_recording(self) -> None:
        """The observation chain (sensing and observers) at t = 0 and the recorder of every
        signal."""
        sc = self.sc
        assert self.fluid is not None
        self.chain = ObservationChain(sc, self.tank, self.fill, self.fluid, self.dir)
        self.chain.update(0.0, 0, self._named_outputs())
        self.recorder = Recorder(self._signal_infos() + self.chain.signals())
        self._recording = True
        self.rec_every = sc.steps_in(1.0 / sc.outputs.rate_Hz, "outputs.rate_Hz")

    def _roles(self, fmu: FmuInterface) -> RoleMap:
        """The vehicle roles bound to the scenario's FMU (its model description, already read;
        checked before t = 0 already)."""
        sc, label = self.sc, self.fmu_path.name if self.fmu_path is not None else "the FMU"
        roles, problems = resolve(sc.vehicle.variable_spec(), fmu)
        if problems:
            raise CoordinatorError("vehicle.variables: " + "; ".join(f"{r}: {m}" for r, m in problems.items()))
        if self.mode == "added-mass" and roles.missing("added-mass"):
            raise CoordinatorError(f"coupling.mode added-mass: {label} gives no "
                                   f"{', '.join(roles.missing('added-mass'))}; use coupling.mode: implicit")
        return roles

    def _signal_infos(self) -> list[SignalInfo]:
        assert self.vehicle is not None and self.fluid is not None
        v = self.vehicle.variables
        infos = [SignalInfo("time_s", "s", "simulated time")]
        infos += [SignalInfo(n, unit, v[fmu_name].description) for n, (fmu_name, unit) in self._out_units.items()]
        infos += [SignalInfo(n, u, d) for n, u, d in COORDINATOR_SIGNALS]
        infos += [SignalInfo(f"fluid_{n}", "rad/s" if "rate" in n else "rad", "fluid backend state")
                  for n in self.fluid.state_names]
        return infos

    # --- coupling helpers ------------------------------------------------------------------
    def _full_loads(self, loads3: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(Fx, Fy, Fz, Mx) of the liquid: the backend's roll-plane loads plus rigid Fx."""
        return np.array([-self.m_liq * y[self._ax], loads3[0], loads3[1], loads3[2]])

    def _applied(self, F: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Loads given to the FMU for liquid loads F with the vehicle in state y."""
        if self.mode == "added-mass":
            return np.asarray(F - y[self._pay])
        return F

    def _steer_command(self, t: float) -> float:
        y = self.y
        fx, fy = y[self._oi["front_axle_x_m"]], y[self._oi["front_axle_y_m"]]
        yaw, v = y[self._oi["tractor_yaw_rad"]], y[self._oi["tractor_speed_mps"]]
        man = self.man
        path = man.path if (man.path is not None and man.started_at_s is not None) else self.straight
        if man.steer_sw_rad is not None and man.started_at_s is not None:
            self.steer = man.steer_sw_rad(t - man.started_at_s)
        else:
            self.steer = self.driver.steer(path, fx, fy, yaw, v, self.h) * self.steering_ratio
        if man.path is not None or man.steer_sw_rad is None:
            _, self.path_error = path.locate(fx, fy)
            self.y_ref = fy - self.path_error
        return self.steer

    # --- stepping --------------------------------------------------------------------------
    def step(self) -> None:
        """Advance all components by one macro step."""
        if self._phase != "running":
            raise CoordinatorError(f"coordinator: step() in phase {self._phase!r}")
        assert self.vehicle is not None and self.fluid is not None
        k, h = self.state.k, self.h
        t = k * h
        steer = self._steer_command(t)
        speed_t = self.man.speed_mps(t - (self.man.started_at_s or 0.0))
        if self.mode == "implicit":
            self._step_implicit(k, t, steer, speed_t)
        else:
            jacobi = self.sc.coupling.order == "jacobi"
            due_start = k % self.every == 0
            if jacobi and due_start:
                self._fluid_step(k, t, self.every * h, self.u, self.u)
            self._vehicle_step(t, steer, speed_t, self.F_applied)
            if not jacobi and (k + 1) % self.every == 0:
                t0 = (k + 1 - self.every) * h
                self._fluid_step(k, t0, self.every * h, self.u_window, self.u)
            self.F = self._full_loads(self.reply.loads_end, self.y)
            self.F_applied = self._applied(self.F, self.y)
        self.state.k = k + 1
        t1 = self.state.k * h
        if self.chain.active:
            self.chain.update(t1, self.state.k, self._named_outputs())
        self._events_and_gates(t1)
        if self.state.k % self.rec_every == 0 or self.state.stopped_by is not None:  # a stop event: its final state too
            self._record(t1)
        if self.surfaces is not None and self.state.k % self.surface_every == 0:
            self.surfaces.add(t1, self.fluid.surface())

    def _vehicle_step(self, t: float, steer: float, speed: float, F: np.ndarray) -> None:
        assert self.vehicle is not None
        self.vehicle.set_inputs([steer, speed, *F])
        self.vehicle.step(t, self.h)
        self.y = self.vehicle.outputs()
        if not np.isfinite(self.y).all():
            bad = [n for n, v in zip(self.out_names, self.y, strict=True) if not math.isfinite(v)][:5]
            raise CoordinatorError(f"vehicle: step {self.state.k} (t={t + self.h:.4f} s): non-finite outputs {bad}")
        self.u = self.y[self._kin].copy()

    def _fluid_step(self, k: int, t: float, dt: float, u0: np.ndarray, u1: np.ndarray) -> None:
        assert self.fluid is not None
        try:
            self.reply = self.fluid.step(k, t, dt, u0, u1)
        except SloshCosimError:
            raise
        except Exception as exc:
            raise CoordinatorError(f"fluid {self.fluid.name}: step {k} (t={t:.4f} s): {exc}") from exc
        if not np.isfinite(self.reply.loads_end).all():
            raise CoordinatorError(f"fluid {self.fluid.name}: step {k} (t={t:.4f} s): non-finite loads "
                                   f"{self.reply.loads_end.tolist()} (the coupling may be unstable: try "
                                   "coupling.mode added-mass or a smaller macro_step_s)")
        self.u_window = u1.copy()

    def _step_implicit(self, k: int, t: float, steer: float, speed: float) -> None:
        assert self.vehicle is not None and self.fluid is not None
        cfg = self.sc.coupling.implicit
        s0 = self.vehicle.get_state()
        c0 = self.fluid.checkpoint()
        y0, u0 = self.y.copy(), self.u.copy()
        guess = self.F_applied.copy()
        omega = cfg.initial_relaxation
        r_prev: np.ndarray | None = None
        try:
            for it in range(1, cfg.max_iterations + 1):
                self.vehicle.set_state(s0)
                self.fluid.restore(c0)
                self._vehicle_step(t, steer, speed, guess)
                reply: FluidReply = self.fluid.step(k, t, self.h, u0, self.u)
                out = np.array([-self.m_liq * 0.5 * (y0[self._ax] + self.y[self._ax]), *reply.loads_mean])
                r = out - guess
                if np.max(np.abs(r)) < cfg.tolerance_N:
                    self.reply = reply
                    self.state.implicit_iterations = it
                    break
                if cfg.aitken and r_prev is not None:
                    dr = r - r_prev
                    denom = float(dr @ dr)
                    if denom > 0.0:
                        omega = -omega * float(r_prev @ dr) / denom
                r_prev = r
                guess = guess + omega * r
            else:
                raise CoordinatorError(
                    f"coupling: step {k} (t={t:.4f} s): implicit iteration did not converge in "
                    f"{cfg.max_iterations} iterations (residual {np.max(np.abs(r)):.3g} > tolerance_N "
                    f"{cfg.tolerance_N}); raise coupling.implicit.max_iterations or reduce macro_step_s")
        finally:
            self.vehicle.free_state(s0)
        self.F = self._full_loads(self.reply.loads_end, self.y)
        self.F_applied = out

    # --- events, gates, recording ----------------------------------------------------------
    def _named_outputs(self) -> Mapping[str, float]:
        """Vehicle outputs by name (read-only view for the sensing and observer stages)."""
        return _OutputsView(self.y, self._oi)

    def current_values(self) -> dict[str, float]:
        """Latest value of every signal, by name (read-only view for events and stages)."""
        row = self._row(self.state.k * self.h)
        return {s.name: float(v) for s, v in zip(self.recorder.signals, row, strict=True)}

    def _events_and_gates(self, t: float) -> None:
        sc = self.sc
        if sc.events:
            values = self.current_values()
            for i, ev in enumerate(sc.events):
                if ev.once and i in self._fired:
                    continue
                c = ev.when
                if c.signal not in values:
                    raise CoordinatorError(f"events[{i}].when.signal: {c.signal!r} is not a signal of this run "
                                           f"(see timeseries.csv header)")
                v = abs(values[c.signal]) if c.abs else values[c.signal]
                if _OPS[c.op](v, c.value):
                    self._fired.add(i)
                    name = ev.name or f"event{i + 1}"
                    self.state.events.append(FiredEvent(name, t, ev.do, f"{c.signal} = {values[c.signal]:.6g}"))
                    if ev.do == "start_manoeuvre" and self.man.started_at_s is None:
                        self.man.start(t, values["front_axle_x_m"])
                    elif ev.do == "stop":
                        self.state.stopped_by = name
        if self.man.gates and self.man.started_at_s is not None:
            fx, fy = self.y[self._oi["front_axle_x_m"]], self.y[self._oi["front_axle_y_m"]]
            for i, (gx, ylo, yhi) in enumerate(self.man.gates):
                if i not in self._gates_done and fx >= gx:
                    self._gates_done.add(i)
                    ok = ylo <= fy <= yhi
                    self.state.events.append(FiredEvent(self._gate_names[i], t, "gate-pass" if ok else "gate-fail",
                                                        f"front axle y = {fy:.3f} m, gate [{ylo}, {yhi}] m"))

    def _row(self, t: float) -> np.ndarray:
        assert self.vehicle is not None
        F, Fa = self.F, self.F_applied
        values = {
            "wheel_lift": float(self.vehicle.get("wheel_lift")) if self._has_lift else math.nan,
            "steering_wheel_angle_rad": self.steer,
            "target_speed_mps": self.man.speed_mps(t - (self.man.started_at_s or 0.0)),
            "path_error_m": self.path_error, "path_y_ref_m": self.y_ref,
            "liquid_Fx_N": F[0], "liquid_Fy_N": F[1], "liquid_Fz_N": F[2], "liquid_Mx_Nm": F[3],
            "liquid_Mx_rollcentre_Nm": F[3] - self._d_rollcentre * F[1],
            "coupling_Fx_N": Fa[0], "coupling_Fy_N": Fa[1], "coupling_Fz_N": Fa[2], "coupling_Mx_Nm": Fa[3],
            "fluid_surface_angle_rad": self.reply.surface_angle_rad,
            "implicit_iterations": float(self.state.implicit_iterations),
        }
        own = in_table_order(COORDINATOR_SIGNALS, values, "coordinator")
        return np.concatenate([[t], self.y, own, self.reply.state, self.chain.row(self.reply.state, self.u)])

    def _record(self, t: float) -> None:
        self.recorder.append(self._row(t))
        self.chain.recorded(len(self.recorder.rows) - 1, self.recorder)
        if self.progress is not None:
            self.progress(t, self.sc.stop_time_s)

    # --- checkpoints -----------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """Everything needed to continue from the end of the last completed step:
        (arrays, JSON-able metadata: :mod:`cosim.run.checkpoint`). Call between steps only."""
        own = self._own_snapshot()
        return self._with_chain(own, self.chain.state()) if self.chain.active else own

    def _with_chain(self, own: Snapshot, chain_state: State) -> Snapshot:
        """``own`` (:meth:`_own_snapshot` of a step) with the observation chain's state of the
        same step."""
        arrays, meta = own
        meta = dict(meta)
        meta["chain"], chain_arrays = to_disk(chain_state, "chain/")
        meta["n_frames"] = int(chain_state["n_frames"])  # append-only, like the rows
        if self.chain.frames:
            meta["frame_shape"] = list(self.chain.frames[0].shape)
        return {**arrays, **{k: np.array(v, copy=True) for k, v in chain_arrays.items()}}, meta

    def _own_snapshot(self) -> Snapshot:
        """:meth:`snapshot` without the observation chain's part."""
        assert self.vehicle is not None and self.fluid is not None
        arrays = {"fmu_state": np.frombuffer(self.vehicle.serialize_state(), dtype=np.uint8).copy()}
        arrays.update({f"fluid_{k}": np.asarray(v) for k, v in self.fluid.checkpoint().items()})
        loop = {n: getattr(self, n) for n in _LOOP_STATE}
        # the reply's diagnostics describe the last step, they are no state
        loop["reply"] = {f.name: getattr(self.reply, f.name) for f in dataclasses.fields(FluidReply)
                         if f.name != "diagnostics"}
        loop["driver"] = self.driver.state()
        meta: dict[str, object] = {
            "k": self.state.k, "manoeuvre_started_at_s": self.man.started_at_s,
            "manoeuvre_anchor_x_m": self.man.anchor_x_m, "fired": sorted(self._fired),
            "gates_done": sorted(self._gates_done), "implicit_iterations": self.state.implicit_iterations,
            "events": [dataclasses.asdict(e) for e in self.state.events],
            "n_rows": len(self.recorder.rows)}  # rows are append-only: a count is enough
        meta["loop"], loop_arrays = to_disk(loop, "loop/")
        arrays.update(loop_arrays)
        if self.surfaces is not None:
            meta["n_surfaces"] = len(self.surfaces.t)  # append-only, like the rows
        return {k: np.array(v, copy=True) for k, v in arrays.items()}, meta

    def outputs(self) -> RunOutputs | None:
        """What the run has recorded so far; None when :meth:`setup` failed before recording."""
        if not self._recording:
            return None
        path_start = self.man.started_at_s if self.man.path is not None else None
        return RunOutputs(self.recorder, self.chain, self.surfaces, path_start, self.checkpointable)

    @property
    def checkpointable(self) -> bool:
        """Whether :meth:`snapshot` captures the whole run (the fluid backend can checkpoint or
        restart, every sensing / observer stage can save its state)."""
        return self.fluid_resumable and (not self.chain.active or self.chain.checkpointable)

    @property
    def fluid_resumable(self) -> bool:
        """Whether the fluid backend can continue a run from a checkpoint."""
        return self.fluid is not None and bool(RESUMABLE & self.fluid.capabilities)

    def restore_snapshot(self, arrays: dict[str, np.ndarray], meta: dict) -> None:  # type: ignore[type-arg]
        """Continue from a :meth:`snapshot` (after :meth:`setup` of the same scenario)."""
        assert self.vehicle is not None and self.fluid is not None
        if self._phase != "running":
            raise CoordinatorError("coordinator: restore_snapshot() needs setup() first")
        self.vehicle.restore_serialized(arrays["fmu_state"].tobytes())
        self.fluid.restore({k[len("fluid_"):]: v for k, v in arrays.items() if k.startswith("fluid_")})
        if "loop" not in meta:
            raise CoordinatorError("checkpoint: written by an earlier version of slosh-cosim (no loop state); "
                                   "run the scenario again with --overwrite")
        loop = from_disk(meta["loop"], arrays)
        for name in _LOOP_STATE:
            setattr(self, name, loop[name])
        self.reply = FluidReply(**loop["reply"])
        self.driver.set_state(loop["driver"])
        started = meta["manoeuvre_started_at_s"]
        if started is not None and self.man.started_at_s is None:
            self.man.start(float(started), float(meta["manoeuvre_anchor_x_m"]))
        self._fired = set(meta["fired"])
        self._gates_done = set(meta["gates_done"])
        self.state.k = int(meta["k"])
        self.resumed_from_s = self.state.k * self.h
        self.state.implicit_iterations = int(meta["implicit_iterations"])
        self.state.events = [FiredEvent(**e) for e in meta["events"]]
        self.recorder.rows = [r for r in arrays["rows"][: int(meta["n_rows"])]]
        if self.surfaces is not None:
            self.surfaces.restore(arrays)
        if self.chain.active:
            if "chain" not in meta:
                raise CoordinatorError("checkpoint: it holds no sensing/observer state, this scenario has them")
            self.chain.set_state(from_disk(meta["chain"], arrays), arrays.get("frames"))

    # --- run -------------------------------------------------------------------------------
    def run(self, on_checkpoint: Callable[[Snapshot], None] | None = None) -> RunState:
        """Step to the stop time or until a stop event; returns the final state.

        Every ``outputs.checkpoint_every_s`` of simulated time (when the run is
        :attr:`checkpointable`) hands a :meth:`snapshot` to ``on_checkpoint`` (the run
        directory keeps it on disk, so that an interrupted, failed or killed run resumes). With
        the chain in its own process the loop does not wait for the chain's state: the snapshot
        of that step is handed over a few steps later, when the state has come.
        """
        if self._phase == "created":
            self.setup()
        n = self.sc.n_steps
        every = self.sc.steps_in(self.sc.outputs.checkpoint_every_s, "outputs.checkpoint_every_s", minimum=0)
        if on_checkpoint is None or not self.checkpointable:
            every = 0
        if self.chain_in_parallel():
            self.chain.start_process()
        # (step, its own snapshot) waiting for the chain's state of that step, at most
        # CHECKPOINT_LAG_STEPS: then the loop waits for it (a checkpoint is never much older
        # than it says, however far the chain lags on a busy machine)
        pending: tuple[int, Snapshot] | None = None
        while self.state.k < n and self.state.stopped_by is None:
            self.step()
            k = self.state.k
            try:  # a full disk, a stage state that cannot be stored: the run itself is fine
                if every and k % every == 0 and k < n and pending is None:
                    pending = (k, self._own_snapshot())
                    if self.chain.active:
                        self.chain.request_state()
                chain_state = None
                if pending is not None:
                    late = k - pending[0] >= CHECKPOINT_LAG_STEPS
                    chain_state = self.chain.requested_state(wait=late) if self.chain.active else {}
                if pending is not None and chain_state is not None:
                    k, own = pending
                    pending = None
                    on_checkpoint(self._with_chain(own, chain_state) if self.chain.active else own)  # type: ignore[misc]
            except (OSError, TypeError, ValueError) as exc:
                # go on without checkpoints, and say so at the end
                self.state.checkpoint_error = f"t = {k * self.h:.3f} s: {type(exc).__name__}: {exc}"
                every, pending = 0, None
        return self.state

    def chain_in_parallel(self) -> bool:
        """Whether :meth:`run` steps the observation chain (sensing and observers) in a second
        process (:mod:`cosim.run.stage_process`: same results, the loop does not wait for them):
        where the machine allows it, unless ``one_process`` or an event reads a sensor or
        observer signal (events are checked every step, before the chain's results come back)."""
        deferred = ("sensor_", "obs_")
        return (self.chain.active and not self.one_process and stage_process.available()
                and not any(e.when.signal.startswith(deferred) for e in self.sc.events))

    def close(self) -> None:
        """Release the observation chain's process, the FMU and the fluid backend (always safe to
        call; the chain's last values are in the recorder afterwards)."""
        try:
            if self._recording:
                self.chain.close()
        finally:
            try:
                if self.fluid is not None:
                    self.fluid.close()
            finally:
                if self.vehicle is not None:
                    self.vehicle.close()
                self._phase = "closed"

