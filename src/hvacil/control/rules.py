"""Rule-based controllers that houses run today: the one-step greedy rule and a hysteresis thermostat."""

from __future__ import annotations

import numpy as np

from ..equipment import IdealHeater
from ..model import ZoneModel
from ..params import Parameters
from ..runtime import greedy_power_and_max
from .base import DayContext, Observation


def observed_state(model: ZoneModel, observation: Observation) -> np.ndarray:
    """The observation's model state, or every node at the measured indoor temperature if it carries none."""
    if observation.state is not None:
        return np.asarray(observation.state, dtype=float)
    return model.uniform_state(observation.indoor_temp_c)


def step_limits(params: Parameters, outdoor_temp_c: float) -> tuple[float, float, float]:
    """The equipment at this outdoor temperature: heat per kW of power [-], least power when on and Pmax [kW]."""
    return params.equipment.limits_one(params.model, outdoor_temp_c)


def heat_pump_greedy_power(params: Parameters, state, outdoor_temp_c: float) -> tuple[float, float]:
    """A heat pump's power that reaches Tmin next step, within [0, Pmax], and Pmax [kW] (one state (n,))."""
    return greedy_power_and_max(params, state, outdoor_temp_c)


def compute_power_to_reach(target_c: float, state, outdoor_temp_c: float, params: Parameters) -> float:
    """Power that brings the indoor temperature to ``target_c`` after one step, from the zone model [kW].

    ``state`` is the model state (n,) or, for a one-node zone, the indoor temperature
    [°C]. Unclipped: negative when the zone would overshoot without heat, above Pmax
    when the target is out of reach.
    """
    model = params.model
    state = np.asarray(state, dtype=float)
    state = model.uniform_state(state) if state.ndim == 0 else state
    ideal_power = float(model.power_to_reach(target_c, state, outdoor_temp_c))
    if isinstance(params.equipment, IdealHeater):
        return ideal_power
    return ideal_power * model.efficiency / step_limits(params, outdoor_temp_c)[0]


class GreedyController:
    """One-step greedy rule: the least power that reaches the comfort band next step.

    ``p = clip(power to reach Tmin, 0, Pmax)``, solved from the zone model: cheapest
    now, blind to later prices. With the paper's parameters the optimum is close to
    it, except where price swings make pre-heating pay.
    """

    forecast = None

    def __init__(self, params: Parameters, name: str = "greedy one-step") -> None:
        self.params = params
        self.model = params.model
        self.name = name
        self._ideal = isinstance(params.equipment, IdealHeater)

    def reset(self, context: DayContext) -> None:
        pass

    def decide(self, observation: Observation) -> float:
        state = observed_state(self.model, observation)
        if not self._ideal:  # the same heat at the heat pump's COP, within its Pmax (an on/off unit rounds it)
            return heat_pump_greedy_power(self.params, state, observation.outdoor_temp_c)[0]
        power = self.model.power_to_reach_one(self.params.comfort.lower_c, state, observation.outdoor_temp_c)
        return float(min(max(power, 0.0), self.model.max_power_kw))


class HysteresisThermostat:
    """An on/off thermostat with hysteresis around a setpoint just above the lower comfort bound.

    Inside each control step it switches the heater at full power on below
    ``setpoint - hysteresis`` and off above ``setpoint + hysteresis``, checked
    ``substeps`` times per step on the zone model discretised for that sub-step,
    starting from the measured state. The step's power is its duty cycle times Pmax,
    which is what an energy meter would see.

    Parameters
    ----------
    params : Parameters
    setpoint_c : float, optional
        Default: lower comfort bound + hysteresis, so it switches on at the bound [°C].
    hysteresis_k : float
        Half-width of the dead band [K].
    substeps : int
        Thermostat checks per control step.
    """

    forecast = None

    def __init__(self, params: Parameters, *, setpoint_c: float | None = None, hysteresis_k: float = 0.5,
                 substeps: int = 12, name: str = "thermostat (hysteresis)") -> None:
        self.params = params
        self.hysteresis_k = float(hysteresis_k)
        self.setpoint_c = params.comfort.lower_c + self.hysteresis_k if setpoint_c is None else float(setpoint_c)
        self.substeps = int(substeps)
        self.name = name
        self.model = params.model
        self._fine = params.zone.discretise(params.horizon.step_h / self.substeps)
        self._on = False
        self._ideal = isinstance(params.equipment, IdealHeater)

    def reset(self, context: DayContext) -> None:
        self._on = False

    def decide(self, observation: Observation) -> float:
        if self.params.equipment.on_off:
            return self._decide_on_off(observation)
        fine = self._fine
        pmax = fine.max_power_kw
        if not self._ideal:  # a modulating heat pump cycles at its full output, Pmax(T_out) at its COP
            cop, _, pmax = step_limits(self.params, observation.outdoor_temp_c)
            heat_scale = cop / fine.efficiency
        else:
            heat_scale = 1.0
        state = observed_state(self.model, observation)
        on_steps = 0
        lo, hi = self.setpoint_c - self.hysteresis_k, self.setpoint_c + self.hysteresis_k
        for _ in range(self.substeps):
            temp = fine.indoor_one(state)
            if temp < lo:
                self._on = True
            elif temp > hi:
                self._on = False
            on_steps += self._on
            state = fine.step_one(state, observation.outdoor_temp_c, pmax * heat_scale * self._on)
        return pmax * on_steps / self.substeps

    def _decide_on_off(self, observation: Observation) -> float:
        # An on/off unit's thermostat acts once per control step (the unit cannot switch within one):
        # full output below the dead band, off above it, the previous state inside it.
        temp = observation.indoor_temp_c
        if temp < self.setpoint_c - self.hysteresis_k:
            self._on = True
        elif temp > self.setpoint_c + self.hysteresis_k:
            self._on = False
        return step_limits(self.params, observation.outdoor_temp_c)[2] if self._on else 0.0
