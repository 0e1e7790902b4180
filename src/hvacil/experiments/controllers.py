"""Controllers by name, as the command line takes them: ``--controllers imitation,greedy,mpc:ar1-daily-high``."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..control.base import Controller
from ..control.plugins import load_controller_factory, make_controller
from ..control.imitation import ImitationController
from ..control.planning import MPCController, PlanController, forecast_milp_controller
from ..control.rules import GreedyController, HysteresisThermostat
from ..control.safety import FeasibilityLayer, SafetyLayer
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
    "imitation+safety": "imitation with the comfort safety layer (ideal heater, modulating heat pump) or the "
                        "comfort guard (on/off heat pump)",
    "greedy": "the one-step greedy rule: the least power that reaches Tmin next step",
    "greedy+safety": "the greedy rule behind the same layer as imitation+safety",
    "thermostat": "a hysteresis thermostat 0.5 K above Tmin",
    "thermostat+safety": "the thermostat behind the same layer as imitation+safety",
    "mpc[:FORECAST]": f"re-plans the rest of the day every step on a forecast (default {DEFAULT_MPC_FORECAST})",
    "mpc-relaxed[:FORECAST]": "MPC on the LP relaxation of an on/off unit's MILP, its plan repaired by the "
                              "plant's rule",
    "forecast-milp[:FORECAST]": "the paper's forecast-based MILP: plans the day once, open loop (default the "
                                "paper's gaussian forecast)",
    "SPEC+feasibility": "any of these with only the commands the equipment can follow (its plant rule)",
}
DEFAULT_CONTROLLERS = ("imitation", "forecast-milp")
_IMITATION_KINDS = ("imitation", "imitation-unguarded")
_LAYERS = ("safety", "feasibility")
_KINDS = (*_IMITATION_KINDS, "greedy", "thermostat", "mpc", "mpc-relaxed", "forecast-milp")
_WITH_FORECAST = ("mpc", "mpc-relaxed", "forecast-milp")


def _split(spec: str) -> tuple[str, str, str]:
    """``kind[:forecast][+layer]`` -> (kind, forecast, layer); a user's ``module:Name`` is returned whole as kind."""
    base, plus, layer = spec.rpartition("+")
    if not plus or layer not in _LAYERS:
        base, layer = spec, ""
    kind, _, forecast = base.partition(":")
    if kind not in _KINDS:
        return spec, "", ""
    return kind, forecast, layer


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
        kind, forecast, layer = _split(spec)
        if kind in _WITH_FORECAST:
            if forecast and forecast not in FORECAST_NAMES:
                raise ConfigError(f"{spec!r}: unknown forecast {forecast!r}; allowed: "
                                  f"{', '.join(FORECAST_NAMES)}")
        elif kind in _KINDS:
            if forecast:
                raise ConfigError(f"{spec!r}: {kind} takes no forecast; allowed: {', '.join(CONTROLLER_SPECS)}")
            if kind == "imitation-unguarded" and layer == "safety":
                raise ConfigError(f"{spec!r}: the unguarded network behind the safety layer is imitation+safety "
                                  "without its fallback: not offered; use imitation+safety")
        elif ":" not in spec and not _is_entry_point(spec):
            raise ConfigError(f"unknown controller {spec!r}; allowed: {', '.join(CONTROLLER_SPECS)}, "
                              "or module:Name (file.py:Name) for your own")
    return specs


def _is_entry_point(name: str) -> bool:
    try:
        load_controller_factory(name)
    except ConfigError:
        return False
    return True


def user_specs(specs: Sequence[str]) -> list[str]:
    """The specs of ``specs`` that name a user's controller (module:Name, file.py:Name, an entry point)."""
    return [s for s in specs if _split(s)[0] not in _KINDS]


def needs_policy(specs: Sequence[str]) -> bool:
    """Whether any of ``specs`` runs the trained network."""
    return any(_split(s)[0] in _IMITATION_KINDS for s in specs)


def build_controllers(specs: Sequence[str], params: Parameters, policy: MLPPolicy | None = None,
                      policy_forecast: ForecastModel | None = None, policy_label: str | None = None, *,
                      names: Mapping[str, str] | None = None, mpc_time_limit_s: float | None = None,
                      decision_time_limit_s: float | None = None,
                      options: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Controller]:
    """The controllers ``specs`` name, keyed by the name their tables show: the one roster of hvacil.

    ``evaluate``, ``compare``, ``stress``, ``reproduce`` and the equipment comparison all
    build their controllers here. ``policy`` runs the imitation specs; ``policy_forecast``
    is the forecast it was trained on, if it uses one; ``policy_label``, if given, tells
    several policies apart in the names (``imitation learning [physics]``); ``names``
    gives a spec another name (a comparison's own row labels); ``mpc_time_limit_s`` caps
    each MPC solve (an on/off unit's MILP); ``decision_time_limit_s`` caps each decision
    of a user's controller (which runs behind :class:`~hvacil.control.plugins.GuardedController`);
    ``options`` the keyword arguments of a user's controller's factory, by spec.
    """
    out: dict[str, Controller] = {}
    for spec in specs:
        controller = build_controller(spec, params, policy, policy_forecast, policy_label,
                                      name=(names or {}).get(spec), mpc_time_limit_s=mpc_time_limit_s,
                                      decision_time_limit_s=decision_time_limit_s, options=(options or {}).get(spec))
        if controller.name in out or controller.name == "optimum":
            raise ConfigError(f"--controllers: {spec!r} makes a controller named {controller.name!r}, a name "
                              "already taken")
        out[controller.name] = controller
    return out


