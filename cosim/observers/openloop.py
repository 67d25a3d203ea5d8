"""Open-loop observers: a model driven by the conditioned IMU signals only (no float board).

- ``open-loop-sp``: the controller's linearised SP itself; its angle is the estimate and
  its loads are the SP force formula.
- ``open-loop-dmtp``: the DMTP; its angles fused to the SP angle (g2, eq. 30, method
  selectable) and put into the SP force formula (the seed's Fig. 16e-f comparison); the
  DMTP's own loads are in ``extra`` (``Fy_model``, ``Fz_model``, ``Mx_model``).

These are the baselines of the seed's Fig. 16g ratios: the sloshing state drifts in phase
whenever the model's natural frequency differs from the liquid's (seed Fig. 9b).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.common.errors import check_range
from cosim.common.state import Stateful
from cosim.contract import SensorContext
from cosim.observers.base import Estimate, ObserverInputs, model_params_for, parse_options, register
from cosim.observers.dmtp_angles import fused_rate
from cosim.observers.imu import ImuOptions, InputTrack
from cosim.observers.readings import checked_dt
from cosim.observers.sp_loads import SPLoads
from cosim.pendulum import FUSION_METHODS, AngleFusion, PendulumModel, make_model
from cosim.physics.tank import EllipticalTank


@dataclass(frozen=True)
class OpenLoopOptions:
    """Options of the open-loop observers.

    Attributes:
        imu: options of :class:`cosim.observers.imu.ImuOptions`.
        nsub: RK4 sub-steps per observer update.
        fusion: DMTP -> SP angle fusion (``cg``, ``conv21``, ``conv22``); DMTP only.
    """

    imu: dict[str, Any] = field(default_factory=dict)
    nsub: int = 1
    fusion: str = "conv22"

    def __post_init__(self) -> None:
        check_range("nsub", self.nsub, ge=1, le=1000)
        if self.fusion not in FUSION_METHODS:
            raise ValueError(f"fusion: got {self.fusion!r}; allowed: {list(FUSION_METHODS)}")


class _OpenLoop(Stateful):
    kind = ""
    name = ""
    OPTIONS = OpenLoopOptions
    STATE = ("track", "_stepper")

    def __init__(self, *, tank: EllipticalTank, fill: float, model_params: dict, options: dict,
                 sensor: SensorContext) -> None:
        self.opt: OpenLoopOptions = parse_options(f"observer.{self.name}", OpenLoopOptions, options)
        imu = parse_options(f"observer.{self.name}.imu", ImuOptions, self.opt.imu)
        model = make_model(self.kind, tank, fill, model_params_for(self.kind, tank, fill, model_params))
        assert isinstance(model, PendulumModel)
        self.model = model
        self.sp = SPLoads(tank, fill, model_params_for("linear-sp", tank, fill, model_params))
        self.track = InputTrack(imu, tank.g_mps2)
        self._stepper = model.stepper()
        self.reset()

    def reset(self) -> None:
        self.track.reset()
        self._stepper.reset(self.model.rest_state())

    def _advance(self, inp: ObserverInputs) -> np.ndarray:
        """Condition the IMU sample, step the model; returns the state after the step."""
        if self.track.advance(inp.imu_ay_mps2, inp.imu_roll_rate_radps, inp.dt_s):
            assert self.track.u_prev is not None  # advance() says a step is due
            self._stepper.step(self.track.u_prev, self.track.u, checked_dt(inp, f"observer.{self.name}"),
                               self.opt.nsub, with_loads=True)
        else:
            self._stepper.step(self.track.u, self.track.u, 0.0, 1, with_loads=True)  # loads at rest
        return self._stepper.x[0]


@register("open-loop-sp")
class OpenLoopSP(_OpenLoop):
    """Linearised SP driven by the conditioned IMU signals only (the controller's own model)."""

    kind = "linear-sp"

    def update(self, inp: ObserverInputs) -> Estimate:
        x = self._advance(inp)
        loads = self.sp.loads(float(x[0]), float(x[1]), self.track.u)
        return Estimate(float(x[0]), loads, {"theta_rate_radps": float(x[1])})


@register("open-loop-dmtp")
class OpenLoopDMTP(_OpenLoop):
    """DMTP driven by the conditioned IMU signals only, fused to the SP angle (g2)."""

    kind = "dmtp"

    def __init__(self, **kw: Any) -> None:
        super().__init__(**kw)
        self.fusion = AngleFusion.for_dmtp(self.model.params, self.opt.fusion)

    def update(self, inp: ObserverInputs) -> Estimate:
        x = self._advance(inp)
        th = self.fusion.fuse(float(x[0]), float(x[1]))  # eq. (30)
        dth = fused_rate(self.fusion, x)
        loads = self.sp.loads(th, dth, self.track.u)
        fy, fz, mx = self._stepper.loads[0]  # the DMTP's own loads at the end of the step
        extra = {"theta1_rad": float(x[0]), "theta2_rad": float(x[1]), "theta_rate_radps": dth,
                 "Fy_model": float(fy), "Fz_model": float(fz), "Mx_model": float(mx)}
        return Estimate(th, loads, extra)
