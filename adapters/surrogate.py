"""In-process surrogate fluid backends: the pendulum, quasi-static and rigid-liquid models, and
the modal liquid (``modal``: :class:`ModalFluidOptions`).

Options (scenario ``fluid:`` section besides ``backend``):
    params: parameter overrides of the pendulum (fields of the kind's parameter set; missing
        fields come from the linear-theory defaults, :func:`cosim.pendulum.defaults.with_overrides`), or
    params_file: a YAML file holding such a mapping (e.g. a fitted parameter file);
    internal_step_s: RK4 step inside one macro step [s] (the macro step must be a whole
        multiple of it);
    frequency_scale, damping_scale: make this liquid differ on purpose from the parameters
        above (natural frequencies and dampings scaled, :func:`cosim.pendulum.defaults.scaled_params`),
        e.g. a "truth" that an observer's default model does not match exactly.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from cosim.adapters.registry import register
from cosim.contract import Capability, FluidInit, FluidReply, whole_steps
from cosim.physics.tank import EllipticalTank

if TYPE_CHECKING:
    from cosim.pendulum.kernels import Stepper
    from cosim.pendulum.models import PendulumModel, SloshModel
    from cosim.sensing.surface import SurfaceDescription

# the pendulum stack (sympy-derived kernels) is imported when a surrogate starts: reading a
# scenario only needs the options model below


class SurrogateOptions(BaseModel):
    """Options of the in-process surrogate backends."""

    model_config = ConfigDict(extra="forbid")
    params: dict[str, float] | None = Field(None, description="pendulum parameter overrides (units in the names)")
    params_file: str | None = Field(None, description="YAML file of pendulum parameters (relative to the scenario)")
    internal_step_s: float = Field(0.001, gt=0.0, le=0.1, description="RK4 step inside a macro step [s]")
    frequency_scale: float = Field(1.0, gt=0.5, lt=2.0, description="scale the natural frequencies [-]")
    damping_scale: float = Field(1.0, ge=0.0, le=20.0, description="scale the dampings [-]")

    def scenario_problems(self, tank: EllipticalTank, fill: float, macro_step_s: float) -> list[tuple[str, str]]:
        """The RK4 step must divide the macro step (:class:`cosim.contract.ScenarioCheckedOptions`)."""
        if whole_steps(self.internal_step_s, macro_step_s) is None:
            return [("internal_step_s", f"got {self.internal_step_s:g} s; allowed: a step that divides the macro "
                                        f"step {macro_step_s:g} s a whole number of times")]
        return []


class SurrogateFluid:
    """A :class:`cosim.contract.FluidAdapter` over a :class:`SloshModel` in this process."""

    capabilities: frozenset[str] = frozenset({Capability.CHECKPOINT, Capability.SURFACE})

    def __init__(self, kind: str, options: dict[str, Any] | None = None, base_dir: Path | None = None) -> None:
        self.name = kind
        self.kind = kind
        self.options = SurrogateOptions(**(options or {}))
        self.base_dir = base_dir or Path.cwd()
        self.model: SloshModel | None = None
        self.x = np.zeros(0)
        self.state_names: tuple[str, ...] = ()
        self._nsub = 1
        self._last_loads = np.zeros(3)
        self._u = np.zeros(5)
        self._stepper: Stepper | None = None
        self._phase = "created"

    def _params(self, init: FluidInit):
        from cosim.pendulum.defaults import scaled_params, with_overrides

        if self.kind in ("quasi-static", "rigid"):
            return None
        values: dict[str, Any] = {}
        if self.options.params_file:
            from cosim.pendulum.params_file import read_params_file

            # kind and fill were checked when the scenario was loaded (cosim.config.scenario)
            values.update(read_params_file((self.base_dir / self.options.params_file).resolve(), "fluid.params_file",
                                            fill=init.fill))
        if self.options.params:
            values.update(self.options.params)
        params = with_overrides(self.kind, init.tank, init.fill, values, where="fluid.params.")
        if self.options.frequency_scale != 1.0 or self.options.damping_scale != 1.0:
            params = scaled_params(params, self.options.frequency_scale, self.options.damping_scale)
        return params

    def _make_model(self, init: FluidInit) -> SloshModel:
        """The model this backend steps (options checked against the scenario's macro step)."""
        from cosim.pendulum.models import make_model

        model = make_model(self.kind, init.tank, init.fill, self._params(init))
        for name, reason in self.options.scenario_problems(init.tank, init.fill, init.macro_step_s):
            raise ValueError(f"fluid.{name}: {reason}")
        self._nsub = whole_steps(self.options.internal_step_s, init.macro_step_s) or 1
        return model

    def start(self, init: FluidInit) -> FluidReply:
        from cosim.pendulum.models import PendulumModel

        if self._phase != "created":
            raise RuntimeError(f"{self.name}: start() called twice")
        self.model = self._make_model(init)
        self.x = self.model.rest_state()
        # pendulums step through a Stepper: pointers prepared once, one C call per step
        self._stepper = self.model.stepper(self.x[None, :]) if isinstance(self.model, PendulumModel) else None
        n = self.model.state_size // 2  # angles, then rates
        self.state_names = tuple(f"theta{i + 1}_rad" for i in range(n)) + tuple(
            f"theta{i + 1}_rate_radps" for i in range(n))
        self._phase = "running"
        u = np.zeros(5)
        self._last_loads = self.model.loads(self.x, u)
        return FluidReply(self._last_loads, self._last_loads, self.model.surface_angle(self.x, u), self.x.copy())

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        if self._phase != "running" or self.model is None:
            raise RuntimeError(f"{self.name}: step() before start()")
        if self._stepper is not None:
            loads = self._stepper.step(u0, u1, dt_s, self._nsub)[0].copy()
            self.x = self._stepper.x[0].copy()
        else:
            self.x = self.model.step(self.x, u0, dt_s, u1, self._nsub)
            loads = self.model.loads(self.x, u1)
        self._u = np.array(u1, dtype=float)
        mean = 0.5 * (loads + self._last_loads)
        self._last_loads = loads
        return FluidReply(loads, mean, self.model.surface_angle(self.x, u1), self.x.copy())

    def surface(self) -> SurfaceDescription:
        """The free surface implied by the current state (:func:`cosim.sensing.surface.surface_from_model`)."""
        from cosim.sensing.surface import surface_from_model

        if self.model is None:
            raise RuntimeError(f"{self.name}: surface() before start()")
        return surface_from_model(self.model, self.x, self._u)

    def checkpoint(self) -> dict[str, np.ndarray]:
        token = {"x": self.x.copy(), "last_loads": self._last_loads.copy(), "u": self._u.copy()}
        if self._stepper is not None:  # a memory damping's breaking intensities (zeros without)
            token["intensity"] = self._stepper.intensity[0].copy()
        return token

    def restore(self, token: dict[str, np.ndarray]) -> None:
        self.x, self._last_loads = np.array(token["x"], float), np.array(token["last_loads"], float)
        self._u = np.array(token["u"], float)
        if self._stepper is not None:
            state = {"x": self.x[None, :]}  # without intensities (a token from before them): zeros
            if "intensity" in token:
                state["intensity"] = np.asarray(token["intensity"], float)[None, :]
            self._stepper.set_state(state)

    def close(self) -> None:
        self._phase = "closed"

    def truth_model(self) -> PendulumModel | None:
        """The pendulum stepped here (None for the quasi-static, rigid and modal liquids)."""
        from cosim.pendulum.models import PendulumModel

        return self.model if isinstance(self.model, PendulumModel) else None


class ModalFluidOptions(BaseModel):
    """Options of the ``modal`` backend (:class:`cosim.physics.modal_model.ModalOptions`): linear theory,
    nothing fitted."""

    model_config = ConfigDict(extra="forbid")
    n_modes: int = Field(2, ge=1, le=10, description="modes with dynamics; higher ones are quasi-static")
    damping_ratio: float = Field(0.02, ge=0.0, le=1.0, description="modal damping ratio of every mode [-]")
    frequency_law: Literal["fixed", "tilted"] = Field(
        "tilted", description="tilted: the frequencies follow the specific force (effective gravity, tilted surface)")
    frequency_scale: float = Field(1.0, gt=0.5, lt=2.0, description="scale the natural frequencies [-]")
    mode1_moment: Literal["tilted-cg", "linear"] = Field("tilted-cg", description="mode 1's roll moment law")


class ModalFluid(SurrogateFluid):
    """The ``modal`` backend: :class:`cosim.physics.modal_model.ModalSloshModel` stepped in process
    (exact transitions: no internal step)."""

    def __init__(self, options: dict[str, Any] | None = None, base_dir: Path | None = None) -> None:
        self.modal = ModalFluidOptions(**(options or {}))
        super().__init__("modal", {}, base_dir)

    def _make_model(self, init: FluidInit) -> SloshModel:
        from cosim.physics.modal_model import ModalOptions, ModalSloshModel

        o = self.modal
        return ModalSloshModel(init.tank, init.fill, ModalOptions(o.n_modes, o.damping_ratio, o.frequency_scale,
                                                                  o.mode1_moment, o.frequency_law))


_DESCRIPTIONS = {
    "dmtp": "double-mass trammel pendulum (2 DOF), in process",
    "tpsp": "trammel + single pendulum in parallel (2 DOF), in process",
    "sp": "single pendulum (1 DOF), in process",
    "linear-sp": "linearised single pendulum (1 DOF), in process",
    "tp": "trammel pendulum (1 DOF), in process",
    "quasi-static": "quasi-static liquid (exact tilted-surface c.g.), in process",
    "rigid": "liquid frozen as a rigid body, in process",
}


def _factory(kind: str):
    def make(options: dict[str, Any] | None = None, base_dir: Path | None = None) -> SurrogateFluid:
        return SurrogateFluid(kind, options, base_dir)

    return make


for _kind, _desc in _DESCRIPTIONS.items():
    register(_kind, _desc, SurrogateOptions, SurrogateFluid.capabilities)(_factory(_kind))
register("modal", "first lateral modes over the exact quasi-static liquid (linear theory, any fill, nothing fitted), "
         "in process", ModalFluidOptions, ModalFluid.capabilities)(ModalFluid)
