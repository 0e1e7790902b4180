"""The learned controller (Algorithm 1, step 3): the trained network fed with real-time measurements.

A thin adapter: every decision is :meth:`hvacil.runtime.Runtime.step`'s, the one
decision core that ``hvacil serve`` and the deployed runtime run too.
"""

from __future__ import annotations

from ..errors import DataError
from ..forecasts import ForecastModel
from ..params import Parameters
from ..runtime import Runtime
from .base import DayContext, Observation


class ImitationController:
    """The trained network fed with the measured indoor temperature, through the runtime's decision core.

    With a policy on the ``prices`` or ``prices+forecast`` feature sets it also sees
    the day's later day-ahead prices (known a day ahead) and, for the latter, the
    forecast it asks for; never the real future.

    Like :class:`hvacil.runtime.Runtime` (whose core decides), it guards against inputs
    the network never saw: when an input lies outside the training range widened by
    ``hvacil.policy.inference.OOD_MARGIN`` of its width, the one-step greedy rule
    decides instead (``fallback="greedy"``, the default) or the network anyway
    (``"none"``). Such a step's info holds ``ood_steps`` = 1 and ``ood_fallback`` = 1 or
    0 (NaN on other steps), and :attr:`ood_steps` counts them over everything simulated.
    So does every step of a day whose prices lie outside the price regime of the training
    days (:class:`hvacil.policy.inference.PriceRegime`: a day's mean price and spread); those
    steps also hold ``regime_steps`` = 1 and :attr:`regime_steps` counts them.

    A guarded ``physics`` or ``physics+prices`` policy also runs Pmax where even Pmax
    leaves the zone below Tmin at the end of the step
    (:func:`hvacil.comfort.tmin_out_of_reach`; info ``full_power_rule`` = 1,
    :attr:`full_power_steps` counts them): the optimum ran Pmax in every such training
    row, and there are few of them outside a cold start.

    ``safety=True`` adds the equipment's comfort rule (:func:`hvacil.comfort.comfort_rule`:
    the ideal heater's projection, info ``safety_change_kw`` and ``safety_acted``; an
    on/off unit's comfort guard, info ``feasibility_change_kw``, ``guard_change_kw`` and
    ``guard_acted``).

    Parameters
    ----------
    policy : MLPPolicy or Network
        Anything with ``to_network()`` (a trained :class:`~hvacil.learning.network.MLPPolicy`),
        or a :class:`~hvacil.policy.inference.Network`.
    """

    def __init__(self, policy, name: str = "imitation", forecast: ForecastModel | None = None, *,
                 fallback: str = "greedy", params: Parameters | None = None, safety: bool = False) -> None:
        self.policy = policy
        self.name = name
        network = policy.to_network() if hasattr(policy, "to_network") else policy
        #: The building the rules plan for: the given parameters, else the policy's.
        self.params = params if params is not None else network.params
        self.runtime = Runtime(network, self.params, safety=safety, fallback=fallback, name=name)
        if safety and not self.runtime.safety:
            kind = self.params.equipment.kind if self.params is not None else "unknown"
            raise DataError(f"{name}: equipment {kind!r} has no comfort rule; run it without safety (its power "
                            "is held within the unit's limits)")
        self.feature_set = self.runtime.feature_set
        if self.runtime.rows.needs_forecast and forecast is None:
            raise DataError(f"{name}: the policy uses forecast temperatures; give a forecast model")
        self.forecast = forecast if self.runtime.rows.needs_forecast else None
        self.fallback = fallback
        self.ood_steps = 0
        self.regime_steps = 0
        self.full_power_steps = 0

    def reset(self, context: DayContext) -> None:
        self.runtime.begin_day(context.price_cents_per_kwh, context.step_h, context.outdoor_forecast_c,
                               date=context.date)

    def decide(self, observation: Observation):
        state = observation.state
        if state is None and self.params is not None:
            state = self.params.model.uniform_state(observation.indoor_temp_c)
        power, info = self.runtime.step(observation.step, observation.outdoor_temp_c, observation.indoor_temp_c,
                                        state, observation.on, observation.steps_in_state, observation.air_temp_c)
        if info is None:
            return power
        self.ood_steps += "ood_steps" in info
        self.regime_steps += "regime_steps" in info
        self.full_power_steps += "full_power_rule" in info
        return power, info
