"""IMU signal conditioning: noisy trailer a_y and roll rate -> pendulum-model inputs u.

The IMU sits at the tank centre, fixed to the trailer body, and measures the lateral
specific force in tank (body) axes, ``a_y_imu = Y'' cos(phi) + (Z'' + g) sin(phi)``, and the
roll rate ``phi'``, both with white noise (seed: variance 0.001). The models need the
tank-centre kinematics ``u = [Y'', Z'', phi, phi', phi'']`` (README, Conventions).

What the conditioner does, per update (``dt`` from the previous one):

- ``phi``: leaky integration of the measured roll rate, ``phi' = omega_m - phi / tau``
  (exact for a rate held linear over the step: trapezoid of the rate times the leak
  factor). The leak bounds the random walk the rate noise would otherwise cause
  (std ~ sigma_w sqrt(dt tau / 2)) and forgets a rate bias; it costs a phase lead of
  atan(1/(omega tau)) at the roll frequency (~5 deg at 0.5 Hz for tau = 3 s).
- ``phi'`` and ``phi''``: a second-order low-pass state-variable filter of the measured
  rate (cut-off ``rate_cutoff_Hz``, damping ``rate_damping``), discretised exactly (zero-order
  hold); its two states are the filtered rate and its derivative ("filtered
  differentiation"). ``use_roll_acc = False`` sets ``phi'' = 0``.
- ``Z''``: not measured; 0 (road plane).
- ``Y''``: from the specific force minus the gravity component,
  ``Y'' = (a_y_imu - g sin(phi)) / cos(phi)``. With ``Z'' = 0`` this reproduces the measured
  lateral specific force in tank axes *exactly whatever the error of phi*, and that is what
  drives the pendulums: the phi error only enters through the vertical specific force
  (second order) and, with phi' and phi'', through the small frame terms.
- optional first-order low-pass of ``a_y`` (``ay_cutoff_Hz``; default off: the pendulums
  are themselves low-pass filters of a_y, and any filter lag costs more than the noise).
- optional Kalman filter of ``a_y`` (``ay_jerk_psd``): state ``(a_y, a_y')`` with white
  noise of power spectral density ``ay_jerk_psd`` [m^2/s^7] on ``a_y''``, measured with the
  IMU's noise variance ``ay_noise_var``. It tracks ramps without lag, so it removes most
  of the noise that a model's loads would pass on at no cost in phase (models whose loads
  depend on a_y directly, such as the quasi-static part of the modal liquid, need it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cosim.common.errors import check_range
from cosim.common.linalg import expm
from cosim.common.state import Stateful


def imu_of_kinematics(u: np.ndarray, g_mps2: float) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free IMU signals of tank-centre kinematics ``u`` (n, 5).

    Returns (lateral specific force in tank axes [m/s^2], roll rate [rad/s]), each (n,).
    """
    u = np.atleast_2d(np.asarray(u, float))
    ay, az, phi = u[:, 0], u[:, 1], u[:, 2]
    f_y = ay * np.cos(phi) + (az + g_mps2) * np.sin(phi)
    return f_y, u[:, 3].copy()


@dataclass(frozen=True)
class ImuOptions:
    """Options of the IMU conditioning (scenario ``observer.<name>.imu``).

    Attributes:
        leak_tau_s: time constant of the leaky roll-angle integrator [s] (``inf``: pure).
        rate_cutoff_Hz: cut-off of the roll-rate filter that gives phi' and phi'' [Hz].
        rate_damping: damping ratio of that filter [-].
        use_roll_acc: feed the filtered phi'' to the model (else 0).
        ay_cutoff_Hz: first-order low-pass of a_y [Hz]; None: no filter.
        ay_jerk_psd: Kalman filter of a_y [m^2/s^7] (module docstring); None: no filter.
        ay_noise_var: variance of the IMU's a_y noise the Kalman filter assumes [(m/s^2)^2].
    """

    leak_tau_s: float = 3.0
    rate_cutoff_Hz: float = 2.0
    rate_damping: float = 0.7071
    use_roll_acc: bool = True
    ay_cutoff_Hz: float | None = None
    ay_jerk_psd: float | None = None
    ay_noise_var: float = 0.001

    def __post_init__(self) -> None:
        if not (self.leak_tau_s > 0.0):
            check_range("imu.leak_tau_s", self.leak_tau_s, gt=0.0, unit="s", why="inf: pure integration")
        check_range("imu.rate_cutoff_Hz", self.rate_cutoff_Hz, gt=0.0, le=1000.0, unit="Hz")
        check_range("imu.rate_damping", self.rate_damping, gt=0.0, le=10.0)
        if self.ay_cutoff_Hz is not None:
            check_range("imu.ay_cutoff_Hz", self.ay_cutoff_Hz, gt=0.0, le=1000.0, unit="Hz")
        if self.ay_jerk_psd is not None:
            check_range("imu.ay_jerk_psd", self.ay_jerk_psd, gt=0.0, unit="m^2/s^7")
            if self.ay_cutoff_Hz is not None:
                raise ValueError("imu: ay_cutoff_Hz and ay_jerk_psd exclude each other (one a_y filter)")
        check_range("imu.ay_noise_var", self.ay_noise_var, gt=0.0, unit="(m/s^2)^2")


@lru_cache(maxsize=64)
def _rate_filter(dt: float, wc: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretisation of x' = A x + B w: x = (filtered rate, its derivative)."""
    A = np.array([[0.0, 1.0], [-wc * wc, -2.0 * zeta * wc]])
    B = np.array([0.0, wc * wc])
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2] = A * dt, B * dt
    E = expm(M)
    return E[:2, :2].copy(), E[:2, 2].copy()


