"""The dashboard's HTTP application (Starlette): pages, a JSON API and server-sent events.

Authentication: the service's own token. ``/login?token=...`` (the URL ``serve --http``
prints) or the login form checks it and sets an HttpOnly, SameSite=Strict session cookie
holding an HMAC of the token (never the token itself); API requests may instead send
``Authorization: Bearer <token>``. Every page and API route refuses a request without one
(401); only ``/static/`` (the package's own scripts and styles, no data) and ``/login`` are
open. State-changing requests (submit, cancel) must be JSON posts: a cross-site form cannot
send one without the browser's CORS check, and the cookie is not sent cross-site anyway.
Responses carry a Content-Security-Policy that allows only this origin's scripts.

Routes (``RUN`` is ``job~<id>`` for a service job or ``sweep~<sweep>~<case hash>``):

    GET  /                      jobs page          GET  /api/jobs            jobs (service)
    GET  /run/RUN               run page           GET  /api/scenarios       scenarios to submit
    GET  /compare?runs=A,B,...  compare page       POST /api/submit          {scenario} or {yaml, filename}
    GET  /sweeps, /sweep/NAME   sweep pages        POST /api/jobs/ID/cancel
    GET  /api/events            server-sent events: ``jobs`` (a snapshot, at connect) and
                                ``job`` (each service event, as it is published)
    GET  /api/runs/RUN          summary            GET  /api/runs/RUN/signals?names=&t0=&t1=&points=
    GET  /api/runs/RUN/animation                   GET  /api/runs/RUN/files/NAME (download)
    GET  /api/sweeps, /api/sweeps/NAME, /api/sweeps/NAME/plot

The service is reached over its ZeroMQ command socket with :class:`cosim.service.client.ServiceClient`
(blocking calls run in worker threads) and its PUB socket (one SUB per event stream).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import (
    FileResponse,
    HTMLResponse,
    JSONResponse,
    PlainTextResponse,
    RedirectResponse,
    Response,
    StreamingResponse,
)
from starlette.routing import BaseRoute, Mount, Route
from starlette.staticfiles import StaticFiles

from cosim.dashboard.runs import SAFE_NAME, RunDataError, RunDir, find_sweeps, sweep_table

STATIC = Path(__file__).resolve().with_name("static")
COOKIE = "slosh_dashboard"
HEARTBEAT_S = 10.0
"""Idle time after which an event stream sends a comment line (keeps proxies and the
browser's connection check happy, and notices a closed tab)."""

MAX_UPLOAD_BYTES = 256 * 1024
"""Largest accepted request body: the project's YAML limit (:data:`cosim.common.yamlio.MAX_YAML_BYTES`)."""

CSP = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
       "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'self'")
"""Only this origin's scripts (no inline ones: every script is a file under /static);
inline styles because the plotting library positions its elements with them."""


@dataclass(frozen=True)
class DashboardConfig:
    """What the dashboard serves.

    Attributes:
        endpoint: the service's command endpoint (``tcp://host:port``).
        events_endpoint: the service's PUB endpoint.
        token: the service's token (the dashboard's too).
        runs_root: the service's run directories (``<service dir>/runs``): job runs are only
            read from inside it.
        jobs_root: the service's jobs root: ``scenarios/*.yaml`` and ``*.yaml`` there are
            offered for submission.
        sweeps_root: directory searched for sweep outputs (``summary.json``).
    """

    endpoint: str
    events_endpoint: str
    token: str
    runs_root: Path
    jobs_root: Path
    sweeps_root: Path


def session_value(token: str) -> str:
    """The cookie value for ``token``: an HMAC of it (the cookie never holds the token)."""
    return hmac.new(token.encode(), b"slosh-cosim dashboard session", hashlib.sha256).hexdigest()


