"""Closed-loop simulation: a controller acts step by step on the zone model driven by the real outdoor temperatures."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import pandas as pd

from ..control.base import Controller, Observation, day_context, split_decision
from ..data import Day, DaySet, episode_air_temps, episode_inputs
from ..errors import DataError
from ..estimation import SiteView
from ..forecasts import day_rng
from ..params import Parameters
from ..plant import Plant
from ..progress import progress_bar


@dataclass(frozen=True, slots=True)
class ClosedLoopResult:
    """What a controller did over a set of days.

    Attributes
    ----------
    name : str
    dates : list
    power_kw : numpy.ndarray, shape (days, steps)
        Electric power applied, after the plant's limits (clipping to [0, Pmax]; for an
        on/off unit also its minimum run times and modulation range) [kW].
    requested_power_kw : numpy.ndarray, shape (days, steps)
        Power the controller asked for [kW].
    indoor_temp_c : numpy.ndarray, shape (days, steps + 1)
        T[1..N+1] [°C].
    outdoor_temp_c, price_cents_per_kwh : numpy.ndarray, shape (days, steps)
        Real outdoor temperature [°C] and price [cents/kWh] of each step.
    clipped_steps : int
        Steps whose requested power the plant could not follow (outside [0, Pmax], or
        for an on/off unit a switch within its minimum time or a power outside its range).
    decision_time_s : numpy.ndarray, shape (days, steps)
        Wall time of each ``decide`` call [s] (day planning in ``reset`` is in ``reset_time_s``).
    reset_time_s : numpy.ndarray, shape (days,)
    state : numpy.ndarray, shape (days, steps + 1, n)
        The zone model's states [°C].
    state_names : tuple of str
    step_h : float
        Step length [h].
    info : dict of str to numpy.ndarray, shape (days, steps)
        Numeric telemetry the controller returned with its decisions (e.g. the safety
        layer's ``safety_acted``); NaN where a step reported none.
    on : numpy.ndarray, shape (days, steps), or None
        An on/off unit's state per step (1 on).
    starts : numpy.ndarray, shape (days,), or None
        Starts of an on/off unit per day.
    heat_kw : numpy.ndarray, shape (days, steps), or None
        Heat delivered (power x COP) where the equipment is not the ideal heater [kW].
    estimated_state : numpy.ndarray, shape (days, steps + 1, n), or None
        The Kalman filter's estimate the controller saw where ``[measurement] state =
        "estimated"`` [°C] (``state`` stays the zone's own).
    measured_temp_c : numpy.ndarray, shape (days, steps + 1), or None
        The sensor's readings of the air temperature there [°C].
    air_temp_c : numpy.ndarray, shape (days, steps), or None
        The outdoor air temperature the equipment followed, where sun and people make ``outdoor_temp_c`` a sol-air
        temperature [°C]; None where the two are the same.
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
    state: np.ndarray | None = None
    state_names: tuple[str, ...] = ("indoor_temp_c",)
    step_h: float = 1.0
    info: dict = field(default_factory=dict)
    on: np.ndarray | None = None
    starts: np.ndarray | None = None
    heat_kw: np.ndarray | None = None
    estimated_state: np.ndarray | None = None
    measured_temp_c: np.ndarray | None = None
    air_temp_c: np.ndarray | None = None

    def estimation_rmse_k(self) -> dict[str, float] | None:
        """Root-mean-square error of the estimate of each node over every step [K]; None without an estimator."""
        if self.estimated_state is None or self.state is None:
            return None
        error = self.estimated_state - self.state
        return {name: float(np.sqrt(np.mean(error[..., i] ** 2))) for i, name in enumerate(self.state_names)}

    def to_pandas(self) -> pd.DataFrame:
        """The trajectory, one row per day and step: time, inputs, power, states and indoor temperature."""
        n_days, steps = self.power_kw.shape
        frame = pd.DataFrame({
            "controller": self.name,
            "date": np.repeat(self.dates, steps),
            "step": np.tile(np.arange(steps), n_days),
            "hour": np.tile(np.arange(steps) * self.step_h, n_days),
            "outdoor_temp_c": self.outdoor_temp_c.ravel(),
            "price_cents_per_kwh": self.price_cents_per_kwh.ravel(),
            "requested_power_kw": self.requested_power_kw.ravel(),
            "power_kw": self.power_kw.ravel(),
            "indoor_temp_c": self.indoor_temp_c[:, :-1].ravel(),
            "next_indoor_temp_c": self.indoor_temp_c[:, 1:].ravel(),
        })
        if self.state is not None:
            for i, name in enumerate(self.state_names):
                if name != "indoor_temp_c":
                    frame[name] = self.state[:, :-1, i].ravel()
        for key, values in (("heat_kw", self.heat_kw), ("on", self.on)):
            if values is not None:
                frame[key] = values.ravel()
        if self.estimated_state is not None:
            frame["measured_temp_c"] = self.measured_temp_c[:, :-1].ravel()
            for i, name in enumerate(self.state_names):
                frame[f"estimated_{name}"] = self.estimated_state[:, :-1, i].ravel()
        for key, values in self.info.items():
            frame[f"info_{key}"] = values.ravel()
        return frame


def simulate_controller(controller: Controller, days: DaySet | Sequence[Day], params: Parameters, *,
                        seed: int = 0, carry_over: bool | None = None, initial_temp_c: float | None = None,
                        initial_state=None, progress: bool = False) -> ClosedLoopResult:
    """Run ``controller`` in closed loop over ``days``.

    Parameters
    ----------
    controller : Controller
    days : DaySet or sequence of Day
    params : Parameters
        The zone model, step and horizon (an episode is the first ``horizon.hours`` of each day).
    seed : int
        Seeds the forecasts; day ``i`` uses ``numpy.random.default_rng([seed, i])``, so a
        day's forecast does not depend on which other days are simulated with it.
    carry_over : bool, optional
        Start each day from the previous day's final state (continuous operation). By
        default: true when ``params.horizon.mode == "continuous"``.
    initial_temp_c : float, optional
        Indoor temperature at the start (every node at it) [°C]; by default each day
        (or, carrying over, the first day) starts at its outdoor temperature at 00:00,
        as in the paper.
    initial_state : array_like, shape (n,), optional
        The first day's full state instead [°C].

    With ``params.measurement.state == "estimated"`` the controller sees what a site
    sees: a :class:`~hvacil.estimation.KalmanFilter`'s estimate from the air temperature
    a :class:`~hvacil.estimation.Sensor` reads (noise from ``numpy.random.default_rng([seed,
    i, 2])`` on day ``i``), as the observation's state and indoor temperature; the plant,
    the metrics and ``state`` stay the zone's own. The filter starts from the first
    reading of each independent day (every node at it) and carries over otherwise.
    """
    days = list(days)
    if not days:
        raise DataError(f"{controller.name}: no days to simulate")
    carry = params.horizon.mode == "continuous" if carry_over is None else carry_over
    model = params.model
    horizon = params.horizon
    n_days, steps, dt = len(days), horizon.steps, horizon.step_h
    applied = np.zeros((n_days, steps))
    requested = np.zeros((n_days, steps))
    states = np.zeros((n_days, steps + 1, model.n_states))
    outdoor_all = np.zeros((n_days, steps))
    air_all = np.zeros((n_days, steps))
    price_all = np.zeros((n_days, steps))
    decision_time = np.zeros((n_days, steps))
    reset_time = np.zeros(n_days)
    info: dict[str, np.ndarray] = {}
    clipped = 0
    previous_end = None
    hourly = dt == 1.0
    first = initial_state if initial_state is not None else initial_temp_c
    plant = Plant(params)
    on_off = plant.status is not None
    on_all = np.zeros((n_days, steps)) if on_off else None
    starts = np.zeros(n_days) if on_off else None
    heat_all = np.zeros((n_days, steps)) if plant.reports_heat else None
    view = SiteView(model, params.measurement)
    estimating = view.estimating
    estimates = np.zeros((n_days, steps + 1, model.n_states)) if estimating else None
    readings = np.zeros((n_days, steps + 1)) if estimating else None
    with progress_bar(total=n_days, desc=f"simulating {controller.name}", unit="day", enabled=progress) as bar:
        for d, day in enumerate(days):
            outdoor, price = episode_inputs(day, horizon.hours, dt)
            air = episode_air_temps(day, horizon.hours, dt)  # what the equipment follows (no sun or people in it)
            outdoor_all[d], price_all[d], air_all[d] = outdoor, price, air
            if carry and d > 0:
                state = previous_end
            else:
                start = float(day.outdoor_temp_c[0]) if (first is None or d > 0) else first
                state = np.asarray(start, dtype=float)
                state = model.uniform_state(state) if state.ndim == 0 else state.copy()
            state.flags.writeable = False  # what a controller observes is not the plant's to change
            view.new_sensor(np.random.default_rng([seed, d, 2]))
            if not (carry and d > 0):
                seen = view.start(state)
            if estimating:
                readings[d, 0], estimates[d, 0] = view.reading, seen
            if not (carry and d > 0):
                plant.new_episode()  # each independent day starts with the unit off, free to start
            following = days[d + 1] if d + 1 < n_days else None
            if following is not None and (following.date - day.date).days != 1:
                following = None  # only the next calendar day's prices are published the day before
            context = day_context(day, seen, controller.forecast, day_rng(seed, d), params, plant.copy_status(),
                                  next_day=following, next_rng=np.random.default_rng([seed, d, 1]))
            t0 = time.perf_counter()
            controller.reset(context)
            reset_time[d] = time.perf_counter() - t0
            states[d, 0] = state
            plant.begin_day(air)
            for k in range(steps):
                obs = Observation(hour=k if hourly else k * dt, step=k, indoor_temp_c=model.indoor_one(seen),
                                  outdoor_temp_c=float(outdoor[k]), price_cents_per_kwh=float(price[k]),
                                  state=seen, on=plant.on, steps_in_state=plant.steps_in_state,
                                  air_temp_c=float(air[k]))
                t0 = time.perf_counter()
                decision = controller.decide(obs)
                decision_time[d, k] = time.perf_counter() - t0
                power, extra = split_decision(decision)
                if not math.isfinite(power):
                    raise DataError(f"{controller.name} asked for power {power!r} on {day.date} step {k}")
                for key, value in extra.items():
                    if key not in info:
                        info[key] = np.full((n_days, steps), np.nan)
                    info[key][d, k] = float(value)
                requested[d, k] = power
                state, power, changed = plant.step(state, k, outdoor[k], power)
                state.flags.writeable = False
                clipped += changed
                if on_off:
                    starts[d] += plant.started
                    on_all[d, k] = power > 0.0
                if heat_all is not None:
                    heat_all[d, k] = plant.heat_kw
                applied[d, k] = power
                states[d, k + 1] = state
                # what the site knows: the unit's heat, the outdoor temperature, the reading (or the state itself)
                seen = view.advance(state, float(outdoor[k]), plant.heat_kw / model.efficiency)
                if estimating:
                    readings[d, k + 1], estimates[d, k + 1] = view.reading, seen
            previous_end = state
            bar.update(1)
    return ClosedLoopResult(
        name=controller.name, dates=[d.date for d in days], power_kw=applied, requested_power_kw=requested,
        indoor_temp_c=model.indoor_temp_c(states), outdoor_temp_c=outdoor_all, price_cents_per_kwh=price_all,
        clipped_steps=int(clipped), decision_time_s=decision_time, reset_time_s=reset_time, state=states,
        state_names=model.state_names, step_h=dt, info=info, on=on_all, starts=starts, heat_kw=heat_all,
        estimated_state=estimates, measured_temp_c=readings,
        air_temp_c=None if np.array_equal(air_all, outdoor_all) else air_all)
