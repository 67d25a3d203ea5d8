"""``slosh-cosim observe``: replay a truth file through the sensing chain and observers, score them.

A truth file (:mod:`cosim.observe.truth`) holds what a liquid did (CFD loads, free-surface polylines)
under known tank motion. The replay:

1. IMU: the trailer's lateral specific force at the tank and its roll rate, from the truth's
   kinematics ``u`` (:func:`cosim.observers.imu.imu_of_kinematics`), plus white noise of variance
   ``imu_noise_variance`` (seed: 0.001), at the truth's sample rate.
2. Sensing at the truth's surface rate: each CFD polyline rendered to an image and read by
   the image pipeline and the float board (``use_images``, default), or its ideal board
   reading (``use_images: false``).
3. Every observer on the same inputs (the scenario ``observer:`` section's shape), one update
   per truth sample. Steps 1-3 are the co-simulation's own
   :class:`cosim.run.observation.ObservationChain`, fed with the truth's surfaces.
4. Scores per observer (seed Fig. 16g time-averaged absolute errors, final values): Mx about
   the tank centre, Mx about the trailer roll centre (``Mx - d Fy`` with the roll centre
   ``d`` below the tank centre), Fy; ratios of the Mx errors to each open-loop baseline run
   alongside; the fraction of sensor samples the observer used; the largest one-sample change of
   Mx against the truth's own. The sensing chain's saturated and rejected fractions and its
   image-vs-ideal error are reported too, with a warning when the board saturates more than
   :data:`SATURATION_WARN` of the time.

Outputs in ``out``: ``observe.json`` (inputs, versions, metrics), ``observe.npz`` (time
series: truth and every observer's loads), ``observe.png``.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cosim.analysis.metrics import SATURATION_WARN
from cosim.common.errors import SloshCosimError
from cosim.config.signals import BASELINES
from cosim.contract import Capability
from cosim.observe.truth import Truth

if TYPE_CHECKING:
    from cosim.config.scenario import Scenario

DEFAULT_OBSERVERS = ("open-loop-sp", "open-loop-dmtp", "open-loop-modal", "ukf-dmtp-paper", "ukf-dmtp-full",
                     "modal-kf")


def default_roll_centre_depth_m() -> float:
    """Tank centre height above the trailer roll centre [m] of the builtin vehicle FMU."""
    from cosim.fmu.variables import TRACTOR_SEMITRAILER

    start = {v.name: v.start for v in TRACTOR_SEMITRAILER}
    centre, roll_centre = start["tank_centre_height_m"], start["trailer_roll_centre_height_m"]
    assert centre is not None and roll_centre is not None  # parameters of the builtin FMU
    return float(centre) - float(roll_centre)


class ObserveError(SloshCosimError):
    """Observer or sensing settings of a replay that a run would refuse (the message names the
    field and the allowed values)."""


@dataclass
class ObserveOptions:
    """How a truth file is replayed.

    Attributes:
        observers: the ``observer.run`` list (``[{name, label?, options?, model_params?}]``).
        model_params: shared model parameters by kind (``observer.model_params``).
        sensing: :class:`cosim.sensing.config.SensingConfig` fields (rate_Hz is the truth's
            surface rate and may not be given).
        imu_noise_variance: variance of the IMU noise [(m/s^2)^2 and (rad/s)^2].
        seed: seed of the noise generator.
        roll_centre_depth_m: roll centre below the tank centre [m]; None: the truth's
            ``roll_centre_depth_m`` attribute or the builtin FMU's value.
        plot: write ``observe.png``.
        progress: called as ``progress(done, total)``.
    """

    observers: list[dict[str, Any]] = field(default_factory=lambda: [{"name": n} for n in DEFAULT_OBSERVERS])
    model_params: dict[str, dict[str, float]] = field(default_factory=dict)
    sensing: dict[str, Any] = field(default_factory=lambda: {"use_images": True})
    imu_noise_variance: float = 0.001
    seed: int = 1
    roll_centre_depth_m: float | None = None
    plot: bool = True
    progress: Callable[[int, int], None] | None = None


@dataclass
class ObserveResult:
    """Scores and series of one replay."""

    metrics: dict[str, Any]
    series: dict[str, np.ndarray]
    warnings: list[str]


class _TruthSurfaces:
    """The truth's free surface as the fluid the observation chain reads (it only reads)."""

    name = "truth"
    capabilities: frozenset[str] = frozenset({Capability.SURFACE})

    def __init__(self, truth: Truth) -> None:
        t0 = float(truth.t_s[0])
        self.by_step = {round((float(t) - t0) * truth.rate_Hz): s for t, s in truth.surfaces()}
        self.k = 0

    def surface(self) -> Any:
        return self.by_step[self.k]

    def truth_model(self) -> None:
        """A CFD's liquid is no pendulum."""
        return None


