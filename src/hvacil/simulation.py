"""Closed-loop simulation: a controller acts hour by hour on the model driven by the real outdoor temperatures."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .controllers import Controller, Observation, day_context
from .datasets import Day, DaySet
from .errors import DataError
from .forecasts import day_rng
from .params import Parameters
from .progress import progress_bar
from .thermal import step_indoor_temp


@dataclass(frozen=True, slots=True)
class ClosedLoopResult:
    """What a controller did over a set of days.

    Attributes
    ----------
    name : str
    dates : list
    power_kw : numpy.ndarray, shape (days, hours)
        Power applied, after clipping to [0, Pmax] [kW].
    requested_power_kw : numpy.ndarray, shape (days, hours)
        Power the controller asked for [kW].
    indoor_temp_c : numpy.ndarray, shape (days, hours + 1)
        T[1..hours+1] [°C].
    outdoor_temp_c, price_cents_per_kwh : numpy.ndarray, shape (days, hours)
    clipped_steps : int
        Hours whose requested power was outside [0, Pmax].
    decision_time_s : numpy.ndarray, shape (days, hours)
        Wall time of each ``decide`` call [s] (day planning in ``reset`` is in ``reset_time_s``).
    reset_time_s : numpy.ndarray, shape (days,)
    """

    name: str
    dates: list
    power_kw: np.ndarray
    requested_power_kw: np.ndarray
    indoor_temp_c: np.ndarray
    outdoor_temp_c: np.ndarray
    price_cents_per_kwh: np.ndarray
    clipped_steps: int
    decision_time_s: np.ndarray
    reset_time_s: np.ndarray


def simulate_controller(controller: Controller, days: DaySet | Sequence[Day], params: Parameters, *,
                        seed: int = 0, carry_over: bool | None = None, initial_temp_c: float | None = None,
                        progress: bool = False) -> ClosedLoopResult:
    """Run ``controller`` in closed loop over ``days``.

    Parameters
    ----------
    controller : Controller
    days : DaySet or sequence of Day
    params : Parameters
    seed : int
        Seeds the forecasts; day ``i`` uses ``numpy.random.default_rng([seed, i])``, so a
        day's forecast does not depend on which other days are simulated with it.
    carry_over : bool, optional
        Start each day from the previous day's final indoor temperature (continuous
        operation). By default: true when ``params.horizon.mode == "continuous"``.
    initial_temp_c : float, optional
        Indoor temperature at the start [°C]; by default each day (or, carrying over,
        the first day) starts at its outdoor temperature at 00:00, as in the paper.
    """
    days = list(days)
    if not days:
        raise DataError(f"{controller.name}: no days to simulate")
    carry = params.horizon.mode == "continuous" if carry_over is None else carry_over
    n_days, hours = len(days), days[0].hours
    zone = params.zone
    applied = np.zeros((n_days, hours))
    requested = np.zeros((n_days, hours))
    temps = np.zeros((n_days, hours + 1))
    decision_time = np.zeros((n_days, hours))
    reset_time = np.zeros(n_days)
    clipped = 0
    previous_end = initial_temp_c
    with progress_bar(total=n_days, desc=f"simulating {controller.name}", unit="day", enabled=progress) as bar:
        for d, day in enumerate(days):
            if carry and d > 0:
                start = previous_end
            else:
                start = float(day.outdoor_temp_c[0]) if (initial_temp_c is None or d > 0) else initial_temp_c
            rng = day_rng(seed, d)
            t0 = time.perf_counter()
            controller.reset(day_context(day, start, controller.forecast, rng))
            reset_time[d] = time.perf_counter() - t0
            temp = float(start)
            temps[d, 0] = temp
            for h in range(hours):
                obs = Observation(hour=h, indoor_temp_c=temp, outdoor_temp_c=float(day.outdoor_temp_c[h]),
                                  price_cents_per_kwh=float(day.price_cents_per_kwh[h]))
                t0 = time.perf_counter()
                power = float(controller.decide(obs))
                decision_time[d, h] = time.perf_counter() - t0
                if not math.isfinite(power):
                    raise ValueError(f"{controller.name} asked for power {power!r} on {day.date} hour {h}")
                requested[d, h] = power
                if not 0.0 <= power <= zone.max_power_kw:
                    clipped += 1
                    power = min(max(power, 0.0), zone.max_power_kw)
                applied[d, h] = power
                temp = float(step_indoor_temp(temp, day.outdoor_temp_c[h], power, zone))
                temps[d, h + 1] = temp
            previous_end = temp
            bar.update(1)
    return ClosedLoopResult(
        name=controller.name, dates=[d.date for d in days], power_kw=applied, requested_power_kw=requested,
        indoor_temp_c=temps, outdoor_temp_c=np.stack([d.outdoor_temp_c for d in days]),
        price_cents_per_kwh=np.stack([d.price_cents_per_kwh for d in days]), clipped_steps=clipped,
        decision_time_s=decision_time, reset_time_s=reset_time)
