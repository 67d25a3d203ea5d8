"""Wire protocol of the job service: versioned JSON, validated by pydantic (never pickle).

Every request is one JSON object ``{"v": 1, "type": ..., "token": ..., ...}`` in one ZeroMQ
frame of at most :data:`MAX_MESSAGE_BYTES` (larger: error reply ``too-large``; beyond 8x that the
socket drops the connection unread, and the client times out). Every reply is ``{"v": 1, "ok": true, ...}`` or
``{"v": 1, "ok": false, "error": "...", "code": "..."}``. Progress and state events are
published on the PUB socket as two frames ``[b"job.<id>", json]``.

Request types (``type``):

- ``ping``: liveness; reply ``{"service": "slosh-cosim", "version": ...}``.
- ``submit``: ``scenario_yaml`` (text) or ``scenario_path`` (a file on the service's machine),
  optional ``scenario_dir`` (where relative paths in the scenario resolve), ``name`` and ``plot``;
  reply ``{"job": JobInfo}``. The scenario is validated first: a bad one is an error reply.
- ``jobs``: optional ``state`` filter and ``limit``; reply ``{"jobs": [JobInfo, ...]}``.
- ``status``: ``job_id``; reply ``{"job": JobInfo}`` with progress (simulated time, rate, ETA).
- ``cancel``: ``job_id``; terminates the worker; reply ``{"job": JobInfo}``.
- ``result``: ``job_id``; reply ``{"job": JobInfo, "run_dir": ..., "metrics": {...}}``.
"""

from __future__ import annotations

import hmac
import json
import math
from typing import Annotated, Any, Final, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

PROTOCOL_VERSION: Final = 1
MAX_MESSAGE_BYTES = 1 << 20
"""Largest accepted request frame [bytes] (1 MiB); larger ones get an error reply."""

JobState = Literal["queued", "running", "complete", "incomplete", "failed", "cancelled"]
FINAL_STATES = ("complete", "incomplete", "failed", "cancelled")


class ProtocolError(Exception):
    """A request that cannot be served; ``code`` is a short machine-readable reason."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


class _Msg(BaseModel):
    model_config = ConfigDict(extra="forbid")
    v: Literal[1] = PROTOCOL_VERSION
    token: str | None = Field(None, max_length=512, description="shared secret (required off loopback)")


class Ping(_Msg):
    type: Literal["ping"] = "ping"


class Submit(_Msg):
    type: Literal["submit"] = "submit"
    scenario_yaml: str | None = Field(None, description="scenario YAML text")
    scenario_path: str | None = Field(None, max_length=4096, description="scenario file on the service's machine")
    scenario_dir: str | None = Field(None, max_length=4096,
                                     description="directory that relative paths in the scenario resolve against")
    name: str | None = Field(None, max_length=200, description="label of the job (default: the scenario name)")
    plot: bool = Field(True, description="write the run's PNG plots (about 1 s per job)")


class ListJobs(_Msg):
    type: Literal["jobs"] = "jobs"
    state: JobState | None = None
    limit: int = Field(100, ge=1, le=10000)


class _JobRef(_Msg):
    job_id: str = Field(min_length=1, max_length=64)


class Status(_JobRef):
    type: Literal["status"] = "status"


class Cancel(_JobRef):
    type: Literal["cancel"] = "cancel"


class Result(_JobRef):
    type: Literal["result"] = "result"


Request = Annotated[Union[Ping, Submit, ListJobs, Status, Cancel, Result], Field(discriminator="type")]
_REQUEST: TypeAdapter[Any] = TypeAdapter(Request)


class JobInfo(BaseModel):
    """One job as the service reports it (times are UTC ISO 8601 strings, rates in sim-s per wall-s)."""

    id: str
    name: str
    state: JobState
    submitted_utc: str
    started_utc: str | None = None
    finished_utc: str | None = None
    message: str = ""
    run_dir: str | None = None
    pid: int | None = None
    t_s: float = Field(0.0, description="simulated time reached [s]")
    stop_time_s: float = Field(0.0, description="simulated time of the whole run [s]")
    rate: float | None = Field(None, description="simulated seconds per wall-clock second")
    eta_s: float | None = Field(None, description="estimated wall time to finish [s]")


class ProgressEvent(BaseModel):
    """Published on ``job.<id>``: a state change or a progress sample of a running job."""

    v: Literal[1] = PROTOCOL_VERSION
    type: Literal["progress", "state"]
    job_id: str
    state: JobState
    t_s: float = 0.0
    stop_time_s: float = 0.0
    rate: float | None = None
    eta_s: float | None = None
    message: str = ""


def decode_request(frame: bytes, max_bytes: int = MAX_MESSAGE_BYTES, token: str | None = None
                   ) -> Ping | Submit | ListJobs | Status | Cancel | Result:
    """Parse and validate one request frame; raises :class:`ProtocolError` with a clear reason.

    ``token``: the service's secret. A frame is checked for it as soon as it is a JSON object,
    before anything else is looked at: an unauthenticated peer learns nothing but
    ``unauthorized`` about the protocol (beyond JSON framing and size).
    """
    if len(frame) > max_bytes:
        raise ProtocolError("too-large", f"message of {len(frame)} bytes exceeds the limit of {max_bytes} bytes")
    try:
        data = json.loads(frame.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProtocolError("bad-json", f"not a UTF-8 JSON message: {exc}") from None
    except RecursionError:
        raise ProtocolError("bad-json", "JSON nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise ProtocolError("bad-json", f"not a usable JSON message: {exc}") from None
    if not isinstance(data, dict):
        raise ProtocolError("bad-message", "a message is a JSON object")
    if token is not None:
        given = data.get("token")
        if not (isinstance(given, str) and hmac.compare_digest(given.encode(), token.encode())):
            raise ProtocolError("unauthorized", "missing or wrong token (the service's token file, "
                                                "or SLOSH_COSIM_TOKEN)")
    if "v" not in data:
        raise ProtocolError("bad-version",
                            f"field v (protocol version) missing; this service speaks v{PROTOCOL_VERSION}")
    if data["v"] != PROTOCOL_VERSION:
        raise ProtocolError("bad-version",
                            f"unsupported protocol version v={data['v']!r}; this service speaks v{PROTOCOL_VERSION}")
    try:
        return _REQUEST.validate_python(data)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or '(message)'}: {e['msg']}" for e in exc.errors())
        raise ProtocolError("invalid", problems) from None


def encode(obj: BaseModel | dict[str, Any]) -> bytes:
    """A message as compact UTF-8 JSON."""
    if isinstance(obj, BaseModel):
        obj = obj.model_dump(mode="json", exclude_none=False)
    return json.dumps(_finite(obj), separators=(",", ":"), allow_nan=False, default=str).encode("utf-8")


def _finite(x: Any) -> Any:
    """NaN and infinities become null (JSON has no such numbers)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def ok_reply(**fields: Any) -> dict[str, Any]:
    return {"v": PROTOCOL_VERSION, "ok": True, **fields}


def error_reply(code: str, message: str) -> dict[str, Any]:
    return {"v": PROTOCOL_VERSION, "ok": False, "code": code, "error": message}
