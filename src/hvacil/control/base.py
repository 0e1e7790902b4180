"""The controller interface: what a controller may know (DayContext, Observation) and how it answers.

Importable with numpy alone (no pandas, scipy, HiGHS or torch; a test holds it):
a building system, a gymnasium adapter or a user's own controller needs only this
module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Protocol, runtime_checkable

import numpy as np

from ..forecasts import ForecastModel, forecast_parts, solar_forecast_error_k
from ..params import Parameters

if TYPE_CHECKING:
    from ..data import Day


@dataclass(frozen=True, slots=True)
class DayContext:
    """What a controller may know before a day starts.

    Attributes
    ----------
    date : datetime.date
    price_cents_per_kwh : numpy.ndarray, shape (steps,)
        The day-ahead prices per step, published the day before [cents/kWh].
    initial_indoor_temp_c : float
        Indoor temperature measured at 00:00 [°C].
    outdoor_forecast_c : numpy.ndarray or None, shape (steps,)
        The forecast the controller asked for, if any [°C]; never the real future
        (except for the perfect-information optimum, whose forecast is exact by definition).
    initial_state : numpy.ndarray or None, shape (n,)
        The zone model's state at 00:00 [°C]: the model state itself, or the Kalman filter's estimate where
        ``[measurement] state = "estimated"`` (:mod:`hvacil.estimation`).
    step_h : float
        Control step [h].
    initial_on : bool or None
        For an on/off unit: whether it ran in the step before 00:00; None for other equipment.
    initial_steps_in_state : int
        For an on/off unit: steps it had been in that state at 00:00.
    next_price_cents_per_kwh : numpy.ndarray or None, shape (steps,)
        The next day's day-ahead prices. MISO publishes them in the early afternoon:
        a controller may use them only from its publication hour on (see
        :class:`~hvacil.control.planning.MPCController`'s ``lookahead``). None when the
        next calendar day is not among the simulated days.
    next_outdoor_forecast_c : numpy.ndarray or None, shape (steps,)
        The forecast for the next day, if a forecast was asked for and the next day is known [°C].
    outdoor_forecast_issued_c : numpy.ndarray or None, shape (hours, hours or 2 x hours)
        For a forecast issued anew every hour (BOPTEST's convention): row ``h`` is the
        forecast made at hour ``h`` of the hours from 00:00 (today's, then the next
        day's where it is known), hourly values, NaN before ``h``. Row 0 is
        ``outdoor_forecast_c`` (and ``next_outdoor_forecast_c``). None otherwise.
    forecast_gain_k, next_forecast_gain_k : numpy.ndarray or None, shape (steps,)
        Where sun and people are folded into the outdoor temperature (a sol-air temperature): their part of the
        forecast per step, today's and the next day's [K] (the sun's as forecast, with its error), so that the
        forecast minus it is the forecast of the outdoor air temperature a heat pump's COP follows. None without
        sun and people, or without a forecast.
    """

    date: object
    price_cents_per_kwh: np.ndarray
    initial_indoor_temp_c: float
    outdoor_forecast_c: np.ndarray | None = None
    initial_state: np.ndarray | None = None
    step_h: float = 1.0
    initial_on: bool | None = None
    initial_steps_in_state: int = 0
    next_price_cents_per_kwh: np.ndarray | None = field(default=None, repr=False)
    next_outdoor_forecast_c: np.ndarray | None = field(default=None, repr=False)
    outdoor_forecast_issued_c: np.ndarray | None = field(default=None, repr=False)
    forecast_gain_k: np.ndarray | None = field(default=None, repr=False)
    next_forecast_gain_k: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True, slots=True)
class Observation:
    """The real-time measurements at the start of one step.

    Attributes
    ----------
    hour : int or float
        Time of day at the start of the step [h since 00:00 EST]: the step index
        (an int) when steps are hours, ``step * step_h`` otherwise.
    indoor_temp_c, outdoor_temp_c : float
        Measured now [°C].
    price_cents_per_kwh : float
        Price of the current step [cents/kWh].
    step : int, optional
        Index of the step in the day; by default ``int(hour)`` (hourly steps).
    state : numpy.ndarray or None
        The zone model's full state (node temperatures [°C]): the model state itself, or a
        Kalman filter's estimate from the noisy air temperature (:mod:`hvacil.estimation`);
        model-based controllers (MPC, rules) read it, the learned controller's physics
        inputs too.
    on : bool or None
        For an on/off unit: whether it ran in the previous step; None for other equipment.
    steps_in_state : int
        For an on/off unit: steps it has been on (or off) since it last switched.
    air_temp_c : float, optional
        The outdoor air temperature [°C], where ``outdoor_temp_c`` is the sol-air temperature the zone model takes
        (sun and people folded in, :attr:`hvacil.data.Day.air_temp_c`): a heat pump's COP and limits follow the
        air. By default ``outdoor_temp_c``.
    """

    hour: float
    indoor_temp_c: float
    outdoor_temp_c: float
    price_cents_per_kwh: float
    step: int | None = None
    state: np.ndarray | None = field(default=None, repr=False)
    on: bool | None = None
    steps_in_state: int = 0
    air_temp_c: float | None = None

    def __post_init__(self) -> None:
        if self.step is None:
            object.__setattr__(self, "step", int(self.hour))
        if self.air_temp_c is None:
            object.__setattr__(self, "air_temp_c", self.outdoor_temp_c)


#: What ``decide`` returns: the power [kW], or the power and a dict of telemetry for this step.
Decision = float | tuple[float, Mapping[str, Any]]


@runtime_checkable
class Controller(Protocol):
    """Chooses heating power step by step from what is known at decision time."""

    name: str
    #: The forecast it asks for before each day, or None.
    forecast: ForecastModel | None

    def reset(self, context: DayContext) -> None: ...

    def decide(self, observation: Observation) -> Decision:
        """Electric power for the coming step [kW] (the simulator clips it to [0, Pmax]), optionally with info."""


def split_decision(decision: Decision) -> tuple[float, Mapping[str, Any]]:
    """The power [kW] and the info dict of a decision (empty if the controller returned a number)."""
    if isinstance(decision, tuple):
        power, info = decision
        return float(power), info
    return float(decision), {}


class ControllerWrapper:
    """Base of layers around another controller (e.g. the safety layer).

    Subclasses override :meth:`act`, which receives the observation, the inner
    controller's power and its info, and returns the power and the merged info.
    """

    def __init__(self, inner: Controller, name: str | None = None) -> None:
        self.inner = inner
        self.forecast = inner.forecast
        self.name = name or inner.name

    def reset(self, context: DayContext) -> None:
        self.inner.reset(context)

    def decide(self, observation: Observation) -> tuple[float, Mapping[str, Any]]:
        power, info = split_decision(self.inner.decide(observation))
        return self.act(observation, power, info)

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        return power_kw, info


def day_context(day: Day, initial_state, forecast: ForecastModel | None, rng: np.random.Generator,
                params: Parameters, status=None, next_day: Day | None = None,
                next_rng: np.random.Generator | None = None) -> DayContext:
    """The context a controller gets before ``day``: prices, the measured start, and its forecast if any.

    Forecasts are drawn hourly (one draw per hour, seeding as in earlier versions) and
    held over the hour's steps, like the real inputs. ``next_day`` adds the next day's
    prices (and, with ``next_rng``, its forecast) for controllers that look past midnight.
    """
    from ..data.days import episode_inputs, hold_hourly  # the simulator's side: days come with pandas

    model = params.model
    hours, step_h = params.horizon.hours, params.horizon.step_h
    _, price = episode_inputs(day, hours, step_h)
    made = issued = None
    next_price = next_forecast = None
    gain = next_gain = None
    sd = params.gains.solar_forecast_sd
    if next_day is not None:
        _, next_price = episode_inputs(next_day, hours, step_h)
    if forecast is not None and hasattr(forecast, "issue"):  # issued anew every hour, into the next day if known
        real = day.outdoor_temp_c[:hours]
        if next_day is not None:
            real = np.concatenate([real, next_day.outdoor_temp_c[:hours]])
        issued = forecast.issue(real, hours, rng)
        gains = _gains_k(day)[:hours]
        if next_day is not None:
            gains = np.concatenate([gains, _gains_k(next_day)[:hours]])
        if day.solar_gain_k is not None:  # one solar error per day on every issued forecast
            sun = day.solar_gain_k[:hours]
            if next_day is not None:
                sun = np.concatenate([sun, np.zeros(hours) if next_day.solar_gain_k is None
                                      else next_day.solar_gain_k[:hours]])
            error = solar_forecast_error_k(forecast, sun, sd, rng)
            issued, gains = issued + error, gains + error
        made = hold_hourly(issued[0, :hours], step_h)
        gain = hold_hourly(gains[:hours], step_h)
        if real.size > hours:
            next_forecast = hold_hourly(issued[0, hours:], step_h)
            next_gain = hold_hourly(gains[hours:], step_h)
    elif forecast is not None:
        made, gain = (hold_hourly(v[:hours], step_h) for v in _forecast_and_gain(forecast, day, rng, sd))
        if next_day is not None and next_rng is not None:
            next_forecast, next_gain = (hold_hourly(v[:hours], step_h)
                                        for v in _forecast_and_gain(forecast, next_day, next_rng, sd))
    if day.solar_gain_k is None and day.internal_gain_k is None:
        gain = next_gain = None  # the forecast is of the air itself
    state = np.asarray(initial_state, dtype=float)
    state = model.uniform_state(state) if state.ndim == 0 else state
    return DayContext(date=day.date, price_cents_per_kwh=price,
                      initial_indoor_temp_c=float(model.indoor_temp_c(state)), outdoor_forecast_c=made,
                      initial_state=state, step_h=step_h, initial_on=None if status is None else bool(status.on),
                      initial_steps_in_state=0 if status is None else int(status.steps_in_state),
                      next_price_cents_per_kwh=next_price, next_outdoor_forecast_c=next_forecast,
                      outdoor_forecast_issued_c=issued, forecast_gain_k=gain, next_forecast_gain_k=next_gain)


def _gains_k(day: Day) -> np.ndarray:
    """What the sun and people add to the day's outdoor temperature per hour [K] (zeros without them)."""
    return day.outdoor_temp_c - day.air_temp_c


def _forecast_and_gain(forecast: ForecastModel, day: Day, rng: np.random.Generator, sd: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """A day's (sol-air) forecast (:func:`hvacil.forecasts.make_forecast`, the same draws) and the sun's and
    people's part of it, hourly [°C], [K]."""
    made, error = forecast_parts(forecast, day.outdoor_temp_c, rng, day.solar_gain_k, sd)
    return made + error, _gains_k(day)[:made.size] + error
