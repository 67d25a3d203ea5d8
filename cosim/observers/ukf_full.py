"""``ukf-dmtp-full``: our improvement: the UKF state is the whole DMTP state.

State ``x = [theta1, theta2, theta1', theta2']`` (tank axes; rad, rad/s), so the
measurement corrects the angles *and* the rates, and the phase error of a mismatched model
(seed Fig. 9b) is removed at its source instead of only being pulled back in angle. The
default measurement is the raw board reading. With ``reading: smoothed`` the state also
carries the two states ``(s, s')`` of the sensing chain's Luenberger smoother
(:class:`cosim.sensing.smoother.LuenbergerSmoother`, poles of the chain), because the
smoothed reading lags the surface by ~12 deg and overshoots it by ~15 % at the first sloshing
mode (0.49 Hz): modelled, the lag costs nothing.

- process: the DMTP itself, RK4 from the previous update to this one with the conditioned
  IMU inputs going linearly from u_{k-1} to u_k; the 2N + 1 sigma points in one batched C
  call. Additive process noise: white angular-acceleration noise of intensity ``q[j]``
  [rad^2/s^3] on each degree of freedom, discretised as
  ``Q_j = q_j [[dt^3/3, dt^2/2], [dt^2/2, dt]]`` on the (angle_j, rate_j) pair.
  Smoother states: exactly the chain's discrete update at each sensor sample,
  ``s_k = Ad s_{k-1} + Bd y_k`` with ``y_k = h_raw(x_k)`` when the chain took the sample
  (``sensor_ok``), ``s_k = Ap s_{k-1}`` (model propagation, rate held) when it was flagged,
  unchanged between sensor samples; the raw board noise enters through Bd
  (``Q_s = Bd Bd^T sensor_var``).
- measurement: the raw reading ``y = h_raw(x)`` (default), the smoothed reading ``y = s``
  (smoother modelled) or ``y = h_raw(x)`` against the smoothed reading (``smoother_poles:
  null``), additive R. The raw board map ``h_raw``:
  ``measurement = "fusion"`` (the issue's map): ``g2(theta1, theta2) / K`` (eqs. 30 and 17,
  K as in the paper observer); ``"surface"``: the DMTP's own equivalent surface angle
  (mass-weighted track-normal / rod angles; what a DMTP surrogate backend reports), no K.
- sigma points and weights: the seed's (36), (41 corrected), N = 4 (6 with the smoother),
  kappa configurable (default 1: all weights positive).
- output: theta_sp = g2(theta1, theta2), its rate from the fused rates, loads by the SP
  force formula.

Tuned defaults: raw reading (default), on the one-way OpenFOAM truth runs of SLC, DLC, left
cornering and a step steer (``data/truth``; not the CDLC): ``q = (1e-2, 1e-2)`` rad^2/s^3,
``R = 4e-3`` rad^2 (what the board sees beyond the DMTP's fused angle, mostly the second
mode); against that CFD it still loses to the open-loop SP (Mx error 0.9-2.0x). Smoothed
reading (tuned earlier on SLC, DLC and left cornering with a mismatched DMTP truth, seed 7):
``R = 1e-7`` rad^2 with the smoother model (the reading is then nearly an exact function of
the state), ``sensor_var = 2.7e-5`` rad^2 (0.3 deg); without the smoother model ``R = 1e-5``
(it has to absorb the smoother's lag).

``model = "linear-sp"`` runs the same filter on the controller's linearised SP (state
[theta, theta'], h = theta / K, K = 1): a linear problem, on which the UKF must equal a
Kalman filter (tested).

Flagged or missing sensor samples: prediction only (and, with the smoother model, the
smoother states follow the chain's model propagation). Assumption about the sensing chain:
flagged readings are withheld from its smoother (passed as NaN = missing).

The default filter (the DMTP, the raw reading through a convex fusion) runs each update as one
compiled call (``full_ukf_step`` in ``_filters.c``, the DMTP kernel passed by address); the
Python update below is its reference (tested to 1e-9) and runs every other configuration.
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
from cosim.observers.dmtp_angles import check_K, fuse_many, fused_rate, resolve_K, surface_angle_many
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.observers.noise import white_accel_Q
from cosim.observers.readings import READINGS, SensorGate, checked_dt
from cosim.observers.sp_loads import SPLoads
from cosim.observers.ukf import UKF, sigma_points
from cosim.pendulum import FUSION_METHODS, AngleFusion, PendulumModel, make_model
from cosim.physics.tank import EllipticalTank
from cosim.sensing.smoother import LuenbergerSmoother


@dataclass(frozen=True)
class FullUKFOptions:
    """Options of ``ukf-dmtp-full``.

    Attributes:
        q: white angular-acceleration noise intensity per DOF [rad^2/s^3] (one per DOF).
        R: variance of the measured reading's error [rad^2]; None: the tuned value for the
            reading (raw 4e-3; smoothed with the smoother modelled 1e-7, the raw error then
            enters through ``sensor_var``; smoothed as a direct measurement 1e-5).
        kappa: sigma-point spread (36), N + kappa > 0.
        P0_angle, P0_rate: initial variances of the angles [rad^2] and rates [rad^2/s^2].
        measurement: ``fusion`` (g2 / K) or ``surface`` (the DMTP's surface angle).
        K: eq. (17) constant for ``fusion``: a number, ``physical`` (linear theory over the
            board span) or ``calibrated`` (free-sloshing least squares on the DMTP).
        fusion: g2 method (``cg``, ``conv21``, ``conv22``).
        model: ``dmtp`` or ``linear-sp`` (the linear test problem).
        reading: ``raw`` (the board's reading, measurement ``h_raw``) or ``smoothed`` (the
            sensing chain's Luenberger output, see ``smoother_poles``).
        smoother_poles: with ``reading: smoothed``: poles [1/s] of the sensing chain's
            Luenberger smoother, modelled in the filter (two more states, the smoother's;
            the chain must sample at the observer's rate); ``chain``: the poles of the
            chain that feeds the observer; None: the smoothed reading is taken as a direct,
            if lagging, measurement.
        sensor_var: raw float-board noise variance [rad^2] (with the smoother model: enters
            the smoother states through its input matrix).
        holdoff_s: float-board readings not used for this long after a flagged one [s]
            (:class:`cosim.observers.base.SensorGate`); 0: only flagged samples are skipped
            (with the smoother model the filter follows the smoother through the gap).
        imu: IMU conditioning options; nsub: RK4 sub-steps per update.
    """

    q: tuple[float, ...] = (1e-2, 1e-2)
    R: float | None = None
    kappa: float = 1.0
    P0_angle: float = 1e-4
    P0_rate: float = 1e-4
    measurement: str = "fusion"
    K: float | str = "physical"
    fusion: str = "conv22"
    model: str = "dmtp"
    reading: str = "raw"
    smoother_poles: tuple[float, float] | str | None = "chain"
    sensor_var: float = 2.7e-5
    holdoff_s: float = 0.0
    imu: dict[str, Any] = field(default_factory=dict)
    nsub: int = 1

    def __post_init__(self) -> None:
        check_range("holdoff_s", self.holdoff_s, ge=0.0, unit="s")
        if self.reading not in READINGS:
            raise ValueError(f"reading: got {self.reading!r}; allowed: {list(READINGS)}")
        if isinstance(self.smoother_poles, str):
            if self.smoother_poles != "chain":
                raise ValueError(f"smoother_poles: got {self.smoother_poles!r}; "
                                 "allowed: two poles [1/s], chain or null")
        elif self.smoother_poles is not None:
            object.__setattr__(self, "smoother_poles", tuple(float(v) for v in self.smoother_poles))
            if len(self.smoother_poles) != 2:
                raise ValueError(f"smoother_poles: got {self.smoother_poles!r}; allowed: two poles [1/s]")
        check_range("sensor_var", self.sensor_var, gt=0.0, unit="rad^2")
        object.__setattr__(self, "q", tuple(float(v) for v in self.q))
        for j, v in enumerate(self.q):
            check_range(f"q[{j}]", v, gt=0.0, unit="rad^2/s^3")
        if self.R is not None:
            check_range("R", self.R, gt=0.0, unit="rad^2")
        check_range("P0_angle", self.P0_angle, gt=0.0, unit="rad^2")
        check_range("P0_rate", self.P0_rate, gt=0.0, unit="rad^2/s^2")
        check_range("nsub", self.nsub, ge=1, le=1000)
        object.__setattr__(self, "K", check_K(self.K))
        if self.measurement not in ("fusion", "surface"):
            raise ValueError(f"measurement: got {self.measurement!r}; allowed: ['fusion', 'surface']")
        if self.fusion not in FUSION_METHODS:
            raise ValueError(f"fusion: got {self.fusion!r}; allowed: {list(FUSION_METHODS)}")
        if self.model not in ("dmtp", "linear-sp"):
            raise ValueError(f"model: got {self.model!r}; allowed: ['dmtp', 'linear-sp']")
        # what the filter's size allows, known from the options alone (so checked before t = 0)
        n_dof = 2 if self.model == "dmtp" else 1
        if len(self.q) != n_dof:
            raise ValueError(f"q: got {len(self.q)} values; allowed: one per DOF of {self.model} ({n_dof})")
        n = 2 * n_dof + (2 if self.reading == "smoothed" and self.smoother_poles is not None else 0)
        check_range("kappa", self.kappa, gt=-n, why=f"N + kappa > 0 for the {n}-state filter")


@register("ukf-dmtp-full")
class FullUKF(Stateful):
    """UKF on the full DMTP state (both angles and rates), float board through the fusion map."""

    name = "ukf-dmtp-full"
    OPTIONS = FullUKFOptions
    STATE = ("track", "gate", "ukf", "innovation", "_sm_started", "_sm_step", "_stepper")

    def __init__(self, *, tank: EllipticalTank, fill: float, model_params: dict, options: dict,
                 sensor: SensorContext) -> None:
        self.opt: FullUKFOptions = parse_options(f"observer.{self.name}", FullUKFOptions, options)
        imu = parse_options(f"observer.{self.name}.imu", ImuOptions, self.opt.imu)
        kind = self.opt.model
        model = make_model(kind, tank, fill, model_params_for(kind, tank, fill, model_params))
        assert isinstance(model, PendulumModel)
        self.model = model
        self.n_dof = model.n_dof
        if len(self.opt.q) != self.n_dof:
            raise ValueError(f"observer.{self.name}.q: got {len(self.opt.q)} values; "
                             f"allowed: one per DOF of {kind} ({self.n_dof})")
        self.dmtp = kind == "dmtp"
        self.fusion = AngleFusion.for_dmtp(model.params, self.opt.fusion) if self.dmtp else None
        if not self.dmtp or self.opt.measurement == "surface":
            self.K = self.opt.K if isinstance(self.opt.K, float) else 1.0
        else:
            assert self.fusion is not None
            self.K = resolve_K(self.opt.K, model, self.fusion, tank, fill, sensor)
        self.sp = SPLoads(tank, fill, model_params_for("linear-sp", tank, fill, model_params))
        self.track = InputTrack(imu, tank.g_mps2)
        self.smoother = self.opt.reading == "smoothed" and self.opt.smoother_poles is not None
        poles = self.opt.smoother_poles
        self.smoother_poles = (sensor.smoother_poles_radps if poles == "chain" else poles)
        self.gate = SensorGate(self.opt.holdoff_s, raw=self.opt.reading == "raw")
        self.R = self.opt.R if self.opt.R is not None else (4e-3 if self.opt.reading == "raw" else
                                                            1e-7 if self.smoother else 1e-5)
        self._R = np.array([[self.R]])
        self.nx = model.state_size
        n = self.nx + (2 if self.smoother else 0)
        self._sm = (LuenbergerSmoother((self.smoother_poles[0], self.smoother_poles[1]), 1.0 / sensor.rate_Hz)
                    if self.smoother else None)
        """The chain's smoother, at the sensor's rate (``reading: smoothed`` with the smoother modelled)."""
        self.points = sigma_points(n, self.opt.kappa)
        self._stepper = model.stepper(n=2 * n + 1)
        self.ukf = UKF(self.points, self._fx_batch, self._hx)
        self._Q_dt: tuple[int, str | None, np.ndarray] = (-1, None, np.zeros((n, n)))
        self._compiled = self._compiled_step()
        self.reset()

    def _compiled_step(self) -> tuple[Any, ...] | None:
        """The arguments of ``full_ukf_step`` (``_filters.c``: one call per update) for the
        default filter (the DMTP, the raw reading through a convex fusion, no smoother, compiled
        kernels), else None (the Python update below, its reference: tested to 1e-9)."""
        lib, ukf, st = clib(), self.ukf, self._stepper
        models = ukf.model_pointers(st, self.sp.stepper)
        if (lib is None or models is None or self.smoother or self.fusion is None or self.fusion.method == "cg"
                or self.opt.measurement != "fusion"):
            return None
        self._c = np.array([self.fusion.k_conv, ukf.x.size + self.opt.kappa, self.K, 0.0, self.opt.nsub, self.R])
        self._out, self._u0, self._u1 = np.zeros(7), np.zeros(5), np.zeros(5)
        head = (self._c.ctypes.data_as(dp), *models, self._u0.ctypes.data_as(dp), self._u1.ctypes.data_as(dp))
        tail = (st.x.ctypes.data_as(dp), *ukf.buffer_pointers(), self._out.ctypes.data_as(dp))
        return lib.full_ukf_step, head, tail

    def _update_compiled(self, inp: ObserverInputs, y: float | None) -> Estimate:
        """:meth:`update` as one call of ``full_ukf_step`` (``_filters.c``)."""
        track = self.track
        stepped = track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s)
        if stepped:
            dt = checked_dt(inp, f"observer.{self.name}")
            self._c[3] = dt
            self.ukf.Q = self._Q(dt)
            self._u0[...] = track.u_prev
        self._u1[...] = track.u
        fn, head, tail = self._compiled  # type: ignore[misc]
        status = fn(*head, int(stepped), math.nan if y is None else y, *tail)
        if status:
            self.ukf.raise_status(status)
        innovation, th, dth, p_th, fy, fz, mx = self._out.tolist()
        if stepped:
            self.innovation = innovation
        x0, x1, x2, x3 = self.ukf.x.tolist()
        extra = {"theta1_rad": x0, "theta2_rad": x1, "theta1_rate_radps": x2, "theta2_rate_radps": x3,
                 "theta_rate_radps": dth, "P": p_th, "innovation_rad": self.innovation, "K": self.K,
                 "sensor_used": 0.0 if y is None else 1.0}
        return Estimate(th, (fy, fz, mx), extra)

    def reset(self) -> None:
        self.track.reset()
        self.gate.reset()
        p0 = [self.opt.P0_angle] * self.n_dof + [self.opt.P0_rate] * self.n_dof
        if self.smoother:
            p0 += [self.opt.P0_angle, self.opt.P0_rate]
        self.ukf.x = np.zeros(len(p0))
        self.ukf.P = np.diag(p0)
        self._stepper.reset(np.zeros(self._stepper.x.shape[1]))  # the sigma points' memory damping forgets
        self.innovation = 0.0
        self._sm_started = False
        self._sm_step: str | None = None  # this update's smoother step: fed, propagated or None

    # --- measurement map of the raw float board and of the modelled smoother --------------
    def _theta_surf(self, X: np.ndarray) -> np.ndarray:
        """Raw float-board reading [rad] of model states X (n, S)."""
        if not self.dmtp:
            return X[:, 0] / self.K
        if self.opt.measurement == "surface":
            return surface_angle_many(self.model, X)
        assert self.fusion is not None
        return fuse_many(self.fusion, X[:, 0], X[:, 1]) / self.K  # (30), (17)

    def _fx_batch(self, X: np.ndarray, dt: float) -> np.ndarray:
        nx = self.nx
        self._stepper.x[...] = X[:, :nx]
        assert self.track.u_prev is not None  # the UKF predicts only once a step is due
        self._stepper.step(self.track.u_prev, self.track.u, dt, self.opt.nsub, with_loads=False)
        out = np.empty_like(X)
        out[:, :nx] = self._stepper.x
        if self.smoother:
            sm = self._sm
            assert sm is not None
            S = X[:, nx:]
            if self._sm_step == "fed":  # the chain's smoother took this sample: s_k = Ad s_{k-1} + Bd y_k
                out[:, nx:] = S @ sm.Ad.T + np.outer(self._theta_surf(out[:, :nx]), sm.Bd)
            elif self._sm_step == "propagated":  # a flagged sample: it only propagated its model
                out[:, nx:] = S @ sm.Ap.T
            else:  # no sensor sample at this update
                out[:, nx:] = S
        return out

    def _hx(self, X: np.ndarray) -> np.ndarray:
        if self.smoother:
            return X[:, self.nx:self.nx + 1]
        return self._theta_surf(X[:, :self.nx])[:, None]

    def _Q(self, dt: float) -> np.ndarray:
        fed = self._sm_step == "fed"
        if self._Q_dt[0] != round(dt * 1e9) or (self._Q_dt[1] == "fed") != fed:
            n = self.ukf.x.size
            Q = np.zeros((n, n))
            Q[:self.nx, :self.nx] = white_accel_Q(self.opt.q, round(dt * 1e9) * 1e-9)  # as the cache key
            if self.smoother and fed:
                assert self._sm is not None
                Bd = self._sm.Bd
                Q[self.nx:, self.nx:] = np.outer(Bd, Bd) * self.opt.sensor_var  # raw noise through Bd
            self._Q_dt = (round(dt * 1e9), self._sm_step, Q)
        return self._Q_dt[2]

    def update(self, inp: ObserverInputs) -> Estimate:
        y = self.gate.reading(inp)
        if self._compiled is not None:
            return self._update_compiled(inp, y)
        ukf = self.ukf
        stepped = self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s)
        if self.smoother:
            # the chain's smoother steps at each sensor sample (theta_surf_rad given): fed when
            # the reading is clean, model propagation when flagged; it starts (rate 0) at its
            # first clean sample, where its output equals that sample
            self._sm_step = None
            if inp.theta_surf_rad is not None and self._sm_started:
                self._sm_step = "fed" if inp.sensor_ok else "propagated"
            if y is not None and not self._sm_started:
                nx = self.nx
                ukf.x[nx:] = (y, 0.0)
                ukf.P[nx:, :] = 0.0
                ukf.P[:, nx:] = 0.0
                ukf.P[nx:, nx:] = np.diag([self.R, self.R])
                self._sm_started = True
                y = None  # used as the smoother's initial state, not as a measurement
        if stepped:
            dt = checked_dt(inp, f"observer.{self.name}")
            ukf.Q = self._Q(dt)
            ukf.predict(dt)
            if y is None:
                self.innovation = 0.0
            else:
                ukf.update(np.array([y]), self._R)
                self.innovation = float(ukf.y[0])
        x = ukf.x
        if self.fusion is not None:  # a DMTP
            th = self.fusion.fuse(float(x[0]), float(x[1]))
            dth = fused_rate(self.fusion, x)
            k = self.fusion.k_conv if self.fusion.method != "cg" else float("nan")
            p_th = float(k * k * ukf.P[0, 0] + 2 * k * (1 - k) * ukf.P[0, 1] + (1 - k) ** 2 * ukf.P[1, 1])
            extra = {"theta1_rad": float(x[0]), "theta2_rad": float(x[1]), "theta1_rate_radps": float(x[2]),
                     "theta2_rate_radps": float(x[3]), "theta_rate_radps": dth, "P": p_th}
        else:
            th, dth = float(x[0]), float(x[1])
            extra = {"theta_rate_radps": dth, "P": float(ukf.P[0, 0])}
        extra.update({"innovation_rad": self.innovation, "K": self.K, "sensor_used": 0.0 if y is None else 1.0})
        loads = self.sp.loads(th, dth, self.track.u)
        return Estimate(th, loads, extra)
