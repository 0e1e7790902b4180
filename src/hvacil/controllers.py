"""Controllers behind one interface: imitation, forecast-based MILP, and the perfect-information optimum."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .features import PAPER_FEATURES, build_features, feature_set_of, needs_forecast
from .datasets import Day
from .errors import DataError
from .forecasts import ForecastModel, GaussianForecastError, PerfectForecast
from .optimize import DayOptimizer, Formulation
from .params import Parameters
from .policy import MLPPolicy


@dataclass(frozen=True, slots=True)
class DayContext:
    """What a controller may know before a day starts.

    Attributes
    ----------
    date : datetime.date
    price_cents_per_kwh : numpy.ndarray, shape (hours,)
        The day-ahead prices, published the day before [cents/kWh].
    initial_indoor_temp_c : float
        Indoor temperature measured at 00:00 [°C].
    outdoor_forecast_c : numpy.ndarray or None
        The forecast the controller asked for, if any [°C]; never the real future
        (except for the perfect-information optimum, whose forecast is exact by definition).
    """

    date: object
    price_cents_per_kwh: np.ndarray
    initial_indoor_temp_c: float
    outdoor_forecast_c: np.ndarray | None = None


@dataclass(frozen=True, slots=True)
class Observation:
    """The real-time measurements at the start of one hour."""

    hour: int
    indoor_temp_c: float
    outdoor_temp_c: float
    price_cents_per_kwh: float


@runtime_checkable
class Controller(Protocol):
    """Chooses heating power hour by hour from what is known at decision time."""

    name: str
    #: The forecast it asks for before each day, or None.
    forecast: ForecastModel | None

    def reset(self, context: DayContext) -> None: ...

    def decide(self, observation: Observation) -> float:
        """Heating power for the coming hour [kW] (the simulator clips it to [0, Pmax])."""


class ImitationController:
    """Algorithm 1, step 3: the trained network fed with the measured indoor temperature.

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
            x = self._x
            x[0] = observation.outdoor_temp_c
            x[1] = observation.indoor_temp_c
            x[2] = observation.price_cents_per_kwh
            x[3] = observation.hour
            return self.policy.decide(x)
        context = self._context
        x = build_features(self.feature_set, [observation.hour], [observation.outdoor_temp_c],
                           [observation.indoor_temp_c], context.price_cents_per_kwh[None, :],
                           None if context.outdoor_forecast_c is None else context.outdoor_forecast_c[None, :])
        return self.policy.decide(x[0])


class MPCController:
    """Receding-horizon MPC: every hour, re-plan the rest of the day from the measured indoor temperature.

    The plan uses the day-ahead prices, the measured outdoor temperature of the
    current hour and the forecast for the later hours; only its first hour is
    applied. The horizon shrinks to the end of the day and follows the parameters'
    convention (in continuous operation T[25] is penalised).
    """

    def __init__(self, params: Parameters, forecast: ForecastModel, *, name: str | None = None) -> None:
        self.params = params
        self.forecast = forecast
        self.name = name or f"MPC ({forecast.name} forecast)"
        hours = params.horizon.hours
        self._optimizers = [DayOptimizer(params, formulation="lp", hours=hours - h) for h in range(hours)]
        self._context: DayContext | None = None

    def reset(self, context: DayContext) -> None:
        if context.outdoor_forecast_c is None:
            raise DataError(f"{self.name}: no forecast in the day context")
        self._context = context

    def decide(self, observation: Observation) -> float:
        h = observation.hour
        outdoor = np.array(self._context.outdoor_forecast_c[h:], dtype=float)
        outdoor[0] = observation.outdoor_temp_c
        plan = self._optimizers[h].solve(outdoor, self._context.price_cents_per_kwh[h:], observation.indoor_temp_c)
        return float(plan.power_kw[0])


class PlanController:
    """Solves the day once on a forecast and applies the plan open loop, ignoring measurements.

    With :class:`GaussianForecastError` this is the paper's forecast-based MILP; with
    :class:`PerfectForecast` it is the perfect-information optimum.
    """

    def __init__(self, params: Parameters, forecast: ForecastModel, *, formulation: Formulation = "milp",
                 name: str | None = None) -> None:
        self.params = params
        self.forecast = forecast
        self.formulation = formulation
        self.name = name or f"{forecast.name}-forecast {formulation}"
        self._optimizer = DayOptimizer(params, formulation=formulation)
        self._plan = np.zeros(params.horizon.hours)

    def reset(self, context: DayContext) -> None:
        if context.outdoor_forecast_c is None:
            raise DataError(f"{self.name}: no forecast in the day context")
        schedule = self._optimizer.solve(context.outdoor_forecast_c, context.price_cents_per_kwh,
                                         context.initial_indoor_temp_c, date=context.date)
        self._plan = schedule.power_kw

    def decide(self, observation: Observation) -> float:
        return float(self._plan[observation.hour])


def forecast_milp_controller(params: Parameters, forecast: ForecastModel | None = None,
                             formulation: Formulation = "milp") -> PlanController:
    """The paper's forecast-based MILP: plan on real + N(0.5 °F, 6 °F), apply the plan open loop."""
    return PlanController(params, forecast or GaussianForecastError(), formulation=formulation,
                          name="forecast-based MILP")


def optimum_controller(params: Parameters, formulation: Formulation = "lp") -> PlanController:
    """The perfect-information optimum (the reference every metric compares against)."""
    return PlanController(params, PerfectForecast(), formulation=formulation, name="optimum")


def day_context(day: Day, initial_temp_c: float, forecast: ForecastModel | None,
                rng: np.random.Generator) -> DayContext:
    """The context a controller gets before ``day``: prices, the measured start, and its forecast if any."""
    made = None if forecast is None else forecast.make(day.outdoor_temp_c, rng)
    return DayContext(date=day.date, price_cents_per_kwh=day.price_cents_per_kwh,
                      initial_indoor_temp_c=float(initial_temp_c), outdoor_forecast_c=made)


class PeriodOptimumController:
    """The perfect-information optimum of a whole period in continuous operation.

    One LP over every hour of ``days`` (chained, T[last+1] penalised), starting from
    the first day's outdoor temperature at 00:00; its plan is then replayed day by
    day. This, not a day-by-day optimum, is the reference of continuous operation:
    a day solved alone cannot see the next morning.
    """

    forecast = PerfectForecast()

    def __init__(self, params: Parameters, days, *, initial_temp_c: float | None = None,
                 name: str = "optimum") -> None:
        days = list(days)
        self.params = params
        self.name = name
        hours = days[0].hours
        optimizer = DayOptimizer(params, formulation="lp", hours=hours * len(days))
        start = float(days[0].outdoor_temp_c[0]) if initial_temp_c is None else float(initial_temp_c)
        schedule = optimizer.solve(np.concatenate([d.outdoor_temp_c for d in days]),
                                   np.concatenate([d.price_cents_per_kwh for d in days]), start)
        self.schedule = schedule
        self._plans = {d.date: schedule.power_kw[i * hours:(i + 1) * hours] for i, d in enumerate(days)}
        self._plan = None

    def reset(self, context: DayContext) -> None:
        if context.date not in self._plans:
            raise DataError(f"{self.name}: day {context.date} is not in the period it was solved for")
        self._plan = self._plans[context.date]

    def decide(self, observation: Observation) -> float:
        return float(self._plan[observation.hour])


def reference_controller(params: Parameters, days) -> Controller:
    """The perfect-information optimum for ``params``: per day (paper), or over the whole period (continuous)."""
    if params.horizon.mode == "continuous":
        return PeriodOptimumController(params, days)
    return optimum_controller(params)
