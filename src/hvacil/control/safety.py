"""Layers around any controller: the equipment's comfort rule, or only the commands the equipment can follow."""

from __future__ import annotations

from typing import Any, Mapping

from ..comfort import ACT_TOLERANCE_KW, band_of_step, comfort_rule, cooling_one, rule_band
from ..equipment import OnOffStatus, cooling_command
from ..errors import ConfigError
from ..params import Parameters
from .base import Controller, ControllerWrapper, DayContext, Observation
from .rules import observed_state


class SafetyLayer(ControllerWrapper):
    """Moves a controller's power by the equipment's comfort rule (:func:`hvacil.comfort.comfort_rule`).

    For the ideal heater the rule is the comfort projection: the power moved so that
    the next step's model temperature stays in the comfort band (info
    ``safety_change_kw``, ``safety_acted``). For an on/off unit it is the comfort guard:
    the plant's own rule (minimum run and rest times, modulation range), then the unit
    is not switched off, or left off, into a zone that would cool below Tmin before it
    could start again, and runs at least at the power that reaches Tmin next step (info
    ``feasibility_change_kw``, ``guard_change_kw``, ``guard_acted``). Only temperatures
    the objective counts are guarded (the paper convention's last step gets the plant's
    rule alone). A trained policy's layer is the runtime's own
    (``ImitationController(..., safety=True)``).
    """

    ACT_TOLERANCE_KW = ACT_TOLERANCE_KW

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None) -> None:
        rule = comfort_rule(params)
        if rule is None:
            raise ConfigError(f"{name or inner.name}: equipment {params.equipment.kind!r} has no comfort rule; its "
                              "power is held within its limits: use FeasibilityLayer")
        super().__init__(inner, name or f"{inner.name} + {rule.label}")
        self.params = params
        self.model = params.model
        self.rule = rule
        self._band = None

    def reset(self, context: DayContext) -> None:
        super().reset(context)
        self._band = rule_band(self.params, context.date)

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        status = (OnOffStatus(bool(observation.on), int(observation.steps_in_state)) if self.rule.needs_status
                  else None)
        power, extra = self.rule.decide(observed_state(self.model, observation), observation.outdoor_temp_c,
                                        power_kw, status, self.params.horizon.counts_end_of(observation.step),
                                        band_of_step(self._band, observation.step), observation.price_cents_per_kwh,
                                        observation.air_temp_c)
        return power, {**info, **extra}


class FeasibilityLayer(ControllerWrapper):
    """Turns any controller's power into a command the equipment can follow this step (its ``command`` rule).

    For a modulating unit: power clipped to [0, Pmax(T_out)], or for a unit that cools to
    [-Cmax(T_out), Pmax(T_out)] (:func:`hvacil.equipment.cooling_command`). For an on/off unit the
    rule of :func:`hvacil.equipment.enforce_on_off` with the unit's state from the
    observation: a request of at least half the least power runs the unit, a switch
    within its minimum on or off time is refused, and a running unit's power is held
    in its modulation range. So the plant never receives an impossible command.
    Each decision's info holds ``feasibility_change_kw``.
    """

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None) -> None:
        super().__init__(inner, name or f"{inner.name} + feasibility")
        self.params = params
        self._min_steps = params.equipment.min_steps(params.horizon.step_h)
        self._stateful = params.equipment.new_status() is not None

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        equipment = self.params.equipment
        if power_kw < 0.0 and equipment.cools:  # cooling, held at the unit's largest cooling power as the plant does
            command, _ = cooling_command(power_kw, cooling_one(self.params, observation.air_temp_c)[1])
            return command, {**info, "feasibility_change_kw": abs(command - power_kw)}
        status = OnOffStatus(bool(observation.on), int(observation.steps_in_state)) if self._stateful else None
        _, pmin, pmax = equipment.limits_one(self.params.model, observation.air_temp_c)
        command, _ = equipment.command(power_kw, status, pmin, pmax, *self._min_steps)
        return command, {**info, "feasibility_change_kw": abs(command - power_kw)}
