"""Controllers that plan with the optimiser: receding-horizon MPC, open-loop plans, the perfect-information optimum."""

from __future__ import annotations

import numpy as np

from ..data import episode_air_temps, episode_inputs, hold_hourly
from ..errors import ConfigError, DataError
from ..forecasts import ForecastModel, GaussianForecastError, PerfectForecast
from ..equipment import OnOffStatus
from ..optimize import DayOptimizer, Formulation, SolveStatus, needs_mip
from ..params import LOOKAHEADS, Parameters
from .base import Controller, DayContext, Observation




def initial_status(context: DayContext) -> OnOffStatus | None:
    """An on/off unit's state at 00:00 from the day's context (None for other equipment)."""
    if context.initial_on is None:
        return None
    return OnOffStatus(bool(context.initial_on), int(context.initial_steps_in_state))


def forecast_at_step(context: DayContext, step: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The outdoor forecast a controller has at ``step``: for today's steps ``step..`` and the next day's [°C].

    A forecast issued anew every hour (BOPTEST's convention) is the one issued at
    the start of the step's hour; any other is the day's forecast made at 00:00.
    The next day's part is None where the next day is unknown.
    """
    issued = context.outdoor_forecast_issued_c
    if issued is None:
        return np.asarray(context.outdoor_forecast_c[step:], dtype=float), context.next_outdoor_forecast_c
    per_hour = int(round(1.0 / context.step_h))
    hours = issued.shape[0]
    hour = min(step // per_hour, hours - 1)
    row = issued[hour]
    today = hold_hourly(row[hour:hours], context.step_h)[step - hour * per_hour:]
    tomorrow = hold_hourly(row[hours:], context.step_h) if row.size > hours else None
    return today, tomorrow


def air_forecast(context: DayContext, forecast, step: int = 0, next_day: bool = False):
    """The outdoor air part of a (sol-air) forecast of the context's day from ``step`` on (or of the next day): the
    forecast minus the sun's and people's part (:attr:`DayContext.forecast_gain_k`); the forecast itself without
    them, or None for None."""
    gain = context.next_forecast_gain_k if next_day else context.forecast_gain_k
    if forecast is None or gain is None:
        return forecast
    return np.asarray(forecast, dtype=float) - gain[0 if next_day else step:]


class MPCController:
    """Receding-horizon MPC: every step, re-plan the rest of the day from the measured state.

    The plan uses the day-ahead prices, the measured outdoor temperature of the
    current step and the forecast for the later steps; only its first step is
    applied. The horizon shrinks to the end of the day and follows the parameters'
    convention (in continuous operation the final temperature is penalised). The
    state is the observation's (the model state, or the Kalman filter's estimate where
    ``[measurement] state = "estimated"``; for a one-node zone it is the measured indoor
    temperature).

    ``lookahead="next-day"`` (by default the parameters' ``horizon.lookahead``): from
    ``publication_hour`` (EST; MISO publishes the next day's day-ahead prices in the
    early afternoon) the plan runs to the end of the next
    day, with its prices and a forecast of its temperatures; before that hour, or when
    the next day is unknown, to the end of today. Each decision's info says which
    (``mpc_next_day``). An on/off unit makes each re-plan a MILP; ``time_limit_s`` then
    bounds it and the incumbent of a stopped solve is applied (``mpc_time_limit``).
    """

    def __init__(self, params: Parameters, forecast: ForecastModel, *, name: str | None = None,
                 relax_on_off: bool = False, time_limit_s: float | None = None, lookahead: str | None = None,
                 publication_hour: float = 14.0) -> None:
        lookahead = params.horizon.lookahead if lookahead is None else lookahead
        if lookahead not in LOOKAHEADS:
            raise ConfigError(f"lookahead={lookahead!r} is not allowed; allowed: {', '.join(LOOKAHEADS)}")
        if not 0.0 <= publication_hour <= 24.0:
            raise ConfigError(f"publication_hour={publication_hour!r} is out of range; allowed: 0 to 24 [h EST]")
        self.params = params
        self.forecast = forecast
        self.name = name or f"MPC ({forecast.name} forecast)"
        self._on_off = params.equipment.new_status() is not None  # the unit carries a switching state
        self.relax_on_off = relax_on_off
        self.time_limit_s = time_limit_s
        self.lookahead = lookahead
        self.publication_hour = float(publication_hour)
        # Built on first use, one per horizon length: an on/off unit's MILP models are many and large.
        self._optimizers: dict[int, DayOptimizer] = {}
        self._context: DayContext | None = None

    def _optimizer(self, steps: int) -> DayOptimizer:
        if steps not in self._optimizers:
            self._optimizers[steps] = DayOptimizer(self.params, formulation="lp", steps=steps,
                                                   relax_on_off=self.relax_on_off, time_limit_s=self.time_limit_s,
                                                   accept_time_limit=self.time_limit_s is not None)
        return self._optimizers[steps]

    def reset(self, context: DayContext) -> None:
        if context.outdoor_forecast_c is None:
            raise DataError(f"{self.name}: no forecast in the day context")
        self._context = context

    def decide(self, observation: Observation):
        k = observation.step
        context = self._context
        today, tomorrow = forecast_at_step(context, k)
        outdoor = today.copy()
        outdoor[0] = observation.outdoor_temp_c
        air = np.array(air_forecast(context, today, k), dtype=float)
        air[0] = observation.air_temp_c
        price = context.price_cents_per_kwh[k:]
        # Past the publication hour the next day's prices are known: plan to the end of the next day.
        ahead = (self.lookahead == "next-day" and observation.hour >= self.publication_hour
                 and context.next_price_cents_per_kwh is not None and tomorrow is not None)
        if ahead:
            outdoor = np.concatenate([outdoor, tomorrow])
            air = np.concatenate([air, air_forecast(context, tomorrow, next_day=True)])
            price = np.concatenate([price, context.next_price_cents_per_kwh])
        start = observation.indoor_temp_c if observation.state is None else observation.state
        status = OnOffStatus(bool(observation.on), int(observation.steps_in_state)) if self._on_off else None
        plan = self._optimizer(price.size).solve(outdoor, price, start, initial_status=status, date=context.date,
                                                 start_step=k, air_temp_c=air)
        # A relaxation's first step may run part-on: the feasibility rule of the plant rounds it
        # (at least half the least power runs the unit), respecting the minimum run times.
        info = {}
        if self._on_off:
            info.update(mpc_time_limit=plan.status is SolveStatus.TIME_LIMIT, mpc_solve_ms=plan.solve_time_s * 1e3)
        if self.lookahead == "next-day":
            info["mpc_next_day"] = ahead
        return (float(plan.power_kw[0]), info) if info else float(plan.power_kw[0])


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
        self._plan = np.zeros(params.horizon.steps)

    def reset(self, context: DayContext) -> None:
        if context.outdoor_forecast_c is None:
            raise DataError(f"{self.name}: no forecast in the day context")
        start = context.initial_indoor_temp_c if context.initial_state is None else context.initial_state
        schedule = self._optimizer.solve(context.outdoor_forecast_c, context.price_cents_per_kwh, start,
                                         date=context.date, initial_status=initial_status(context),
                                         air_temp_c=air_forecast(context, context.outdoor_forecast_c))
        self._plan = schedule.power_kw

    def decide(self, observation: Observation) -> float:
        return float(self._plan[observation.step])


def forecast_milp_controller(params: Parameters, forecast: ForecastModel | None = None,
                             formulation: Formulation = "milp") -> PlanController:
    """The paper's forecast-based MILP: plan on real + N(0.5 °F, 6 °F), apply the plan open loop."""
    return PlanController(params, forecast or GaussianForecastError(), formulation=formulation,
                          name="forecast-based MILP")


def optimum_controller(params: Parameters, formulation: Formulation = "lp") -> PlanController:
    """The perfect-information optimum (the reference every metric compares against)."""
    return PlanController(params, PerfectForecast(), formulation=formulation, name="optimum")


def period_band(params: Parameters, days) -> tuple[np.ndarray, np.ndarray] | None:
    """The comfort band at every temperature of ``days`` run one after the other (each day's own, whether or not
    the days are consecutive), shape (steps x days + 1,) each; None without a schedule."""
    if not params.comfort.scheduled:
        return None
    bounds = params.comfort.day_bounds([d.date for d in days], params.horizon.steps, params.horizon.step_h)
    return tuple(np.concatenate([b[:, :-1].ravel(), b[-1, -1:]]) for b in bounds)


class PeriodOptimumController:
    """The perfect-information optimum of a whole period in continuous operation.

    One LP over every step of ``days`` (chained, the final temperature penalised),
    starting with every node at the first day's outdoor temperature at 00:00; its plan
    is then replayed day by day. This, not a day-by-day optimum, is the reference of
    continuous operation: a day solved alone cannot see the next morning.
    """

    forecast = PerfectForecast()

    def __init__(self, params: Parameters, days, *, initial_state=None, name: str = "optimum") -> None:
        days = list(days)
        self.params = params
        self.name = name
        steps = params.horizon.steps
        optimizer = DayOptimizer(params, formulation="lp", steps=steps * len(days))
        inputs = [episode_inputs(d, params.horizon.hours, params.horizon.step_h) for d in days]
        air = np.concatenate([episode_air_temps(d, params.horizon.hours, params.horizon.step_h) for d in days])
        start = float(days[0].outdoor_temp_c[0]) if initial_state is None else initial_state
        schedule = optimizer.solve(np.concatenate([i[0] for i in inputs]), np.concatenate([i[1] for i in inputs]),
                                   start, band=period_band(params, days), air_temp_c=air)
        self.schedule = schedule
        self._plans = {d.date: schedule.power_kw[i * steps:(i + 1) * steps] for i, d in enumerate(days)}
        self._plan = None

    def reset(self, context: DayContext) -> None:
        if context.date not in self._plans:
            raise DataError(f"{self.name}: day {context.date} is not in the period it was solved for")
        self._plan = self._plans[context.date]

    def decide(self, observation: Observation) -> float:
        return float(self._plan[observation.step])


class DayOptimumController:
    """The perfect-information optimum of each day from the state the day actually starts in.

    Solved at the start of each day with the real outdoor temperatures, from the
    day's start state and, for an on/off unit, its state at 00:00. In continuous
    operation this chains day-by-day optima: the reference where one MILP over the
    whole period is out of reach (an on/off unit). Being myopic at midnight, it is
    not a lower bound of the period: a controller may beat it by a little.
    """

    forecast = PerfectForecast()

    def __init__(self, params: Parameters, *, name: str = "optimum", time_limit_s: float | None = None) -> None:
        self.params = params
        self.name = name
        self._optimizer = DayOptimizer(params, formulation="lp", time_limit_s=time_limit_s)
        self._plan = None
        self.schedules: list = []

    def reset(self, context: DayContext) -> None:
        schedule = self._optimizer.solve(context.outdoor_forecast_c, context.price_cents_per_kwh,
                                         context.initial_state, date=context.date,
                                         initial_status=initial_status(context),
                                         air_temp_c=air_forecast(context, context.outdoor_forecast_c))
        self.schedules.append(schedule)
        self._plan = schedule.power_kw

    def decide(self, observation: Observation) -> float:
        return float(self._plan[observation.step])


def reference_controller(params: Parameters, days) -> Controller:
    """The perfect-information optimum for ``params``: per day (paper), or over the whole period (continuous).

    With an on/off unit (a MILP) the reference is the day-by-day optimum
    (:class:`DayOptimumController`), chained in continuous operation.
    """
    if needs_mip(params):
        return DayOptimumController(params)
    if params.horizon.mode == "continuous":
        return PeriodOptimumController(params, days)
    return optimum_controller(params)
