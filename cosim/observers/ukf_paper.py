"""``ukf-dmtp-paper``: the seed's observer, eqs. (17)-(51), with the DESIGN section 4 fixes.

State: the linearised-SP angle theta alone (one-dimensional). The DMTP sits inside the
process model (32):

    theta_k = g2( DMTP_step( g1(theta_{k-1} + w_k, theta10_{k-1}, theta20_{k-1}),
                             rates_{k-1}, v_{k-1} -> v_k ) )

with g1 the decomposition (29) (closest DMTP angles to the previous ones, eqs. 24-28),
g2 the fusion (30) and the DMTP rates carried from the previous step (they are not part of
the filter state, so the measurement never corrects them directly: the paper's choice).

UKF (33)-(51), :class:`cosim.observers.ukf.UKF` with the seed's sigma points and the corrected
weights:

- prediction: joint variable z = [theta, w] (N = 2), mean [theta_hat, 0], covariance
  diag(P_hat, Q) (33-34); 2N + 1 = 5 sigma points (35-36) through (32) (38); prior mean and
  covariance (39-40) with weights kappa/(N+kappa), 1/(2(N+kappa)) (41, corrected);
- correction: z = [theta, n], covariance diag(P_prior, R) (42-44); observation (45)
  ``y = theta / K + n`` where y is the float-board reading theta_surf and K the constant of
  eq. (17) ``theta = K theta_surf`` (the seed writes (45) with the same letter K; read with
  (17) it is the reciprocal); (46)-(51) by the filter's update. (45) is linear, so the
  augmented n is the same as an additive R.

The filter's two-element state is exactly the joint variable: its second slot is w during
the prediction and n during the correction (its prior variance is set to R by the "process
noise" ``Q = diag(0, R)`` of the filter).

With a convex fusion and the compiled kernels an update is one compiled call
(``paper_ukf_step`` in ``_filters.c``, the DMTP and linear-SP kernels passed by address); the
Python update is its reference (tested to 1e-9; in the CDLC they agree to ~5e-16).

The nominal DMTP after each step: the alpha-weighted mean of the 5 propagated DMTP sigma
states, with its angles projected (g1) onto the posterior theta. Flagged or missing sensor
samples: prediction only; and (our addition, not in the seed) readings within
``holdoff_s`` = 1 s after a flagged one are not used either, because the smoother has only
extrapolated across the gap and needs ~1 s to re-converge (:class:`SensorGate`; -10 % Mx
error on the CDLC).

Tuned defaults (the raw board reading of the one-way OpenFOAM truth runs of SLC, DLC, left
cornering and a step steer, ``data/truth``; not the CDLC): ``Q = 1e-5`` rad^2 per 10 ms
update, ``R = 4e-3`` rad^2 (R absorbs what the board sees beyond the DMTP's fused angle, mostly
the liquid's second mode: the raw board noise is only ~2e-6 rad^2); ``kappa = 1`` (N = 2:
Julier's 3 - N); K physical (0.885 at 50 % with the pulley's board; the seed's calibration on
the DMTP gives 1.114). Against that CFD it still loses to the open-loop SP (Mx error 1.03-2.4x).

Options (:class:`PaperUKFOptions`): ``Q`` [rad^2 per update], ``R`` [rad^2], ``kappa``,
``P0`` [rad^2], ``K`` (None: calibrated from a free-sloshing run, :func:`calibrate_K`),
``fusion``, ``imu``, ``nsub``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.common.errors import check_range
from cosim.common.state import Stateful
from cosim.contract import SensorContext
from cosim.observers.base import Estimate, ObserverInputs, model_params_for, parse_options, register
from cosim.observers.compiled import clib, dp
from cosim.observers.dmtp_angles import check_K, fuse_many, fused_rate, resolve_K
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.observers.readings import READINGS, SensorGate, checked_dt
from cosim.observers.sp_loads import SPLoads
from cosim.observers.ukf import UKF, sigma_points
from cosim.pendulum import FUSION_METHODS, AngleFusion, PendulumModel, make_model
from cosim.pendulum.fusion import decompose_many
from cosim.physics.tank import EllipticalTank


@dataclass(frozen=True)
class PaperUKFOptions:
    """Options of ``ukf-dmtp-paper`` (units: rad^2 for variances).

    Attributes:
        Q: variance of the process noise w on theta per update (34).
        R: variance of the observation noise n (43), for the smoothed float-board reading.
        kappa: sigma-point spread (36), N + kappa > 0.
        P0: initial variance of theta.
        K: eq. (17) constant: a number, ``physical`` (1 / the first mode's board-span slope,
            linear theory) or ``calibrated`` (the seed's way: least squares over a
            free-sloshing run of the observer's own DMTP, :func:`calibrate_K`).
        fusion: g2 / g1 method: ``cg``, ``conv21``, ``conv22`` (the seed's choice).
        holdoff_s: float-board readings not used for this long after a flagged one [s]
            (:class:`cosim.observers.base.SensorGate`); 0: only flagged samples are skipped.
        reading: ``raw`` (the board's reading) or ``smoothed`` (the sensing chain's Luenberger
            output, the seed's choice: its lag and its drift across saturation gaps are not
            modelled here).
        imu: IMU conditioning options; nsub: RK4 sub-steps per update.

    The seed's observer as published: ``K: calibrated, reading: smoothed, holdoff_s: 0``.
    """

    Q: float = 1e-5
    R: float = 4e-3
    kappa: float = 1.0
    P0: float = 1e-4
    K: float | str = "physical"
    fusion: str = "conv22"
    holdoff_s: float = 0.0
    reading: str = "raw"
    imu: dict[str, Any] = field(default_factory=dict)
    nsub: int = 1

    def __post_init__(self) -> None:
        check_range("holdoff_s", self.holdoff_s, ge=0.0, unit="s")
        if self.reading not in READINGS:
            raise ValueError(f"reading: got {self.reading!r}; allowed: {list(READINGS)}")
        check_range("Q", self.Q, gt=0.0, unit="rad^2")
        check_range("R", self.R, gt=0.0, unit="rad^2")
        check_range("P0", self.P0, gt=0.0, unit="rad^2")
        check_range("nsub", self.nsub, ge=1, le=1000)
        object.__setattr__(self, "K", check_K(self.K))
        if self.fusion not in FUSION_METHODS:
            raise ValueError(f"fusion: got {self.fusion!r}; allowed: {list(FUSION_METHODS)}")


@register("ukf-dmtp-paper")
class PaperUKF(Stateful):
    """The seed's UKF: 1-D SP-angle state, DMTP inside the process model, eqs. (17)-(51)."""

    name = "ukf-dmtp-paper"
    N = 2  # joint dimension of [theta, w] and [theta, n]
    OPTIONS = PaperUKFOptions
    STATE = ("track", "gate", "ukf", "theta", "P", "x", "innovation", "_stepper")
    BUFFERS = ("x",)  # the compiled step's nominal DMTP state

    def __init__(self, *, tank: EllipticalTank, fill: float, model_params: dict, options: dict,
                 sensor: SensorContext) -> None:
        self.opt: PaperUKFOptions = parse_options(f"observer.{self.name}", PaperUKFOptions, options)
        imu = parse_options(f"observer.{self.name}.imu", ImuOptions, self.opt.imu)
        model = make_model("dmtp", tank, fill, model_params_for("dmtp", tank, fill, model_params))
        assert isinstance(model, PendulumModel)
        self.model = model
        self.fusion = AngleFusion.for_dmtp(model.params, self.opt.fusion)
        self.K = resolve_K(self.opt.K, model, self.fusion, tank, fill, sensor)
        self.sp = SPLoads(tank, fill, model_params_for("linear-sp", tank, fill, model_params))
        self.track = InputTrack(imu, tank.g_mps2)
        self.gate = SensorGate(self.opt.holdoff_s, raw=self.opt.reading == "raw")
        self.points = sigma_points(self.N, self.opt.kappa)
        self._stepper = model.stepper(n=2 * self.N + 1)
        self.ukf = UKF(self.points, self._fx_batch, self._hx)
        self._R0 = np.zeros((1, 1))
        self.ukf.Q = np.diag([0.0, self.opt.R])  # prior of the n slot (43), the same at every update
        self.x = np.zeros(4)
        self._compiled = self._compiled_step()
        self.reset()

    def _compiled_step(self) -> tuple[Any, ...] | None:
        """The arguments of ``paper_ukf_step`` (``_filters.c``: one call per update) when the
        filter, both kernels and the fusion allow it (convex fusions, compiled kernels), else
        None (the Python update below, its reference: tested to 1e-9)."""
        lib, ukf, st = clib(), self.ukf, self._stepper
        models = ukf.model_pointers(st, self.sp.stepper)
        if lib is None or models is None or self.fusion.method == "cg":
            return None
        self._c = np.array([self.fusion.k_conv, self.N + self.opt.kappa, self.opt.Q, self.K, 0.0, self.opt.nsub])
        self._state, self._out = np.zeros(3), np.zeros(4)
        self._u0, self._u1 = np.zeros(5), np.zeros(5)
        ptr = {k: v.ctypes.data_as(dp) for k, v in (("c", self._c), ("state", self._state), ("out", self._out),
                                                     ("u0", self._u0), ("u1", self._u1))}
        head = (ptr["c"], *models, ptr["u0"], ptr["u1"])
        tail = (ptr["state"], self.x.ctypes.data_as(dp), st.x.ctypes.data_as(dp), *ukf.buffer_pointers(), ptr["out"])
        return lib.paper_ukf_step, head, tail

    def reset(self) -> None:
        self.track.reset()
        self.gate.reset()
        self.theta = 0.0          # posterior theta_hat [rad]
        self.P = self.opt.P0      # posterior variance [rad^2]
        self.x[...] = self.model.rest_state()  # nominal DMTP state (theta10, theta20, rates)
        self._stepper.reset(self.model.rest_state())  # the sigma points' memory damping forgets
        self.innovation = 0.0

    # --- the process model (32), batched over the sigma points -----------------------------
    def _fx_batch(self, Z: np.ndarray, dt: float) -> np.ndarray:
        X = self._stepper.x
        # g1, eq. (29)
        X[:, 0], X[:, 1] = decompose_many(self.fusion, Z[:, 0] + Z[:, 1], float(self.x[0]), float(self.x[1]))
        X[:, 2:] = self.x[2:]
        assert self.track.u_prev is not None  # the UKF predicts only once a step is due
        self._stepper.step(self.track.u_prev, self.track.u, dt, self.opt.nsub, with_loads=False)  # (31)
        out = np.zeros_like(Z)
        out[:, 0] = fuse_many(self.fusion, X[:, 0], X[:, 1])  # g2, (30)
        return out

    def _hx(self, Z: np.ndarray) -> np.ndarray:
        return (Z[:, 0] / self.K + Z[:, 1])[:, None]  # (45): y = theta / K + n

    def update(self, inp: ObserverInputs) -> Estimate:
        y = self.gate.reading(inp)
        if self._compiled is not None:
            return self._update_compiled(inp, y)
        if self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s):
            dt = checked_dt(inp, f"observer.{self.name}")
            ukf = self.ukf
            x, P = ukf.x, ukf.P                               # (34), in the filter's own buffers
            x[0], x[1] = self.theta, 0.0
            P[0, 0], P[0, 1], P[1, 0], P[1, 1] = self.P, 0.0, 0.0, self.opt.Q
            ukf.predict(dt)                                   # (35)-(41)
            Xm = self.ukf.Wm @ self._stepper.x                # nominal DMTP: mean of the sigma states
            if y is None:
                self.innovation = 0.0
            else:
                ukf.update(np.array([y]), self._R0)          # (42)-(51)
                self.innovation = float(ukf.y[0])
            self.theta = float(ukf.x[0])
            self.P = float(ukf.P[0, 0])
            self.x[...] = Xm
            self.x[0], self.x[1] = self.fusion.decompose(self.theta, float(Xm[0]), float(Xm[1]))  # g1
        dth = fused_rate(self.fusion, self.x)
        return self._estimate(dth, self.sp.loads(self.theta, dth, self.track.u), y is not None)

    def _update_compiled(self, inp: ObserverInputs, y: float | None) -> Estimate:
        """:meth:`update` as one call of ``paper_ukf_step`` (``_filters.c``)."""
        stepped = self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s)
        track = self.track
        if stepped:
            self._c[4] = checked_dt(inp, f"observer.{self.name}")
            self._u0[...] = track.u_prev
        self._u1[...] = track.u
        self._state[...] = (self.theta, self.P, self.innovation)
        fn, head, tail = self._compiled  # type: ignore[misc]
        status = fn(*head, int(stepped), math.nan if y is None else y, *tail)
        if status:
            self.ukf.raise_status(status)
        self.theta, self.P, self.innovation = self._state.tolist()
        dth, fy, fz, mx = self._out.tolist()
        return self._estimate(dth, (fy, fz, mx), y is not None)

    def _estimate(self, dth: float, loads: tuple[float, float, float], used: bool) -> Estimate:
        x0, x1 = self.x[:2].tolist()
        extra = {"theta1_rad": x0, "theta2_rad": x1, "theta_rate_radps": dth, "P": self.P,
                 "innovation_rad": self.innovation, "K": self.K, "sensor_used": 1.0 if used else 0.0}
        return Estimate(self.theta, loads, extra)
