"""The fluid exchange protocol: pydantic message models and their JSON encoding (spec: PROTOCOL.md).

One request, one reply, in lockstep. The coordinator side (:mod:`cosim.adapters.external`) sends
requests; the solver side (:mod:`cosim.adapters.serve`, or any program in any language that follows
``adapters/PROTOCOL.md``) answers each with exactly one reply. Every message is one UTF-8 JSON
object carrying ``protocol``, ``version``, ``type``, ``run_id`` and ``seq`` (the request
counter of the run; a reply repeats its request's ``seq``).

Units SI, frames as in the README: tank axes (origin at the tank centre, y left, z up, rolled
with the trailer body); loads are those of the liquid ON the tank, Mx about the tank centre;
kinematics are the tank-centre inputs ``u = [Y'', Z'', phi, phi', phi'']`` (road-plane
accelerations [m/s^2], roll [rad], roll rate [rad/s], roll acceleration [rad/s^2]).

Floats: JSON numbers written in their shortest round-trip form (Python ``repr``), so every
float64 survives the wire bit for bit; the non-finite values travel as the strings ``"NaN"``,
``"Infinity"``, ``"-Infinity"`` (bare NaN / Infinity tokens are rejected).

:func:`decode` is the only parser; it raises :class:`ProtocolError` and nothing else.
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Any, Final, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from cosim.common.errors import SloshCosimError
from cosim.contract import Capability

PROTOCOL_NAME: Final = "slosh-cosim-fluid"
PROTOCOL_VERSION: Final = 1
MAX_MESSAGE_BYTES = 8 * 1024 * 1024
"""Largest accepted message [bytes] (a 400 x 400 float64 volume-fraction field fits)."""

UNITS = {"length": "m", "time": "s", "force": "N", "moment": "N m", "angle": "rad", "mass": "kg",
         "acceleration": "m/s^2"}
FRAME = ("tank axes: origin at the tank centre, y left, z up, rolled with the trailer body (ISO 8855); "
         "loads of the liquid on the tank, Mx about the tank centre, Fz includes the weight")
CAPABILITIES = tuple(c.value for c in Capability)
"""Capabilities a server may announce (:class:`cosim.contract.Capability`): ``checkpoint`` and
``restart`` (checkpoint / restore requests: at any step, or at the backend's restart times),
``surface`` (free-surface descriptions); any other is garbage."""


class ProtocolError(SloshCosimError):
    """A message that is not a valid protocol message (bad JSON, wrong version, bad fields,
    too large, stale run id or sequence number). The message says what and where."""


class TransportError(SloshCosimError):
    """The exchange itself failed (no answer in time, peer gone); see the subclasses."""


class PeerTimeout(TransportError):
    """No message arrived within the timeout."""


class PeerGone(TransportError):
    """The peer process exited or disconnected."""


# --- building blocks --------------------------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="strings")


class Kinematics(_Strict):
    """Tank-centre kinematics at one instant (README, Conventions)."""

    ay_mps2: float = Field(description="inertial lateral acceleration, road-plane frame [m/s^2]")
    az_mps2: float = Field(description="inertial vertical acceleration, road-plane frame [m/s^2]")
    roll_rad: float = Field(description="roll angle, positive right side down [rad]")
    roll_rate_radps: float = Field(description="roll rate [rad/s]")
    roll_acc_radps2: float = Field(description="roll acceleration [rad/s^2]")

    @classmethod
    def from_array(cls, u: np.ndarray) -> Kinematics:
        v = [float(x) for x in np.asarray(u, dtype=float).reshape(-1)]
        if len(v) != 5:
            raise ProtocolError(f"kinematics: got {len(v)} values; allowed: 5 (ay, az, roll, rate, acc)")
        return cls(ay_mps2=v[0], az_mps2=v[1], roll_rad=v[2], roll_rate_radps=v[3], roll_acc_radps2=v[4])

    def to_array(self) -> np.ndarray:
        return np.array([self.ay_mps2, self.az_mps2, self.roll_rad, self.roll_rate_radps, self.roll_acc_radps2])


class Loads(_Strict):
    """Loads of the liquid on the tank, tank axes, Mx about the tank centre."""

    Fy_N: float
    Fz_N: float
    Mx_Nm: float

    @classmethod
    def from_array(cls, f: np.ndarray) -> Loads:
        v = [float(x) for x in np.asarray(f, dtype=float).reshape(-1)]
        if len(v) != 3:
            raise ProtocolError(f"loads: got {len(v)} values; allowed: 3 (Fy, Fz, Mx)")
        return cls(Fy_N=v[0], Fz_N=v[1], Mx_Nm=v[2])

    def to_array(self) -> np.ndarray:
        return np.array([self.Fy_N, self.Fz_N, self.Mx_Nm])


class Array(_Strict):
    """An n-d array: ``data`` holds the elements in C (row-major) order."""

    dtype: Literal["float64", "int64"] = "float64"
    shape: list[Annotated[int, Field(ge=0, le=10_000_000)]] = Field(max_length=8)
    data: list[float] | list[int]

    @classmethod
    def from_numpy(cls, a: np.ndarray) -> Array:
        a = np.asarray(a)
        if a.dtype.kind in "iub":
            return cls(dtype="int64", shape=list(a.shape), data=[int(x) for x in a.reshape(-1)])
        return cls(dtype="float64", shape=list(a.shape), data=[float(x) for x in a.astype(float).reshape(-1)])

    def to_numpy(self) -> np.ndarray:
        n = math.prod(self.shape)
        if n != len(self.data):
            raise ProtocolError(f"array: shape {self.shape} needs {n} elements; got {len(self.data)}")
        try:
            return np.array(self.data, dtype=np.float64 if self.dtype == "float64" else np.int64).reshape(self.shape)
        except (OverflowError, ValueError, TypeError) as exc:
            raise ProtocolError(f"array: {exc}") from None


class TankSpec(_Strict):
    """Tank geometry and liquid (cosim.physics.tank.EllipticalTank)."""

    a_m: float = Field(gt=0, description="horizontal semi-axis [m]")
    b_m: float = Field(gt=0, description="vertical semi-axis [m]")
    length_m: float = Field(gt=0, description="barrel length [m]")
    rho_kgpm3: float = Field(gt=0, description="liquid density [kg/m^3]")
    g_mps2: float = Field(gt=0, description="gravitational acceleration [m/s^2]")


class SurfaceLineMsg(_Strict):
    """Straight surface ``-sin(theta) y + cos(theta) z = offset_m`` (tank axes)."""

    type: Literal["line"] = "line"
    theta_rad: float
    offset_m: float


class SurfacePolylineMsg(_Strict):
    """Surface ``z(y)`` through points ordered by increasing y [m] (tank axes)."""

    type: Literal["polyline"] = "polyline"
    y_m: list[float] = Field(min_length=2)
    z_m: list[float] = Field(min_length=2)


class SurfaceFieldMsg(_Strict):
    """Liquid volume fraction on a Cartesian grid; ``alpha`` is (nz, ny), row 0 the lowest."""

    type: Literal["field"] = "field"
    alpha: Array
    y0_m: float
    z0_m: float
    dy_m: float
    dz_m: float


SurfaceMsg = Annotated[SurfaceLineMsg | SurfacePolylineMsg | SurfaceFieldMsg, Field(discriminator="type")]


# --- messages -----------------------------------------------------------------------------------
class _Message(_Strict):
    protocol: Literal["slosh-cosim-fluid"] = PROTOCOL_NAME
    version: Literal[1] = PROTOCOL_VERSION
    run_id: str = Field(min_length=1, max_length=128)
    seq: int = Field(ge=0, le=2**53)


class Hello(_Message):
    """Request 0 of a run: who is calling, which backend it wants."""

    type: Literal["hello"] = "hello"
    client: str = Field("slosh-cosim", max_length=200)
    backend: str = Field(max_length=200, description="backend the solver should run")
    options: dict[str, Any] = Field(default_factory=dict, description="the served backend's own options")
    base_dir: str | None = Field(None, description="directory relative option paths refer to")


class HelloReply(_Message):
    type: Literal["hello_ok"] = "hello_ok"
    backend: str = Field(max_length=200)
    capabilities: list[Literal["checkpoint", "restart", "surface"]] = Field(max_length=32)
    units: dict[str, str] = Field(default_factory=lambda: dict(UNITS))
    frame: str = FRAME
    pid: int | None = Field(None, description="server process id (dead-peer detection on the same host)")
    host: str | None = None


class Init(_Message):
    """Everything the solver needs before the first step."""

    type: Literal["init"] = "init"
    tank: TankSpec
    fill: float = Field(gt=0, lt=1, description="area fill ratio [-]")
    start_time_s: float
    macro_step_s: float = Field(gt=0, description="coupling step [s]")


class StepResult(_Message):
    """Common body of init and step replies (cosim.contract.FluidReply)."""

    loads_end: Loads
    loads_mean: Loads
    surface_angle_rad: float
    state: list[float] = Field(max_length=100_000)
    surface: SurfaceMsg | None = None
    diagnostics: dict[str, float] = Field(default_factory=dict)


class TruthModelMsg(_Strict):
    """The pendulum a served surrogate steps (:meth:`cosim.contract.FluidAdapter.truth_model`)."""

    kind: str = Field(max_length=40)
    params: dict[str, float] = Field(max_length=64, description="its parameter set, SI units as in the names")


class InitReply(StepResult):
    type: Literal["init_ok"] = "init_ok"
    state_names: list[str] = Field(max_length=100_000)
    truth: TruthModelMsg | None = Field(None, description="the pendulum whose state the replies carry, if one")


class Step(_Message):
    """Advance from ``t_s`` to ``t_s + dt_s``; kinematics go linearly from ``u0`` to ``u1``."""

    type: Literal["step"] = "step"
    k: int = Field(ge=0, description="macro step index")
    t_s: float = Field(description="time at the start of the step [s]")
    dt_s: float = Field(gt=0, description="step length [s]")
    u0: Kinematics
    u1: Kinematics
    want_surface: bool = False


class StepReply(StepResult):
    type: Literal["step_ok"] = "step_ok"
    k: int = Field(ge=0)


class SurfaceRequest(_Message):
    type: Literal["surface"] = "surface"


class SurfaceReply(_Message):
    type: Literal["surface_ok"] = "surface_ok"
    surface: SurfaceMsg


class Checkpoint(_Message):
    type: Literal["checkpoint"] = "checkpoint"


class CheckpointReply(_Message):
    type: Literal["checkpoint_ok"] = "checkpoint_ok"
    token: dict[str, Array]


class Restore(_Message):
    type: Literal["restore"] = "restore"
    token: dict[str, Array]


class RestoreReply(_Message):
    type: Literal["restore_ok"] = "restore_ok"


class Stop(_Message):
    type: Literal["stop"] = "stop"


class StopReply(_Message):
    type: Literal["stop_ok"] = "stop_ok"


class ErrorReply(_Message):
    """The solver could not carry out the request (the run fails with this message)."""

    type: Literal["error"] = "error"
    message: str = Field(max_length=100_000)
    k: int | None = None


Request = Annotated[Hello | Init | Step | SurfaceRequest | Checkpoint | Restore | Stop, Field(discriminator="type")]
Reply = Annotated[HelloReply | InitReply | StepReply | SurfaceReply | CheckpointReply | RestoreReply | StopReply
                  | ErrorReply, Field(discriminator="type")]

REPLY_TO = {"hello": "hello_ok", "init": "init_ok", "step": "step_ok", "surface": "surface_ok",
            "checkpoint": "checkpoint_ok", "restore": "restore_ok", "stop": "stop_ok"}
"""Reply type expected for each request type (besides ``error``)."""

_REQUESTS: TypeAdapter[Any] = TypeAdapter(Request)
_REPLIES: TypeAdapter[Any] = TypeAdapter(Reply)


# --- encoding -----------------------------------------------------------------------------------
def encode(msg: BaseModel) -> bytes:
    """UTF-8 JSON of ``msg``: shortest round-trip floats, non-finite floats as strings, no spaces."""
    data = msg.model_dump_json(exclude_none=True).encode("utf-8")
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"{msg.__class__.__name__}: {len(data)} bytes is over the {MAX_MESSAGE_BYTES} byte limit")
    return data


def _no_constants(name: str) -> Any:
    raise ValueError(f"bare {name} is not JSON; send the string \"{name}\"")


def _short(data: bytes, n: int = 120) -> str:
    s = data[:n].decode("utf-8", "replace")
    return repr(s) + ("..." if len(data) > n else "")


def decode(data: bytes, kind: Literal["request", "reply"]) -> Any:
    """Parse and validate one message (``kind``: a request or a reply). Raises ProtocolError only."""
    try:
        return _decode(data, kind)
    except ProtocolError:
        raise
    except Exception as exc:  # anything else a hostile message could provoke
        raise ProtocolError(f"bad {kind}: {type(exc).__name__}: {exc}") from None


def _decode(data: bytes, kind: str) -> Any:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ProtocolError(f"bad {kind}: expected bytes; got {type(data).__name__}")
    data = bytes(data)
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"oversized {kind}: {len(data)} bytes; allowed: at most {MAX_MESSAGE_BYTES}")
    adapter = _REQUESTS if kind == "request" else _REPLIES
    if b"NaN" not in data and b"Infinity" not in data:  # fast path (bare NaN tokens need the strict one)
        try:
            return adapter.validate_json(data)
        except Exception:
            pass  # the careful path below says what is wrong
    if not data.strip():
        raise ProtocolError(f"bad {kind}: empty message")
    try:
        obj = json.loads(data.decode("utf-8"), parse_constant=_no_constants)
    except UnicodeDecodeError as exc:
        raise ProtocolError(f"bad {kind}: not UTF-8 ({exc.reason} at byte {exc.start})") from None
    except RecursionError:
        raise ProtocolError(f"bad {kind}: JSON nested too deeply") from None
    except ValueError as exc:
        raise ProtocolError(f"bad {kind}: not valid JSON ({exc}; truncated?): {_short(data)}") from None
    if not isinstance(obj, dict):
        raise ProtocolError(f"bad {kind}: expected a JSON object; got {type(obj).__name__}: {_short(data)}")
    if obj.get("protocol") != PROTOCOL_NAME:
        raise ProtocolError(f"bad {kind}: protocol {obj.get('protocol')!r}; allowed: {PROTOCOL_NAME!r}")
    if obj.get("version") != PROTOCOL_VERSION:
        raise ProtocolError(f"wrong protocol version in {kind}: got {obj.get('version')!r}; "
                            f"allowed: {PROTOCOL_VERSION}")
    try:
        return adapter.validate_python(obj)
    except ValidationError as exc:
        errs = exc.errors(include_url=False)[:3]
        where = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or '(message)'}: {e['msg']}" for e in errs)
        raise ProtocolError(f"bad {kind} {str(obj.get('type'))[:40]!r}: {where}") from None


# --- conversions -----------------------------------------------------------------------------------
def surface_to_msg(s: Any) -> SurfaceLineMsg | SurfacePolylineMsg | SurfaceFieldMsg:
    """A cosim.sensing.surface description as a message part."""
    from cosim.sensing.surface import SurfaceField, SurfaceLine, SurfacePolyline

    if isinstance(s, SurfaceLine):
        return SurfaceLineMsg(theta_rad=float(s.theta_rad), offset_m=float(s.offset_m))
    if isinstance(s, SurfacePolyline):
        return SurfacePolylineMsg(y_m=[float(v) for v in s.y_m], z_m=[float(v) for v in s.z_m])
    if isinstance(s, SurfaceField):
        return SurfaceFieldMsg(alpha=Array.from_numpy(np.asarray(s.alpha, dtype=float)), y0_m=float(s.y0_m),
                               z0_m=float(s.z0_m), dy_m=float(s.dy_m), dz_m=float(s.dz_m))
    raise ProtocolError(f"surface: cannot encode {type(s).__name__}; allowed: SurfaceLine, SurfacePolyline, "
                        "SurfaceField")


def surface_from_msg(m: SurfaceLineMsg | SurfacePolylineMsg | SurfaceFieldMsg) -> Any:
    """The cosim.sensing.surface description of a message part (ProtocolError if invalid)."""
    from cosim.sensing.surface import SurfaceField, SurfaceLine, SurfacePolyline

    try:
        if isinstance(m, SurfaceLineMsg):
            return SurfaceLine(m.theta_rad, m.offset_m)
        if isinstance(m, SurfacePolylineMsg):
            return SurfacePolyline(np.array(m.y_m), np.array(m.z_m))
        return SurfaceField(m.alpha.to_numpy(), m.y0_m, m.z0_m, m.dy_m, m.dz_m)
    except SloshCosimError as exc:
        if isinstance(exc, ProtocolError):
            raise
        raise ProtocolError(f"bad surface: {exc}") from None


def token_to_msg(token: dict[str, np.ndarray]) -> dict[str, Array]:
    return {str(k): Array.from_numpy(v) for k, v in token.items()}


def token_from_msg(token: dict[str, Array]) -> dict[str, np.ndarray]:
    return {k: v.to_numpy() for k, v in token.items()}
