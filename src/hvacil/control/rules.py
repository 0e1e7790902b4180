"""Rule-based controllers that houses run today: the one-step greedy rule and a hysteresis thermostat."""

from __future__ import annotations

import numpy as np

from ..comfort import band_of_step, cooling_one, greedy_power, rule_band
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
        band = None if self._band is None else band_of_step(self._band, observation.step)
        lower, upper = (None, None) if band is None else (float(band[0][0]), float(band[1][0]))
        return greedy_power(self.params, observed_state(self.model, observation), observation.outdoor_temp_c, lower,
                            upper, observation.air_temp_c)


class HysteresisThermostat:
    """An on/off thermostat with hysteresis around a setpoint just above the lower comfort bound.

    Inside each control step it switches the heater at full power on below
    ``setpoint - hysteresis`` and off above ``setpoint + hysteresis``, checked
    ``substeps`` times per step on the zone model discretised for that sub-step,
    starting from the measured state. The step's power is its duty cycle times Pmax,
    which is what an energy meter would see. A unit that can cool also cools at its full
    cooling power above the upper comfort bound until ``2 * hysteresis`` below it (a
    negative power: the cooling duty cycle times its largest cooling power).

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
        self._cooling = False
        self._cools = bool(params.equipment.cools)
        self._once_per_step = not params.equipment.cycles_within_step

    def reset(self, context: DayContext) -> None:
        self._on = self._cooling = False
        self._band = rule_band(self.params, context.date) if self._follows_band else None

    def decide(self, observation: Observation) -> float:
        if self._band is not None:  # the setpoint follows the comfort schedule
            self.setpoint_c = float(self._band[0][observation.step]) + self.hysteresis_k
        if self._once_per_step:
            return self._decide_on_off(observation)
        fine = self._fine
        # The unit cycles at its full output: Pmax(T_out) at its COP (the ideal heater's heat per kW is the zone's).
        cop, _, pmax = self.params.equipment.limits_one(self.model, observation.air_temp_c)
        heat_scale = cop / fine.efficiency
        eer, cmax = cooling_one(self.params, observation.air_temp_c)
        cool_kw = cmax * eer / fine.efficiency  # the zone model's input when cooling at full power
        state = observed_state(self.model, observation)
        on_steps = cool_steps = 0
        lo, hi = self.setpoint_c - self.hysteresis_k, self.setpoint_c + self.hysteresis_k
        if self._cools:
            upper = (float(self._band[1][observation.step]) if self._band is not None else
                     self.params.comfort.upper_c)
            cool_off = upper - 2.0 * self.hysteresis_k
        for _ in range(self.substeps):
            temp = fine.indoor_one(state)
            if temp < lo:
                self._on = True
            elif temp > hi:
                self._on = False
            if self._cools:
                if temp > upper:
                    self._cooling = True
                elif temp < cool_off:
                    self._cooling = False
                self._cooling = self._cooling and not self._on
            on_steps += self._on
            cool_steps += self._cooling
            state = fine.step_one(state, observation.outdoor_temp_c,
                                  pmax * heat_scale * self._on - cool_kw * self._cooling)
        return (pmax * on_steps - cmax * cool_steps) / self.substeps

    def _decide_on_off(self, observation: Observation) -> float:
        # A unit that cannot switch within a control step (an on/off unit) is switched once per step:
        # full output below the dead band, off above it, the previous state inside it.
        temp = observation.indoor_temp_c
        if temp < self.setpoint_c - self.hysteresis_k:
            self._on = True
        elif temp > self.setpoint_c + self.hysteresis_k:
            self._on = False
        return self.params.equipment.limits_one(self.model, observation.air_temp_c)[2] if self._on else 0.0
