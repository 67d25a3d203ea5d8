"""Offline evaluation of observers: truth model + synthetic measurements -> observers -> metrics.

Pipeline (:func:`evaluate`):

1. an excitation: tank-centre kinematics ``u(t)`` (n, 5) on a uniform time grid
   (:func:`cdlc_excitation` and friends synthesise CDLC-like ones, or the lead feeds
   co-simulation runs);
2. the truth: a pendulum model (e.g. a DMTP whose parameters differ from the observer's,
   :func:`mismatched_dmtp`) stepped with those inputs; its own loads are the truth
   (:func:`simulate_truth`);
3. measurements (:func:`make_measurements`): IMU lateral specific force and roll rate with
   white noise (seed: variance 0.001 each), the float board: truth surface angle + white
   noise, saturated and flagged beyond +-20 deg, smoothed by the sensing chain's 2-pole
   Luenberger smoother (:class:`cosim.sensing.smoother.LuenbergerSmoother`, poles -5, -5;
   flagged samples enter it as missing);
4. every observer side by side on the same :class:`ObserverInputs` (:func:`run_observers`);
5. time-averaged errors (Fig. 16g) and the ratios to the open-loop observers
   (:func:`cosim.observers.metrics.with_ratios`), optionally written as JSON.

:func:`fusion_comparison` is the seed's Fig. 12: DMTP angles fused by each method into the
SP force formula, time-averaged load errors against the truth loads.

All random numbers come from one seeded ``numpy.random.Generator``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.signal

from cosim.observers.base import ObserverInputs, create, model_params_for
from cosim.observers.dmtp_angles import fused_rate
from cosim.observers.imu import imu_of_kinematics
from cosim.observers.metrics import (
    observer_metrics,
    running_mean_abs_error,
    with_ratios,
)
from cosim.observers.sp_loads import SPLoads
from cosim.pendulum import (
    FUSION_METHODS,
    AngleFusion,
    DMTPParams,
    PendulumModel,
    make_model,
)
from cosim.pendulum.defaults import default_params, scaled_params
from cosim.physics.tank import EllipticalTank
from cosim.sensing.smoother import LuenbergerSmoother

# --- excitations -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Excitation:
    """Tank-centre kinematics on a uniform grid: ``t_s`` (n,), ``u`` (n, 5) (README inputs)."""

    name: str
    t_s: np.ndarray
    u: np.ndarray

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])


def _lane_change_accel(s_m: np.ndarray, start_m: float, length_m: float, offset_m: float,
                       speed_mps: float) -> np.ndarray:
    """Lateral acceleration [m/s^2] of a cosine lane change of ``offset_m`` over ``length_m``,
    path ``y = offset (1 - cos(pi xi)) / 2``, ``a = v^2 y''`` (small slopes)."""
    xi = (s_m - start_m) / length_m
    a = speed_mps**2 * offset_m / 2.0 * (math.pi / length_m) ** 2 * np.cos(math.pi * xi)
    return np.where((xi >= 0.0) & (xi <= 1.0), a, 0.0)


def _vehicle_response(name: str, t: np.ndarray, a_path: np.ndarray, peak_ay_mps2: float | None,
                      ay_lag_Hz: float, roll_gain_rad_per_mps2: float, roll_freq_Hz: float,
                      roll_damping: float, roll_arm_m: float) -> Excitation:
    """A plausible trailer response to a path acceleration: second-order lag of a_y (the
    vehicle does not follow the path's curvature steps), scaled to ``peak_ay_mps2``; sprung
    roll ``phi`` as a second-order response to ``a_y`` (positive a_y -> right side down,
    phi > 0, ISO); the tank centre, ``roll_arm_m`` above the roll axis, feels
    ``Y'' = a_y + roll_arm phi''``; ``Z'' = 0``."""
    w = 2 * math.pi * ay_lag_Hz
    lag = scipy.signal.lti([w * w], [1.0, 2 * 0.7 * w, w * w])
    _, ay, _ = scipy.signal.lsim(lag, a_path, t)
    if peak_ay_mps2 is not None:
        ay = ay * (peak_ay_mps2 / np.max(np.abs(ay)))
    wr = 2 * math.pi * roll_freq_Hz
    A = np.array([[0.0, 1.0], [-wr * wr, -2 * roll_damping * wr]])
    B = np.array([[0.0], [wr * wr * roll_gain_rad_per_mps2]])
    sys = scipy.signal.StateSpace(A, B, np.eye(2), np.zeros((2, 1)))
    _, _, xs = scipy.signal.lsim(sys, ay, t)
    phi, dphi = xs[:, 0], xs[:, 1]
    ddphi = -2 * roll_damping * wr * dphi - wr * wr * phi + wr * wr * roll_gain_rad_per_mps2 * ay
    u = np.column_stack([ay + roll_arm_m * ddphi, np.zeros_like(t), phi, dphi, ddphi])
    return Excitation(name, t, u)


@dataclass(frozen=True)
class ManoeuvreOptions:
    """Shape of the synthetic manoeuvres (defaults: the seed's CDLC at 70 km/h).

    Attributes:
        speed_kph: speed; offset_m: lane offset; change_m / hold_m: lengths of a lane change
        and of the hold between the two of a double lane change; gap_m: distance between the
        two double lane changes; lead_in_m: straight road before the first one;
        duration_s, dt_s: time grid; peak_ay_mps2: the trailer's peak lateral acceleration
        (None: the path's own); ay_lag_Hz: bandwidth of the trailer's lag; roll_*: roll
        response (gain [rad per m/s^2], natural frequency, damping, arm above the roll axis).
    """

    speed_kph: float = 70.0
    offset_m: float = 3.5
    change_m: float = 45.0
    hold_m: float = 45.0
    gap_m: float = 100.0
    lead_in_m: float = 10.0
    duration_s: float = 25.0
    dt_s: float = 0.01
    peak_ay_mps2: float | None = 2.0
    ay_lag_Hz: float = 0.8
    roll_gain_rad_per_mps2: float = 0.02
    roll_freq_Hz: float = 0.9
    roll_damping: float = 0.35
    roll_arm_m: float = 1.0


def _grid(opt: ManoeuvreOptions) -> tuple[np.ndarray, np.ndarray]:
    n = round(opt.duration_s / opt.dt_s)
    t = np.arange(n + 1) * opt.dt_s
    return t, t * opt.speed_kph / 3.6


def _respond(name: str, t: np.ndarray, a: np.ndarray, opt: ManoeuvreOptions) -> Excitation:
    return _vehicle_response(name, t, a, opt.peak_ay_mps2, opt.ay_lag_Hz, opt.roll_gain_rad_per_mps2,
                             opt.roll_freq_Hz, opt.roll_damping, opt.roll_arm_m)


def _dlc_accel(s: np.ndarray, start: float, opt: ManoeuvreOptions, v: float) -> np.ndarray:
    a = _lane_change_accel(s, start, opt.change_m, opt.offset_m, v)
    return a - _lane_change_accel(s, start + opt.change_m + opt.hold_m, opt.change_m, opt.offset_m, v)


def cdlc_excitation(opt: ManoeuvreOptions = ManoeuvreOptions()) -> Excitation:
    """Consecutive double lane change (seed Fig. 16a): two double lane changes (change /
    hold / back) ``gap_m`` apart, to the left first."""
    t, s = _grid(opt)
    v = opt.speed_kph / 3.6
    s2 = opt.lead_in_m + 2 * opt.change_m + opt.hold_m + opt.gap_m
    a = _dlc_accel(s, opt.lead_in_m, opt, v) + _dlc_accel(s, s2, opt, v)
    return _respond("cdlc", t, a, opt)


def double_lane_change_excitation(opt: ManoeuvreOptions = ManoeuvreOptions(duration_s=15.0)) -> Excitation:
    """One double lane change (change / hold / back), to the left."""
    t, s = _grid(opt)
    return _respond("double-lane-change", t, _dlc_accel(s, opt.lead_in_m, opt, opt.speed_kph / 3.6), opt)


def single_lane_change_excitation(opt: ManoeuvreOptions = ManoeuvreOptions(duration_s=12.0)) -> Excitation:
    """One lane change to the left, then straight on (free sloshing)."""
    t, s = _grid(opt)
    a = _lane_change_accel(s, opt.lead_in_m, opt.change_m, opt.offset_m, opt.speed_kph / 3.6)
    return _respond("single-lane-change", t, a, opt)


def left_cornering_excitation(opt: ManoeuvreOptions = ManoeuvreOptions(duration_s=12.0),
                              ay_mps2: float = 2.0, ramp_s: float = 1.5, start_s: float = 1.0) -> Excitation:
    """Left turn: a_y ramps (half cosine) to ``ay_mps2`` in ``ramp_s`` and is held."""
    t, _ = _grid(opt)
    xi = np.clip((t - start_s) / ramp_s, 0.0, 1.0)
    a = ay_mps2 * 0.5 * (1.0 - np.cos(math.pi * xi))
    return _respond("left-cornering", t, a, replace(opt, peak_ay_mps2=None, ay_lag_Hz=5.0))


# --- truth -------------------------------------------------------------------------------------


def mismatched_dmtp(tank: EllipticalTank, fill: float, freq_scale: float = 1.03,
                    damping_scale: float = 1.5, base: DMTPParams | None = None) -> DMTPParams:
    """A DMTP whose natural frequencies are ``freq_scale`` times those of ``base`` (default:
    the geometry-based default, i.e. the observer's model) and whose dampings are
    ``damping_scale`` times (:func:`cosim.pendulum.defaults.scaled_params`)."""
    p = base or default_params("dmtp", tank, fill)
    assert isinstance(p, DMTPParams)
    out = scaled_params(p, freq_scale, damping_scale)
    assert isinstance(out, DMTPParams)
    return out


def damped_model_params(tank: EllipticalTank, fill: float, damping_ratio: float = 0.05) -> dict[str, dict]:
    """Observer ``model_params`` with the default geometry but modal damping ratio
    ``damping_ratio`` on every mode (``c = 2 zeta omega``; defaults have 1 %, too little for
    the large-amplitude sloshing of a CDLC)."""
    from cosim.pendulum.defaults import DEFAULT_DAMPING_RATIO

    s = damping_ratio / DEFAULT_DAMPING_RATIO
    d = default_params("dmtp", tank, fill)
    p = default_params("linear-sp", tank, fill)
    assert isinstance(d, DMTPParams)
    return {"dmtp": {"c1_1ps": d.c1_1ps * s, "c2_1ps": d.c2_1ps * s}, "linear-sp": {"c1_1ps": p.c1_1ps * s}}


@dataclass(frozen=True)
class TruthRun:
    """The truth along an excitation: states (n, S), loads (n, 3) [N, N, N m] (tank axes,
    about the tank centre), equivalent surface angle (n,) [rad]."""

    x: np.ndarray
    loads: np.ndarray
    surface_rad: np.ndarray


def simulate_truth(model: PendulumModel, exc: Excitation, nsub: int = 1) -> TruthRun:
    """Step the truth model from rest along ``exc`` (inputs linear within each step)."""
    n = exc.t_s.size
    X = np.empty((n, model.state_size))
    L = np.empty((n, 3))
    st = model.stepper()
    X[0] = st.x[0]
    L[0] = model.loads(X[0], exc.u[0])
    dt = exc.dt_s
    for k in range(1, n):
        L[k] = st.step(exc.u[k - 1], exc.u[k], dt, nsub)[0]
        X[k] = st.x[0]
    surf = np.array([model.surface_angle(X[k], exc.u[k]) for k in range(n)])
    return TruthRun(X, L, surf)


def truth_theta_sp(model: PendulumModel, truth: TruthRun, fusion: str = "conv22") -> np.ndarray:
    """The truth's SP angle [rad]: g2 of a DMTP truth (``fusion`` method), theta of an SP truth."""
    if model.kind == "dmtp":
        f = AngleFusion.for_dmtp(model.params, fusion)
        return np.array([f.fuse(a, b) for a, b in truth.x[:, :2]])
    return truth.x[:, 0].copy()


# --- sensing -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class MeasurementOptions:
    """Synthetic measurement noise and sensor model.

    Attributes:
        imu_ay_var, imu_rate_var: white-noise variances of the IMU channels
            [(m/s^2)^2, (rad/s)^2] (seed: 0.001 each).
        sensor_noise_deg: std of the float-board white noise [deg].
        sensor_range_deg: board range; beyond it the reading saturates and is flagged.
        smoother_pole_1ps: double pole of the Luenberger smoother [1/s]; None: no smoother.
        seed: RNG seed.
    """

    imu_ay_var: float = 1e-3
    imu_rate_var: float = 1e-3
    sensor_noise_deg: float = 0.3
    sensor_range_deg: float = 20.0
    smoother_pole_1ps: float | None = -5.0
    seed: int = 1


@dataclass(frozen=True)
class Measurements:
    """Per-sample measurements (n,): IMU, the (smoothed) float board, its flag, the raw board."""

    imu_ay_mps2: np.ndarray
    imu_roll_rate_radps: np.ndarray
    theta_surf_rad: np.ndarray
    sensor_ok: np.ndarray
    smoother: str
    theta_surf_raw_rad: np.ndarray | None = None


def make_measurements(exc: Excitation, truth: TruthRun, g_mps2: float,
                      opt: MeasurementOptions = MeasurementOptions()) -> Measurements:
    """IMU and float-board measurements of the truth (see the module docstring)."""
    rng = np.random.default_rng(opt.seed)
    n = exc.t_s.size
    f_y, rate = imu_of_kinematics(exc.u, g_mps2)
    ay_m = f_y + rng.normal(0.0, math.sqrt(opt.imu_ay_var), n) if opt.imu_ay_var > 0 else f_y
    rate_m = rate + rng.normal(0.0, math.sqrt(opt.imu_rate_var), n) if opt.imu_rate_var > 0 else rate
    rng_lim = math.radians(opt.sensor_range_deg)
    raw = truth.surface_rad + rng.normal(0.0, math.radians(opt.sensor_noise_deg), n) \
        if opt.sensor_noise_deg > 0 else truth.surface_rad.copy()
    ok = np.abs(raw) < rng_lim
    raw = np.clip(raw, -rng_lim, rng_lim)
    if opt.smoother_pole_1ps is None:
        return Measurements(ay_m, rate_m, raw, ok, "none", raw)
    p = opt.smoother_pole_1ps
    smoother = LuenbergerSmoother((p, p), exc.dt_s)
    # flagged samples are missing for the smoother (it propagates its model, rate held)
    smoothed = np.array([smoother.update(float(raw[k]) if ok[k] else math.nan)[0] for k in range(n)])
    return Measurements(ay_m, rate_m, smoothed, ok, f"cosim.sensing.smoother.LuenbergerSmoother({p:g}, {p:g})", raw)


# --- running observers ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ObserverRun:
    """Per-sample outputs of one observer: SP angle (n,), loads (n, 3), extras by name."""

    theta_sp_rad: np.ndarray
    loads: np.ndarray
    extra: dict[str, np.ndarray]


DEFAULT_OBSERVERS: dict[str, tuple[str, dict[str, Any]]] = {
    "open-loop-sp": ("open-loop-sp", {}),
    "open-loop-dmtp": ("open-loop-dmtp", {}),
    "ukf-dmtp-paper": ("ukf-dmtp-paper", {}),
    "ukf-dmtp-full": ("ukf-dmtp-full", {}),
}
"""Label -> (registered observer name, options): every observer with its default options."""


def run_observers(observers: Mapping[str, tuple[str, dict[str, Any]]], tank: EllipticalTank, fill: float,
                  exc: Excitation, meas: Measurements, model_params: dict | None = None) -> dict[str, ObserverRun]:
    """Run the observers side by side on the same inputs, one update per sample."""
    obs = {label: create(name, tank=tank, fill=fill, model_params=model_params, options=dict(opts))
           for label, (name, opts) in observers.items()}
    n = exc.t_s.size
    th = {k: np.empty(n) for k in obs}
    ld = {k: np.empty((n, 3)) for k in obs}
    ex: dict[str, dict[str, np.ndarray]] = {k: {} for k in obs}
    dt = exc.dt_s
    for k in range(n):
        inp = ObserverInputs(t_s=float(exc.t_s[k]), dt_s=dt, imu_ay_mps2=float(meas.imu_ay_mps2[k]),
                             imu_roll_rate_radps=float(meas.imu_roll_rate_radps[k]),
                             theta_surf_rad=float(meas.theta_surf_rad[k]), sensor_ok=bool(meas.sensor_ok[k]),
                             theta_surf_raw_rad=None if meas.theta_surf_raw_rad is None
                             else float(meas.theta_surf_raw_rad[k]))
        for label, o in obs.items():
            e = o.update(inp)
            th[label][k] = e.theta_sp_rad
            ld[label][k] = e.loads
            for name, v in e.extra.items():
                ex[label].setdefault(name, np.full(n, np.nan))[k] = v
    return {k: ObserverRun(th[k], ld[k], ex[k]) for k in obs}


@dataclass
class Evaluation:
    """Result of :func:`evaluate`: metrics per observer (JSON-ready) and the time series."""

    metrics: dict[str, Any]
    truth: TruthRun
    truth_theta_sp_rad: np.ndarray
    runs: dict[str, ObserverRun]
    measurements: Measurements
    excitation: Excitation
    curves: dict[str, np.ndarray] = field(default_factory=dict)


def evaluate(exc: Excitation, truth_model: PendulumModel, tank: EllipticalTank, fill: float,
             observers: Mapping[str, tuple[str, dict[str, Any]]] = DEFAULT_OBSERVERS,
             model_params: dict | None = None, meas_opt: MeasurementOptions = MeasurementOptions(),
             truth_nsub: int = 1, truth_fusion: str = "conv22", metrics_path: str | Path | None = None
             ) -> Evaluation:
    """The whole offline evaluation (module docstring); writes ``metrics_path`` (JSON) if given.

    Mx errors are about the tank centre (tank axes), against the truth model's own loads.
    """
    truth = simulate_truth(truth_model, exc, truth_nsub)
    meas = make_measurements(exc, truth, tank.g_mps2, meas_opt)
    runs = run_observers(observers, tank, fill, exc, meas, model_params)
    th_true = truth_theta_sp(truth_model, truth, truth_fusion)
    per = {k: observer_metrics(r.theta_sp_rad, r.loads, th_true, truth.loads) for k, r in runs.items()}
    per = with_ratios(per, tuple(k for k in ("open-loop-sp", "open-loop-dmtp") if k in per))
    floor = None
    if truth_model.kind == "dmtp":
        floor = _sp_formula_floor(truth_model, truth, exc, tank, fill, model_params or {}, truth_fusion)
    curves = {k: running_mean_abs_error(r.loads[:, 2], truth.loads[:, 2]) for k, r in runs.items()}
    flagged = float(np.mean(~meas.sensor_ok))
    metrics = {
        "excitation": exc.name, "duration_s": float(exc.t_s[-1]), "dt_s": exc.dt_s,
        "truth_kind": truth_model.kind, "truth_params": truth_model.params.as_dict(),
        "Mx_about": "tank centre, tank axes",
        "truth_peak_abs_Mx_Nm": float(np.max(np.abs(truth.loads[:, 2]))),
        "truth_peak_abs_surface_deg": float(np.degrees(np.max(np.abs(truth.surface_rad)))),
        "sensor_flagged_fraction": flagged, "smoother": meas.smoother,
        "measurement_options": asdict(meas_opt),
        "observers": {k: {"type": observers[k][0], "options": observers[k][1], **per[k]} for k in runs},
        "sp_formula_floor": floor,
    }
    if metrics_path is not None:
        write_metrics(metrics_path, metrics)
    return Evaluation(metrics, truth, th_true, runs, meas, exc, curves)


def _sp_formula_floor(truth_model: PendulumModel, truth: TruthRun, exc: Excitation, tank: EllipticalTank,
                      fill: float, model_params: dict, fusion: str) -> dict[str, float]:
    """Errors of the SP force formula fed with the *truth's* fused angle and rate and the true
    inputs: what remains when theta_sp is known exactly. A reference, not a bound: the SP
    formula is not the truth's load model, so an estimate off that angle can give lower load
    errors (both UKFs do on the mismatched-DMTP CDLC, with the fixed mass of the default DMTP
    placed for exact statics: 1080-1192 N m against 1934)."""
    from cosim.observers.metrics import load_errors

    sp = SPLoads(tank, fill, model_params_for("linear-sp", tank, fill, model_params))
    f = AngleFusion.for_dmtp(truth_model.params, fusion)
    loads = np.array([sp.loads(f.fuse(x[0], x[1]), fused_rate(f, x), exc.u[k]) for k, x in enumerate(truth.x)])
    return load_errors(loads, truth.loads)


def write_metrics(path: str | Path, metrics: Mapping[str, Any]) -> None:
    """Write metrics as JSON (non-finite numbers as null)."""

    def clean(v: Any) -> Any:
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, (float, np.floating)):
            return float(v) if math.isfinite(v) else None
        if isinstance(v, np.integer):
            return int(v)
        return v

    Path(path).write_text(json.dumps(clean(metrics), indent=2, sort_keys=True) + "\n")


# --- the seed's Fig. 12: fusion methods -----------------------------------------------------------


def fusion_comparison(runs: Mapping[str, tuple[Excitation, np.ndarray]], tank: EllipticalTank, fill: float,
                      model_params: dict | None = None, methods: tuple[str, ...] = FUSION_METHODS,
                      nsub: int = 1) -> dict[str, dict[str, dict[str, float]]]:
    """Time-averaged load errors of each DMTP -> SP fusion method (seed Fig. 12d-f).

    For each run (excitation, truth loads (n, 3) from the fluid backend), the observer's DMTP
    is driven open loop by the true kinematics, its angles fused by each method (g2) and put,
    with the fused rate, into the SP force formula; ``open-loop-sp`` is the linearised SP
    driven the same way. Returns ``{run: {method or "open-loop-sp": {Fy_N, Fz_N, Mx_Nm}}}``.
    """
    from cosim.observers.metrics import load_errors

    mp = model_params or {}
    dmtp = make_model("dmtp", tank, fill, model_params_for("dmtp", tank, fill, mp))
    lsp = make_model("linear-sp", tank, fill, model_params_for("linear-sp", tank, fill, mp))
    assert isinstance(dmtp, PendulumModel) and isinstance(lsp, PendulumModel)
    sp = SPLoads(tank, fill, lsp.params)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for name, (exc, truth_loads) in runs.items():
        td = simulate_truth(dmtp, exc, nsub)
        ts = simulate_truth(lsp, exc, nsub)
        res: dict[str, dict[str, float]] = {}
        for m in methods:
            f = AngleFusion.for_dmtp(dmtp.params, m)
            loads = np.array([sp.loads(f.fuse(x[0], x[1]), fused_rate(f, x), exc.u[k])
                              for k, x in enumerate(td.x)])
            res[m] = load_errors(loads, truth_loads)
        res["open-loop-sp"] = load_errors(ts.loads, truth_loads)
        res["open-loop-dmtp-own-loads"] = load_errors(td.loads, truth_loads)
        out[name] = res
    return out
