"""A user's own controllers: found by name (a module, a file, an entry point), made with the scenario's
parameters, and run behind a guard that turns their faults into one clear error naming the controller, the day
and the step."""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import math
import numbers
import sys
import time
import tomllib
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Mapping, NamedTuple

import numpy as np

from ..errors import ConfigError, ControllerError, shown
from ..params import Parameters
from .base import Controller, DayContext, Observation

#: Entry-point group under which packages offer controllers to ``hvacil compare --controller NAME``.
ENTRY_POINT_GROUP = "hvacil.controllers"


class PluginSpec(NamedTuple):
    """A user's controller as the command line names it: the spec and the options its factory is called with
    (``--controller file.py:Agent --controller-option model=agent.zip``)."""

    spec: str
    options: Mapping[str, Any] = {}


def plugin_spec(spec: "str | PluginSpec") -> PluginSpec:
    """A spec with its options (none for a bare spec)."""
    return spec if isinstance(spec, PluginSpec) else PluginSpec(spec, {})


def parse_option(text: str) -> tuple[str, Any]:
    """``key=value`` of ``--controller-option``: the value read as a TOML value where it is one (``3``, ``0.5``,
    ``true``, ``"text"``, ``[1, 2]``), else kept as the text (a path, a name)."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key.isidentifier():
        raise ConfigError(f"--controller-option {text!r}: allowed: KEY=VALUE with KEY a Python identifier (the "
                          "factory's keyword argument)")
    try:
        return key, tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        return key, value.strip()


def load_controller_factory(spec: str) -> Callable[[Parameters], Controller]:
    """A user's controller class or factory, called with the scenario's Parameters to make a Controller.

    ``spec`` is ``package.module:Name``, ``path/to/file.py:Name``, or the name of an entry
    point in the group ``hvacil.controllers`` of an installed package.

    Raises
    ------
    ConfigError
        If the module, file, name or entry point cannot be found or imported.
    """
    if ":" not in spec:
        found = [ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name == spec]
        if not found:
            names = sorted(ep.name for ep in metadata.entry_points(group=ENTRY_POINT_GROUP))
            raise ConfigError(f"controller {spec!r}: not 'module:Name' or 'file.py:Name', and no installed entry "
                              f"point of that name in group {ENTRY_POINT_GROUP!r} (installed: "
                              f"{', '.join(names) or 'none'})")
        try:
            return found[0].load()
        except (Exception, SystemExit) as exc:  # a plug-in's own import error (or exit), reported as its own
            raise ConfigError(f"controller {spec!r}: loading its entry point failed: {exc}") from None
    where, _, attr = spec.rpartition(":")
    try:
        if where.endswith(".py"):
            path = Path(where)
            if not path.is_file():
                raise ConfigError(f"controller {spec!r}: file {where} not found")
            module_name = f"hvacil_user_controller_{path.stem}"
            loader = importlib.util.spec_from_file_location(module_name, path)
            module = importlib.util.module_from_spec(loader)
            sys.modules[module_name] = module
            loader.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except (Exception, SystemExit) as exc:  # the user's module failing to import (or exiting) is theirs to see
        raise ConfigError(f"controller {spec!r}: importing {where} failed: {type(exc).__name__}: {exc}") from None
    if not hasattr(module, attr):
        raise ConfigError(f"controller {spec!r}: {where} has no attribute {attr!r}")
    return getattr(module, attr)


def make_controller(factory: Callable[..., Controller], params: Parameters, spec: str = "",
                    time_limit_s: float | None = None, options: Mapping[str, Any] | None = None
                    ) -> "GuardedController":
    """Call a factory from :func:`load_controller_factory` with the parameters and ``options`` as keyword
    arguments, check that it made a Controller, and guard it (:class:`GuardedController`, with ``time_limit_s``
    per decision [s] if given). Options the factory does not take are refused before it is called."""
    options = dict(options or {})
    if options:
        try:
            signature = inspect.signature(factory)
        except (TypeError, ValueError):  # a builtin without a signature: let the call say
            signature = None
        if signature is not None:
            takes = list(signature.parameters.values())[1:]
            named = [p.name for p in takes if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
            unknown = sorted(set(options) - set(named))
            if any(p.kind == p.VAR_KEYWORD for p in takes):
                unknown = []
            try:
                if unknown:
                    raise TypeError(f"{', '.join(map(repr, unknown))} not among its options")
                signature.bind(params, **options)
            except TypeError as exc:
                raise ConfigError(f"controller {spec or factory!r}: --controller-option "
                                  f"{', '.join(sorted(options))}: {exc}; it takes: "
                                  f"{', '.join(named) or 'no options'}") from None
    try:
        controller = factory(params, **options)
    except (Exception, SystemExit) as exc:
        raise ConfigError(f"controller {spec or factory!r}: making it with the scenario's parameters failed: "
                          f"{type(exc).__name__}: {exc}") from None
    missing = [m for m in ("name", "forecast", "reset", "decide") if not hasattr(controller, m)]
    if missing:
        raise ConfigError(f"controller {spec or factory!r}: the object it made lacks {', '.join(missing)}; a "
                          "Controller has name, forecast, reset(context) and decide(observation)")
    return GuardedController(controller, spec or getattr(factory, "__name__", repr(factory)), time_limit_s)


class GuardedController:
    """A user's controller behind a guard: what it raises, returns or takes too long over is one
    :class:`~hvacil.errors.ControllerError` naming the controller, the day and the step (the user's code is bad
    input: exit status 2), never hvacil's own internal error or a silent exit.

    A decision must be a real number (an ``int`` or ``float``, not a ``bool`` or a string),
    finite, or a tuple ``(power, info)`` with a mapping of numbers as ``info``. With
    ``time_limit_s``, a decision that takes longer is refused.
    """

    def __init__(self, inner: Controller, spec: str, time_limit_s: float | None = None) -> None:
        self.inner = inner
        self.spec = spec
        self.name = inner.name
        self.forecast = inner.forecast
        self.time_limit_s = time_limit_s
        self._date = None

    def _fault(self, where: str, what: str) -> ControllerError:
        return ControllerError(f"controller {self.name!r} ({self.spec}) {where}: {what}")

    def reset(self, context: DayContext) -> None:
        self._date = context.date
        try:
            self.inner.reset(context)
        except (Exception, SystemExit) as exc:
            raise self._fault(f"on {self._date}, reset", f"raised {type(exc).__name__}: {exc}") from None

    def decide(self, observation: Observation):
        where = f"on {self._date} step {observation.step}"
        start = time.perf_counter()
        try:
            decision = self.inner.decide(observation)
        except (Exception, SystemExit) as exc:
            raise self._fault(where, f"decide raised {type(exc).__name__}: {exc}") from None
        took = time.perf_counter() - start
        if self.time_limit_s is not None and took > self.time_limit_s:
            raise self._fault(where, f"decide took {took:.3g} s; allowed: at most {self.time_limit_s:g} s")
        return check_decision(decision, lambda what: self._fault(where, what))


def check_decision(decision, fault: Callable[[str], Exception]):
    """``decision`` if it is one (a finite real power [kW], or ``(power, info)``), else raise ``fault(why)``."""
    info: Mapping[str, Any] | None = None
    power = decision
    if isinstance(decision, tuple):
        if len(decision) != 2 or not isinstance(decision[1], Mapping):
            raise fault(f"returned {shown(decision)}; allowed: a power [kW], or (power, info) with info a dict")
        power, info = decision
    if isinstance(power, (bool, np.bool_)) or not isinstance(power, numbers.Real):
        raise fault(f"returned {shown(power)} ({type(power).__name__}); allowed: a number, the power [kW]")
    if not math.isfinite(float(power)):
        raise fault(f"returned power {float(power)!r}; allowed: a finite number [kW]")
    if info is None:
        return float(power)
    for key, value in info.items():
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise fault(f"returned info[{key!r}] = {shown(value)}; allowed: numbers (telemetry)")
    return float(power), info


