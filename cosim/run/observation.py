"""The measurement side of the loop: float-board sensing chain and observers, as coordinator
stages that only read (vehicle outputs, the fluid's free surface) and never set anything.

Call order: ``ObservationChain(scenario, tank, fill, fluid)`` -> ``update(t_s, k, outputs)``
after every macro step (each stage acts on its own multiple of the macro step) ->
``row()`` for the recorder (then ``recorded(i, recorder)``) -> ``close()``. Noise comes from one
generator seeded by ``scenario.seed``.

After ``start_process()`` the chain's work (sensing and observers) runs in a second process
(:mod:`cosim.run.stage_process`): ``update`` hands each step's work over (the free surface and the
two vehicle outputs it reads) and returns; a row then carries NaN in its sensor and observer
columns until their values arrive, and the chain writes them into the recorded row
(``recorded``); ``state()`` and ``close()`` wait for everything handed over, so a checkpoint
and the finished recording hold every value (``request_state()`` asks for the state without
waiting: ``requested_state()`` has it once it has come).

IMU model (seed section 6.3): the trailer's lateral specific force at the tank and its roll
rate, each with white noise of variance ``observer.imu_noise_variance`` (seed: 0.001).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cosim.common.errors import SloshCosimError
from cosim.common.state import State
from cosim.config.scenario import ObserverSpec, Scenario
from cosim.config.signals import OBSERVER_SIGNALS, SENSOR_SIGNALS, TRUTH_SIGNALS, in_table_order
from cosim.contract import Capability, FluidAdapter, truth_model_of
from cosim.observers import ObserverInputs, create_all
from cosim.observers.base import Observer
from cosim.observers.dmtp_angles import fused_rate
from cosim.observers.sp_loads import SPLoads
from cosim.pendulum.fusion import AngleFusion
from cosim.physics.tank import EllipticalTank
from cosim.run.record import Recorder, SignalInfo
from cosim.run.stage_process import StageProcess
from cosim.sensing.stage import SensingStage, SensorReading


def _steps(sc: Scenario, period_s: float, where: str) -> int:
    # scenarios built with model_copy skip validation: check the rate here too
    try:
        return sc.steps_in(period_s, where, f"{where}: {1.0 / period_s:g} Hz must divide the macro rate "
                                             f"{1.0 / sc.coupling.macro_step_s:g} Hz a whole number of times")
    except ValueError as exc:
        raise SloshCosimError(str(exc)) from None


def observer_model_params(obs: ObserverSpec, fill: float, base_dir: Path) -> dict[str, dict[str, float]]:
    """``observer.model_params`` with ``model_params_files`` read in (explicit entries win)."""
    out = read_params_files(obs.model_params_files, fill, base_dir)
    for kind, values in obs.model_params.items():
        out[kind] = {**out.get(kind, {}), **values}
    return out


def read_params_files(files: Mapping[str, str], fill: float, base_dir: Path) -> dict[str, dict[str, float]]:
    """Model parameters by kind from fitted parameter files (``slosh-cosim fit`` output), paths
    relative to ``base_dir``; a file of another kind or fill is an error."""
    from cosim.pendulum.params_file import read_params_file

    out: dict[str, dict[str, float]] = {}
    for kind, name in files.items():
        values = read_params_file((base_dir / name).resolve(), f"observer.model_params_files.{kind}", kind, fill)
        out[kind] = {k: v for k, v in values.items() if v is not None}
    return out


ESTIMATE_ORDER: tuple[int, ...] = tuple(int(i) for i in in_table_order(
    OBSERVER_SIGNALS, {"theta_sp_rad": 0, "Fy_N": 1, "Fz_N": 2, "Mx_Nm": 3}, "observer estimates"))
"""Where each of an observer's signals is in its estimate (SP angle, Fy, Fz, Mx): the table's
order, checked once."""

Values = tuple[float, float, float, float, float]
"""One observer's values of one update: SP angle [rad], Fy [N], Fz [N], Mx [N m], reading used (0/1)."""
FAILED: Values = (math.nan, math.nan, math.nan, math.nan, 0.0)


