"""``modal-kf``: a Kalman filter on the liquid's first lateral sloshing modes, and its open loop.

Model (:class:`cosim.physics.modal_model.ModalLiquid`): the first N lateral modes of the tank at the
fill (N = 2 by default) as linear pendulums over the exact quasi-static liquid, driven by the
conditioned IMU inputs (:mod:`cosim.observers.imu`). Linear in the state
``x = [theta_1..theta_N, theta_1'..theta_N']`` (mode angles, tank axes), so the filter is an
exact linear Kalman filter; the inputs enter through the (nonlinear, exact) equilibrium angles.

Measurement (:mod:`cosim.sensing.board_modes`): the float board sees each mode through its
board-span slope and the higher modes at the quasi-static angle,

    theta_board = sum_n k_n theta_n + (1 - sum_n k_n) theta_qs(u) + v,   Var(v) = R,

with ``k_n`` for the board length of the sensing chain that feeds the observer. Default: the
raw board reading (``reading: raw``), every clean sample used, flagged (saturated, rejected)
samples skipped, no hold-off: unobserved, the filter runs on its model. ``reading: smoothed``
takes the chain's Luenberger output instead and models that smoother exactly (two more
states stepped at the sensor's rate: fed with the raw reading when the chain fed it, model
propagation when the sample was flagged, unchanged between sensor samples).

Outputs: the liquid loads from the modal model (Fy, Fz, Mx about the tank centre); the angle
a controller's linearised SP wants is mode 1's (``theta_sp_rad``: the SP of linear theory is
mode 1's equivalent pendulum). ``extra`` has every mode angle and rate and the innovation.

Process noise: white angular-acceleration noise of intensity ``q[n]`` [rad^2/s^3] on each
mode (:func:`cosim.observers.base.white_accel_Q`): it stands for what the linear model misses
(amplitude-dependent frequency, nonlinear surface shapes, the IMU's noise).

``open-loop-modal`` is the same model without the sensor: the open-loop baseline of the same
physics.

With the raw reading, an update is one call of ``modal_kf_packed`` (``_filters.c``: equilibrium,
predict, correct or censor, loads; its arguments packed in two arrays, since converting 18
ctypes arguments cost more than the arithmetic), the Python update its reference (tested to
1e-9). About 13 us per update, like the compiled UKFs (``benchmarks/bench_observers.py``):
what remains is the Python every observer's update shares (IMU conditioning ~2 us, the
frequency key, the estimate's record), not the filter (~1 us in C).

Frequencies (``frequency_law: tilted``, :mod:`cosim.physics.modal_tilted`): linearised about the
tilted quasi-static liquid, ``omega_n^2 = |f| lambda_n(alpha)``: every mode's frequency follows
the effective gravity and mode 1's also the tilted surface (no tuning: from the modal
solver). It predicts the CFD's free-sloshing frequency rise after lateral steps (+11 % at 50 %
for 5 m/s^2; law +13 %) and took 4-19 % off modal-kf's Mx error on every tuning case against
the former constant ``frequency_scale: 1.03``.

Tuned defaults (one-way OpenFOAM 20 mm truth runs of SLC, DLC, left cornering and a step
steer, ``data/truth``, ideal board reading, grid over damping 0-0.05, frequency scale
1.0-1.05, q and R; the CDLC is never used for tuning): damping ratio 0.01, frequency scale
1.01 over the tilted law (re-tuned alone when the law came in: 1.00 / 1.01 / 1.02 give mean
ratios 0.221 / 0.219 / 0.222), ``q = (0.02, 10)`` (mode 2 nearly free: the CFD carries far
more second mode than linear forcing gives it, and the board sees it with ``k_2 = -0.136``;
modelling that is what matters: with ``k_2 = 0`` the DLC error triples), ``R = 4e-3`` rad^2
(flat within 1 % for 1e-3..1e-2), mode 1's moment along the exact c.g. locus (``tilted-cg``).
Mx error / open-loop SP's on the tuning cases: 0.31 (DLC), 0.45 (SLC, where the open-loop SP
is unusually good), 0.06 (left cornering), 0.06 (step steer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.common.errors import check_range
from cosim.common.state import Stateful
from cosim.contract import SensorContext
from cosim.observers.base import Estimate, ObserverInputs, parse_options, register
from cosim.observers.compiled import clib
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.observers.noise import white_accel_Q
from cosim.observers.readings import checked_dt
from cosim.physics.modal_model import FACTOR_STEP, ModalLiquid, ModalOptions
from cosim.physics.tank import EllipticalTank, centroid_distance
from cosim.sensing.board_modes import board_slopes
from cosim.sensing.smoother import LuenbergerSmoother

READINGS = ("raw", "smoothed")

IMU_DEFAULTS = {"use_roll_acc": False, "ay_jerk_psd": 30.0}
"""IMU conditioning of the modal observers, unless their ``imu`` option says otherwise: the roll
acceleration differentiated from the noisy gyro (seed: variance 0.001) passes more noise into
the loads (quasi-static roll-inertia terms) than the roll-acceleration forcing adds signal
(measured on the tuning truth runs: modal-kf Mx error 551 -> 329 N m on the DLC); the a_y
Kalman filter takes a further ~3 % off the tuning cases' Mx errors."""

