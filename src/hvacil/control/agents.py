"""Agents trained on hvacil's gym environments, run as hvacil controllers.

:class:`PolicyController` takes anything that maps an observation to an action, a
stable-baselines3 model (its ``predict``), an ONNX session wrapped in a function, or a plain
callable, and runs it in hvacil's closed loop, ``hvacil evaluate`` and ``hvacil compare``
with the observation the environment gave it: the same feature set's inputs, built by the
same row builder (:class:`hvacil.policy.features.InputRows`) from the same measurements.
So an agent is judged as it was trained.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..comfort import rule_band
from ..errors import ConfigError, DataError
from ..forecasts import forecast_model
from ..params import Parameters
from ..policy.features import InputRows, needs_forecast, observation_features
from ..policy.scaling import AgentScaling
from .base import DayContext, Observation
from .rules import observed_state


class PolicyController:
    """An agent with ``predict(observation) -> action`` (or a callable) as an hvacil controller.

    Parameters
    ----------
    agent : object
        ``agent.predict(observation)`` (stable-baselines3: ``(action, state)``, called with
        ``deterministic=True``) or ``agent(observation)``; the action is the electric power
        [kW] (the environment's action), one number.
    params : Parameters
        The building the agent was trained on.
    features : str, optional
        The environment's observation set (default: ``on-off`` for an on/off unit, else
        ``paper``, as :class:`hvacil.envs.HvacilEnv`).
    normalize : bool
        The agent was trained on ``HvacilEnv(normalize=True)``: it sees the scaled
        observation and its action ``a`` in ``[-1, 1]`` is the power ``(a + 1) / 2 * Pmax``
        (:class:`hvacil.policy.scaling.AgentScaling`, the environment's own).
    name : str
    """

    def __init__(self, agent: Any, params: Parameters, features: str | None = None, name: str = "agent",
                 normalize: bool = False) -> None:
        if not (hasattr(agent, "predict") or callable(agent)):
            raise ConfigError(f"{name}: the agent has no predict(observation) and is not callable")
        self.features = observation_features(params, features)
        self.agent, self.params, self.name = agent, params, name
        self.forecast = forecast_model("gaussian") if needs_forecast(self.features) else None
        self._rows = InputRows(self.features, params)
        self._model = params.model
        self.scaling = AgentScaling(self.features, params) if normalize else None

    def reset(self, context: DayContext) -> None:
        self._rows.begin_day(context.price_cents_per_kwh, context.step_h, context.outdoor_forecast_c,
                             rule_band(self.params, context.date))

    def decide(self, observation: Observation) -> float:
        x = self._rows.fill(observation.step, observation.outdoor_temp_c, observation.indoor_temp_c,
                            observed_state(self._model, observation), observation.on,
                            observation.steps_in_state, observation.air_temp_c)
        x = x.copy() if self.scaling is None else self.scaling.observation(x)
        if hasattr(self.agent, "predict"):
            try:
                action = self.agent.predict(x, deterministic=True)
            except TypeError:  # a predict without the keyword
                action = self.agent.predict(x)
        else:
            action = self.agent(x)
        if isinstance(action, tuple):  # stable-baselines3: (action, recurrent state)
            action = action[0]
        values = np.asarray(action, dtype=float).reshape(-1)
        if values.size != 1 or not np.isfinite(values[0]):
            raise DataError(f"{self.name}: the agent's action {action!r} is not one finite power [kW]")
        return float(values[0]) if self.scaling is None else self.scaling.power_kw(values[0])
