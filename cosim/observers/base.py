"""The observer interface, its data, the registry by name, and shared pieces.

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
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Protocol

import numpy as np

from cosim.errors import ParameterError, check_range
from cosim.observers import BUILTIN
from cosim.pendulum import (
    AngleFusion,
    PendulumModel,
    SPParams,
    make_model,
)
from cosim.pendulum.defaults import default_params, with_overrides
from cosim.pendulum.params import PendulumParams
from cosim.stages import SensorContext
from cosim.state import Stateful
from cosim.tank import EllipticalTank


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
    """An observer whose run state can be saved and restored (``cosim.state.Stateful`` gives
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
    """Registered observer names -> one-line descriptions (plugins included, :mod:`cosim.plugins`)."""
    from cosim import plugins

    _load_builtin()
    plugins.load_all("observer")
    return {k: d for k, (_, d) in sorted(_REGISTRY.items())}


def _lookup(name: str) -> ObserverFactory:
    """The class of observer ``name``: built in, registered, an installed plugin's, or a
    one-off ``module:Class``."""
    from cosim import plugins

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
    from cosim import plugins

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


# --- the SP force formula -----------------------------------------------------------------


class SPLoads:
    """Loads of the controller's linearised SP at an estimated angle (the seed's "force
    calculating equations for SP", Fig. 16f).

    ``loads(theta, theta_rate, u)`` evaluates the generated linear-SP load kernel (which
    takes the bob acceleration from the SP's own equation of motion) at state
    ``[theta, theta_rate]`` with the conditioned inputs ``u``; the fixed mass is included,
    so at rest ``Fz = -m g``. (Evaluated as a zero-length step of a one-instance Stepper:
    the same kernel as ``PendulumModel.loads`` without its per-call array set-up.)
    """

    def __init__(self, tank: EllipticalTank, fill: float, params: PendulumParams | None = None) -> None:
        if params is not None and not isinstance(params, SPParams):
            raise TypeError(f"the SP force formula needs SP parameters, got {type(params).__name__}")
        model = make_model("linear-sp", tank, fill, params)
        assert isinstance(model, PendulumModel)
        self.model = model
        self._st = model.stepper()

    def loads(self, theta_rad: float, theta_rate_radps: float, u: np.ndarray) -> tuple[float, float, float]:
        self._st.x[0, 0], self._st.x[0, 1] = theta_rad, theta_rate_radps
        fy, fz, mx = self._st.step(u, u, 0.0, 1, with_loads=True)[0]
        return float(fy), float(fz), float(mx)

    def loads_many(self, theta_rad: np.ndarray, theta_rate_radps: np.ndarray, U: np.ndarray) -> np.ndarray:
        """:meth:`loads` of many samples at once: angles and rates (n,), inputs (n, 5) -> (n, 3)."""
        X = np.column_stack([theta_rad, theta_rate_radps])
        return self.model.kernels.accel_loads(self.model.p, X, np.asarray(U, float))[1]


# --- DMTP pieces shared by the DMTP-based observers ---------------------------------------


def fuse_many(fusion: AngleFusion, th1: np.ndarray, th2: np.ndarray) -> np.ndarray:
    """g2 (eq. 30) of many DMTP angle pairs [rad] (vectorised for the convex methods)."""
    if fusion.method == "cg":
        return np.array([fusion.fuse(float(a), float(b)) for a, b in zip(th1, th2, strict=True)])
    k = fusion.k_conv
    return k * th1 + (1.0 - k) * th2  # eq. (20)


def fused_rates_many(fusion: AngleFusion, X: np.ndarray) -> np.ndarray:
    """:func:`fused_rate` of many DMTP states (n, 4) [rad/s]."""
    if fusion.method != "cg":
        return fusion.k_conv * X[:, 2] + (1.0 - fusion.k_conv) * X[:, 3]
    return np.array([fused_rate(fusion, x) for x in X])


def fused_rate(fusion: AngleFusion, x: np.ndarray, eps_s: float = 1e-6) -> float:
    """Time derivative [rad/s] of the fused angle along the DMTP state ``x`` (angles, rates)."""
    th1, th2, w1, w2 = (float(v) for v in x[:4])
    if fusion.method != "cg":
        return fusion.k_conv * w1 + (1.0 - fusion.k_conv) * w2
    up = fusion.fuse(th1 + eps_s * w1, th2 + eps_s * w2)
    dn = fusion.fuse(th1 - eps_s * w1, th2 - eps_s * w2)
    return (up - dn) / (2.0 * eps_s)


def surface_angle_many(model: PendulumModel, X: np.ndarray) -> np.ndarray:
    """Equivalent free-surface angle [rad] of many DMTP states (n, 4): the same map as
    ``PendulumModel.surface_angle`` (mass-weighted track-normal / rod angles)."""
    m1, m2 = model.param("m1_kg"), model.param("m2_kg")
    ap, bp = model.param("ap_m"), model.param("bp_m")
    t1 = np.arctan2(bp * np.sin(X[:, 0]), ap * np.cos(X[:, 0]))
    return (m1 * t1 + m2 * (X[:, 0] + X[:, 1])) / (m1 + m2)


def calibrate_K(model: PendulumModel, fusion: AngleFusion, dt_s: float = 0.01, duration_s: float = 20.0,
                ay0_mps2: float = 1.0) -> float:
    """K of eq. (17), ``theta = K theta_surf``, by least squares over a free-sloshing run of
    the observer's own DMTP.

    The run: the DMTP starts at its equilibrium under a lateral acceleration ``ay0_mps2``
    (tilted surface, both modes displaced) and sloshes freely in a still tank for
    ``duration_s``. theta is the fused angle g2 (eq. 30), theta_surf the model's equivalent
    surface angle (what the float board sees of this liquid); the least-squares fit is
    :func:`cosim.sensing.calibration.least_squares_K`.
    """
    from cosim.sensing.calibration import least_squares_K

    n = round(duration_s / dt_s)
    u0 = np.zeros(5)
    st = model.stepper(model.static_state(np.array([ay0_mps2, 0.0, 0.0, 0.0, 0.0]))[None, :])
    X = np.empty((n + 1, model.state_size))
    X[0] = st.x[0]
    for k in range(n):
        st.step(u0, None, dt_s, with_loads=False)
        X[k + 1] = st.x[0]
    th = fuse_many(fusion, X[:, 0], X[:, 1])
    ths = surface_angle_many(model, X)
    return least_squares_K(th, ths)[0]


K_CHOICES = ("physical", "calibrated")
"""How an observer sets eq. (17)'s K when not given a number: ``physical`` = 1 / (first mode's
board-span slope) from linear theory (:func:`cosim.sensing.board_modes.physical_K`),
``calibrated`` = the seed's least squares on the observer's own DMTP (:func:`calibrate_K`)."""


def check_K(K: float | str) -> float | str:
    """A valid ``K`` option: a positive number or one of :data:`K_CHOICES`."""
    if isinstance(K, str):
        if K not in K_CHOICES:
            raise ValueError(f"K: got {K!r}; allowed: a number > 0 or one of {list(K_CHOICES)}")
        return K
    check_range("K", K, gt=0.0)
    return float(K)


def resolve_K(K: float | str, model: PendulumModel, fusion: AngleFusion, tank: EllipticalTank, fill: float,
              sensor: SensorContext) -> float:
    """The number for the ``K`` option (see :data:`K_CHOICES`)."""
    if K == "physical":
        from cosim.sensing.board_modes import physical_K

        return physical_K(tank, fill, sensor.board_length_m)
    if K == "calibrated":
        return calibrate_K(model, fusion)
    return float(K)


def white_accel_Q(q: tuple[float, ...] | np.ndarray, dt: float) -> np.ndarray:
    """Discrete process noise [angles..., rates...] of white angular-acceleration noise of
    intensity ``q[j]`` [rad^2/s^3] on each degree of freedom, over ``dt`` [s]."""
    n = len(q)
    Q = np.zeros((2 * n, 2 * n))
    for j, qj in enumerate(q):
        Q[j, j] = qj * dt**3 / 3.0
        Q[j, n + j] = Q[n + j, j] = qj * dt**2 / 2.0
        Q[n + j, n + j] = qj * dt
    return Q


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


__all__ = [
    "Estimate",
    "Observer",
    "ObserverInputs",
    "SPLoads",
    "SensorContext",
    "available",
    "create",
    "create_all",
    "model_params_for",
    "parse_options",
    "register",
]
