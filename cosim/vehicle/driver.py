"""Manoeuvres (reference paths, open-loop steering, speed profiles) and the preview driver.

Global frame: X forward along the initial heading, Y left, on the road plane [m]. The driver
steers the tractor front-axle centre along the path.

Path manoeuvres (lane changes, steady turn) are polylines ``(X, Y)`` sampled every
``PATH_STEP_M``; lane-change offsets follow a minimum-jerk (quintic, default), cosine or
sine-acceleration transition (``sine``: the lateral acceleration along the path is one sine
period, ``2 pi d v^2 / X^2`` at its peak for an offset d over a length X at speed v, the
rearward-amplification lane change of SAE J2179 / ISO 14791). Open-loop manoeuvres (step
steer, sine steer) prescribe the steering-wheel angle over time and have no path. Every
manoeuvre has an ``anchor`` (X where it starts, and time when it starts): scenario events may
start it when a state condition is met.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cosim.common.state import Stateful

PATH_STEP_M = 0.25


def transition(s: np.ndarray, shape: str) -> np.ndarray:
    """Normalised lateral transition 0 -> 1 over s in [0, 1] (clipped outside)."""
    s = np.clip(s, 0.0, 1.0)
    if shape == "cosine":
        return 0.5 * (1.0 - np.cos(np.pi * s))
    if shape == "quintic":
        return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    if shape == "sine":  # one sine period of lateral acceleration: SAE J2179 / ISO 14791 lane change
        return s - np.sin(2.0 * np.pi * s) / (2.0 * np.pi)
    if shape == "linear":
        return s
    raise ValueError(f"manoeuvre.shape: got {shape!r}; allowed: cosine, quintic, sine, linear")


@dataclass(frozen=True)
class LaneChangeSegment:
    """Lateral offset change of ``delta_y_m`` over ``length_m``, starting at ``x_start_m``."""

    x_start_m: float
    length_m: float
    delta_y_m: float


@dataclass
class Path:
    """A reference path as a dense polyline, with arc length and heading per point."""

    X: np.ndarray
    Y: np.ndarray

    def __post_init__(self) -> None:
        d = np.hypot(np.diff(self.X), np.diff(self.Y))
        self.s = np.concatenate([[0.0], np.cumsum(d)])
        self.heading = np.unwrap(np.arctan2(np.gradient(self.Y), np.gradient(self.X)))
        self.curvature = np.gradient(self.heading, self.s)
        self._near = 0
        self._near_query: tuple[float, float] | None = None

    @classmethod
    def from_offsets(cls, segments: list[LaneChangeSegment], x_end_m: float, shape: str) -> Path:
        X = np.arange(-50.0, x_end_m + PATH_STEP_M, PATH_STEP_M)
        Y = np.zeros_like(X)
        for seg in segments:
            Y += seg.delta_y_m * transition((X - seg.x_start_m) / seg.length_m, shape)
        return cls(X, Y)

    def shifted(self, dx_m: float, dy_m: float = 0.0) -> Path:
        return Path(self.X + dx_m, self.Y + dy_m)

    def locate(self, x: float, y: float) -> tuple[int, float]:
        """Index of the nearest path point and the signed lateral error of (x, y) from the
        path [m], positive to the left of the path."""
        i = self._near if (x, y) == self._near_query else self.nearest(x, y)
        h = self.heading[i]
        err = -(x - self.X[i]) * math.sin(h) + (y - self.Y[i]) * math.cos(h)
        return i, float(err)

    def nearest(self, x: float, y: float) -> int:
        """Index of the path point nearest to (x, y), searched near the previous answer."""
        c = self._near  # a vehicle moves < 0.5 m (2 points) per step: a window of +-10 m is plenty
        lo, hi = max(0, c - 40), min(len(self.X), c + 40)
        i = lo + int(np.argmin((self.X[lo:hi] - x) ** 2 + (self.Y[lo:hi] - y) ** 2))
        if i in (lo, hi - 1) and (lo > 0 or hi < len(self.X)):
            i = int(np.argmin((self.X - x) ** 2 + (self.Y - y) ** 2))
        self._near = i
        self._near_query = (x, y)
        return i

    def point_at(self, s_m: float) -> tuple[float, float]:
        return float(np.interp(s_m, self.s, self.X)), float(np.interp(s_m, self.s, self.Y))

    def lateral_offset_at(self, x_m: float) -> float:
        """Y of the path at global X (for paths that are functions of X)."""
        return float(np.interp(x_m, self.X, self.Y))


@dataclass
class Manoeuvre:
    """A built manoeuvre: a path to follow and/or an open-loop steering law, and a speed law.

    Attributes:
        kind: the scenario's manoeuvre type.
        path: reference path for the driver (None for open-loop steering).
        steer_sw_rad: open-loop steering-wheel angle as a function of time since start.
        speed_mps: target speed as a function of time [m/s].
        gates: (x_m, y_min_m, y_max_m) cone gates on the path, for pass/fail events.
        started_at_s: time the manoeuvre started (None: not yet; 0 unless an event starts it).
    """

    kind: str
    path: Path | None
    steer_sw_rad: Callable[[float], float] | None
    speed_mps: Callable[[float], float]
    gates: list[tuple[float, float, float]] = field(default_factory=list)
    started_at_s: float | None = 0.0
    anchor_x_m: float = 0.0

    def start(self, t_s: float, x_front_m: float) -> None:
        """Start now: anchor the path at the current front-axle X."""
        if self.path is not None:
            self.path = self.path.shifted(x_front_m)
            self.gates = [(x + x_front_m, a, b) for x, a, b in self.gates]
        self.started_at_s = t_s
        self.anchor_x_m = x_front_m


@dataclass(frozen=True)
class DriverParams:
    """Preview path follower on the front axle: curvature feedforward plus preview feedback.

    - Feedforward: the steady-state steer of the path curvature ``kappa`` found
      ``feedforward_time_s * v`` ahead of the front axle (compensating the vehicle's lag):
      ``atan(wheelbase kappa) + understeer_gain * v^2 * kappa``.
    - Feedback (single-point preview): with ``d_p = max(min_preview_m, preview_time_s v)``,
      the lateral offset ``e_p`` of the path at the preview point ahead of the front axle, in
      the tractor frame, asks for the curvature ``2 e_p / d_p^2`` (pure-pursuit geometry); the
      feedback acts on its difference from the path's mean curvature over the preview (which
      the feedforward already supplies): ``gain * atan(wheelbase (2 e_p / d_p^2 - kappa_mean))``.
    - A first-order lag of ``lag_s`` (neuromuscular delay) smooths the sum, and the road-wheel
      angle changes by at most ``max_road_wheel_rate_radps`` (a driver's hands; None: no limit).
    """

    preview_time_s: float = 1.0
    min_preview_m: float = 6.0
    wheelbase_m: float = 3.875
    gain: float = 1.0
    lag_s: float = 0.08
    feedforward_time_s: float = 0.5
    understeer_gain_s2pm: float = 0.004
    max_road_wheel_rad: float = 0.6
    max_road_wheel_rate_radps: float | None = None


class PreviewDriver(Stateful):
    """Closed-loop steering towards a :class:`Path` (road-wheel angle, radians, left positive).

    Inputs: front-axle centre (x, y) [m], tractor heading yaw [rad], speed [m/s], step dt [s].
    """

    STATE = ("delta",)

    def __init__(self, params: DriverParams) -> None:
        self.p = params
        self.delta = 0.0

    def steer(self, path: Path, x: float, y: float, yaw: float, speed: float, dt: float) -> float:
        p = self.p
        v = abs(speed)
        i = path.nearest(x, y)
        kappa = float(np.interp(path.s[i] + p.feedforward_time_s * v, path.s, path.curvature))
        ff = math.atan(p.wheelbase_m * kappa) + p.understeer_gain_s2pm * v * v * kappa
        d_p = max(p.min_preview_m, p.preview_time_s * v)
        qx, qy = x + d_p * math.cos(yaw), y + d_p * math.sin(yaw)
        j1 = min(len(path.X), i + int(3 * d_p / PATH_STEP_M) + 10)
        j = i + int(np.argmin((path.X[i:j1] - qx) ** 2 + (path.Y[i:j1] - qy) ** 2))
        ex, ey = path.X[j] - x, path.Y[j] - y
        e_p = -ex * math.sin(yaw) + ey * math.cos(yaw)  # path offset at the preview point, tractor frame
        # feedback on the curvature error only: the path's own bend over the preview is fed forward
        window = path.curvature[i:j + 1]
        bend = float(window.sum()) / window.size  # np.mean's own sum and division, without its overhead
        fb = p.gain * math.atan(p.wheelbase_m * (2.0 * e_p / (ex * ex + ey * ey + 1e-9) - bend))
        target = max(-p.max_road_wheel_rad, min(p.max_road_wheel_rad, ff + fb))
        a = dt / (p.lag_s + dt) if p.lag_s > 0 else 1.0
        change = a * (target - self.delta)
        if p.max_road_wheel_rate_radps is not None:
            limit = p.max_road_wheel_rate_radps * dt
            change = max(-limit, min(limit, change))
        self.delta += change
        return self.delta


def constant(value: float) -> Callable[[float], float]:
    return lambda t: value


def piecewise_linear(points: list[tuple[float, float]]) -> Callable[[float], float]:
    ts = np.array([p[0] for p in points])
    vs = np.array([p[1] for p in points])
    return lambda t: float(np.interp(t, ts, vs))


def lane_change_segments(offset_m: float, lengths: list[tuple[float, float]], x0: float) -> tuple[
        list[LaneChangeSegment], float]:
    """Segments for a sequence of (length, delta-offset factor) pieces; 0 factor = straight."""
    segs = []
    x = x0
    for length, factor in lengths:
        if factor != 0.0:
            segs.append(LaneChangeSegment(x, length, factor * offset_m))
        x += length
    return segs, x


def circle_path(radius_m: float, lead_in_m: float, turn_angle_rad: float, left: bool = True) -> Path:
    """Straight lead-in along X, then a circular arc of ``radius_m`` (left or right turn)."""
    xs = np.arange(-50.0, lead_in_m, PATH_STEP_M)
    ys = np.zeros_like(xs)
    n = max(2, int(radius_m * turn_angle_rad / PATH_STEP_M))
    ang = np.linspace(0.0, turn_angle_rad, n)
    sign = 1.0 if left else -1.0
    ax = lead_in_m + radius_m * np.sin(ang)
    ay = sign * radius_m * (1.0 - np.cos(ang))
    return Path(np.concatenate([xs, ax[1:]]), np.concatenate([ys, ay[1:]]))


def speed_law(spec: object) -> Callable[[float], float]:
    """Target speed [m/s] over time [s] of a manoeuvre section (``speed_kmh`` or
    ``speed_profile``)."""
    profile = spec.speed_profile  # type: ignore[attr-defined]
    return piecewise_linear([(t, s / 3.6) for t, s in profile]) if profile else constant(spec.speed_kmh / 3.6)  # type: ignore[attr-defined]