class Dashboard:
    """The application state: configuration and the service client factory."""

    def __init__(self, cfg: DashboardConfig) -> None:
        self.cfg = cfg
        self.session = session_value(cfg.token)

    # --- authentication -------------------------------------------------------------------
    def authorised(self, request: Request) -> bool:
        cookie = request.cookies.get(COOKIE, "")
        if cookie and hmac.compare_digest(cookie, self.session):
            return True
        auth = request.headers.get("authorization", "")
        if auth.lower().startswith("bearer "):
            return hmac.compare_digest(auth[7:].strip().encode(), self.cfg.token.encode())
        return False

    def valid_token(self, token: str) -> bool:
        return bool(token) and hmac.compare_digest(token.encode(), self.cfg.token.encode())

    # --- the service ----------------------------------------------------------------------
    def client(self) -> Any:
        from cosim.service.client import ServiceClient

        return ServiceClient(self.cfg.endpoint, token=self.cfg.token, timeout_s=5.0)

    async def call(self, method: str, *args: Any, **kwargs: Any) -> Any:
        """A service request in a worker thread; ServiceError / ServiceTimeout propagate."""
        def do() -> Any:
            return getattr(self.client(), method)(*args, **kwargs)

        return await run_in_threadpool(do)

    def scenarios(self) -> list[str]:
        """Scenario files offered for submission (relative to the jobs root)."""
        root = self.cfg.jobs_root
        found = sorted(root.glob("*.yaml")) + sorted((root / "scenarios").glob("*.yaml"))
        return [str(p.relative_to(root)) for p in found if p.is_file()]

    async def run_dir(self, ref: str) -> RunDir:
        """The run directory of ``ref`` (``job~ID`` or ``sweep~NAME~HASH``), confined to the
        service's runs or a found sweep; RunDataError otherwise."""
        parts = ref.split("~")
        if not all(SAFE_NAME.match(p) for p in parts):
            raise RunDataError(f"run {ref!r}: not a run name")
        if len(parts) == 2 and parts[0] == "job":
            from cosim.service.client import ServiceError

            try:
                job = await self.call("status", parts[1])
            except ServiceError as exc:
                raise RunDataError(f"run {ref}: {exc}") from None
            if not job.get("run_dir"):
                raise RunDataError(f"run {ref}: the job has no run directory yet ({job['state']})")
            path = Path(job["run_dir"]).resolve()
            root = self.cfg.runs_root.resolve()
            if root not in path.parents:
                raise RunDataError(f"run {ref}: its directory is outside the service's runs")
            return RunDir(path)
        if len(parts) == 3 and parts[0] == "sweep":
            sweeps = find_sweeps(self.cfg.sweeps_root)
            if parts[1] not in sweeps or not (sweeps[parts[1]] / parts[2]).is_dir():
                raise RunDataError(f"run {ref}: no such sweep case")
            return RunDir(sweeps[parts[1]] / parts[2])
        raise RunDataError(f"run {ref!r}: expected job~ID or sweep~NAME~HASH")


def _security_headers(resp: Response) -> Response:
    resp.headers["Content-Security-Policy"] = CSP
    resp.headers["X-Content-Type-Options"] = "nosniff"
    resp.headers["Referrer-Policy"] = "no-referrer"
    resp.headers["Cache-Control"] = resp.headers.get("Cache-Control", "no-store")
    return resp


def _json(data: Any, status: int = 200) -> JSONResponse:
    return JSONResponse(data, status_code=status)


def _error(status: int, code: str, message: str, **extra: Any) -> JSONResponse:
    return _json({"ok": False, "error": code, "message": message, **extra}, status)


async def _body_json(request: Request) -> dict[str, Any]:
    if request.headers.get("content-type", "").split(";")[0].strip() != "application/json":
        raise ValueError("send JSON (Content-Type: application/json)")
    body = await request.body()
    if len(body) > MAX_UPLOAD_BYTES:
        raise ValueError(f"request larger than {MAX_UPLOAD_BYTES} bytes")
    try:
        data = json.loads(body)
    except ValueError:
        raise ValueError("the request body is not JSON") from None
    if not isinstance(data, dict):
        raise ValueError("the request body must be a JSON object")
    return data


