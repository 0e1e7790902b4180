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

Errors: 401 without the right token; 404 for a day without prices; 409 when a
decision is asked for a day whose prices were not pushed; 422 for a malformed
request, with one message naming the field, the value and what is allowed. The
state (prices, last decision) lives in ``--state-dir`` and every change is written
atomically before it is acknowledged, so a restart or a kill loses nothing that was
acknowledged. Logs are JSON lines on standard error; tokens are never logged.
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
from .errors import ConfigError
from .files import write_json_atomic
from .runtime import Runtime

#: Day-ahead prices are for days 00:00-24:00 Eastern Standard Time (UTC-5 all year), as hvacil's data.
EST = dt.timezone(dt.timedelta(hours=-5), "EST")
TOKEN_ENV = "HVACIL_TOKEN"
STATE_FORMAT = "hvacil-serve-state-1"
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
    if len(token) < 16 or any(c.isspace() for c in token):
        raise ConfigError(f"{where}: the token must be at least 16 characters without spaces")
    return token


class ServiceState:
    """The prices pushed and the last decision, kept in memory and in ``state.json`` (atomic writes)."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / "state.json"
        self.lock = threading.Lock()
        self.prices: dict[str, dict[str, Any]] = {}
        self.last_decision: dict[str, Any] | None = None
        if self.path.exists():
            try:
                data = json.loads(self.path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise ConfigError(f"{self.path}: the service state cannot be read ({exc}); move it away to start "
                                  "afresh") from None
            if not isinstance(data, dict) or data.get("format") != STATE_FORMAT:
                raise ConfigError(f"{self.path}: not an hvacil serve state file (format {STATE_FORMAT!r} expected)")
            self.prices = dict(data.get("prices") or {})
            self.last_decision = data.get("last_decision")

    def save(self) -> None:
        write_json_atomic(self.path, {"format": STATE_FORMAT, "prices": self.prices,
                                      "last_decision": self.last_decision})


def create_app(runtime: Runtime, token: str, state_dir: Path):
    """The FastAPI application serving ``runtime``."""
    require("fastapi", "hvacil serve")
    pydantic = require("pydantic", "hvacil serve")
    from fastapi import Depends, FastAPI, HTTPException, Request
    from fastapi.exceptions import RequestValidationError
    from fastapi.responses import JSONResponse
    from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
    from starlette.exceptions import HTTPException as StarletteHTTPException

    BaseModel, Field, ConfigDict = pydantic.BaseModel, pydantic.Field, pydantic.ConfigDict
    steps = runtime.steps_per_day
    step_h = runtime.params.horizon.step_h
    per_hour = int(round(1.0 / step_h))
    state = ServiceState(state_dir)
    finite = {"allow_inf_nan": False}

    class Prices(BaseModel):
        model_config = ConfigDict(extra="forbid", **finite)
        prices_cents_per_kwh: list[float] = Field(description="day-ahead price per hour (24) or per step [cents/kWh]")
        outdoor_forecast_c: list[float] | None = Field(default=None, description="outdoor forecast, same layout [°C]")

    class DecisionRequest(BaseModel):
        model_config = ConfigDict(extra="forbid", **finite)
        time: dt.datetime = Field(description="start of the step, ISO 8601 with its UTC offset")
        indoor_temp_c: float = Field(ge=-60.0, le=80.0, description="measured indoor temperature [°C]")
        outdoor_temp_c: float = Field(ge=-90.0, le=60.0, description="measured outdoor temperature [°C]")
        state: list[float] | None = Field(default=None, description="the zone's full state where it has more nodes")
        on: bool | None = Field(default=None, description="on/off unit: ran in the previous step")
        steps_in_state: int | None = Field(default=None, ge=0, description="on/off unit: steps since it switched")

    bearer = Depends(HTTPBearer(auto_error=False))

    def authorised(credentials: HTTPAuthorizationCredentials | None = bearer) -> None:
        if credentials is None or credentials.scheme.lower() != "bearer":
            raise HTTPException(401, "missing bearer token: send 'Authorization: Bearer <token>'",
                                headers={"WWW-Authenticate": "Bearer"})
        if not hmac.compare_digest(credentials.credentials.encode(), token.encode()):
            raise HTTPException(401, "wrong token", headers={"WWW-Authenticate": "Bearer"})

    app = FastAPI(title="hvacil controller service", version=runtime.version,
                  description="A trained hvacil policy: push day-ahead prices, ask for decisions.")

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError):
        messages = []
        for error in exc.errors():
            where = ".".join(str(p) for p in error.get("loc", ()) if p != "body") or "body"
            value = error.get("input")
            shown = "" if isinstance(value, (dict, list)) or value is None else f" (got {value!r})"
            messages.append(f"{where}: {error.get('msg')}{shown}")
        return JSONResponse({"error": "; ".join(messages)}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        return JSONResponse({"error": exc.detail}, status_code=exc.status_code, headers=exc.headers)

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

    @app.get("/model", dependencies=[Depends(authorised)])
    def model() -> dict:
        return runtime.describe()

    @app.put("/prices/{date}", dependencies=[Depends(authorised)])
    def put_prices(date: str, body: Prices) -> dict:
        day = parse_date(date)
        prices = per_step("prices_cents_per_kwh", body.prices_cents_per_kwh)
        forecast = None if body.outdoor_forecast_c is None else per_step("outdoor_forecast_c",
                                                                         body.outdoor_forecast_c)
        entry = {"prices_cents_per_kwh": prices, "outdoor_forecast_c": forecast,
                 "pushed_at": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")}
        with state.lock:
            previous = state.prices.get(day)
            state.prices[day] = entry
            try:
                state.save()
            except BaseException:
                if previous is None:
                    state.prices.pop(day)
                else:
                    state.prices[day] = previous
                raise
        log.info("prices stored", extra={"event": "prices", "date": day})
        return {"date": day, "steps": steps, "stored": True}

    @app.get("/prices/{date}", dependencies=[Depends(authorised)])
    def get_prices(date: str) -> dict:
        day = parse_date(date)
        with state.lock:
            entry = state.prices.get(day)
        if entry is None:
            raise HTTPException(404, f"no prices pushed for {day}")
        return {"date": day, **entry}

    @app.post("/decision", dependencies=[Depends(authorised)])
    def decision(body: DecisionRequest) -> dict:
        if body.time.tzinfo is None:
            raise HTTPException(422, f"time: {body.time.isoformat()} has no UTC offset; allowed: ISO 8601 with an "
                                "offset, e.g. 2017-01-15T07:00:00-05:00")
        local = body.time.astimezone(EST)
        day = local.date().isoformat()
        since = (local - local.replace(hour=0, minute=0, second=0, microsecond=0)).total_seconds() / 3600.0
        step = min(int(math.floor(since / step_h + 1e-9)), steps - 1)
        with state.lock:
            entry = state.prices.get(day)
        if entry is None:
            raise HTTPException(409, f"no prices pushed for {day} (EST): PUT /prices/{day} first")
        try:
            made = runtime.decide(step=step, outdoor_temp_c=body.outdoor_temp_c, indoor_temp_c=body.indoor_temp_c,
                                  prices_cents_per_kwh=entry["prices_cents_per_kwh"],
                                  outdoor_forecast_c=entry.get("outdoor_forecast_c"), state=body.state, on=body.on,
                                  steps_in_state=body.steps_in_state)
        except Exception as exc:  # a typed hvacil error: the request does not fit this policy
            from .errors import HvacilError

            if isinstance(exc, HvacilError):
                raise HTTPException(422, str(exc)) from None
            raise
        answer = {**made.to_dict(), "date": day, "step": step, "model_version": runtime.version,
                  "time": body.time.isoformat()}
        with state.lock:
            state.last_decision = answer
            state.save()
        log.info("decision", extra={"event": "decision", "date": day, "step": step, "power_kw": made.power_kw})
        return answer

    @app.get("/decision/last", dependencies=[Depends(authorised)])
    def last_decision() -> dict:
        with state.lock:
            last = state.last_decision
        if last is None:
            raise HTTPException(404, "no decision made yet")
        return last

    return app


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
    configure_logging(log_level)
    log.info("serving", extra={"event": "start", "model_version": runtime.version, "host": host, "port": port,
                               "state_dir": str(state_dir)})
    config = uvicorn.Config(app, host=host, port=port, log_config=None, log_level=log_level.lower(),
                            access_log=False)
    server = _server_class()(config)
    server.run()
    log.info("stopped", extra={"event": "stop", "model_version": runtime.version})


def _server_class():
    import contextlib
    import signal

    import uvicorn

    class Server(uvicorn.Server):
        """uvicorn's server, stopped by SIGINT or SIGTERM after a graceful shutdown with exit status 0.

        (uvicorn itself re-raises the signal after shutting down, so the process would
        end as killed by it.)
        """

        @contextlib.contextmanager
        def capture_signals(self):
            def stop(signum, frame):
                self.should_exit = True

            previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
            try:
                yield
            finally:
                for sig, handler in previous.items():
                    signal.signal(sig, handler)

    return Server