def replay(truth: Truth, opt: ObserveOptions) -> ObserveResult:
    """Run the sensing chain and the observers over ``truth`` (module docstring): the same
    :class:`cosim.run.observation.ObservationChain` a co-simulation runs, one macro step per truth
    sample, the truth's surfaces as the fluid's."""
    from cosim.observers.imu import imu_of_kinematics
    from cosim.run.observation import ObservationChain

    tank, fill, rate, n = truth.tank, truth.fill, truth.rate_Hz, truth.t_s.size
    sc = _replay_scenario(truth, opt)
    surfaces = _TruthSurfaces(truth)
    chain = ObservationChain(sc, tank, fill, surfaces)  # type: ignore[arg-type]
    assert chain.sensing is not None
    f_y, rate_x = imu_of_kinematics(truth.u, tank.g_mps2)
    est = {lab: np.full((n, 4), np.nan) for lab in chain.observers}
    sensor = np.full((n, 4), np.nan)  # ideal, measured, smoothed, clean
    flags = {"saturated": 0, "rejected": 0, "samples": 0}
    for k in range(n):
        surfaces.k = k
        chain.update(k / rate, k, {"tank_specific_force_y_mps2": float(f_y[k]),
                                          "trailer_roll_rate_radps": float(rate_x[k])})
        if k % chain.sense_every == 0 and chain.reading is not None:
            r = chain.reading
            flags["samples"] += 1
            flags["saturated"] += int(r.saturated)
            flags["rejected"] += int(not r.quality_ok)
            sensor[k] = (r.theta_surf_true_rad, r.theta_surf_measured_rad, r.theta_surf_smoothed_rad,
                         float(r.quality_ok and not r.saturated))
        for lab, e in chain.estimates.items():
            est[lab][k] = e
        if opt.progress is not None and (k % 250 == 0 or k == n - 1):
            opt.progress(k + 1, n)
    failures = {lab: f"t = {t:.3f} s: {err}" for lab, (t, err) in chain.failures.items()}
    d_rc = opt.roll_centre_depth_m
    if d_rc is None:
        d_rc = float(truth.attrs.get("roll_centre_depth_m", default_roll_centre_depth_m()))
    m = _observer_errors(truth, est, failures, chain.observed_fractions(), d_rc)
    _add_ratios(m, {lab: ob.name for lab, ob in chain.observers.items()})
    ok_rows = np.isfinite(sensor[:, 1]) & np.isfinite(sensor[:, 0]) & (sensor[:, 3] > 0.5)  # clean samples only
    nsamp = max(flags["samples"], 1)
    sens = {"samples": flags["samples"], "saturated_fraction": flags["saturated"] / nsamp,
            "rejected_fraction": flags["rejected"] / nsamp,
            "observed_fraction": float(np.nansum(sensor[:, 3]) / nsamp),
            "board_length_m": chain.sensing.board_length_m,
            "board_error_rms_deg": float(np.degrees(np.sqrt(np.mean((sensor[ok_rows, 1] - sensor[ok_rows, 0]) ** 2))))
            if ok_rows.any() else math.nan}
    warnings = []
    if sens["saturated_fraction"] > SATURATION_WARN:
        warnings.append(f"the float board was saturated {100 * sens['saturated_fraction']:.0f} % of the time "
                        f"(+-{math.degrees(chain.sensing.config.board_range_rad):.0f} deg): the observers ran on "
                        "their models alone then")
    for lab, why in failures.items():
        warnings.append(f"observer {lab} failed at {why}")
    metrics = {"truth": truth.name, "n_samples": n, "duration_s": float(truth.t_s[-1] - truth.t_s[0]),
               "truth_max_step_Mx_Nm": float(np.max(np.abs(np.diff(truth.loads[:, 2])))), "roll_centre_depth_m": d_rc,
               "truth_mean_abs_Mx_Nm": float(np.mean(np.abs(truth.loads[:, 2]))),
               "sensing": sens, "observers": m}
    series = {"t_s": truth.t_s, "truth_loads": truth.loads, "sensor": sensor,
              **{f"obs_{lab}": E for lab, E in est.items()}}
    return ObserveResult(metrics, series, warnings)