Handler = Callable[[Dashboard, Request], Awaitable[Response]]


def _page(dash: Dashboard, name: str) -> Callable[[Request], Awaitable[Response]]:
    """A page route: the login page for a stranger, else the page (its data comes from the API)."""
    async def handler(request: Request) -> Response:
        if not dash.authorised(request):
            return RedirectResponse("/login", status_code=303)
        return _security_headers(HTMLResponse(_page_html(name)))
    return handler


def _api(dash: Dashboard, fn: Handler) -> Callable[[Request], Awaitable[Response]]:
    """An API route: 401 for a stranger; errors as JSON with a status and a message, never a
    traceback."""
    from cosim.service.client import ServiceError, ServiceTimeout

    async def handler(request: Request) -> Response:
        if not dash.authorised(request):
            return _security_headers(_error(401, "unauthorized", "log in: open the URL `serve --http` printed, "
                                                                  "or send Authorization: Bearer <token>"))
        try:
            resp = await fn(dash, request)
        except RunDataError as exc:
            resp = _error(404, "not-found", str(exc))
        except ServiceTimeout as exc:
            resp = _error(503, "service-unreachable", f"the job service does not answer ({exc})")
        except ServiceError as exc:
            resp = _error(400 if exc.code in ("bad-scenario", "invalid", "forbidden") else
                          404 if exc.code == "unknown-job" else 409, exc.code, str(exc))
        except ValueError as exc:
            resp = _error(400, "invalid", str(exc))
        except Exception as exc:  # noqa: BLE001 - a message, never a traceback, to the browser
            resp = _error(500, "internal", f"{type(exc).__name__}: {exc}")
        return _security_headers(resp)
    return handler


async def login(dash: Dashboard, request: Request) -> Response:
    """``GET /login?token=`` or the form's POST: the session cookie, or the login page."""
    token = request.query_params.get("token", "")
    if request.method == "POST":
        body = (await request.body())[:4096].decode("utf-8", "replace")
        token = (parse_qs(body).get("token") or [""])[0].strip()
    if token:
        if not dash.valid_token(token):
            return _security_headers(_login_page("That is not the service's token.", 401))
        resp = RedirectResponse("/", status_code=303)
        resp.set_cookie(COOKIE, dash.session, httponly=True, samesite="strict", path="/")
        return _security_headers(resp)
    return _security_headers(_login_page(""))


async def jobs(dash: Dashboard, request: Request) -> Response:
    return _json({"ok": True, "jobs": await dash.call("jobs", None, 200)})


async def scenarios(dash: Dashboard, request: Request) -> Response:
    return _json({"ok": True, "scenarios": dash.scenarios()})


async def submit(dash: Dashboard, request: Request) -> Response:
    """``{scenario: NAME}`` (one of :meth:`Dashboard.scenarios`) or ``{yaml, filename}``,
    validated here first so that the problems come back with file, line and field."""
    data = await _body_json(request)
    if "scenario" in data:
        name = str(data["scenario"])
        if name not in dash.scenarios():
            return _error(400, "invalid", f"scenario: {name!r} is not one of the offered scenarios")
        return _json({"ok": True, "job": await dash.call("submit_path", str(dash.cfg.jobs_root / name))})
    text, filename = data.get("yaml"), str(data.get("filename") or "uploaded.yaml")
    if not isinstance(text, str) or not text.strip():
        return _error(400, "invalid", "give {scenario: NAME} or {yaml: TEXT, filename: NAME}")
    from cosim.common.errors import ScenarioError
    from cosim.config.scenario import parse_scenario

    try:
        await run_in_threadpool(parse_scenario, text, filename)
    except ScenarioError as exc:
        problems = [{"file": filename, "line": line, "field": loc, "message": msg} for line, loc, msg in exc.problems]
        return _error(400, "bad-scenario", str(exc), problems=problems)
    job = await dash.call("submit_yaml", text, None, Path(filename).stem or None)
    return _json({"ok": True, "job": job})


