"""The driver's manoeuvre from a scenario's ``manoeuvre:`` section: the reference path (lane
changes, steady turns) or the open-loop steering-wheel angle (step and sine steers), and the
speed law.

The driver (:mod:`cosim.vehicle.driver`) knows paths and steering, not scenarios; this module
translates one into the other, so that the driver imports nothing of the configuration.
"""

from __future__ import annotations

import math
from typing import Any

from cosim.config.scenario import PluginManoeuvreSpec
from cosim.vehicle.driver import Manoeuvre, Path, circle_path, lane_change_segments, speed_law


def build_manoeuvre(spec: Any) -> Manoeuvre:
    """The driver's :class:`Manoeuvre` from a scenario's manoeuvre section (a plugin's section
    builds itself)."""
    if isinstance(spec, PluginManoeuvreSpec):
        man = spec.build()
        if not isinstance(man, Manoeuvre):
            raise TypeError(f"manoeuvre {spec.type!r}: build() returned {type(man).__name__}, "
                            "not a cosim.vehicle.driver.Manoeuvre")
        return man
    kind = spec.type
    speed = speed_law(spec)
    sign = -1.0 if getattr(spec, "direction", "left") == "right" else 1.0
    if kind in ("cdlc", "dlc", "slc"):
        s = spec
        if kind == "slc":
            pieces = [(s.change_length_m, sign)]
        else:
            pieces = [(s.change_length_m, sign), (s.hold_length_m, 0.0), (s.return_length_m, -sign)]
            if kind == "cdlc":
                pieces = pieces + [(s.gap_m, 0.0)] + pieces
        segs, x_end = lane_change_segments(s.offset_m, pieces, s.lead_in_m)
        path = Path.from_offsets(segs, x_end + 3000.0, s.shape)
        return Manoeuvre(kind, path, None, speed)
    if kind == "steady_turn":
        path = circle_path(spec.radius_m, spec.lead_in_m, math.radians(spec.turn_deg), left=sign > 0)
        return Manoeuvre(kind, path, None, speed)
    if kind == "step_steer":
        final = math.radians(spec.steering_wheel_deg)
        t0, ramp = spec.start_s, spec.ramp_s
        return Manoeuvre(kind, None, lambda t: final * min(1.0, max(0.0, (t - t0) / ramp)), speed)
    if kind == "sine_steer":
        amp, f, t0, cyc = math.radians(spec.amplitude_deg), spec.frequency_Hz, spec.start_s, spec.cycles

        def sine(t: float) -> float:
            tau = t - t0
            return amp * math.sin(2 * math.pi * f * tau) if 0.0 <= tau <= cyc / f else 0.0

        return Manoeuvre(kind, None, sine, speed)
    raise ValueError(f"manoeuvre.type: got {kind!r}")
