"""Rule-based controllers that houses run today, and a safety layer for any controller."""

from __future__ import annotations

import numpy as np

from .controllers import Controller, DayContext, Observation
from .params import Parameters


def compute_power_to_reach(target_c: float, indoor_temp_c: float, outdoor_temp_c: float, params: Parameters) -> float:
    """Power that brings the indoor temperature to ``target_c`` after one hour (formula_input_temperature) [kW].

    Unclipped: negative when the zone would overshoot without heat, above Pmax when
    the target is out of reach.
    """
    zone = params.zone
    eps = zone.inertia
    return ((target_c - eps * indoor_temp_c) / (1.0 - eps) - outdoor_temp_c) / zone.heating_gain_k_per_kw


class GreedyController:
    """One-step greedy rule: the least power that reaches the comfort band next hour.

    ``p = clip(power to reach Tmin, 0, Pmax)``: cheapest now, blind to later prices.
    With the paper's parameters the optimum is close to it, except where price
    swings make pre-heating pay.
    """

    forecast = None

    def __init__(self, params: Parameters, name: str = "greedy one-step") -> None:
        self.params = params
        self.name = name

    def reset(self, context: DayContext) -> None:
        pass

    def decide(self, observation: Observation) -> float:
        power = compute_power_to_reach(self.params.comfort.lower_c, observation.indoor_temp_c,
                                       observation.outdoor_temp_c, self.params)
        return float(min(max(power, 0.0), self.params.zone.max_power_kw))


class HysteresisThermostat:
    """An on/off thermostat with hysteresis around a setpoint just above the lower comfort bound.

    Inside each hour it switches the heat pump at full power on below
    ``setpoint - hysteresis`` and off above ``setpoint + hysteresis``, checked every
    ``60/substeps`` minutes on the zone model sampled at that step (inertia
    ``eps**(1/substeps)``, same steady state), starting from the measured indoor
    temperature. The hour's power is its duty cycle times Pmax, which is what an
    hourly energy meter would see.

    Parameters
    ----------
    params : Parameters
    setpoint_c : float, optional
        Default: lower comfort bound + hysteresis, so it switches on at the bound [°C].
    hysteresis_k : float
        Half-width of the dead band [K].
    substeps : int
        Thermostat checks per hour.
    """

    forecast = None

    def __init__(self, params: Parameters, *, setpoint_c: float | None = None, hysteresis_k: float = 0.5,
                 substeps: int = 12, name: str = "thermostat (hysteresis)") -> None:
        self.params = params
        self.hysteresis_k = float(hysteresis_k)
        self.setpoint_c = params.comfort.lower_c + self.hysteresis_k if setpoint_c is None else float(setpoint_c)
        self.substeps = int(substeps)
        self.name = name
        self._eps = params.zone.inertia ** (1.0 / self.substeps)
        self._on = False

    def reset(self, context: DayContext) -> None:
        self._on = False

    def decide(self, observation: Observation) -> float:
        zone = self.params.zone
        temp = observation.indoor_temp_c
        on_steps = 0
        lo, hi = self.setpoint_c - self.hysteresis_k, self.setpoint_c + self.hysteresis_k
        heat = zone.heating_gain_k_per_kw * zone.max_power_kw
        for _ in range(self.substeps):
            if temp < lo:
                self._on = True
            elif temp > hi:
                self._on = False
            on_steps += self._on
            temp = self._eps * temp + (1.0 - self._eps) * (observation.outdoor_temp_c + heat * self._on)
        return zone.max_power_kw * on_steps / self.substeps


class SafetyLayer:
    """Projects a controller's power so that the next hour's model temperature stays in the comfort band.

    The band after one hour is reachable within [0, Pmax] when the power needed for
    Tmin is at most Pmax and the power that would reach Tmax is at least 0. Then the
    power is moved into that interval; otherwise into the closest feasible end.
    Only temperatures the objective counts are guarded: in the paper's convention
    T[25] is not, so the last hour of the day is left alone (guarding it would buy
    an hour of heating every day that nothing values). ``acted`` counts the hours
    in which it moved the power by more than ``ACT_TOLERANCE_KW`` and ``steps`` all
    hours; ``largest_change_kw`` is its biggest correction.
    """

    #: Corrections up to 1 W are counted as not acting: they only undo the network's round-off.
    ACT_TOLERANCE_KW = 1e-3

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None) -> None:
        self.inner = inner
        self.params = params
        self.forecast = inner.forecast
        self.name = name or f"{inner.name} + safety"
        self.acted = 0
        self.steps = 0
        self.largest_change_kw = 0.0

    def reset(self, context: DayContext) -> None:
        self.inner.reset(context)

    def decide(self, observation: Observation) -> float:
        power = float(self.inner.decide(observation))
        self.steps += 1
        horizon = self.params.horizon
        if not horizon.penalises_terminal and observation.hour == horizon.hours - 1:
            return power
        zone, comfort = self.params.zone, self.params.comfort
        need = compute_power_to_reach(comfort.lower_c, observation.indoor_temp_c, observation.outdoor_temp_c,
                                      self.params)
        most = compute_power_to_reach(comfort.upper_c, observation.indoor_temp_c, observation.outdoor_temp_c,
                                      self.params)
        lo = min(max(need, 0.0), zone.max_power_kw)
        hi = min(max(most, 0.0), zone.max_power_kw)
        safe = float(np.clip(power, lo, max(lo, hi)))
        change = abs(safe - power)
        if change > self.ACT_TOLERANCE_KW:
            self.acted += 1
        self.largest_change_kw = max(self.largest_change_kw, change)
        return safe