async def cancel(dash: Dashboard, request: Request) -> Response:
    job_id = request.path_params["job_id"]
    if not SAFE_NAME.match(job_id):
        return _error(400, "invalid", "job id: not a job id")
    await _body_json(request)
    return _json({"ok": True, "job": await dash.call("cancel", job_id)})


async def events(dash: Dashboard, request: Request) -> Response:
    return StreamingResponse(_event_stream(dash, request), media_type="text/event-stream",
                             headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})


async def run_summary(dash: Dashboard, request: Request) -> Response:
    rd = await dash.run_dir(request.path_params["ref"])
    if not rd.exists():
        raise RunDataError(f"run {request.path_params['ref']}: no results yet")
    return _json({"ok": True, "ref": request.path_params["ref"], **(await run_in_threadpool(rd.summary))})


async def run_signals(dash: Dashboard, request: Request) -> Response:
    """``?names=A,B&t0=&t1=&points=``: :meth:`RunDir.series`."""
    rd = await dash.run_dir(request.path_params["ref"])
    q = request.query_params
    names = [n for n in q.get("names", "").split(",") if n]
    if not names:
        return _error(400, "invalid", "names: give one or more signal names, comma-separated")
    if len(names) > 32:
        return _error(400, "invalid", f"names: at most 32 signals at once, got {len(names)}")
    t0, t1 = _float(q.get("t0")), _float(q.get("t1"))
    points = int(_float(q.get("points")) or 2000)
    if not 10 <= points <= 200_000:
        return _error(400, "invalid", f"points: got {points}; allowed: 10..200000")
    return _json({"ok": True, **(await run_in_threadpool(rd.series, names, t0, t1, points))})


async def run_animation(dash: Dashboard, request: Request) -> Response:
    rd = await dash.run_dir(request.path_params["ref"])
    return _json({"ok": True, **(await run_in_threadpool(rd.animation))})


async def run_file(dash: Dashboard, request: Request) -> Response:
    rd = await dash.run_dir(request.path_params["ref"])
    name = request.path_params["name"]
    return FileResponse(rd.file_path(name), filename=f"{rd.path.name}-{name}", content_disposition_type="attachment")


async def sweeps(dash: Dashboard, request: Request) -> Response:
    out = []
    for name, path in find_sweeps(dash.cfg.sweeps_root).items():
        try:
            n = len(json.loads((path / "summary.json").read_text()))
        except (OSError, ValueError, TypeError):
            n = None
        out.append({"name": name, "cases": n})
    return _json({"ok": True, "sweeps": out})


def _sweep_dir(dash: Dashboard, name: str) -> Path:
    found = find_sweeps(dash.cfg.sweeps_root)
    if name not in found:
        raise RunDataError(f"sweep {name!r}: not found")
    return found[name]


async def sweep(dash: Dashboard, request: Request) -> Response:
    return _json({"ok": True, **sweep_table(_sweep_dir(dash, request.path_params["name"]))})


async def sweep_plot(dash: Dashboard, request: Request) -> Response:
    path = _sweep_dir(dash, request.path_params["name"]) / "summary.png"
    if not path.is_file():
        raise RunDataError(f"sweep {request.path_params['name']!r}: no summary plot")
    return FileResponse(path, media_type="image/png")


API: list[tuple[str, Handler, list[str]]] = [
    ("/api/jobs", jobs, ["GET"]), ("/api/scenarios", scenarios, ["GET"]), ("/api/submit", submit, ["POST"]),
    ("/api/jobs/{job_id}/cancel", cancel, ["POST"]), ("/api/events", events, ["GET"]),
    ("/api/runs/{ref}", run_summary, ["GET"]), ("/api/runs/{ref}/signals", run_signals, ["GET"]),
    ("/api/runs/{ref}/animation", run_animation, ["GET"]), ("/api/runs/{ref}/files/{name}", run_file, ["GET"]),
    ("/api/sweeps", sweeps, ["GET"]), ("/api/sweeps/{name}", sweep, ["GET"]),
    ("/api/sweeps/{name}/plot", sweep_plot, ["GET"]),
]
"""The JSON API: (path, handler, methods); every route needs the session or the token."""

