"""``hvacil serve``: a trained policy as an HTTP JSON controller service (FastAPI on uvicorn).

A building system pushes each day's day-ahead prices (and, for a policy that uses
one, the outdoor forecast), then asks for a decision at the start of every control
step with the measured indoor and outdoor temperatures. The answer is the power to
run, the setpoint a thermostat should be given to follow it (the indoor
temperature the zone model expects at the end of the step), whether the safety
rule or the out-of-distribution fallback acted, and the model version.

Endpoints (JSON; all but ``/healthz`` need ``Authorization: Bearer <token>``):

``GET /healthz``
    ``{"status": "ok", "model_version": ...}``: for a load balancer; no token.
``GET /model``
    The policy: version, inputs, building parameters, trained input ranges.
``PUT /prices/{date}``
    ``{"prices_cents_per_kwh": [...], "outdoor_forecast_c": [...]}`` for the EST day
    ``date`` (YYYY-MM-DD): 24 hourly values, or one per control step.
``GET /prices/{date}``
    What was pushed for that day.
``POST /decision``
    ``{"time": "2017-01-15T07:00:00-05:00", "indoor_temp_c": 19.6, "outdoor_temp_c": -4.2}``
    (optional ``state``, ``on``, ``steps_in_state``); ``time`` carries its UTC offset and
    falls in the step it starts. Returns the decision.
``GET /decision/last``
    The last decision made (survives a restart).

Errors: 401 without the right token (checked before any body is read); 404 for a
day without prices; 408 when a body does not arrive within ``BODY_TIMEOUT_S``; 409
when a decision is asked for a day whose prices were not pushed; 413 for a body
over ``MAX_BODY_BYTES``; 422 for a malformed request, with one message naming the
field, the value (shortened) and what is allowed; 500 for a fault of the service,
whose exception is logged. The OpenAPI description (``/openapi.json``) needs the
token like everything but ``/healthz``; the interactive ``/docs`` pages are not
served (they load their scripts from a CDN). The state (prices of the last
``MAX_STORED_DAYS`` days pushed, the last decision) lives in ``--state-dir`` and
every change is written atomically before it is acknowledged or kept in memory, so
a restart or a kill loses nothing that was acknowledged and nothing unacknowledged
is ever served. Logs are JSON lines on standard error; tokens are never logged.
SIGINT or SIGTERM stops the service after at most ``GRACE_S`` seconds for open
requests; a second signal stops it at once.
"""

import datetime as dt
import hmac
import json
import logging
import math
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

from ._lazy import require
from .errors import ConfigError, shown
from .files import write_json_atomic
from .runtime import Runtime

#: Day-ahead prices are for days 00:00-24:00 Eastern Standard Time (UTC-5 all year), as hvacil's data.
EST = dt.timezone(dt.timedelta(hours=-5), "EST")
TOKEN_ENV = "HVACIL_TOKEN"
STATE_FORMAT = "hvacil-serve-state-1"
#: A request body larger than this is refused (413) before it is read further [bytes].
MAX_BODY_BYTES = 64 * 1024
#: A request body must arrive within this long (408 otherwise) [s].
BODY_TIMEOUT_S = 10.0
#: Open requests get this long after SIGINT or SIGTERM before the service stops anyway [s].
GRACE_S = 5.0
#: Days of pushed prices kept (the newest dates); older ones are pruned when a day is pushed.
MAX_STORED_DAYS = 60
#: Physical ranges of what a building system pushes and sends.
PRICE_RANGE_CENTS_PER_KWH = (-1000.0, 10000.0)
OUTDOOR_RANGE_C = (-90.0, 60.0)
STATE_RANGE_C = (-60.0, 100.0)
log = logging.getLogger("hvacil.serve")