def step_observers(observers: dict[str, Observer], inp: ObserverInputs,
                   failures: dict[str, tuple[float, str]]) -> list[Values]:
    """One update of every observer that has not failed, in order; an observer that raises is
    entered in ``failures`` (label -> (t [s], first line of the error)) and gives NaN from then
    on (one diverging observer must not end the run)."""
    out: list[Values] = []
    for label, ob in observers.items():
        if label in failures:
            out.append(FAILED)
            continue
        try:
            est = ob.update(inp)
        except Exception as exc:  # noqa: BLE001 - one diverging observer must not end the run
            first = str(exc).splitlines()[0] if str(exc) else ""
            failures[label] = (inp.t_s, f"{type(exc).__name__}: {first[:300]}")
            out.append(FAILED)
            continue
        out.append((est.theta_sp_rad, *est.loads, est.extra.get("sensor_used", 0.0)))
    return out


@dataclasses.dataclass(frozen=True)
class _Work:
    """What one macro step gives the chain: the free surface when the sensor is due, the
    vehicle's lateral specific force at the tank [m/s^2] and trailer roll rate [rad/s] when
    the observers are (NaN otherwise)."""

    t_s: float
    surface: Any
    ideal: tuple[float, float] | None
    """The ideal board reading of ``surface`` (:meth:`cosim.sensing.stage.SensingStage.ideal`)."""
    ay_mps2: float
    roll_rate_radps: float
    sense: bool
    observe: bool


@dataclasses.dataclass(frozen=True)
class _Result:
    """What the chain's work of one step gives the recording: the sensor's reading, each
    observer's values, the observers that failed in it."""

    t_s: float
    reading: SensorReading | None
    values: list[Values] | None
    failures: dict[str, tuple[float, str]]


