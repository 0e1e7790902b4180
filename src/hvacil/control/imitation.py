"""The learned controller (Algorithm 1, step 3): the trained network fed with real-time measurements."""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..forecasts import ForecastModel
from ..learning.features import (AHEAD_HOURS, HOURS_IN_STATE_CAP, PAPER_FEATURES, ahead_prices, build_features,
                                 day_rows, feature_set_of, needs_forecast, needs_need_power)
from ..learning.network import MLPPolicy
from ..params import Parameters
from ..runtime import FALLBACKS, greedy_power, need_power_and_max, tmin_out_of_reach, widened_range
from .base import DayContext, Observation
from .rules import heat_pump_greedy_power, observed_state


class ImitationController:
    """The trained network fed with the measured indoor temperature.

    With a policy on the ``prices`` or ``prices+forecast`` feature sets it also sees
    the day's later day-ahead prices (known a day ahead) and, for the latter, the
    forecast it asks for; never the real future.

    Like :class:`hvacil.runtime.Runtime`, it guards against inputs the network never
    saw: when an input lies outside the training range widened by
    ``hvacil.runtime.OOD_MARGIN`` of its width, the one-step greedy rule decides instead (``fallback="greedy"``, the
    default) or the network anyway (``"none"``). Such a step's info holds
    ``ood_steps`` = 1 and ``ood_fallback`` = 1 or 0 (NaN on other steps), and
    :attr:`ood_steps` counts them over everything simulated.

    A guarded ``physics`` or ``physics+prices`` policy also runs Pmax where even Pmax
    leaves the zone below Tmin at the end of the step
    (:func:`hvacil.runtime.tmin_out_of_reach`; info ``full_power_rule`` = 1,
    :attr:`full_power_steps` counts them): the optimum ran Pmax in every such training
    row, and there are few of them outside a cold start.
    """

    def __init__(self, policy: MLPPolicy, name: str = "imitation", forecast: ForecastModel | None = None, *,
                 fallback: str = "greedy", params: Parameters | None = None) -> None:
        if fallback not in FALLBACKS:
            raise DataError(f"{name}: fallback={fallback!r} is not allowed; allowed: {', '.join(FALLBACKS)}")
        self.policy = policy
        self.name = name
        self.feature_set = feature_set_of(policy.feature_names)
        if needs_forecast(self.feature_set) and forecast is None:
            raise DataError(f"{name}: the policy uses forecast temperatures; give a forecast model")
        self.forecast = forecast if needs_forecast(self.feature_set) else None
        self.fallback = fallback
        #: The building the greedy fallback plans for: the given parameters, else the policy's.
        self.params = params if params is not None else policy.params
        self.ood_steps = 0
        self.full_power_steps = 0
        if policy.input_min_ is not None:
            self._low, self._high = widened_range(policy.input_min_, policy.input_max_)
        else:
            self._low = self._high = None
        self._x = np.zeros(len(PAPER_FEATURES))
        self._context: DayContext | None = None

    def reset(self, context: DayContext) -> None:
        self._context = context
        if needs_need_power(self.feature_set):
            # The price inputs are the day's, per step: computed once, a decision fills in the measurements.
            self._day_rows = day_rows(self.feature_set, context.price_cents_per_kwh, context.step_h)[0]
        if self.feature_set == "on-off":
            # Everything the day's prices say, per step, once: a decision then fills one vector.
            ahead = ahead_prices(context.price_cents_per_kwh, context.step_h)
            self._day_rows = np.zeros((ahead.shape[0], len(self.policy.feature_names)))
            self._day_rows[:, 2] = context.price_cents_per_kwh
            self._day_rows[:, 4:4 + AHEAD_HOURS] = ahead

    def decide(self, observation: Observation) -> float:
        need = None  # the physics sets' power to Tmin [kW]
        if self.feature_set == "paper":
            # The paper's four inputs, filled by hand: a decision stays at a few µs.
            x = self._x
            x[0] = observation.outdoor_temp_c
            x[1] = observation.indoor_temp_c
            x[2] = observation.price_cents_per_kwh
            x[3] = observation.hour
        elif self.feature_set == "on-off":
            x = self._on_off_row(observation)
        elif needs_need_power(self.feature_set):
            if self.params is None:
                raise DataError(f"{self.name}: a {self.feature_set!r} policy needs the parameters of its zone model")
            power, pmax = need_power_and_max(self.params, observed_state(self.params.model, observation),
                                             observation.outdoor_temp_c)
            need = power
            x = self._day_rows[observation.step]
            x[0], x[1], x[4] = observation.outdoor_temp_c, observation.indoor_temp_c, power
        else:
            context = self._context
            x = build_features(self.feature_set, [observation.step], [observation.outdoor_temp_c],
                               [observation.indoor_temp_c], context.price_cents_per_kwh[None, :],
                               None if context.outdoor_forecast_c is None else context.outdoor_forecast_c[None, :],
                               step_h=context.step_h)[0]
        if self._low is not None and ((x < self._low).any() or (x > self._high).any()):
            return self._out_of_range(x, observation)
        if need is not None and self.fallback != "none" and tmin_out_of_reach(need, pmax):
            self.full_power_steps += 1
            return pmax, {"full_power_rule": 1.0}
        return self.policy.decide(x)

    def _out_of_range(self, x: np.ndarray, observation: Observation):
        """A step with an input outside the trained range: the fallback's power, reported."""
        self.ood_steps += 1
        if self.fallback == "none" or self.params is None:
            return self.policy.decide(x), {"ood_steps": 1.0, "ood_fallback": 0.0}
        state = observed_state(self.params.model, observation)
        return greedy_power(self.params, state, observation.outdoor_temp_c), {"ood_steps": 1.0, "ood_fallback": 1.0}

    def _on_off_row(self, observation: Observation) -> np.ndarray:
        """The ``on-off`` inputs of this step: the day's row with the measurements filled in."""
        if observation.on is None:
            raise DataError(f"{self.name}: the policy needs an on/off unit's state; the observation has none")
        params = self.policy.params
        if params is None:
            raise DataError(f"{self.name}: an on-off policy needs the parameters it was trained with")
        state = observed_state(params.model, observation)
        outdoor = observation.outdoor_temp_c
        greedy, pmax = heat_pump_greedy_power(params, state, outdoor)
        x = self._day_rows[observation.step]
        x[0], x[1], x[3] = outdoor, observation.indoor_temp_c, observation.hour
        base = 4 + AHEAD_HOURS
        x[base] = float(state[-1])
        x[base + 1] = float(observation.on)
        x[base + 2] = min(observation.steps_in_state * self._context.step_h, HOURS_IN_STATE_CAP)
        x[base + 3] = greedy
        x[base + 4] = pmax
        return x
