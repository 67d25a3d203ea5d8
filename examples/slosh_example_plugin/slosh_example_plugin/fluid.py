"""Fluid backend ``lagged-quasi-static`` (registered on import, found through the
``slosh_cosim.fluids`` entry point): the contract is :class:`cosim.contract.FluidAdapter`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from cosim.adapters.registry import register
from cosim.contract import FluidInit, FluidReply
from cosim.sensing.surface import SurfaceLine
from slosh_example_plugin.lag import lag_step, loads


class LagOptions(BaseModel):
    """Options of ``fluid: {backend: lagged-quasi-static, ...}`` (shown by ``slosh-cosim list``)."""

    model_config = ConfigDict(extra="forbid")
    tau_s: float = Field(0.5, gt=0.0, le=60.0, description="time constant of the surface's lag [s]")


class LaggedQuasiStatic:
    name = "lagged-quasi-static"
    capabilities = frozenset({"checkpoint", "surface"})  # "surface": the float board can read it
    state_names = ("theta_rad",)

    def __init__(self, options: dict[str, Any] | None = None, base_dir: Path | None = None) -> None:
        self.opt = LagOptions.model_validate(options or {})

    def start(self, init: FluidInit) -> FluidReply:
        self.tank, self.fill, self.theta = init.tank, init.fill, 0.0
        self._last = loads(self.tank, self.fill, 0.0, np.zeros(5))
        return FluidReply(self._last, self._last, 0.0, np.array([0.0]))

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        self.theta = lag_step(self.theta, 0.5 * (u0 + u1), dt_s, self.opt.tau_s, self.tank.g_mps2)
        end = loads(self.tank, self.fill, self.theta, u1)
        mean, self._last = 0.5 * (end + self._last), end
        return FluidReply(end, mean, self.theta, np.array([self.theta]))

    def surface(self) -> SurfaceLine:
        """A plane at the lagged angle, at the height that holds the liquid's area."""
        return SurfaceLine(self.theta, self.tank.surface_offset_m(self.fill, self.theta))

    def checkpoint(self) -> dict[str, np.ndarray]:
        return {"theta": np.array(self.theta), "last": self._last.copy()}

    def restore(self, token: dict[str, np.ndarray]) -> None:
        self.theta, self._last = float(token["theta"]), np.array(token["last"], float)

    def truth_model(self) -> None:
        """Not a pendulum: no truth SP angle for the observers' comparison."""
        return None

    def close(self) -> None:
        pass


@register("lagged-quasi-static", "liquid surface lagging the quasi-static angle (example plugin)", LagOptions,
          LaggedQuasiStatic.capabilities)
def make(options: dict[str, Any] | None = None, base_dir: Path | None = None) -> LaggedQuasiStatic:
    return LaggedQuasiStatic(options, base_dir)