class ImuConditioner(Stateful):
    """Turns one IMU sample per update into model inputs ``u`` (see the module docstring).

    Call order: ``reset()`` -> ``first(ay, rate)`` -> ``next(ay, rate, dt)`` *.
    """

    STATE = ("_phi", "_rate_prev", "_xf", "_ay_f", "_ay_kf", "started")

    def __init__(self, options: ImuOptions, g_mps2: float) -> None:
        self.opt = options
        self.g = g_mps2
        self.reset()

    def reset(self) -> None:
        self._phi = 0.0
        self._rate_prev = 0.0
        self._xf = (0.0, 0.0)  # filtered roll rate and its derivative
        self._filter: tuple[int, tuple[float, ...]] = (-1, ())  # (dt [ns], F and G as floats)
        self._ay_f = 0.0
        self._ay_kf = (0.0, 0.0, 0.0, 0.0, 0.0)  # a_y Kalman filter: a, a', P00, P01, P11
        self.started = False

    def _inputs(self, ay_f: float) -> np.ndarray:
        phi = self._phi
        yddot = (ay_f - self.g * math.sin(phi)) / math.cos(phi)
        ddphi = self._xf[1] if self.opt.use_roll_acc else 0.0
        return np.array([yddot, 0.0, phi, self._xf[0], ddphi])

    def first(self, ay_mps2: float, rate_radps: float) -> np.ndarray:
        """Initialise at the first sample (roll angle 0, filters at the measured values)."""
        self._phi = 0.0
        self._rate_prev = float(rate_radps)
        self._xf = (float(rate_radps), 0.0)
        self._ay_f = float(ay_mps2)
        self._ay_kf = (float(ay_mps2), 0.0, self.opt.ay_noise_var, 0.0, 1.0)
        self.started = True
        return self._inputs(self._ay_f)

    def next(self, ay_mps2: float, rate_radps: float, dt_s: float) -> np.ndarray:
        """Inputs u at this sample, ``dt_s`` after the previous one."""
        w = float(rate_radps)
        tau = self.opt.leak_tau_s
        mean_rate = 0.5 * (w + self._rate_prev)
        if math.isfinite(tau):
            a = math.exp(-dt_s / tau)
            self._phi = a * self._phi + tau * (1.0 - a) * mean_rate
        else:
            self._phi += dt_s * mean_rate
        self._rate_prev = w
        key = round(dt_s * 1e9)  # the step in ns: a float dt jitters by rounding
        if self._filter[0] != key:
            F, G = _rate_filter(key * 1e-9, 2.0 * math.pi * self.opt.rate_cutoff_Hz, self.opt.rate_damping)
            self._filter = (key, (float(F[0, 0]), float(F[0, 1]), float(F[1, 0]), float(F[1, 1]), float(G[0]),
                                  float(G[1])))
        f00, f01, f10, f11, g0, g1 = self._filter[1]
        x0, x1 = self._xf
        self._xf = (f00 * x0 + f01 * x1 + g0 * w, f10 * x0 + f11 * x1 + g1 * w)
        if self.opt.ay_jerk_psd is not None:
            self._ay_f = self._ay_kalman(float(ay_mps2), dt_s)
        elif self.opt.ay_cutoff_Hz is None:
            self._ay_f = float(ay_mps2)
        else:
            b = math.exp(-dt_s * 2.0 * math.pi * self.opt.ay_cutoff_Hz)
            self._ay_f = b * self._ay_f + (1.0 - b) * float(ay_mps2)
        return self._inputs(self._ay_f)


    def _ay_kalman(self, z: float, dt: float) -> float:
        """One predict + update of the (a_y, a_y') filter (scalar arithmetic: it runs per sample)."""
        assert self.opt.ay_jerk_psd is not None  # called only with the filter on
        q = float(self.opt.ay_jerk_psd)
        a, da, p00, p01, p11 = self._ay_kf
        a = a + dt * da
        p00, p01, p11 = (p00 + 2.0 * dt * p01 + dt * dt * p11 + q * dt**3 / 3.0, p01 + dt * p11 + q * dt * dt / 2.0,
                         p11 + q * dt)
        s = p00 + self.opt.ay_noise_var
        k0, k1 = p00 / s, p01 / s
        r = z - a
        a, da = a + k0 * r, da + k1 * r
        p00, p01, p11 = p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01
        self._ay_kf = (a, da, p00, p01, p11)
        return a


class InputTrack(Stateful):
    """The conditioned inputs of the previous and the current update, for stepping a model
    from one update to the next (inputs linear in between, like the fluid backends)."""

    STATE = ("cond", "u_prev", "u")

    def __init__(self, options: ImuOptions, g_mps2: float) -> None:
        self.cond = ImuConditioner(options, g_mps2)
        self.u_prev: np.ndarray | None = None
        self.u = np.zeros(5)

    def reset(self) -> None:
        self.cond.reset()
        self.u_prev = None
        self.u = np.zeros(5)

    def advance(self, ay_mps2: float, rate_radps: float, dt_s: float) -> bool:
        """Condition one sample; True if there is a step to integrate (not the first sample)."""
        if not self.cond.started:
            self.u = self.cond.first(ay_mps2, rate_radps)
            self.u_prev = None
            return False
        self.u_prev = self.u
        self.u = self.cond.next(ay_mps2, rate_radps, dt_s)
        return True
