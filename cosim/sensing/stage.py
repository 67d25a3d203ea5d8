"""The sensing chain as one coordinator stage: surface -> (render -> image pipeline) ->
float board + level meter -> Luenberger smoother.

Call order: ``SensingStage(config, tank, fill)`` -> ``update(t_s, surface, rng)`` once per
sensor period, times on the grid ``t_0 + k / rate_Hz`` with k increasing (the first call sets
t_0; a skipped period is allowed and only propagates the smoother; off-grid or non-increasing
times raise). The stage reads the surface it is given and never touches the coordinator.

Using the readings: a sample is a measurement only when ``quality_ok and not saturated``;
``saturated`` samples are clipped at the board's +-range (or outside the fill design window),
``quality_ok = False`` samples carry NaN in ``theta_surf_measured_rad``. The smoother takes
only measurements: across flagged samples it propagates its model (a clipped reading is not
the surface, and every observer that models the smoother assumes exactly this).
``theta_surf_true_rad`` is what a perfect board would read on the same surface
(:func:`cosim.sensing.floatboard.ideal_board_reading`), the reference for the chain's error.
The chain's settings are :class:`cosim.sensing.config.SensingConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.common.errors import SloshCosimError, check_range
from cosim.common.state import Stateful
from cosim.physics.tank import EllipticalTank
from cosim.sensing.config import SensingConfig
from cosim.sensing.floatboard import FloatBoardSensor, ideal_board_reading
from cosim.sensing.pipeline import ImagePipeline, surface_band_m
from cosim.sensing.render import Renderer
from cosim.sensing.smoother import LuenbergerSmoother
from cosim.sensing.surface import SurfaceDescription


@dataclass(frozen=True)
class SensorReading:
    """One sample of the sensing chain at time ``t_s``.

    Attributes:
        theta_surf_true_rad: ideal board reading of the surface [rad] (tank axes).
        theta_surf_measured_rad: the chain's reading [rad]; NaN when quality_ok is False.
        theta_surf_smoothed_rad, theta_surf_rate_radps: Luenberger output [rad, rad/s].
        mean_height_m: measured liquid level at the rod above the tank bottom [m] (NaN when
            no surface was seen).
        quality_ok: the image pipeline accepted the frame (always True without images).
        saturated: board at a stop or fill outside the design window.
        flags: comma-separated reasons for quality / saturation, empty when clean.
        frame: the rendered frame (h, w) uint8 when store_frames, else None.
    """

    t_s: float
    theta_surf_true_rad: float
    theta_surf_measured_rad: float
    theta_surf_smoothed_rad: float
    theta_surf_rate_radps: float
    mean_height_m: float
    quality_ok: bool
    saturated: bool
    flags: str
    frame: np.ndarray | None = None


READING_UNITS: dict[str, str] = {
    "t_s": "s", "theta_surf_true_rad": "rad", "theta_surf_measured_rad": "rad",
    "theta_surf_smoothed_rad": "rad", "theta_surf_rate_radps": "rad/s", "mean_height_m": "m",
    "quality_ok": "bool", "saturated": "bool", "flags": "text",
}
"""Units of the recordable SensorReading fields (everything but ``frame``)."""


class SensingStage(Stateful):
    """The virtual free-surface sensor of one tank at one fill (module docstring)."""

    STATE = ("smoother", "renderer", "_t0", "_k")

    def __init__(self, config: SensingConfig, tank: EllipticalTank, fill: float) -> None:
        self.config = config
        self.tank = tank
        self.fill = check_range("fill", fill, gt=0.0, lt=1.0, why="area fill ratio")
        self.board = FloatBoardSensor(tank, self.fill, config.board_geometry(tank), config.meter(),
                                      config.board_length_m(tank, self.fill))
        self.board_length_m = self.board.board_length_m
        self.smoother = LuenbergerSmoother(config.smoother_poles_radps, 1.0 / config.rate_Hz,
                                           config.smoother_omega_radps)
        self.renderer: Renderer | None = None
        self.pipeline: ImagePipeline | None = None
        if config.use_images:
            self.renderer = Renderer(tank, config.render_config())
            self.pipeline = ImagePipeline(tank, self.renderer.geometry)
            self.z_band_m = surface_band_m(tank, self.fill, self.board_length_m)
        self._t0: float | None = None
        self._k = -1

    def _advance_clock(self, t_s: float) -> int:
        """Sample index of ``t_s``; raises for off-grid or non-increasing times."""
        rate = self.config.rate_Hz
        if self._t0 is None:
            self._t0 = float(t_s)
        kf = (float(t_s) - self._t0) * rate
        k = round(kf)
        if abs(kf - k) > 1e-6 or k <= self._k:
            raise SloshCosimError(
                f"sensing stage at t={t_s!r} s: updates must be on the grid t0 + k/{rate:g} Hz with k "
                f"increasing (t0={self._t0!r} s, last k={self._k}, this k={kf:.6f})")
        skipped = k - self._k - 1 if self._k >= 0 else 0
        self._k = k
        return skipped

    def ideal(self, surface: SurfaceDescription) -> tuple[float, float]:
        """What a perfect board reads on ``surface`` (:func:`ideal_board_reading`): a pure
        function of the surface, so whoever holds it can compute it."""
        return ideal_board_reading(surface, self.tank, self.board_length_m)

    def update(self, t_s: float, surface: SurfaceDescription, rng: np.random.Generator | None = None,
               ideal: tuple[float, float] | None = None) -> SensorReading:
        """Sense ``surface`` at ``t_s`` [s]. ``rng`` is needed for image noise and the
        ``uniform`` meter error model; ``ideal``: :meth:`ideal` of this surface if the caller
        has it already (the observation chain computes it in the loop's process, beside the
        chain's own)."""
        for _ in range(self._advance_clock(t_s)):
            self.smoother.predict()
        L = self.board_length_m
        theta_true, z_true = self.ideal(surface) if ideal is None else ideal
        frame, flags, quality_ok = None, [], True
        if self.renderer is not None and self.pipeline is not None:
            # only the part of the frame the pipeline reads, unless the whole frame is kept
            window = None if self.config.store_frames else self.pipeline.window(L, self.z_band_m)
            frame = self.renderer.render(surface, rng, window)
            res = self.pipeline.process(frame, L, self.z_band_m)
            theta_seen, z_seen, quality_ok = res.theta_rad, res.z_rod_m, res.quality_ok
            if res.flags:
                flags.append(res.flags)
        else:
            theta_seen, z_seen = theta_true, z_true
            if not (math.isfinite(theta_seen) and math.isfinite(z_seen)):
                quality_ok = False
                flags.append("no surface under the board")
        reading = self.board.measure(theta_seen, z_seen, rng)
        if reading.flags:
            flags.append(reading.flags)
        theta_meas = reading.theta_rad if quality_ok else math.nan
        smoothed, rate = self.smoother.update(math.nan if reading.saturated else theta_meas)
        return SensorReading(float(t_s), float(theta_true), float(theta_meas), smoothed, rate,
                             float(reading.mean_height_m) if quality_ok else math.nan, bool(quality_ok),
                             bool(reading.saturated), ",".join(flags),
                             frame if self.config.store_frames else None)