def _replay_scenario(truth: Truth, opt: ObserveOptions) -> Scenario:
    """The scenario whose observation chain replays ``truth``: its tank, one macro step per
    truth sample, the board read at the truth's surface rate."""
    from pydantic import ValidationError

    from cosim.common.errors import ParameterError
    from cosim.config.scenario import Scenario, validation_messages
    from cosim.contract import whole_steps

    tank, rate, srate = truth.tank, truth.rate_Hz, truth.surface_rate_Hz
    if "rate_Hz" in opt.sensing:
        raise ParameterError("sensing.rate_Hz", opt.sensing["rate_Hz"], "not given: the truth's surface rate is used")
    on_grid = np.allclose(truth.surface_t_s * srate, np.round(truth.surface_t_s * srate))
    if whole_steps(1.0 / rate, 1.0 / srate) is None or not on_grid:
        raise ParameterError("truth surface/t_s", srate, f"surfaces on a grid that divides the sample rate {rate:g} Hz")
    try:
        return Scenario.model_validate({
            "name": f"observe-{truth.name}", "stop_time_s": (truth.t_s.size - 1) / rate, "seed": opt.seed,
            "tank": {"a_m": tank.a_m, "b_m": tank.b_m, "length_m": tank.length_m, "fill": truth.fill,
                     "liquid": {"density_kgpm3": tank.rho_kgpm3}},
            "coupling": {"macro_step_s": 1.0 / rate},
            "sensing": {**opt.sensing, "rate_Hz": srate},
            "observer": {"rate_Hz": rate, "imu_noise_variance": opt.imu_noise_variance,
                         "model_params": opt.model_params, "run": opt.observers}})
    except ValidationError as exc:
        raise ObserveError("observer / sensing settings: " + "; ".join(validation_messages(exc))) from None


def _observer_errors(truth: Truth, est: dict[str, np.ndarray], failures: dict[str, str], used: dict[str, float],
                     d_rc: float) -> dict[str, Any]:
    """Each observer's time-averaged errors against the truth's loads (``est[label]``: n x 4,
    angle [rad], Fy [N], Fz [N], Mx [N m]); Mx also about the roll centre ``d_rc`` [m] below the
    tank centre."""
    from cosim.observers.metrics import time_averaged_error

    truth_mx_rc = truth.loads[:, 2] - d_rc * truth.loads[:, 0]
    m: dict[str, Any] = {}
    for lab, E in est.items():
        if lab in failures:
            m[lab] = {"failed": failures[lab]}
            continue
        m[lab] = {
            "Mx_error_Nm": time_averaged_error(E[:, 3], truth.loads[:, 2]),
            "Mx_rollcentre_error_Nm": time_averaged_error(E[:, 3] - d_rc * E[:, 1], truth_mx_rc),
            "Fy_error_N": time_averaged_error(E[:, 1], truth.loads[:, 0]),
            "Fz_error_N": time_averaged_error(E[:, 2], truth.loads[:, 1]),
            "observed_fraction": used[lab],
            "max_step_Mx_Nm": float(np.max(np.abs(np.diff(E[:, 3])))),
        }
    return m


