"""Which sample an observer takes: the step it integrates over (checked), and the float-board
reading it may use (raw or smoothed; flagged samples and an optional hold-off after them
skipped)."""

from __future__ import annotations

import math

from cosim.common.errors import ParameterError
from cosim.common.state import Stateful
from cosim.observers.base import ObserverInputs


def checked_dt(inp: ObserverInputs, where: str) -> float:
    """``inp.dt_s`` if it is a finite positive step, else a clear error."""
    dt = float(inp.dt_s)
    if not (dt > 0.0 and math.isfinite(dt)):
        raise ParameterError(f"{where}.update(t_s={inp.t_s:g}).dt_s", inp.dt_s, "0 < dt_s (finite)")
    return dt


READINGS = ("raw", "smoothed")
"""Which float-board reading an observer takes: the board's own (``raw``) or the sensing
chain's Luenberger output (``smoothed``, the seed's)."""


def sensor_reading(inp: ObserverInputs, raw: bool = False) -> float | None:
    """The usable float-board reading of this update [rad] (raw or smoothed), or None
    (missing or flagged)."""
    v = inp.theta_surf_raw_rad if raw else inp.theta_surf_rad
    if v is None or not inp.sensor_ok:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


class SensorGate(Stateful):
    """Which float-board readings an observer uses.

    A flagged sample (``sensor_ok`` False: saturated board, broken surface) is not used, and
    neither are the readings of the next ``holdoff_s`` seconds (for the smoothed reading: the
    smoother has only propagated its model across the gap, rate held, so just after a flag it
    is off by roughly rate x gap and needs about 1 s, double pole at -5 1/s, to re-converge).
    Missing readings (None, NaN) are skipped without a hold-off. ``raw``: the board's own
    reading instead of the smoothed one.
    """

    STATE = ("_t_flag",)

    def __init__(self, holdoff_s: float, raw: bool = False) -> None:
        self.holdoff_s = holdoff_s
        self.raw = raw
        self.reset()

    def reset(self) -> None:
        self._t_flag = -math.inf

    def reading(self, inp: ObserverInputs) -> float | None:
        if not inp.sensor_ok:
            self._t_flag = float(inp.t_s)
            return None
        if float(inp.t_s) - self._t_flag < self.holdoff_s:
            return None
        return sensor_reading(inp, self.raw)