PAGES = {"/": "jobs", "/run/{ref}": "run", "/compare": "compare", "/sweeps": "sweeps", "/sweep/{name}": "sweep"}


def create_app(cfg: DashboardConfig) -> Starlette:
    """The Starlette application of the dashboard for ``cfg`` (routes: module docstring)."""
    dash = Dashboard(cfg)

    async def login_route(request: Request) -> Response:
        return await login(dash, request)

    async def not_found(request: Request, exc: Exception) -> Response:
        return _security_headers(PlainTextResponse("not found", status_code=404))

    routes: list[BaseRoute] = [Route(path, _page(dash, name)) for path, name in PAGES.items()]
    routes += [Route("/login", login_route, methods=["GET", "POST"]),
               Route("/favicon.ico", lambda request: Response(status_code=204))]
    routes += [Route(path, _api(dash, fn), methods=methods) for path, fn, methods in API]
    routes.append(Mount("/static", StaticFiles(directory=STATIC), name="static"))
    return Starlette(routes=routes, exception_handlers={404: not_found})


PAGE_TITLES = {"jobs": "Jobs", "run": "Run", "compare": "Compare", "sweeps": "Sweeps", "sweep": "Sweep"}


@lru_cache(maxsize=None)
def _page_html(name: str) -> str:
    """A page: ``static/layout.html`` (head, header, the one script) around ``static/pages/NAME.html``."""
    layout = (STATIC / "layout.html").read_text()
    body = (STATIC / "pages" / f"{name}.html").read_text()
    return layout.replace("{title}", PAGE_TITLES[name]).replace("{page}", name).replace("{body}", body)


def _login_page(message: str, status: int = 200) -> Response:
    import html

    text = (STATIC / "login.html").read_text()
    note = f'<p class="error" id="login-error">{html.escape(message)}</p>' if message else ""
    return HTMLResponse(text.replace("<!--message-->", note), status_code=status)


def _float(v: str | None) -> float | None:
    if v is None or v == "":
        return None
    x = float(v)
    if not math.isfinite(x):
        raise ValueError(f"not a finite number: {v!r}")
    return x


def _sse(event: str, data: Any) -> bytes:
    return f"event: {event}\ndata: {json.dumps(data, allow_nan=False)}\n\n".encode()


async def _event_stream(dash: Dashboard, request: Request) -> Any:
    """The server-sent events of one browser tab: ``retry`` (reconnect after 1 s), a ``jobs``
    snapshot, then every service event as ``job``; a comment every :data:`HEARTBEAT_S` idle.
    The service's PUB socket is subscribed before the snapshot is asked for (a ZeroMQ
    subscription takes effect after a round trip, about the time the snapshot takes; the page
    refreshes the table when an event names a job it does not know)."""
    import zmq
    import zmq.asyncio

    ctx = zmq.asyncio.Context.instance()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, b"job.")
    sub.connect(dash.cfg.events_endpoint)
    try:
        yield b"retry: 1000\n\n"
        try:
            jobs = await dash.call("jobs", None, 200)
            yield _sse("jobs", {"jobs": jobs})
        except Exception as exc:  # noqa: BLE001 - the service may be restarting: say so, keep the stream
            yield _sse("service", {"ok": False, "message": f"the job service does not answer ({exc})"})
        while not await request.is_disconnected():
            if await sub.poll(int(HEARTBEAT_S * 1000)):  # POLLIN
                frames = await sub.recv_multipart()
                if len(frames) == 2:
                    try:
                        yield _sse("job", json.loads(frames[1]))
                    except ValueError:
                        continue
            else:
                yield b": heartbeat\n\n"
    finally:
        sub.close(0)