class JsonLogFormatter(logging.Formatter):
    """One JSON object per line: time, level, logger, message and the record's ``extra`` fields."""

    FIELDS = ("event", "method", "path", "status", "latency_ms", "date", "step", "power_kw", "model_version",
              "host", "port", "state_dir")

    def format(self, record: logging.LogRecord) -> str:
        entry = {"time": dt.datetime.fromtimestamp(record.created, dt.timezone.utc).isoformat(timespec="milliseconds"),
                 "level": record.levelname.lower(), "logger": record.name, "message": record.getMessage()}
        for key in self.FIELDS:
            if hasattr(record, key):
                entry[key] = getattr(record, key)
        if record.exc_info and record.exc_info[1] is not None:  # a fault: its type and message always, and
            exc = record.exc_info[1]                              # the traceback with HVACIL_TRACEBACK=1
            entry["exception"] = f"{type(exc).__name__}: {exc}"
            if os.environ.get("HVACIL_TRACEBACK"):
                entry["traceback"] = self.formatException(record.exc_info)
        return json.dumps(entry)


def read_token(token_file: Path | None) -> str:
    """The bearer token: the first line of ``token_file``, else ``$HVACIL_TOKEN``; at least 16 characters."""
    if token_file is not None:
        try:
            token = token_file.read_text(encoding="utf-8-sig").strip()
        except UnicodeDecodeError:
            raise ConfigError(f"{token_file}: the token file is not UTF-8 text") from None
        except OSError as exc:
            raise ConfigError(f"{token_file}: cannot read the token file: {exc.strerror or exc}") from None
        where = str(token_file)
    else:
        token = os.environ.get(TOKEN_ENV, "").strip()
        where = f"${TOKEN_ENV}"
        if not token:
            raise ConfigError(f"no token: give --token-file FILE or set {TOKEN_ENV} (the service refuses to run "
                              "without authentication)")
    if token_file is not None:
        token = token.splitlines()[0].strip() if token else token  # the first line is the token
    if len(token) < 16 or any(c.isspace() for c in token):
        raise ConfigError(f"{where}: the token must be at least 16 characters without spaces")
    if not token.isascii() or not token.isprintable():
        raise ConfigError(f"{where}: the token must be printable ASCII (an HTTP header carries it as bytes)")
    return token


