"""Settings of the float-board sensing chain (the scenario's ``sensing:`` section).

Kept apart from the chain itself (:mod:`cosim.sensing.stage`) so that reading and validating a
scenario imports neither OpenCV nor SciPy's signal stack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.common.errors import ParameterError, check_range
from cosim.contract import SensorContext
from cosim.physics.tank import EllipticalTank
from cosim.sensing.floatboard import BoardGeometry, LevelMeter, max_board_length_m
from cosim.sensing.render import RenderConfig
from cosim.sensing.smoother import check_poles

BOARD_LENGTHS = ("pulley", "mode2-blind")
"""Named board lengths of ``SensingConfig.board_length``."""


@dataclass(frozen=True)
class SensingConfig:
    """Everything the sensing chain is configured by (validated on construction).

    Attributes:
        rate_Hz: sensor (frame) rate [Hz], <= meter_rate_Hz.
        use_images: True (default): render each surface and run the image pipeline (seed
            section 6.2, the mission's chain: ~0.12 ms per sample); False: the ideal board
            reading of the surface goes straight to the float board (~0.01-0.05 ms). The image
            path agrees with it to ~0.02 deg RMS on clean surfaces and adds the image effects
            (noise, splash / broken-surface rejection).
        store_frames: return each rendered frame in ``SensorReading.frame`` (needs use_images).
        width_px, height_px: image resolution [px].
        noise_sigma, gain_sigma, offset_sigma, gradient: camera / lighting noise
            (:class:`cosim.sensing.render.RenderConfig`); noise_sigma = 0 disables all noise.
        board_r_m, board_l_m: board hinge distance and rocker length [m]; None: scaled to the
            tank (:meth:`BoardGeometry.for_tank`: 0.30 / 0.33 m for the default tank).
        board_length: ``pulley`` (the seed's pulley sets the length from the fill,
            :meth:`BoardGeometry.board_length_m`), ``mode2-blind`` (the length at which the
            second sloshing mode gives no board slope, :func:`cosim.sensing.board_modes.
            mode2_blind_length_m`, capped at the longest board that stays on the surface over
            the board's range), or a length in metres.
        board_range_rad: board angle range +- [rad] (seed: 20 deg).
        fill_min, fill_max: fill design window [-] (seed: 0.5 .. 0.9).
        meter_accuracy_rel, meter_accuracy_abs_m: level-meter accuracy, the larger applies
            (seed: 0.5 %, 0.3 mm).
        meter_rate_Hz: level-meter sampling rate [Hz] (seed: up to 2500-4000 Hz).
        meter_error_model: ``quantise`` (deterministic), ``uniform`` (random) or ``none``.
        smoother_poles_radps: the two Luenberger poles [rad/s].
        smoother_omega_radps: oscillator frequency of the smoother's model [rad/s]; 0 (default):
            double integrator (see :mod:`cosim.sensing.smoother` for the lag this causes).
    """

    rate_Hz: float = 100.0
    use_images: bool = True
    store_frames: bool = False
    width_px: int = 160
    height_px: int = 120
    noise_sigma: float = 4.0
    gain_sigma: float = 0.05
    offset_sigma: float = 5.0
    gradient: float = 10.0
    board_r_m: float | None = None
    board_l_m: float | None = None
    board_length: str | float = "pulley"
    board_range_rad: float = math.radians(20.0)
    fill_min: float = 0.5
    fill_max: float = 0.9
    meter_accuracy_rel: float = 0.005
    meter_accuracy_abs_m: float = 0.3e-3
    meter_rate_Hz: float = 2500.0
    meter_error_model: str = "quantise"
    smoother_poles_radps: tuple[float, float] = (-5.0, -5.0)
    # scenario files validate this dataclass with pydantic: unknown keys are errors there
    __pydantic_config__ = {"extra": "forbid"}
    smoother_omega_radps: float = 0.0

    def __post_init__(self) -> None:
        check_range("sensing.rate_Hz", self.rate_Hz, gt=0.0, le=min(1000.0, self.meter_rate_Hz), unit="Hz",
                    why="at most 1000 Hz and at most meter_rate_Hz")
        if self.store_frames and not self.use_images:
            raise ParameterError("sensing.store_frames", True, "store_frames needs use_images = True")
        self.render_config()
        self.meter()
        check_poles(self.smoother_poles_radps)
        check_range("sensing.smoother_omega_radps", self.smoother_omega_radps, ge=0.0, le=100.0, unit="rad/s")
        BoardGeometry(**{"r_m": 0.30, "l_m": 0.33, **self._board_kwargs()})  # field ranges; the tank is checked later
        if isinstance(self.board_length, str):
            if self.board_length not in BOARD_LENGTHS:
                raise ParameterError("sensing.board_length", self.board_length,
                                     f"one of {list(BOARD_LENGTHS)} or a length in metres")
        else:
            check_range("sensing.board_length", self.board_length, gt=0.0, le=20.0, unit="m")

    def render_config(self) -> RenderConfig:
        return RenderConfig(width_px=self.width_px, height_px=self.height_px, noise_sigma=self.noise_sigma,
                            gain_sigma=self.gain_sigma, offset_sigma=self.offset_sigma, gradient=self.gradient)

    def meter(self) -> LevelMeter:
        return LevelMeter(self.meter_accuracy_rel, self.meter_accuracy_abs_m, self.meter_rate_Hz,
                          self.meter_error_model)

    def _board_kwargs(self) -> dict:
        kw: dict = {"range_rad": self.board_range_rad, "fill_min": self.fill_min, "fill_max": self.fill_max}
        if self.board_r_m is not None:
            kw["r_m"] = self.board_r_m
            kw["l_m"] = 1.1 * self.board_r_m
        if self.board_l_m is not None:
            kw["l_m"] = self.board_l_m
        return kw

    def board_geometry(self, tank: EllipticalTank) -> BoardGeometry:
        """The board geometry on ``tank`` (r, l scaled to the tank unless given)."""
        return BoardGeometry.for_tank(tank, **self._board_kwargs())

    def board_length_m(self, tank: EllipticalTank, fill: float) -> float:
        """The board length [m] on ``tank`` at ``fill`` (see ``board_length``)."""
        g = self.board_geometry(tank)
        if self.board_length == "pulley":
            return g.board_length_m(tank, fill)
        longest = max_board_length_m(tank, fill, g.range_rad)
        if self.board_length == "mode2-blind":
            from cosim.sensing.board_modes import mode2_blind_length_m

            return min(mode2_blind_length_m(tank, fill), longest)
        L = float(self.board_length)
        if L > longest:
            raise ParameterError("sensing.board_length", L,
                                 f"<= {longest:.3f} m, the longest board that stays on the surface at fill "
                                 f"{fill:g} over +-{math.degrees(g.range_rad):.0f} deg")
        return L

    def context(self, tank: EllipticalTank, fill: float) -> SensorContext:
        """What an observer fed by this chain knows of it."""
        return SensorContext(self.board_length_m(tank, fill), self.board_range_rad, self.rate_Hz,
                             tuple(float(p) for p in self.smoother_poles_radps),  # type: ignore[arg-type]
                             self.smoother_omega_radps)
