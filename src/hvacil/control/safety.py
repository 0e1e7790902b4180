"""Layers around any controller: keep the next step in the comfort band; send only feasible commands."""

from __future__ import annotations

from typing import Any, Mapping

from ..equipment import IdealHeater, OnOffStatus, enforce_on_off
from ..errors import ConfigError
from ..params import Parameters
from ..runtime import ACT_TOLERANCE_KW, OnOffComfortGuard, comfort_projection
from .base import Controller, ControllerWrapper, Observation
from .rules import observed_state, step_limits


class SafetyLayer(ControllerWrapper):
    """Projects a controller's power so that the next step's model temperature stays in the comfort band.

    The rule is :func:`hvacil.runtime.comfort_projection` (the deployed runtime's).
    Only temperatures the objective counts are guarded: in the paper's convention
    the temperature after the day is not, so the last step is left alone (guarding
    it would buy heating every day that nothing values).

    Every decision's info holds ``safety_change_kw`` (how far it moved the power)
    and ``safety_acted`` (moved by more than ``ACT_TOLERANCE_KW``).
    """

    ACT_TOLERANCE_KW = ACT_TOLERANCE_KW

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None) -> None:
        super().__init__(inner, name or f"{inner.name} + safety")
        if not isinstance(params.equipment, IdealHeater):
            raise ConfigError(f"{self.name}: the safety layer supports the ideal heater only (equipment "
                              f"{params.equipment.kind!r}); use FeasibilityLayer for heat pumps")
        self.params = params
        self.model = params.model

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        if not self.params.horizon.counts_end_of(observation.step):
            return power_kw, {**info, "safety_change_kw": 0.0, "safety_acted": False}
        state = observed_state(self.model, observation)
        safe = comfort_projection(self.params, state, observation.outdoor_temp_c, power_kw)
        change = abs(safe - power_kw)
        return safe, {**info, "safety_change_kw": change, "safety_acted": change > self.ACT_TOLERANCE_KW}


class FeasibilityLayer(ControllerWrapper):
    """Turns any controller's power into a command the equipment can follow this step.

    For a modulating unit: power clipped to [0, Pmax(T_out)]. For an on/off unit the
    rule of :func:`hvacil.equipment.enforce_on_off` with the unit's state from the
    observation: a request of at least half the least power runs the unit, a switch
    within its minimum on or off time is refused, and a running unit's power is held
    in its modulation range. So the plant never receives an impossible command.
    Each decision's info holds ``feasibility_change_kw``.

    ``comfort_guard=True`` (on/off units only) adds the comfort rule of
    :class:`hvacil.runtime.OnOffComfortGuard`: the unit is not switched off, or left
    off, into a zone that would cool below Tmin before it could start again, and runs
    at least at the power that reaches Tmin next step. Steps the objective does not
    count (the paper convention's last step) are left to the plant's rule alone. The
    info then also holds ``guard_change_kw`` (how far the guard moved the plant's
    command) and ``guard_acted``.
    """

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None, *,
                 comfort_guard: bool = False) -> None:
        equipment = params.equipment
        self._on_off = bool(equipment.on_off)
        if comfort_guard and not self._on_off:
            raise ConfigError(f"{name or inner.name}: the comfort guard is for on/off units (equipment "
                              f"{equipment.kind!r}); use SafetyLayer for the ideal heater")
        suffix = " + comfort guard" if comfort_guard else " + feasibility"
        super().__init__(inner, name or f"{inner.name}{suffix}")
        self.params = params
        self.comfort_guard = bool(comfort_guard)
        self._min_steps = equipment.min_steps(params.horizon.step_h) if self._on_off else (0, 0)
        self._guard = OnOffComfortGuard(params) if comfort_guard else None

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        status = OnOffStatus(bool(observation.on), int(observation.steps_in_state)) if self._on_off else None
        if self.comfort_guard and self.params.horizon.counts_end_of(observation.step):
            state = observed_state(self.params.model, observation)
            command, guarded = self._guard.apply(state, observation.outdoor_temp_c, power_kw, status)
        else:
            _, pmin, pmax = step_limits(self.params, observation.outdoor_temp_c)
            if not self._on_off:
                command = min(max(power_kw, 0.0), pmax)
            else:
                command, _ = enforce_on_off(power_kw, status, pmin, pmax, *self._min_steps)
            if not self.comfort_guard:
                return command, {**info, "feasibility_change_kw": abs(command - power_kw)}
            guarded = command  # the paper convention's uncounted last step: the plant's rule alone
        change = abs(guarded - command)
        return guarded, {**info, "feasibility_change_kw": abs(guarded - power_kw), "guard_change_kw": change,
                         "guard_acted": change > ACT_TOLERANCE_KW}
