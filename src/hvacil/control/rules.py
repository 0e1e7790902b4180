"""Rule-based controllers that houses run today: the one-step greedy rule and a hysteresis thermostat."""

from __future__ import annotations

import numpy as np

from ..comfort import greedy_power, rule_band
from ..model import ZoneModel
from ..params import Parameters
from .base import DayContext, Observation


def observed_state(model: ZoneModel, observation: Observation) -> np.ndarray:
    """The observation's model state, or every node at the measured indoor temperature if it carries none."""
    if observation.state is not None:
        return np.asarray(observation.state, dtype=float)
    return model.uniform_state(observation.indoor_temp_c)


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
        self._band = None

    def reset(self, context: DayContext) -> None:
        self._band = rule_band(self.params, context.date)

    def decide(self, observation: Observation) -> float:
        # The heat that reaches Tmin at the equipment's COP, within its Pmax (an on/off unit's plant rounds it).
        lower = None if self._band is None else float(self._band[0][observation.step])
        return greedy_power(self.params, observed_state(self.model, observation), observation.outdoor_temp_c, lower)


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
        Default: lower comfort bound + hysteresis, so it switches on at the bound [°C]; where the band follows a
        schedule, the bound in force at the end of each step.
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
        self._follows_band = setpoint_c is None and params.comfort.scheduled
        self.setpoint_c = params.comfort.lower_c + self.hysteresis_k if setpoint_c is None else float(setpoint_c)
        self._band = None
        self.substeps = int(substeps)
        self.name = name
        self.model = params.model
        self._fine = params.zone.discretise(params.horizon.step_h / self.substeps)
        self._on = False
        self._once_per_step = not params.equipment.cycles_within_step

    def reset(self, context: DayContext) -> None:
        self._on = False
        self._band = rule_band(self.params, context.date) if self._follows_band else None

    def decide(self, observation: Observation) -> float:
        if self._band is not None:  # the setpoint follows the comfort schedule
            self.setpoint_c = float(self._band[0][observation.step]) + self.hysteresis_k
        if self._once_per_step:
            return self._decide_on_off(observation)
        fine = self._fine
        # The unit cycles at its full output: Pmax(T_out) at its COP (the ideal heater's heat per kW is the zone's).
        cop, _, pmax = self.params.equipment.limits_one(self.model, observation.outdoor_temp_c)
        heat_scale = cop / fine.efficiency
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
        # A unit that cannot switch within a control step (an on/off unit) is switched once per step:
        # full output below the dead band, off above it, the previous state inside it.
        temp = observation.indoor_temp_c
        if temp < self.setpoint_c - self.hysteresis_k:
            self._on = True
        elif temp > self.setpoint_c + self.hysteresis_k:
            self._on = False
        return self.params.equipment.limits_one(self.model, observation.outdoor_temp_c)[2] if self._on else 0.0