class ObservationChain:
    """Sensing stage and observers of one run (either may be absent)."""

    def __init__(self, sc: Scenario, tank: EllipticalTank, fill: float, fluid: FluidAdapter,
                 base_dir: Path | None = None) -> None:
        self.h = sc.coupling.macro_step_s
        self.fluid = fluid
        self.rng = np.random.default_rng(sc.seed)
        self.sensing: SensingStage | None = None
        self.reading: SensorReading | None = None
        self.frames: list[np.ndarray] = []
        self.frame_times: list[float] = []
        if sc.sensing is not None:
            if Capability.SURFACE not in fluid.capabilities:
                raise SloshCosimError(f"sensing: fluid backend {fluid.name!r} gives no free surface")
            self.sensing = SensingStage(sc.sensing, tank, fill)
            self.sense_every = _steps(sc, 1.0 / sc.sensing.rate_Hz, "sensing.rate_Hz")
        self.observers = {}
        self.estimates: dict[str, tuple[float, float, float, float]] = {}
        self.failures: dict[str, tuple[float, str]] = {}
        """Observers that raised: label -> (time [s], error); their estimates are NaN from then on."""
        self.sensor_samples = 0
        """Fresh sensor readings offered to the observers."""
        self.readings_used: dict[str, float] = {}
        """Per observer label: how many of them it used (``Estimate.extra['sensor_used']``)."""
        self.truth_fusion: AngleFusion | None = None
        self.truth: Any = None
        """The fluid's pendulum model, if it is one (:func:`cosim.contract.truth_model_of`)."""
        if sc.observer is not None:
            obs = sc.observer
            section = {"model_params": observer_model_params(obs, fill, base_dir or Path.cwd()),
                       "run": [r.model_dump(exclude_none=True) for r in obs.run]}
            sensor = sc.sensing.context(tank, fill) if sc.sensing is not None else None
            self.observers = create_all(section, tank=tank, fill=fill, sensor=sensor)
            self.obs_every = _steps(sc, 1.0 / obs.rate_Hz, "observer.rate_Hz")
            self.imu_sigma = math.sqrt(obs.imu_noise_variance)
            self.estimates = {label: (math.nan,) * 4 for label in self.observers}
            self.readings_used = {label: 0.0 for label in self.observers}
            pend = self.truth = truth_model_of(fluid)
            if pend is not None and pend.kind == "dmtp":
                self.truth_fusion = AngleFusion.for_dmtp(pend.params, obs.truth_fusion)
            self.sp_loads = SPLoads(tank, fill)
        self._last_obs_t: float | None = None
        self.n_items = 0
        """Steps whose work was handed over so far."""
        self._applied = 0
        """Steps whose results have arrived (all of them when the chain runs inline)."""
        self._process: StageProcess | None = None
        self._pending: dict[int, list[int]] = {}
        """Step's work -> recorded rows waiting for its results."""
        self._recorder: Recorder | None = None
        self._columns: list[int] = []
        self._requested: State | None = None
        """The state :meth:`request_state` asked for, once it is here."""

    @property
    def active(self) -> bool:
        return self.sensing is not None or bool(self.observers)

    # --- checkpoints ---------------------------------------------------------------------------
    @property
    def checkpointable(self) -> bool:
        """True when every observer can save its state (the built-in ones all can)."""
        return all(callable(getattr(ob, "state", None)) and callable(getattr(ob, "set_state", None))
                   for ob in self.observers.values())

    def start_process(self) -> None:
        """Run the chain's work in a second process from now on (:mod:`cosim.run.stage_process`;
        it starts as a copy of the chain as it is: call it after any :meth:`set_state`)."""
        if self.active and self._process is None:
            self._process = StageProcess(self._work, self._stage_state, self._apply, self._state_arrived)

    def close(self) -> None:
        """Wait for the last results and end the chain's process (if it has one)."""
        if self._process is not None:
            self._process.close()
            self._process = None

    def _work(self, w: _Work) -> _Result:
        """Step the stages due (sensing, observers) on one step's inputs: the part that runs in
        the chain's process. Changes only the stages (sensor, noise generator, observers)."""
        reading = (self.sensing.update(w.t_s, w.surface, self.rng, w.ideal) if w.sense and self.sensing is not None
                   else None)
        if not w.observe:
            return _Result(w.t_s, reading, None, {})
        r = reading
        ok = bool(r is not None and r.quality_ok and not r.saturated)
        dt = 0.0 if self._last_obs_t is None else w.t_s - self._last_obs_t
        inp = ObserverInputs(
            t_s=w.t_s, dt_s=dt,
            imu_ay_mps2=w.ay_mps2 + self.imu_sigma * self.rng.standard_normal(),
            imu_roll_rate_radps=w.roll_rate_radps + self.imu_sigma * self.rng.standard_normal(),
            theta_surf_rad=r.theta_surf_smoothed_rad if r is not None else None, sensor_ok=ok,
            theta_surf_raw_rad=r.theta_surf_measured_rad if r is not None else None)
        before = len(self.failures)
        values = step_observers(self.observers, inp, self.failures)
        self._last_obs_t = w.t_s
        failed = dict(list(self.failures.items())[before:]) if len(self.failures) > before else {}
        return _Result(w.t_s, reading, values, failed)

    def _apply(self, res: _Result) -> None:
        """One step's results into the recording's view: the latest reading and estimates, the
        stored frames, the counts, and the recorded rows that waited for them."""
        if res.reading is not None:
            self.reading = res.reading
            if res.reading.frame is not None:
                self.frames.append(res.reading.frame)
                self.frame_times.append(res.t_s)
        if res.values is not None:
            self.sensor_samples += int(res.reading is not None)
            for label, v in zip(self.observers, res.values, strict=True):
                self.estimates[label] = v[:4]
                self.readings_used[label] += v[4]
            self.failures.update(res.failures)
        rows = self._pending.pop(self._applied, None)
        self._applied += 1
        if rows and self._recorder is not None:
            values = self._deferred_values()
            for i in rows:
                self._recorder.rows[i][self._columns] = values

    def recorded(self, index: int, recorder: Recorder) -> None:
        """Row ``index`` of ``recorder`` is :meth:`row`'s: if it waits for the chain's results
        (the chain in its process), they are written into it when they arrive."""
        if self._applied < self.n_items:
            if self._recorder is None:
                self._recorder = recorder
                names = [n for n, _, _ in SENSOR_SIGNALS] if self.sensing is not None else []
                names += [f"obs_{label}_{n}" for label in self.observers for n, _, _ in OBSERVER_SIGNALS]
                self._columns = [recorder.index[n] for n in names]
            self._pending.setdefault(self.n_items - 1, []).append(index)

    def _stage_state(self) -> State:
        """The state of the stages :meth:`_work` steps (where it runs)."""
        return {"rng": self.rng.bit_generator.state,
                "sensing": self.sensing.state() if self.sensing is not None else None,
                "observers": {label: ob.state() for label, ob in self.observers.items()},
                "last_obs_t": self._last_obs_t}

    def state(self) -> State:
        """Everything the chain carries from one step to the next (see :mod:`cosim.common.state`)."""
        stages = self._process.state() if self._process is not None else self._stage_state()
        return {**stages, **self._bookkeeping()}

    def request_state(self) -> None:
        """Ask for :meth:`state` as of now without waiting for the chain's process:
        :meth:`requested_state` gives it once it is here (at once in one process)."""
        self._requested = None
        if self._process is None:
            self._requested = self.state()
        else:
            self._process.request_state()

    def requested_state(self, wait: bool = False) -> State | None:
        """The state asked for by :meth:`request_state` if it has arrived (``wait``: wait for
        it), then forgotten."""
        if self._requested is None and self._process is not None:
            self._process.poll(wait)
        got, self._requested = self._requested, None
        return got

    def _state_arrived(self, stages: State) -> None:
        # the results of every step before the request came first, none after it yet: the
        # recording's view is the one of the step the state was asked at
        self._requested = {**stages, **self._bookkeeping()}

    def _bookkeeping(self) -> State:
        """The recording's view of the chain (the part of :meth:`state` this process keeps)."""
        return {
            "reading": dataclasses.asdict(self.reading) if self.reading is not None else None,
            # the frames themselves go to the checkpoint's append-only file (cosim.run.checkpoint)
            "n_frames": len(self.frames), "frame_times": list(self.frame_times),
            "estimates": {k: list(v) for k, v in self.estimates.items()},
            "failures": {k: list(v) for k, v in self.failures.items()},
            "sensor_samples": self.sensor_samples, "readings_used": dict(self.readings_used),
        }

    def set_state(self, s: State, frames: np.ndarray | None = None) -> None:
        """Continue from :meth:`state` of a chain built from the same scenario; ``frames``:
        the stored frames (n, h, w) the checkpoint kept (at least ``n_frames`` of them)."""
        if self._process is not None:
            raise SloshCosimError("checkpoint: the chain runs in its process already (set_state comes first)")
        if sorted(s["observers"]) != sorted(self.observers):
            raise SloshCosimError(f"checkpoint: observers {sorted(s['observers'])}, "
                                  f"this run's {sorted(self.observers)}")
        self.rng.bit_generator.state = s["rng"]
        if self.sensing is not None:
            self.sensing.set_state(s["sensing"])
        r = s["reading"]
        self.reading = SensorReading(**r) if r is not None else None
        if "frames" in s:  # a checkpoint of an earlier version kept its frames in the state
            frames, s = np.asarray(s["frames"], np.uint8), {**s, "n_frames": len(s["frames"])}
        n_frames = int(s["n_frames"])
        if n_frames and (frames is None or len(frames) < n_frames):
            raise SloshCosimError(f"checkpoint: {n_frames} stored frames expected, "
                                  f"{0 if frames is None else len(frames)} kept")
        self.frames = [np.array(f, np.uint8) for f in frames[:n_frames]] if n_frames else []  # type: ignore[index]
        self.frame_times = [float(t) for t in s["frame_times"]]
        for label, ob in self.observers.items():
            ob.set_state(s["observers"][label])
        self.estimates = {k: tuple(float(x) for x in v) for k, v in s["estimates"].items()}  # type: ignore[misc]
        self.failures = {k: (float(v[0]), str(v[1])) for k, v in s["failures"].items()}
        self.sensor_samples = int(s["sensor_samples"])
        self.readings_used = {k: float(v) for k, v in s["readings_used"].items()}
        self._last_obs_t = None if s["last_obs_t"] is None else float(s["last_obs_t"])

    def signals(self) -> list[SignalInfo]:
        out: list[SignalInfo] = []
        if self.sensing is not None:
            out += [SignalInfo(n, u, d) for n, u, d in SENSOR_SIGNALS]
        if self.observers:
            out += [SignalInfo(n, u, d) for n, u, d in TRUTH_SIGNALS]
            for label in self.observers:
                out += [SignalInfo(f"obs_{label}_{n}", u, f"observer {label}: {d}") for n, u, d in OBSERVER_SIGNALS]
        return out

    def update(self, t_s: float, k: int, y: Mapping[str, float]) -> None:
        """Run the stages due at macro step ``k`` (time ``t_s``), reading vehicle outputs ``y``
        (in the chain's process, if it has one: the results come later)."""
        sense = self.sensing is not None and k % self.sense_every == 0
        observe = bool(self.observers) and k % self.obs_every == 0
        if not (sense or observe):
            return
        surface = ideal = None
        if sense and self.sensing is not None:
            surface = self.fluid.surface()
            # the ideal reading is a pure function of the surface: the loop's process has the time
            ideal = self.sensing.ideal(surface)
        w = _Work(t_s, surface, ideal, float(y["tank_specific_force_y_mps2"]) if observe else math.nan,
                  float(y["trailer_roll_rate_radps"]) if observe else math.nan, sense, observe)
        self.n_items += 1
        if self._process is not None:
            self._process.submit(w)
        else:
            self._apply(self._work(w))

    def observed_fractions(self) -> dict[str, float]:
        """Per observer label: the fraction of the sensor's readings it used (0 for open loop)."""
        n = max(self.sensor_samples, 1)
        return {label: used / n for label, used in self.readings_used.items()}

    def truth_theta_sp(self, fluid_state: np.ndarray) -> tuple[float, float]:
        """The truth's SP angle [rad] and its rate [rad/s] (NaN if the truth has none)."""
        if self.truth_fusion is not None:
            return (self.truth_fusion.fuse(float(fluid_state[0]), float(fluid_state[1])),
                    fused_rate(self.truth_fusion, fluid_state))
        pend = self.truth
        if pend is not None and pend.kind in ("sp", "linear-sp"):
            return float(fluid_state[0]), float(fluid_state[1])
        return math.nan, math.nan

    def row(self, fluid_state: np.ndarray, u: np.ndarray) -> list[float]:
        """This step's values of :meth:`signals` (the sensor's and observers' NaN while the
        chain's process has not answered: :meth:`recorded`)."""
        waiting = self._applied < self.n_items
        sensor = self._sensor_values(waiting) if self.sensing is not None else []
        if not self.observers:
            return sensor
        th, dth = self.truth_theta_sp(fluid_state)
        floor = self.sp_loads.loads(th, dth, u)[2] if math.isfinite(th) else math.nan
        return (sensor + in_table_order(TRUTH_SIGNALS, {"truth_theta_sp_rad": th, "truth_sp_formula_Mx_Nm": floor},
                                        "observers' truth")
                + self._observer_values(waiting))

    def _deferred_values(self) -> list[float]:
        """The sensor's and the observers' values as of the latest result, in the order of
        :attr:`_columns`."""
        return (self._sensor_values(False) if self.sensing is not None else []) + self._observer_values(False)

    def _sensor_values(self, waiting: bool) -> list[float]:
        r = self.reading
        if r is None or waiting:
            return [math.nan] * len(SENSOR_SIGNALS)
        return in_table_order(SENSOR_SIGNALS, {
            "sensor_theta_true_rad": r.theta_surf_true_rad, "sensor_theta_measured_rad": r.theta_surf_measured_rad,
            "sensor_theta_smoothed_rad": r.theta_surf_smoothed_rad, "sensor_theta_rate_radps": r.theta_surf_rate_radps,
            "sensor_mean_height_m": r.mean_height_m, "sensor_quality_ok": float(r.quality_ok),
            "sensor_saturated": float(r.saturated)}, "sensing")

    def _observer_values(self, waiting: bool) -> list[float]:
        if waiting:
            return [math.nan] * (len(OBSERVER_SIGNALS) * len(self.observers))
        est = self.estimates
        return [est[label][i] for label in self.observers for i in ESTIMATE_ORDER]