def _add_ratios(m: dict[str, Any], kinds: dict[str, str]) -> None:
    """Each observer's Mx error ratios to the first observer of every baseline kind
    (``kinds``: label -> registered name; failed observers get none)."""
    for base in BASELINES:
        for lab in [b for b in m if b == base or kinds[b] == base][:1]:
            ref = m[lab]
            if "failed" in ref:
                continue
            for other in m.values():
                if "failed" in other:
                    continue
                for key in ("Mx_error_Nm", "Mx_rollcentre_error_Nm"):
                    name = key.replace("_error_Nm", "")
                    other[f"{name}_ratio_to_{base}"] = other[key] / ref[key] if ref[key] > 0 else math.nan


def write_outputs(res: ObserveResult, out: Path, inputs: dict[str, Any], plot: bool = True) -> None:
    """``observe.json``, ``observe.npz`` and (``plot``) ``observe.png`` in ``out``."""
    import io

    from cosim.run.record import versions, write_atomic, write_json

    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "observe.json", {"inputs": inputs, "versions": versions(), "warnings": res.warnings,
                                      "metrics": res.metrics})
    buf = io.BytesIO()
    np.savez_compressed(buf, **res.series)  # type: ignore[arg-type]  # numpy's stub
    write_atomic(out / "observe.npz", buf.getvalue())
    if plot:
        _plot(res, out / "observe.png")


def _plot(res: ObserveResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = res.series
    t, truth = s["t_s"], s["truth_loads"]
    labels = [k[len("obs_"):] for k in s if k.startswith("obs_")]
    fig, ax = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    ax[0].plot(t, truth[:, 2] / 1e3, "k", lw=1.6, label="truth (CFD)")
    for lab in labels:
        ax[0].plot(t, s[f"obs_{lab}"][:, 3] / 1e3, lw=0.9, label=lab)
        e = np.abs(s[f"obs_{lab}"][:, 3] - truth[:, 2])
        ax[1].plot(t, np.cumsum(np.nan_to_num(e)) / np.arange(1, e.size + 1) / 1e3, lw=1.0, label=lab)
    ax[0].set_ylabel("Mx about tank centre [kN m]")
    ax[0].legend(fontsize=7, ncol=4)
    ax[1].set_ylabel("time-averaged |Mx error| [kN m]")
    sen = s["sensor"]
    ok = np.isfinite(sen[:, 0])
    ax[2].plot(t[ok], np.degrees(sen[ok, 0]), "k", lw=1.2, label="ideal board reading")
    ax[2].plot(t[ok], np.degrees(sen[ok, 1]), lw=0.8, label="board reading (chain)")
    ax[2].plot(t[ok], np.degrees(sen[ok, 2]), lw=0.8, label="smoothed")
    bad = ok & (sen[:, 3] < 0.5)
    ax[2].plot(t[bad], np.degrees(sen[bad, 1]), "rx", ms=3, label="flagged")
    ax[2].set_ylabel("board angle [deg]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize=7, ncol=4)
    fig.suptitle(f"observers against {res.metrics['truth']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def progress_bar(name: str) -> Callable[[int, int], None]:
    """A stderr progress line for :attr:`ObserveOptions.progress`."""
    t0 = time.perf_counter()

    def show(done: int, total: int) -> None:
        frac = done / total
        sys.stderr.write(f"\r{name} [{'#' * int(30 * frac):<30s}] {done}/{total} samples  "
                         f"{time.perf_counter() - t0:5.1f} s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
