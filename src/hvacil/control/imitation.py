"""The learned controller (Algorithm 1, step 3): the trained network fed with real-time measurements."""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..forecasts import ForecastModel
from ..learning.features import PAPER_FEATURES, build_features, feature_set_of, needs_forecast
from ..learning.network import MLPPolicy
from .base import DayContext, Observation


class ImitationController:
    """The trained network fed with the measured indoor temperature.

    With a policy on the ``prices`` or ``prices+forecast`` feature sets it also sees
    the day's later day-ahead prices (known a day ahead) and, for the latter, the
    forecast it asks for; never the real future.
    """

    def __init__(self, policy: MLPPolicy, name: str = "imitation", forecast: ForecastModel | None = None) -> None:
        self.policy = policy
        self.name = name
        self.feature_set = feature_set_of(policy.feature_names)
        if needs_forecast(self.feature_set) and forecast is None:
            raise DataError(f"{name}: the policy uses forecast temperatures; give a forecast model")
        self.forecast = forecast if needs_forecast(self.feature_set) else None
        self._x = np.zeros(len(PAPER_FEATURES))
        self._context: DayContext | None = None

    def reset(self, context: DayContext) -> None:
        self._context = context

    def decide(self, observation: Observation) -> float:
        if self.feature_set == "paper":
            # The paper's four inputs, filled by hand: a decision stays at a few µs.
            x = self._x
            x[0] = observation.outdoor_temp_c
            x[1] = observation.indoor_temp_c
            x[2] = observation.price_cents_per_kwh
            x[3] = observation.hour
            return self.policy.decide(x)
        context = self._context
        extra = {}
        if self.feature_set == "on-off":
            if observation.on is None:
                raise DataError(f"{self.name}: the policy needs an on/off unit's state; the observation has none")
            state = observation.state
            extra = {"mass_temp_c": [observation.indoor_temp_c if state is None else float(state[-1])],
                     "on": [float(observation.on)], "steps_in_state": [observation.steps_in_state]}
        x = build_features(self.feature_set, [observation.step], [observation.outdoor_temp_c],
                           [observation.indoor_temp_c], context.price_cents_per_kwh[None, :],
                           None if context.outdoor_forecast_c is None else context.outdoor_forecast_c[None, :],
                           step_h=context.step_h, **extra)
        return self.policy.decide(x[0])
