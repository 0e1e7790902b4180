"""Controllers by name, as the command line takes them: ``--controllers imitation,greedy,mpc:ar1-daily-high``."""

from __future__ import annotations

from typing import Sequence

from ..control.base import Controller, load_controller_factory, make_controller
from ..control.imitation import ImitationController
from ..control.planning import MPCController, PlanController, forecast_milp_controller
from ..control.rules import GreedyController, HysteresisThermostat
from ..control.safety import SafetyLayer
from ..errors import ConfigError
from ..forecasts import FORECAST_NAMES, ForecastModel, forecast_model
from ..learning.network import MLPPolicy
from ..params import Parameters

IMITATION = "imitation learning"
FORECAST_MILP = "forecast-based MILP"
#: The forecast MPC plans with when the spec names none: BOPTEST's "high" uncertainty as a day-ahead forecast.
DEFAULT_MPC_FORECAST = "ar1-daily-high"

#: Every built-in spec and what it runs; ``module:Name`` or an entry point adds a user's controller.
CONTROLLER_SPECS = {
    "imitation": "the trained network (--model); the greedy rule decides where an input is outside its "
                 "trained range",
    "imitation-unguarded": "the network alone, also outside its trained range (counted, not replaced)",
    "imitation+safety": "imitation with the comfort safety layer (ideal heater) or the comfort guard (on/off "
                        "heat pump)",
    "greedy": "the one-step greedy rule: the least power that reaches Tmin next step",
    "greedy+safety": "the greedy rule behind the same layer as imitation+safety",
    "thermostat": "a hysteresis thermostat 0.5 K above Tmin",
    "thermostat+safety": "the thermostat behind the same layer as imitation+safety",
    "mpc[:FORECAST]": f"re-plans the rest of the day every step on a forecast (default {DEFAULT_MPC_FORECAST})",
    "forecast-milp[:FORECAST]": "the paper's forecast-based MILP: plans the day once, open loop (default the "
                                "paper's gaussian forecast)",
}
DEFAULT_CONTROLLERS = ("imitation", "forecast-milp")
_IMITATION_SPECS = ("imitation", "imitation-unguarded", "imitation+safety")


def parse_controller_list(text: str) -> tuple[str, ...]:
    """``imitation,greedy,mpc:ar1-daily-high`` -> its specs, each checked (a user's ``module:Name`` loads later)."""
    specs = tuple(part.strip() for part in text.split(","))
    if not text.strip() or any(not s for s in specs):
        raise ConfigError(f"{text!r}: give a comma-separated list of controllers, e.g. "
                          f"'imitation,greedy,mpc:{DEFAULT_MPC_FORECAST}'; allowed: {', '.join(CONTROLLER_SPECS)}, "
                          "or module:Name for your own")
    if len(set(specs)) != len(specs):
        raise ConfigError(f"{text!r}: a controller is named twice")
    for spec in specs:
        kind, _, forecast = spec.partition(":")
        if kind in ("mpc", "forecast-milp"):
            if forecast and forecast not in FORECAST_NAMES:
                raise ConfigError(f"{spec!r}: unknown forecast {forecast!r}; allowed: "
                                  f"{', '.join(FORECAST_NAMES)}")
        elif ":" not in spec and spec not in CONTROLLER_SPECS and not _is_entry_point(spec):
            raise ConfigError(f"unknown controller {spec!r}; allowed: {', '.join(CONTROLLER_SPECS)}, "
                              "or module:Name (file.py:Name) for your own")
    return specs


def _is_entry_point(name: str) -> bool:
    try:
        load_controller_factory(name)
    except ConfigError:
        return False
    return True


def needs_policy(specs: Sequence[str]) -> bool:
    """Whether any of ``specs`` runs the trained network."""
    return any(s in _IMITATION_SPECS for s in specs)


def build_controllers(specs: Sequence[str], params: Parameters, policy: MLPPolicy | None = None,
                      policy_forecast: ForecastModel | None = None, policy_label: str | None = None
                      ) -> dict[str, Controller]:
    """The controllers ``specs`` name, keyed by the name their tables show.

    ``policy`` runs the imitation specs; ``policy_forecast`` is the forecast it was
    trained on, if it uses one; ``policy_label``, if given, tells several policies
    apart in the names (``imitation learning [physics]``).
    """
    out: dict[str, Controller] = {}
    base = IMITATION if policy_label is None else f"{IMITATION} [{policy_label}]"
    for spec in specs:
        kind, _, forecast = spec.partition(":")
        if spec in _IMITATION_SPECS:
            if policy is None:
                raise ConfigError(f"--controllers {spec}: needs a trained policy (--model FILE)")
            guard = "none" if spec == "imitation-unguarded" else "greedy"
            name = {"imitation": base, "imitation-unguarded": f"{base} (unguarded)",
                    "imitation+safety": f"{base} + safety"}[spec]
            if spec == "imitation+safety":
                _check_safety(params, spec)
            controller = ImitationController(policy, name=name, forecast=policy_forecast, fallback=guard,
                                             params=params, safety=spec == "imitation+safety")
        elif spec in ("greedy", "greedy+safety"):
            controller = GreedyController(params)
            if spec == "greedy+safety":
                controller = _with_safety(controller, params, f"{controller.name} + safety", spec)
        elif spec in ("thermostat", "thermostat+safety"):
            controller = HysteresisThermostat(params)
            if spec == "thermostat+safety":
                controller = _with_safety(controller, params, f"{controller.name} + safety", spec)
        elif kind == "mpc":
            model = forecast_model(forecast or DEFAULT_MPC_FORECAST)
            controller = MPCController(params, model, name=f"MPC ({model.name})")
        elif kind == "forecast-milp":
            controller = (forecast_milp_controller(params) if not forecast or forecast == "gaussian" else
                          PlanController(params, forecast_model(forecast), formulation="milp",
                                         name=f"{FORECAST_MILP} ({forecast})"))
        else:
            controller = make_controller(load_controller_factory(spec), params, spec)
        if controller.name in out or controller.name == "optimum":
            raise ConfigError(f"--controllers: {spec!r} makes a controller named {controller.name!r}, a name "
                              "already taken")
        out[controller.name] = controller
    return out


def _check_safety(params: Parameters, spec: str) -> None:
    if params.equipment.comfort_rule is None:
        raise ConfigError(f"--controllers {spec}: +safety is the comfort projection of the ideal heater or the "
                          f"comfort guard of an on/off heat pump; equipment {params.equipment.kind!r} has neither: "
                          f"use {spec.removesuffix('+safety')} alone (its power is held within the unit's limits)")


def _with_safety(controller: Controller, params: Parameters, name: str, spec: str) -> Controller:
    """The ``+safety`` layer around a rule: the equipment's comfort rule (:class:`SafetyLayer`)."""
    _check_safety(params, spec)
    return SafetyLayer(controller, params, name=name)