def build_controller(spec: str, params: Parameters, policy: MLPPolicy | None = None,
                     policy_forecast: ForecastModel | None = None, policy_label: str | None = None, *,
                     name: str | None = None, mpc_time_limit_s: float | None = None,
                     decision_time_limit_s: float | None = None, options: Mapping[str, Any] | None = None
                     ) -> Controller:
    """The controller one spec names (see :func:`build_controllers`), called ``name`` if given; ``options`` are
    passed to a user's controller's factory (hvacil's own take none)."""
    kind, forecast, layer = _split(spec)
    if options and (kind in _KINDS or kind in _WITH_FORECAST):
        raise ConfigError(f"--controller-option {', '.join(sorted(options))}: {spec!r} is hvacil's own controller, "
                          "which takes no options; they are for your own (module:Name, file.py:Name)")
    if kind in _IMITATION_KINDS:
        if policy is None:
            raise ConfigError(f"--controllers {spec}: needs a trained policy (--model FILE)")
        unguarded = kind == "imitation-unguarded"
        bare = IMITATION if policy_label is None else f"{IMITATION} [{policy_label}]"
        bare = f"{bare} (unguarded)" if unguarded else bare
        display = name or (f"{bare} + {layer}" if layer else bare)
        if layer == "safety":  # the runtime's own comfort rule, not a layer around it
            _check_safety(params, spec)
        inner = ImitationController(policy, name=bare if layer == "feasibility" else display,
                                    forecast=policy_forecast, fallback="none" if unguarded else "greedy",
                                    params=params, safety=layer == "safety")
        return FeasibilityLayer(inner, params, name=display) if layer == "feasibility" else inner
    if kind == "greedy":
        inner = GreedyController(params)
    elif kind == "thermostat":
        inner = HysteresisThermostat(params)
    elif kind in ("mpc", "mpc-relaxed"):
        model = forecast_model(forecast or DEFAULT_MPC_FORECAST)
        relaxed = kind == "mpc-relaxed"
        inner = MPCController(params, model, relax_on_off=relaxed, time_limit_s=None if relaxed else mpc_time_limit_s,
                              name=f"LP-relaxation MPC + repair ({model.name})" if relaxed else f"MPC ({model.name})")
    elif kind == "forecast-milp":
        inner = (forecast_milp_controller(params) if not forecast or forecast == "gaussian" else
                 PlanController(params, forecast_model(forecast), formulation="milp",
                                name=f"{FORECAST_MILP} ({forecast})"))
    else:
        inner = make_controller(load_controller_factory(spec), params, spec, decision_time_limit_s, options)
        if name:
            inner.name = name
        return inner
    if layer == "safety":
        _check_safety(params, spec)
        return SafetyLayer(inner, params, name=name or f"{inner.name} + safety")
    if layer == "feasibility":
        return FeasibilityLayer(inner, params, name=name or f"{inner.name} + feasibility")
    if name:
        inner.name = name
    return inner


def _check_safety(params: Parameters, spec: str) -> None:
    if params.equipment.comfort_rule is None:
        raise ConfigError(f"--controllers {spec}: +safety is the comfort projection of a modulating unit or the "
                          f"comfort guard of an on/off heat pump; equipment {params.equipment.kind!r} has neither: "
                          f"use {spec.removesuffix('+safety')} alone (its power is held within the unit's limits)")


def dry_run(controller: Controller, day, params: Parameters) -> None:
    """One decision of ``controller`` on the first step of ``day``, as the closed loop would ask it: a user's
    controller that cannot decide says so now, not after minutes of labelling and training (its
    :class:`~hvacil.errors.ControllerError` names it, the day and the step)."""
    from ..control.base import Observation, day_context

    model = params.model
    state = model.uniform_state(float(day.outdoor_temp_c[0]))
    state.flags.writeable = False
    status = params.equipment.new_status()
    controller.reset(day_context(day, state, controller.forecast, np.random.default_rng(0), params, status))
    controller.decide(Observation(hour=0, step=0, indoor_temp_c=model.indoor_one(state),
                                  outdoor_temp_c=float(day.outdoor_temp_c[0]),
                                  price_cents_per_kwh=float(day.price_cents_per_kwh[0]), state=state,
                                  on=None if status is None else status.on,
                                  steps_in_state=0 if status is None else status.steps_in_state))