SATURATION = ("censored", "skip")


@dataclass(frozen=True)
class ModalKFOptions:
    """Options of ``modal-kf`` and ``open-loop-modal``.

    Attributes:
        n_modes: modes with dynamics (1..10); higher ones are quasi-static.
        damping_ratio: modal damping ratio of every mode [-].
        frequency_scale: multiplies every linear-theory frequency [-].
        mode1_moment: ``tilted-cg`` (mode 1's moment follows the exact c.g. locus) or ``linear``
            (:class:`cosim.physics.modal_model.ModalOptions`).
        frequency_law: ``tilted`` (the frequencies follow the specific force: effective
            gravity and mode 1's tilted-surface factor) or ``fixed``
            (:class:`cosim.physics.modal_model.ModalOptions`).
        q: white angular-acceleration noise intensity per mode [rad^2/s^3] (one value for
            all modes, or one per mode).
        R: variance of the board reading's error [rad^2] (raw reading: sensor noise plus
            what the measurement model misses; smoothed: the raw error before the smoother).
        P0_angle, P0_rate: initial variances of the mode angles [rad^2] and rates [rad^2/s^2].
        reading: ``raw`` (the board reading) or ``smoothed`` (the chain's Luenberger output,
            with the smoother modelled).
        saturation: what a reading at the board's stop tells the filter: ``censored`` (the
            board angle is at least the range: when the prediction is inside the range the
            filter is corrected to the stop, otherwise not at all; raw reading only) or
            ``skip`` (nothing).
        imu: IMU conditioning options (:class:`cosim.observers.imu.ImuOptions`) over
            :data:`IMU_DEFAULTS`.
    """

    n_modes: int = 2
    damping_ratio: float = 0.01
    frequency_scale: float = 1.01
    mode1_moment: str = "tilted-cg"
    frequency_law: str = "tilted"
    q: float | tuple[float, ...] = (0.02, 10.0)
    R: float = 4e-3
    P0_angle: float = 1e-4
    P0_rate: float = 1e-4
    reading: str = "raw"
    saturation: str = "censored"
    imu: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ModalOptions(self.n_modes, self.damping_ratio, self.frequency_scale, self.mode1_moment, self.frequency_law)
        q = (float(self.q),) * self.n_modes if isinstance(self.q, (int, float)) else tuple(float(v) for v in self.q)
        if len(q) == 2 and self.n_modes != 2 and self.q == ModalKFOptions.q:  # the default: mode 1, then the rest
            q = (q[0],) + (q[1],) * (self.n_modes - 1)
        if len(q) != self.n_modes:
            raise ValueError(f"q: got {len(q)} values; allowed: one, or one per mode ({self.n_modes})")
        for j, v in enumerate(q):
            check_range(f"q[{j}]", v, gt=0.0, unit="rad^2/s^3")
        object.__setattr__(self, "q", q)
        check_range("R", self.R, gt=0.0, unit="rad^2")
        check_range("P0_angle", self.P0_angle, gt=0.0, unit="rad^2")
        check_range("P0_rate", self.P0_rate, gt=0.0, unit="rad^2/s^2")
        if self.reading not in READINGS:
            raise ValueError(f"reading: got {self.reading!r}; allowed: {list(READINGS)}")
        if self.saturation not in SATURATION:
            raise ValueError(f"saturation: got {self.saturation!r}; allowed: {list(SATURATION)}")