class ServiceState:
    """The prices pushed and the last decision, kept in memory and in ``state.json`` (atomic writes)."""

    def __init__(self, folder: Path, steps: int, tracker=None) -> None:
        folder = Path(folder)
        if folder.exists() and not folder.is_dir():
            raise ConfigError(f"--state-dir {folder} is a file; give a folder (it is created if missing)")
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"--state-dir {folder}: cannot create it: {exc.strerror or exc}") from None
        if not os.access(folder, os.W_OK | os.X_OK):
            raise ConfigError(f"--state-dir {folder}: no permission to write in it")
        self.path = folder / "state.json"
        self.lock = threading.Lock()
        self.prices: dict[str, dict[str, Any]] = {}
        self.last_decision: dict[str, Any] | None = None
        #: The state estimate kept between decisions (a policy whose parameters estimate the state), or None.
        self.tracker = tracker
        if self.path.exists():
            try:
                data = json.loads(self.path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise ConfigError(f"{self.path}: the service state cannot be read ({exc}); move it away to start "
                                  "afresh") from None
            if not isinstance(data, dict) or data.get("format") != STATE_FORMAT:
                raise ConfigError(f"{self.path}: not an hvacil serve state file (format {STATE_FORMAT!r} expected)")
            self.prices = _checked_prices(self.path, data.get("prices") or {}, steps)
            last = data.get("last_decision")
            if last is not None and not isinstance(last, dict):
                raise ConfigError(f"{self.path}: last_decision is {type(last).__name__}; allowed: an object or null "
                                  "(move the file away to start afresh)")
            self.last_decision = last
            saved = data.get("estimator")
            if tracker is not None and saved is not None:
                tracker.load(saved, f"{self.path} (move the file away to start afresh)")

    def commit(self, *, prices: dict | None = None, last_decision: Any = ...) -> None:
        """Write the state with these changes, then keep them in memory: nothing is served that is not on disk.

        The estimator's state (already moved by the decision) is written with it; if the
        write fails, the caller restores it (:meth:`decide_and_commit`)."""
        new_prices = self.prices if prices is None else prices
        new_last = self.last_decision if last_decision is ... else last_decision
        write_json_atomic(self.path, {"format": STATE_FORMAT, "prices": new_prices, "last_decision": new_last,
                                      "estimator": None if self.tracker is None else self.tracker.to_dict()})
        self.prices, self.last_decision = new_prices, new_last


def _checked_prices(path: Path, prices: Any, steps: int) -> dict[str, dict[str, Any]]:
    """The stored prices of a state file, each day checked (a date, ``steps`` finite numbers, their ranges)."""
    def bad(what: str) -> ConfigError:
        return ConfigError(f"{path}: {what} (move the file away to start afresh)")

    if not isinstance(prices, dict):
        raise bad(f"prices is {type(prices).__name__}; allowed: an object of days")
    for day, entry in prices.items():
        try:
            dt.date.fromisoformat(day)
        except (TypeError, ValueError):
            raise bad(f"prices holds the day {day!r}; allowed: YYYY-MM-DD") from None
        if not isinstance(entry, dict):
            raise bad(f"prices[{day!r}] is {type(entry).__name__}; allowed: an object")
        for key, (low, high) in (("prices_cents_per_kwh", PRICE_RANGE_CENTS_PER_KWH),
                                 ("outdoor_forecast_c", OUTDOOR_RANGE_C)):
            values = entry.get(key)
            if values is None and key == "outdoor_forecast_c":
                continue
            if (not isinstance(values, list) or len(values) != steps
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not low <= v <= high
                           for v in values)):
                raise bad(f"prices[{day!r}].{key} is not {steps} numbers from {low:g} to {high:g}")
    return dict(prices)


