"""The observer interface, its data, the registry by name and the options of each (what a
plugin observer needs; the pieces the built-in ones share live beside it: :mod:`.sp_loads`,
:mod:`.dmtp_angles`, :mod:`.readings`, :mod:`.noise`).

An observer estimates the swing angle of the controller's linearised single pendulum
(``theta_sp``, tank axes, positive counter-clockwise about +x) and the liquid loads from the
trailer IMU and the float-board sensor (seed section 5.2).

Call order: ``create(...)`` -> ``update(inp)`` * (``reset()`` at any time returns to the
state after construction). The first ``update`` after construction or ``reset`` only
initialises (there is no previous sample to integrate from); every later one integrates the
observer's model over ``inp.dt_s`` (checked: finite and positive) to ``inp.t_s``.

Registry: observers register their class with ``@register("name")``; the coordinator and
the harness build them with :func:`create` from a scenario's ``observer:`` section and run
several side by side on the same :class:`ObserverInputs`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Protocol

from cosim.common.errors import ParameterError
from cosim.contract import SensorContext
from cosim.observers import BUILTIN
from cosim.pendulum.defaults import default_params, with_overrides
from cosim.pendulum.params import PendulumParams
from cosim.physics.tank import EllipticalTank


@dataclass(frozen=True)
class ObserverInputs:
    """One observer update, at the observer rate.

    Attributes:
        t_s: time of this update [s].
        dt_s: time since the previous update [s].
        imu_ay_mps2: measured trailer lateral specific force at the tank (IMU, tank/body
            axes) [m/s^2], noisy.
        imu_roll_rate_radps: measured trailer roll rate [rad/s], noisy.
        theta_surf_rad: float-board reading [rad] (smoothed by the sensing chain's
            Luenberger filter), None if not available this step.
        sensor_ok: False when the sensor flagged the reading (saturated / broken surface):
            do not use it. The chain's smoother did not take a flagged reading either (it
            only propagated its model: :mod:`cosim.sensing.stage`).
        theta_surf_raw_rad: the raw float-board reading [rad] of the same sample (before the
            smoother), None if not available.
    """

    t_s: float
    dt_s: float
    imu_ay_mps2: float
    imu_roll_rate_radps: float
    theta_surf_rad: float | None
    sensor_ok: bool
    theta_surf_raw_rad: float | None = None


@dataclass(frozen=True)
class Estimate:
    """What an observer returns at each update.

    Attributes:
        theta_sp_rad: estimated linearised-SP angle [rad], tank axes.
        loads: (Fy [N], Fz [N], Mx [N m]) of the liquid ON the tank, tank axes, Mx about the
            tank centre: the SP force formula with the estimated angle (SP-angle observers) or
            the observer's own load model (modal observers).
        extra: further numbers, e.g. ``theta1_rad``, ``theta2_rad`` of the DMTP, ``P``.
    """

    theta_sp_rad: float
    loads: tuple[float, float, float]
    extra: dict[str, float] = field(default_factory=dict)


class Observer(Protocol):
    """A sloshing observer (see the module docstring for the call order)."""

    name: str

    def reset(self) -> None: ...

    def update(self, inp: ObserverInputs) -> Estimate: ...


class CheckpointableObserver(Observer, Protocol):
    """An observer whose run state can be saved and restored (``cosim.common.state.Stateful`` gives
    both from a ``STATE`` list): a run that hosts only such observers resumes from its
    checkpoints bit for bit; with any other observer it restarts from t = 0."""

    def state(self) -> dict[str, Any]: ...

    def set_state(self, s: dict[str, Any]) -> None: ...


ObserverFactory = Callable[..., Observer]
_REGISTRY: dict[str, tuple[ObserverFactory, str]] = {}


def register(name: str) -> Callable[[type], type]:
    """Class decorator: make an observer class available to :func:`create` as ``name``.

    The first line of the class docstring is its description in :func:`available`.
    """

    def deco(cls: type) -> type:
        if name in _REGISTRY:
            raise ValueError(f"observer {name!r} is already registered")
        module = cls.__module__.rsplit(".", 1)[-1]
        if cls.__module__.startswith("cosim.observers.") and BUILTIN.get(name) != module:
            raise ValueError(f"observer {name!r}: add it to cosim.observers.BUILTIN as {name!r}: {module!r}")
        doc = (cls.__doc__ or "").strip().splitlines()
        _REGISTRY[name] = (cls, doc[0] if doc else "")
        cls.name = name  # type: ignore[attr-defined]  # every observer class carries its name
        return cls

    return deco


def available() -> dict[str, str]:
    """Registered observer names -> one-line descriptions (plugins included, :mod:`cosim.common.plugins`)."""
    from cosim.common import plugins

    _load_builtin()
    plugins.load_all("observer")
    return {k: d for k, (_, d) in sorted(_REGISTRY.items())}


def _lookup(name: str) -> ObserverFactory:
    """The class of observer ``name``: built in, registered, an installed plugin's, or a
    one-off ``module:Class``."""
    from cosim.common import plugins

    _load_builtin()
    if name not in _REGISTRY and not plugins.load("observer", name) and plugins.OBJECT_SPEC.match(name):
        cls = plugins.import_object(name, "observer.name")
        if not (isinstance(cls, type) and callable(getattr(cls, "update", None))):
            raise ParameterError("observer.name", name, "module:Class of an observer class (with update())")
        register(name)(cls)
    if name not in _REGISTRY:
        raise ParameterError("observer.name", name, f"one of {sorted(available())}, or module:Class")
    return _REGISTRY[name][0]


def create(name: str, *, tank: EllipticalTank, fill: float, model_params: dict | None = None,
           options: dict | None = None, sensor: SensorContext | None = None) -> Observer:
    """Build the observer registered as ``name``.

    Args:
        tank, fill: the tank and its area fill ratio (the observer's own knowledge).
        sensor: the sensing chain feeding it (None: the default sensing configuration).
        model_params: the observer's model parameters, by model kind, e.g.
            ``{"dmtp": {"c1_1ps": 0.07}, "linear-sp": {...}}``; fields given override the
            geometry-based defaults (:mod:`cosim.pendulum.defaults`), kinds not given use them.
        options: the observer's own options (see each class); unknown keys are an error.
    """
    cls = _lookup(name)
    return cls(tank=tank, fill=fill, model_params=model_params or {}, options=options or {},
               sensor=sensor or SensorContext.default(tank, fill))


def check_options(name: str, options: Mapping[str, Any], where: str) -> None:
    """The ParameterError observer ``name`` would raise for ``options`` (and its ``imu``
    options) when built, raised now; observers without an ``OPTIONS`` dataclass (plugins may
    not have one) and one-off ``module:Class`` names are checked when they are built."""
    from cosim.common import plugins

    if plugins.OBJECT_SPEC.match(name):
        return
    cls = _lookup(name)
    options_cls = getattr(cls, "OPTIONS", None)
    if options_cls is None:
        return
    opt = parse_options(where, options_cls, options)
    imu = getattr(opt, "imu", None)
    if isinstance(imu, Mapping):
        from cosim.observers.imu import ImuOptions

        parse_options(f"{where}.imu", ImuOptions, {**getattr(cls, "IMU_DEFAULTS", {}), **imu})


def create_all(section: Mapping[str, Any], *, tank: EllipticalTank, fill: float,
               sensor: SensorContext | None = None) -> dict[str, Observer]:
    """All observers of a scenario's ``observer:`` section, by label, to run side by side.

    Shape (YAML)::

        observer:
          model_params: {dmtp: {c1_1ps: 0.3}}     # optional, shared by all observers
          run:
            - name: open-loop-sp
            - name: ukf-dmtp-full
              label: full-surface                  # optional, default: name
              options: {measurement: surface}
              model_params: {...}                  # optional, this observer only

    Labels must be unique (so one observer type can run twice with different options).
    """
    unknown = sorted(set(section) - {"model_params", "run"})
    if unknown:
        raise ParameterError(f"observer.{unknown[0]}", section[unknown[0]], "keys model_params, run")
    shared = dict(section.get("model_params") or {})
    out: dict[str, Observer] = {}
    for i, item in enumerate(section.get("run") or []):
        bad = sorted(set(item) - {"name", "label", "options", "model_params"})
        if bad or "name" not in item:
            raise ParameterError(f"observer.run[{i}]", dict(item), "keys name (required), label, options, model_params")
        label = str(item.get("label", item["name"]))
        if label in out:
            raise ParameterError(f"observer.run[{i}].label", label, "a label not used by another observer")
        mp = {**shared, **dict(item.get("model_params") or {})}
        out[label] = create(item["name"], tank=tank, fill=fill, model_params=mp,
                            options=dict(item.get("options") or {}), sensor=sensor)
    return out


def _load_builtin() -> None:
    # importing the modules runs their @register decorators
    for module in sorted(set(BUILTIN.values())):
        importlib.import_module(f"cosim.observers.{module}")


# --- options ------------------------------------------------------------------------------


def parse_options(where: str, cls: type, options: Mapping[str, Any]) -> Any:
    """Fill the frozen dataclass ``cls`` from ``options``; unknown keys name the field."""
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(options) - names)
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}", options[unknown[0]], f"options of {where}: {sorted(names)}")
    try:
        return cls(**options)
    except (TypeError, ValueError) as exc:
        raise ParameterError(where, dict(options), str(exc)) from exc


def model_params_for(kind: str, tank: EllipticalTank, fill: float, model_params: Mapping[str, Any],
                     where: str = "observer.model_params.") -> PendulumParams:
    """Parameters of ``kind`` for an observer: defaults overridden by ``model_params[kind]``."""
    given = dict(model_params.get(kind, {}) or {})
    if not given:
        return default_params(kind, tank, fill)
    return with_overrides(kind, tank, fill, given, where)


__all__ = [
    "CheckpointableObserver",
    "Estimate",
    "Observer",
    "ObserverInputs",
    "available",
    "check_options",
    "create",
    "create_all",
    "model_params_for",
    "parse_options",
    "register",
]
