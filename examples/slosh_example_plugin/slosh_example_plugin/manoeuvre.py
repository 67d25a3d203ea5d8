"""Manoeuvre ``fishhook`` (registered on import, found through the ``slosh_cosim.manoeuvres``
entry point): the NHTSA-style open-loop fishhook, a steering-wheel ramp to one side, a hold,
a fast ramp through to the other side and a hold there. What a manoeuvre plugin gives: its
``manoeuvre:`` section as a pydantic model (a :class:`cosim.config.scenario.PluginManoeuvreSpec`
subclass: its own fields beside ``type`` and the speed) whose ``build()`` returns a
:class:`cosim.vehicle.driver.Manoeuvre` (a path for the driver, or a steering-wheel angle [rad, + left]
over time since the start [s], and the speed law [m/s])."""

from __future__ import annotations

import math

from pydantic import Field

from cosim.config.scenario import PluginManoeuvreSpec, register_manoeuvre
from cosim.vehicle.driver import Manoeuvre, speed_law


@register_manoeuvre("fishhook")
class Fishhook(PluginManoeuvreSpec):
    """Open-loop fishhook: ramp to one side, hold, ramp through to the other side, hold."""

    steering_wheel_deg: float = Field(90.0, gt=0.0, le=720.0, description="steering-wheel amplitude [deg]")
    rate_degps: float = Field(720.0, gt=0.0, le=2000.0, description="steering-wheel rate of the ramps [deg/s]")
    dwell_s: float = Field(0.25, ge=0.0, le=10.0, description="hold at the first side [s]")
    start_s: float = Field(1.0, ge=0.0, description="when the first ramp starts [s]")

    def build(self) -> Manoeuvre:
        amp, t0, dwell = math.radians(self.steering_wheel_deg), self.start_s, self.dwell_s
        ramp = self.steering_wheel_deg / self.rate_degps  # time of one ramp to full angle [s]

        def steer(t: float) -> float:
            tau = t - t0
            if tau <= 0.0:
                return 0.0
            if tau <= ramp:
                return amp * tau / ramp
            tau -= ramp + dwell
            if tau <= 0.0:
                return amp
            return amp * max(-1.0, 1.0 - tau / ramp)  # through zero to the other side in two ramps

        return Manoeuvre("fishhook", None, steer, speed_law(self))