@register("modal-kf")
class ModalKF(Stateful):
    """Kalman filter on the first lateral sloshing modes, float board modelled per mode."""

    name = "modal-kf"
    uses_sensor = True
    OPTIONS = ModalKFOptions
    IMU_DEFAULTS = IMU_DEFAULTS
    STATE = ("track", "x", "P", "innovation", "_sm_started", "observed", "_eq", "_th_qs")
    BUFFERS = ("x", "P", "_eq")  # the compiled update's buffers (raw reading); plain arrays otherwise

    def __init__(self, *, tank: EllipticalTank, fill: float, model_params: dict, options: dict,
                 sensor: SensorContext) -> None:
        self.opt: ModalKFOptions = parse_options(f"observer.{self.name}", ModalKFOptions, options)
        imu = parse_options(f"observer.{self.name}.imu", ImuOptions, {**IMU_DEFAULTS, **self.opt.imu})
        self.liquid = ModalLiquid(tank, fill, ModalOptions(self.opt.n_modes, self.opt.damping_ratio,
                                                           self.opt.frequency_scale, self.opt.mode1_moment,
                                                           self.opt.frequency_law))
        self.sensor = sensor
        n = self.opt.n_modes
        self.k = board_slopes(tank, fill, sensor.board_length_m, n)
        self.k_rest = 1.0 - float(self.k.sum())
        self.h = np.concatenate([self.k, np.zeros(n)])  # board reading per state
        self._extra_keys = ([f"theta{j + 1}_rad" for j in range(n)] + [f"theta{j + 1}_rate_radps" for j in range(n)]
                            + ["theta_rate_radps", "P", "innovation_rad", "sensor_used"])
        self.track = InputTrack(imu, tank.g_mps2)
        self.smoothed = self.opt.reading == "smoothed"
        self.nx = 2 * n
        self._Q: dict[int, np.ndarray] = {}
        self._sm = (LuenbergerSmoother(sensor.smoother_poles_radps, 1.0 / sensor.rate_Hz, sensor.smoother_omega_radps)
                    if self.smoothed else None)
        """The chain's smoother, at the sensor's rate (``reading: smoothed``)."""
        # the raw-reading filter's update runs compiled (``_filters.c``) on buffers made once;
        # the smoothed-reading filter (two more states, rarer) stays in NumPy
        self._lib = None if self.smoothed else clib()
        if self._lib is not None:
            liq = self.liquid
            self._xb, self._Pb = np.zeros(self.nx), np.zeros((self.nx, self.nx))
            self._eqb, self._T = np.zeros(n), np.zeros((self.nx, self.nx))
            self._h = np.ascontiguousarray(self.h)
            # constants in _filters.c's MODAL_C_* order; mode 1's tilt factor as a table (fixed law: none)
            tilt = liq.tilt.table() if liq.tilt is not None else ([], 0.0, 1.0)
            self._tilt = np.array(tilt[0])
            self._c = np.array([liq.g, liq.qs.liquid_mass_kg, liq.qs.I0, tank.a_m, tank.b_m,
                                centroid_distance(fill), liq.alpha1, float(liq.opt.mode1_moment == "tilted-cg"),
                                self.k_rest, self.opt.R, FACTOR_STEP, tilt[1], tilt[2], max(len(tilt[0]) - 1, 0)])
            self._bob_z, self._J = np.ascontiguousarray(liq.bob_z_m), np.ascontiguousarray(liq.J)
            self._u = np.zeros(5)
            self._out = np.zeros(5 + len(self._extra_keys))  # th_qs, innovation, Fy, Fz, Mx, the extras
            # one call of modal_kf_packed per update: the buffers' addresses (MODAL_A_* order; the
            # step's matrices, slots 3-6, set when the call asks for another key) and the scalars
            # (MODAL_S_*: modes, reading, stop, stepped, dt, key of the matrices in slots 3-6)
            bufs = (self._c, self._bob_z, self._J, None, None, None, None, self._h, self._u, self._xb, self._Pb,
                    self._eqb, self._T, self._out, self._tilt if liq.tilt is not None else None)
            self._addr = np.array([0 if a is None else a.ctypes.data for a in bufs], dtype=np.uintp)
            self._scalars = np.array([n, math.nan, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan])
            self._call = (self._lib.modal_kf_packed, self._addr.ctypes.data, self._scalars.ctypes.data)
            self._disc_addr: dict[tuple[int, tuple[int, int]], tuple[tuple[np.ndarray, ...], np.ndarray]] = {}
        self.reset()

    def reset(self) -> None:
        self.track.reset()
        n = self.opt.n_modes
        self.x = np.zeros(self.nx + (2 if self.smoothed else 0))
        self.P = np.diag([self.opt.P0_angle] * n + [self.opt.P0_rate] * n + ([1e-6, 1e-6] if self.smoothed else []))
        self.innovation = 0.0
        self._sm_started = False
        self.observed = False
        # equilibrium angles of this / the previous update (the latter set before use, not state)
        self._eq: np.ndarray = np.zeros(self.opt.n_modes)
        self._eq_prev: np.ndarray | None = self._eq
        if self._lib is not None:  # the compiled update works in place on these buffers
            self._xb[...], self._Pb[...], self._eqb[...] = self.x, self.P, self._eq
            self.x, self.P, self._eq = self._xb, self._Pb, self._eqb
        self._th_qs = 0.0  # quasi-static surface angle of this update [rad]

    # --- pieces -----------------------------------------------------------------------------
    def _process_noise(self, dt: float) -> np.ndarray:
        key = round(dt * 1e9)
        if key not in self._Q:  # from the step in ns: the same matrix whichever rounding came first
            q = self.opt.q
            assert isinstance(q, tuple)  # one per mode after __post_init__
            self._Q[key] = white_accel_Q(q, key * 1e-9)
        return self._Q[key]

    def _reading(self, inp: ObserverInputs) -> float | None:
        if not self.uses_sensor or not inp.sensor_ok:
            return None
        v = inp.theta_surf_rad if self.smoothed else inp.theta_surf_raw_rad
        return float(v) if v is not None and math.isfinite(v) else None

    def _stop(self, inp: ObserverInputs) -> float | None:
        """The board's stop angle [rad] (signed) when this sample is a raw reading at it."""
        if (self.smoothed or not self.uses_sensor or self.opt.saturation != "censored" or inp.sensor_ok
                or inp.theta_surf_raw_rad is None or not math.isfinite(inp.theta_surf_raw_rad)):
            return None
        stop = self.sensor.range_rad
        raw = float(inp.theta_surf_raw_rad)
        return math.copysign(stop, raw) if abs(raw) >= stop - math.radians(0.5) else None

    def _step_addresses(self, key: tuple[int, tuple[int, int]]) -> np.ndarray:
        """Addresses of (Phi, G0, G1, Q) of the step ``key[0]`` [ns] with the frequencies
        ``key[1]`` (:meth:`cosim.physics.modal_model.ModalLiquid.frequency_key`) for the compiled update
        (kept per key with their arrays)."""
        if key not in self._disc_addr:
            dt, fkey = key[0] * 1e-9, key[1]
            mats = (*(np.ascontiguousarray(a) for a in self.liquid.discrete(dt, fkey)),
                    np.ascontiguousarray(self._process_noise(dt)))
            self._disc_addr[key] = (mats, np.array([a.ctypes.data for a in mats], dtype=np.uintp))
        return self._disc_addr[key][1]

    def _predict(self, dt: float, smoother_step: str | None, fkey: tuple[int, int]) -> None:
        """Model step from the previous update to this one (frequencies ``fkey``), and the
        smoother states' step at the sensor's rate: ``fed`` (the chain's smoother took this
        sample), ``propagated`` (a flagged sample: it only propagated its model) or None (no
        sensor sample now)."""
        nx, liq = self.nx, self.liquid
        Phi, G0, G1 = liq.discrete(dt, fkey)
        xm = Phi @ self.x[:nx] + G0 @ self._eq_prev + G1 @ self._eq
        Q = self._process_noise(dt)
        if not self.smoothed:
            self.x = xm
            self.P = Phi @ self.P @ Phi.T + Q
            return
        sm = self._sm
        assert sm is not None
        F = np.zeros((nx + 2, nx + 2))
        F[:nx, :nx] = Phi
        Qa = np.zeros_like(F)
        Qa[:nx, :nx] = Q
        s = self.x[nx:]
        if smoother_step is None:
            F[nx:, nx:] = np.eye(2)
            s_new = s
        elif smoother_step == "fed":  # s = Ad s + Bd (h x + d) with this raw sample
            Bh = np.outer(sm.Bd, self.h)
            F[nx:, :nx] = Bh @ Phi
            F[nx:, nx:] = sm.Ad
            Qa[:nx, nx:] = Q @ Bh.T
            Qa[nx:, :nx] = Bh @ Q
            Qa[nx:, nx:] = Bh @ Q @ Bh.T + np.outer(sm.Bd, sm.Bd) * self.opt.R
            s_new = sm.Ad @ s + sm.Bd * (self.h @ xm + self.k_rest * self._th_qs)
        else:
            F[nx:, nx:] = sm.Ap
            s_new = sm.Ap @ s
        self.x = np.concatenate([xm, s_new])
        self.P = F @ self.P @ F.T + Qa

    def _correct(self, y: float) -> None:
        if self.smoothed:
            H = np.zeros(self.x.size)
            H[self.nx] = 1.0
            pred, R = float(self.x[self.nx]), 1e-12  # the smoothed output is a state
        else:
            H = self.h
            pred, R = float(H @ self.x) + self.k_rest * self._th_qs, self.opt.R
        PH = self.P @ H
        S = float(H @ PH) + R
        K = PH / S
        self.innovation = y - pred
        self.x = self.x + K * self.innovation
        # Joseph form (I - K H) P (I - K H)^T + K R K^T, expanded for a scalar measurement
        KPH = np.outer(K, PH)
        self.P = self.P - KPH - KPH.T + S * np.outer(K, K)
        self.P = 0.5 * (self.P + self.P.T)

    # --- the update -------------------------------------------------------------------------
    def _update_compiled(self, inp: ObserverInputs, y: float | None, stepped: bool) -> Estimate:
        """:meth:`update` (raw reading) as one call of ``modal_kf_packed`` (``_filters.c``; a
        second one when the step needs matrices of another key: rarely between updates)."""
        self._u[...] = self.track.u
        sc = self._scalars
        sc[1] = math.nan if y is None else y
        stop = self._stop(inp) if y is None else None
        sc[2] = 0.0 if stop is None else stop
        sc[3] = 1.0 if stepped else 0.0
        sc[4] = inp.dt_s
        fn, addr, scalars = self._call
        status = fn(addr, scalars)
        if status == 1:  # the key of the step's matrices (in sc[5:8]) changed
            ns, kg, kt = sc[5:8].tolist()
            self._addr[3:7] = self._step_addresses((int(ns), (int(kg), int(kt))))
            status = fn(addr, scalars)
        if status:  # 2: a bad step, which checked_dt names
            checked_dt(inp, f"observer.{self.name}")
            raise RuntimeError(f"observer.{self.name}: modal_kf_packed returned {status} at t_s={inp.t_s:g}")
        o = self._out.tolist()
        self._th_qs, self.innovation = o[0], o[1]
        self.observed = y is not None
        return Estimate(o[5], (o[2], o[3], o[4]), dict(zip(self._extra_keys, o[5:], strict=True)))

    def _estimate(self, loads: tuple[float, float, float]) -> Estimate:
        x = self.x[:self.nx].tolist()
        values = x + [x[self.opt.n_modes], float(self.P[0, 0]), self.innovation, 1.0 if self.observed else 0.0]
        return Estimate(x[0], loads, dict(zip(self._extra_keys, values, strict=True)))

    def update(self, inp: ObserverInputs) -> Estimate:
        y = self._reading(inp)
        stepped = self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s)
        if self._lib is not None:
            return self._update_compiled(inp, y, stepped)
        smoother_step = None
        if self.smoothed and inp.theta_surf_rad is not None:  # a sensor sample: the chain's smoother stepped
            if y is not None and not self._sm_started:  # it starts at its first clean sample
                self.x[self.nx:] = (y, 0.0)
                self._sm_started = True
                y = None
            elif self._sm_started:
                smoother_step = "fed" if y is not None else "propagated"
        liq, u = self.liquid, self.track.u
        self._eq_prev, self._eq = (self._eq if stepped else None), liq.equilibrium(u)
        self._th_qs = liq.quasi_static_angle(u)
        if not stepped:
            self.x[:self.opt.n_modes] = self._eq  # at rest relative to the tank
            self.x[self.opt.n_modes:self.nx] = 0.0
        else:
            self._predict(checked_dt(inp, f"observer.{self.name}"), smoother_step, liq.frequency_key(u))
            self.innovation = 0.0
            if y is not None:
                self._correct(y)
            else:
                stop = self._stop(inp)
                if stop is not None:
                    pred = float(self.h @ self.x) + self.k_rest * self._th_qs
                    if abs(pred) < abs(stop):  # the board says: at least at the stop
                        self._correct(stop)
        self.observed = y is not None
        fy, fz, mx = liq.loads(self.x[:self.nx], u, self._eq)
        return self._estimate((float(fy), float(fz), float(mx)))


@register("open-loop-modal")
class OpenLoopModal(ModalKF):
    """The modal liquid of modal-kf driven by the conditioned IMU only (no float board)."""

    name = "open-loop-modal"
    uses_sensor = False