def create_app(runtime: Runtime, token: str, state_dir: Path):
    """The service serving ``runtime``: the FastAPI application behind its guard (token, body size and time)."""
    require("fastapi", "hvacil serve")
    pydantic = require("pydantic", "hvacil serve")
    from fastapi import FastAPI, HTTPException, Request
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import JSONResponse
    from starlette.exceptions import HTTPException as StarletteHTTPException

    from typing import Annotated

    BaseModel, Field, ConfigDict = pydantic.BaseModel, pydantic.Field, pydantic.ConfigDict
    steps = runtime.steps_per_day
    step_h = runtime.params.horizon.step_h
    per_hour = int(round(1.0 / step_h))
    state = ServiceState(state_dir, steps, runtime.tracker)
    finite = {"allow_inf_nan": False}

    def number(low: float, high: float):
        """A JSON number in [low, high]: ``true`` is not a number here (pydantic would take it as 1)."""
        def no_bool(value):
            if isinstance(value, bool):
                raise ValueError("a boolean is not a number")
            return value
        return Annotated[float, pydantic.BeforeValidator(no_bool), Field(ge=low, le=high)]

    Price, Outdoor, Node = number(*PRICE_RANGE_CENTS_PER_KWH), number(*OUTDOOR_RANGE_C), number(*STATE_RANGE_C)

    class Prices(BaseModel):
        model_config = ConfigDict(extra="forbid", **finite)
        prices_cents_per_kwh: list[Price] = Field(description="day-ahead price per hour (24) or per step [cents/kWh]",
                                                  max_length=steps)
        outdoor_forecast_c: list[Outdoor] | None = Field(default=None, max_length=steps,
                                                         description="outdoor forecast, same layout [°C]")

    class DecisionRequest(BaseModel):
        model_config = ConfigDict(extra="forbid", **finite)
        time: dt.datetime = Field(description="start of the step, ISO 8601 with its UTC offset")
        indoor_temp_c: number(-60.0, 80.0) = Field(description="measured indoor temperature [°C]")
        outdoor_temp_c: Outdoor = Field(description="measured outdoor temperature [°C]")
        state: list[Node] | None = Field(default=None, max_length=16,
                                         description="the zone's full state where it has more nodes [°C]")
        on: bool | None = Field(default=None, description="on/off unit: ran in the previous step")
        steps_in_state: int | None = Field(default=None, ge=0, le=10 ** 9,
                                           description="on/off unit: steps since it switched")
        solar_w_m2: number(0.0, 1400.0) | None = Field(
            default=None, description="irradiance on the windows' plane now [W/m²]: folded with the zone's aperture "
                                      "into the sol-air temperature the policy takes")
        internal_gains_kw: number(0.0, 100.0) | None = Field(
            default=None, description="heat of people and appliances now [kW], folded in the same way")

    app = FastAPI(title="hvacil controller service", version=runtime.version, docs_url=None, redoc_url=None,
                  description="A trained hvacil policy: push day-ahead prices, ask for decisions.")

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError):
        messages = []
        for error in exc.errors():
            where = ".".join(str(p) for p in error.get("loc", ()) if p != "body") or "body"
            value = error.get("input")
            got = "" if isinstance(value, (dict, list)) or value is None else f" (got {shown(value)})"
            messages.append(f"{where}: {error.get('msg')}{got}")
        more = f"; ... ({len(messages) - 3} more)" if len(messages) > 3 else ""  # never megabytes back
        return JSONResponse({"error": "; ".join(messages[:3]) + more}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        return JSONResponse({"error": exc.detail}, status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(Exception)
    async def _fault(request: Request, exc: Exception):  # the service's own fault: logged with its exception
        log.error("internal error", exc_info=exc, extra={"event": "error", "method": request.method,
                                                          "path": request.url.path, "status": 500})
        return JSONResponse({"error": f"internal error ({type(exc).__name__}); the service logged it"},
                            status_code=500)

    @app.middleware("http")
    async def _log(request: Request, call_next):
        start = time.perf_counter()
        response = await call_next(request)
        log.info("request", extra={"event": "request", "method": request.method, "path": request.url.path,
                                   "status": response.status_code,
                                   "latency_ms": round(1e3 * (time.perf_counter() - start), 3)})
        return response

    def parse_date(text: str) -> str:
        try:
            return dt.date.fromisoformat(text).isoformat()
        except ValueError:
            raise HTTPException(422, f"date {text!r} is not a date; allowed: YYYY-MM-DD (an EST day)") from None

    def per_step(name: str, values: list[float]) -> list[float]:
        if len(values) == 24 and steps != 24:
            return [v for v in values for _ in range(per_hour)][:steps]
        if len(values) != steps:
            raise HTTPException(422, f"{name}: {len(values)} values; allowed: 24 (hourly) or {steps} (one per step)")
        return values

    @app.get("/healthz")
    def healthz() -> dict:
        return {"status": "ok", "model_version": runtime.version}

    @app.get("/model")
    def model() -> dict:
        return runtime.describe()

    def write_state(request_path: str, **changes) -> None:
        """:meth:`ServiceState.commit`, a failed write answered as the 500 it is (logged with its exception) while
        the connection stays usable: an exception left to the server would close it."""
        try:
            state.commit(**changes)
        except OSError as exc:
            log.error("internal error", exc_info=exc, extra={"event": "error", "path": request_path, "status": 500})
            raise HTTPException(500, f"internal error ({type(exc).__name__}: the state could not be written, nothing "
                                     "was stored); the service logged it") from None

    @app.put("/prices/{date}")
    def put_prices(date: str, body: Prices) -> dict:
        day = parse_date(date)
        prices = per_step("prices_cents_per_kwh", body.prices_cents_per_kwh)
        forecast = None if body.outdoor_forecast_c is None else per_step("outdoor_forecast_c",
                                                                         body.outdoor_forecast_c)
        entry = {"prices_cents_per_kwh": prices, "outdoor_forecast_c": forecast,
                 "pushed_at": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")}
        with state.lock:
            kept = {**state.prices, day: entry}
            for old in sorted(kept)[:-MAX_STORED_DAYS]:  # the newest days only: the file stays small and fast
                kept.pop(old)
            write_state(request_path=f"/prices/{day}", prices=kept)
        log.info("prices stored", extra={"event": "prices", "date": day})
        return {"date": day, "steps": steps, "stored": True}

    @app.get("/prices/{date}")
    def get_prices(date: str) -> dict:
        day = parse_date(date)
        with state.lock:
            entry = state.prices.get(day)
        if entry is None:
            raise HTTPException(404, f"no prices pushed for {day}")
        return {"date": day, **entry}

    @app.post("/decision")
    def decision(body: DecisionRequest) -> dict:
        if body.time.tzinfo is None:
            raise HTTPException(422, f"time: {body.time.isoformat()} has no UTC offset; allowed: ISO 8601 with an "
                                "offset, e.g. 2017-01-15T07:00:00-05:00")
        local = body.time.astimezone(EST)
        day = local.date().isoformat()
        since = (local - local.replace(hour=0, minute=0, second=0, microsecond=0)).total_seconds() / 3600.0
        step = min(int(math.floor(since / step_h + 1e-9)), steps - 1)
        with state.lock:  # one decision at a time: the state estimate moves with each
            entry = state.prices.get(day)
            if entry is None:
                raise HTTPException(409, f"no prices pushed for {day} (EST): PUT /prices/{day} first")
            before = None if state.tracker is None else state.tracker.to_dict()
            try:
                outdoor = body.outdoor_temp_c
                if body.solar_w_m2 is not None or body.internal_gains_kw is not None:
                    outdoor = float(runtime.params.model.sol_air_c(outdoor, body.solar_w_m2 or 0.0,
                                                                   body.internal_gains_kw or 0.0))
                made = runtime.decide(step=step, outdoor_temp_c=outdoor,
                                      indoor_temp_c=body.indoor_temp_c,
                                      prices_cents_per_kwh=entry["prices_cents_per_kwh"],
                                      outdoor_forecast_c=entry.get("outdoor_forecast_c"), state=body.state,
                                      on=body.on, steps_in_state=body.steps_in_state, day=day,
                                      air_temp_c=body.outdoor_temp_c)
                answer = {**made.to_dict(), "date": day, "step": step, "model_version": runtime.version,
                          "time": body.time.isoformat()}
                write_state(request_path="/decision", last_decision=answer)  # on disk first: nothing unacknowledged
            except Exception as exc:
                if before is not None:  # memory as on disk: the estimate as before this request
                    state.tracker.load(before, "the service's own estimator state")
                from .errors import HvacilError

                if isinstance(exc, HvacilError):  # a typed hvacil error: the request does not fit this policy
                    raise HTTPException(422, str(exc)) from None
                raise
        log.info("decision", extra={"event": "decision", "date": day, "step": step, "power_kw": made.power_kw})
        return answer

    @app.get("/decision/last")
    def last_decision() -> dict:
        with state.lock:
            last = state.last_decision
        if last is None:
            raise HTTPException(404, "no decision made yet")
        return last

    return _Guard(app, token)


class _Guard:
    """ASGI layer in front of the application: the token is checked from the headers before any body is read,
    a body is bounded in size (``MAX_BODY_BYTES``, 413) and in time (``BODY_TIMEOUT_S``, 408)."""

    OPEN = ("/healthz",)

    def __init__(self, app, token: str) -> None:
        self.app = app
        self.token = token.encode()

    async def __call__(self, scope, receive, send):
        import asyncio

        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        if scope.get("path") not in self.OPEN:
            scheme, _, credentials = headers.get(b"authorization", b"").partition(b" ")
            if scheme.lower() != b"bearer" or not credentials:
                return await _reply(send, 401, "missing bearer token: send 'Authorization: Bearer <token>'")
            if not hmac.compare_digest(credentials.strip(), self.token):
                return await _reply(send, 401, "wrong token")
        length = headers.get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > MAX_BODY_BYTES):
            return await _reply(send, 413, f"request body over {MAX_BODY_BYTES} bytes (Content-Length "
                                           f"{shown(length)})")
        # The body is read here, bounded in size and time, before the application sees the request.
        deadline = time.monotonic() + BODY_TIMEOUT_S
        chunks, size = [], 0
        while True:
            try:
                message = await asyncio.wait_for(receive(), timeout=max(deadline - time.monotonic(), 0.0))
            except asyncio.TimeoutError:
                return await _reply(send, 408, f"the request body did not arrive within {BODY_TIMEOUT_S:g} s")
            if message["type"] != "http.request":  # the client went away
                return
            size += len(message.get("body", b""))
            if size > MAX_BODY_BYTES:
                return await _reply(send, 413, f"request body over {MAX_BODY_BYTES} bytes")
            chunks.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        sent = False

        async def replay():
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()  # after the body: the disconnect, when it comes

        await self.app(scope, replay, send)


async def _reply(send, status: int, error: str) -> None:
    body = json.dumps({"error": error}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    if status == 401:
        headers.append((b"www-authenticate", b"Bearer"))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
    log.info("request refused", extra={"event": "request", "status": status})


def configure_logging(level: str) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonLogFormatter())
    for name in ("hvacil", "uvicorn", "uvicorn.error"):
        logger = logging.getLogger(name)
        logger.handlers[:] = [handler]
        logger.setLevel(level.upper())
        logger.propagate = False
    logging.getLogger("uvicorn.access").disabled = True  # our middleware logs each request, as JSON


def serve(model: Path, *, params=None, host: str = "127.0.0.1", port: int = 8000, state_dir: Path,
          token_file: Path | None = None, log_level: str = "info", allow_mismatch: bool = False) -> None:
    """Run the service until interrupted (SIGINT/SIGTERM end it cleanly)."""
    uvicorn = require("uvicorn", "hvacil serve")
    token = read_token(token_file)
    runtime = Runtime.load(model, params, allow_mismatch=allow_mismatch)
    app = create_app(runtime, token, Path(state_dir))
    _check_port(host, port)
    configure_logging(log_level)
    log.info("serving", extra={"event": "start", "model_version": runtime.version, "host": host, "port": port,
                               "state_dir": str(state_dir)})
    config = uvicorn.Config(app, host=host, port=port, log_config=None, log_level=log_level.lower(),
                            access_log=False, timeout_graceful_shutdown=GRACE_S, h11_max_incomplete_event_size=16384)
    server = _server_class()(config)
    server.run()
    log.info("stopped", extra={"event": "stop", "model_version": runtime.version})


def _check_port(host: str, port: int) -> None:
    """Refuse a port out of range or in use with one line, before uvicorn would print its own."""
    import socket

    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise ConfigError(f"--port {port!r}; allowed: an integer from 1 to 65535")
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds
            probe.bind((host, port))
    except OSError as exc:
        raise ConfigError(f"--host {host} --port {port}: cannot listen there: {exc.strerror or exc}") from None


def _server_class():
    import contextlib
    import signal

    import uvicorn

    class Server(uvicorn.Server):
        """uvicorn's server, stopped by SIGINT or SIGTERM after a graceful shutdown (open requests get
        ``GRACE_S``) with exit status 0; a second signal of either kind stops it at once.

        (uvicorn itself re-raises the signal after shutting down, so the process would
        end as killed by it, and forces the exit only on a second SIGINT.)
        """

        @contextlib.contextmanager
        def capture_signals(self):
            def stop(signum, frame):
                if self.should_exit:  # a second signal: stop now, open requests or not
                    self.force_exit = True
                self.should_exit = True

            previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
            try:
                yield
            finally:
                for sig, handler in previous.items():
                    signal.signal(sig, handler)

    return Server
