"""The small typed interfaces the coordinator talks through.

Backends and stages import this module, never the coordinator. Sensors and observers read;
only the coordinator sets inputs and steps.

Fluid adapter call order (checked by each adapter): ``start(init)`` -> ``step(request)`` * ->
``close()``; ``checkpoint()`` / ``restore(token)`` between steps where ``capabilities``
includes :attr:`Capability.CHECKPOINT` (any step: needed by implicit coupling) or
:attr:`Capability.RESTART` (a run on disk resumes from it). A checkpoint token is a dict of
numpy arrays, so the coordinator can also save it to disk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from cosim.physics.tank import EllipticalTank

KINEMATICS_NAMES = ("ay_mps2", "az_mps2", "roll_rad", "roll_rate_radps", "roll_acc_radps2")
"""Tank-centre kinematics u handed to fluid backends (see README, Conventions)."""


class Capability(StrEnum):
    """What a fluid backend can do besides stepping (``FluidAdapter.capabilities``; members
    are their own names as strings, so a backend may also list plain strings)."""

    SURFACE = "surface"
    """``surface()`` gives the free surface (the float board reads it; runs can record it)."""
    CHECKPOINT = "checkpoint"
    """``checkpoint()`` / ``restore()`` at any step (the implicit iteration rolls back with it)."""
    RESTART = "restart"
    """``checkpoint()`` says where the backend's own restart data are and ``restore()`` continues
    from them (at its write times: a run on disk resumes, no implicit coupling)."""


RESUMABLE = frozenset({Capability.CHECKPOINT, Capability.RESTART})
"""Either capability lets a run on disk continue from its checkpoint."""


@dataclass(frozen=True)
class FluidInit:
    """Everything a fluid backend needs before the first step.

    Attributes:
        tank: tank geometry and liquid; fill: area fill ratio.
        start_time_s: time of the first step; macro_step_s: coupling step [s].
        options: the backend's own options from the scenario (validated by the backend).
        work_dir: a folder of the run directory for the backend's logs (None outside a run).
    """

    tank: EllipticalTank
    fill: float
    start_time_s: float
    macro_step_s: float
    options: dict[str, Any] = field(default_factory=dict)
    work_dir: Path | None = None


@dataclass(frozen=True)
class FluidReply:
    """Result of one fluid step.

    Attributes:
        loads_end: (Fy [N], Fz [N], Mx [N m]) at the end of the step, tank axes, Mx about the
            tank centre, loads of the liquid ON the tank.
        loads_mean: the same as step means (trapezoid of start and end).
        surface_angle_rad: equivalent free-surface angle in tank axes.
        state: the backend's state vector (recorded, e.g. pendulum angles and rates).
        diagnostics: free-form numbers (solver iterations, Courant number, ...).
    """

    loads_end: np.ndarray
    loads_mean: np.ndarray
    surface_angle_rad: float
    state: np.ndarray
    diagnostics: dict[str, float] = field(default_factory=dict)


class FluidAdapter(Protocol):
    """A fluid backend in the lockstep loop (in process or external)."""

    name: str
    capabilities: frozenset[str]
    """:class:`Capability` members (or their names)."""
    state_names: tuple[str, ...]

    def start(self, init: FluidInit) -> FluidReply:
        """Initialise; returns the loads at rest (t = start_time_s)."""
        ...

    def step(self, k: int, t_s: float, dt_s: float, u0: np.ndarray, u1: np.ndarray) -> FluidReply:
        """Advance from t_s to t_s + dt_s with tank kinematics going from u0 to u1."""
        ...

    def surface(self) -> Any:
        """Free-surface description for the sensing chain (a ``cosim.sensing.surface``
        SurfaceLine / SurfacePolyline / SurfaceField); only where ``capabilities`` has
        :attr:`Capability.SURFACE`."""
        ...

    def checkpoint(self) -> dict[str, np.ndarray]:
        """The state to continue from, as arrays (only where ``capabilities`` has
        :attr:`Capability.CHECKPOINT` or :attr:`Capability.RESTART`)."""
        ...

    def restore(self, token: dict[str, np.ndarray]) -> None:
        """Continue from what :meth:`checkpoint` returned (between steps)."""
        ...

    def close(self) -> None: ...

    def truth_model(self) -> Any:
        """The pendulum model (:class:`cosim.pendulum.models.PendulumModel`: kind and
        parameters) whose state ``FluidReply.state`` is, when the backend is one (in process or
        served), else None; known after :meth:`start`. Runs use it for the truth's SP angle
        beside the observers and for the seed's fusion comparison."""
        ...


def truth_model_of(fluid: Any) -> Any:
    """``fluid.truth_model()``; None for a backend (a plugin) written before the method existed."""
    method = getattr(fluid, "truth_model", None)
    return method() if callable(method) else None


@runtime_checkable
class ScenarioCheckedOptions(Protocol):
    """A backend's options model that can say, before t = 0, what its backend would refuse in
    this scenario (an option that must agree with the macro step or the tank); the backend's
    ``start()`` applies the same rule, so validate and run refuse the same things."""

    def scenario_problems(self, tank: EllipticalTank, fill: float, macro_step_s: float) -> list[tuple[str, str]]:
        """(option name, reason with the allowed range) of each problem; [] when none."""
        ...


def whole_steps(step_s: float, span_s: float, minimum: int = 1) -> int | None:
    """The number of steps ``step_s`` in ``span_s`` when it is whole (to 1e-9 relative) and at
    least ``minimum``, else None: the one step-grid rule (``Scenario.steps_in`` for the
    scenario's rates, the backends for their own steps)."""
    ratio = span_s / step_s
    n = int(round(ratio))
    return n if n >= minimum and abs(ratio - n) <= 1e-9 * max(1.0, ratio) else None


@dataclass(frozen=True)
class SensorContext:
    """What an observer knows of the sensing chain that feeds it.

    Attributes:
        board_length_m: float-board length at this fill [m].
        range_rad: board angle range +- [rad] (readings beyond are flagged saturated).
        rate_Hz: sensor sample rate [Hz].
        smoother_poles_radps: poles of the chain's Luenberger smoother [rad/s].
        smoother_omega_radps: oscillator frequency of the smoother's model [rad/s].
    """

    board_length_m: float
    range_rad: float = math.radians(20.0)
    rate_Hz: float = 100.0
    smoother_poles_radps: tuple[float, float] = (-5.0, -5.0)
    smoother_omega_radps: float = 0.0

    @classmethod
    def default(cls, tank: EllipticalTank, fill: float) -> SensorContext:
        """The default sensing configuration's board on ``tank`` at ``fill``."""
        from cosim.sensing.config import SensingConfig

        return SensingConfig().context(tank, fill)
