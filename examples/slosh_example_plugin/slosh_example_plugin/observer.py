"""Observer ``lagged-quasi-static`` (registered on import, found through the
``slosh_cosim.observers`` entry point). What an observer gets and gives:
:class:`cosim.observers.ObserverInputs` (IMU a_y [m/s^2] and roll rate [rad/s] with noise, the
float-board reading [rad] or None, sensor_ok) -> :class:`cosim.observers.base.Estimate` (SP
angle [rad], (Fy, Fz, Mx) [N, N, N m] on the tank, tank axes). With ``STATE`` (via
``Stateful``) its runs resume from their checkpoints."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cosim.common.state import Stateful
from cosim.contract import SensorContext
from cosim.observers.base import Estimate, ObserverInputs, parse_options, register
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.physics.tank import EllipticalTank
from slosh_example_plugin.lag import lag_step, loads


@dataclass(frozen=True)
class LagObserverOptions:
    tau_s: float = 0.5
    gain: float = 0.2  # how far each clean board reading pulls the angle towards itself [-]


@register("lagged-quasi-static")
class LaggedQuasiStaticObserver(Stateful):
    """The lagged quasi-static liquid, nudged towards the float-board reading (example plugin)."""

    STATE = ("track", "theta")

    def __init__(self, *, tank: EllipticalTank, fill: float, model_params: dict, options: dict,
                 sensor: SensorContext) -> None:
        self.opt: LagObserverOptions = parse_options(f"observer.{self.name}", LagObserverOptions, options)
        self.tank, self.fill = tank, fill
        self.track = InputTrack(ImuOptions(), tank.g_mps2)
        self.reset()

    def reset(self) -> None:
        self.track.reset()
        self.theta = 0.0

    def update(self, inp: ObserverInputs) -> Estimate:
        if self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s):
            self.theta = lag_step(self.theta, self.track.u, inp.dt_s, self.opt.tau_s, self.tank.g_mps2)
        used = inp.sensor_ok and inp.theta_surf_rad is not None
        if used:
            self.theta += self.opt.gain * (float(inp.theta_surf_rad) - self.theta)  # type: ignore[arg-type]
        fy, fz, mx = loads(self.tank, self.fill, self.theta, self.track.u)
        return Estimate(self.theta, (float(fy), float(fz), float(mx)), {"sensor_used": 1.0 if used else 0.0})


__all__: list[Any] = ["LaggedQuasiStaticObserver"]
