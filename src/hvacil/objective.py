"""The objective (MOF_2) in one place: which slots count, energy cost, thermal discomfort, their sum.

Counted slots. A day of ``N`` steps has indoor temperatures ``T[1..N+1]`` (index
0..N here); ``T[1]`` is the given start, the same for every controller, so it never
counts. In the paper's convention ``T[N+1]`` does not count either (the last step's
power is free: nothing values the temperature after the day), so the counted
temperatures are ``T[2..N]``; in continuous operation they are ``T[2..N+1]``. The
paper's MOF_2 also sums TDC at slot 1: that constant is reported apart
(:func:`compute_start_discomfort_kh`) and left out of every objective hvacil
compares, because it only inflates the reference.

Units: cost ``sum p*price*dt`` [cents] with p [kW], price [cents/kWh], dt [h];
discomfort ``sum TDC*dt`` [K·h]; objective ``cost + alpha*discomfort`` [cents], plus,
for an on/off heat pump with a start-up penalty, ``start_cost_cents`` per start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .params import Parameters


def compute_discomfort_k(indoor_temp_c, lower_c, upper_c) -> np.ndarray:
    """Thermal discomfort TDC (the paper's discomfort equation): distance outside the band [K], element-wise (the
    band's bounds [°C] broadcast against the temperatures: one band, or the band in force at each one)."""
    temp = np.asarray(indoor_temp_c, dtype=float)
    return np.maximum(np.maximum(np.asarray(lower_c, dtype=float) - temp, 0.0), temp - np.asarray(upper_c, dtype=float))


def counted_indices(steps: int, params: Parameters) -> np.ndarray:
    """Indices into ``T[1..steps+1]`` (0-based) of the temperatures the objective counts."""
    return np.arange(1, steps + 1) if params.horizon.penalises_terminal else np.arange(1, steps)


def controlled_temps(indoor_temp_c, params: Parameters) -> np.ndarray:
    """Indoor temperatures of the counted slots: 2..N (paper) or 2..N+1 (continuous) [°C].

    Works on one day, shape (N + 1,), or many, shape (days, N + 1).
    """
    temps = np.asarray(indoor_temp_c, dtype=float)
    return temps[..., 1:] if params.horizon.penalises_terminal else temps[..., 1:-1]


@dataclass(frozen=True, slots=True)
class ObjectiveBreakdown:
    """Cost, discomfort and objective of one or many days (arrays of shape (days,) or scalars)."""

    cost_cents: np.ndarray
    discomfort_kh: np.ndarray
    objective_cents: np.ndarray
    start_cents: np.ndarray | float = 0.0

    def to_pandas(self) -> pd.DataFrame:
        return pd.DataFrame({"cost_cents": np.atleast_1d(self.cost_cents),
                             "discomfort_kh": np.atleast_1d(self.discomfort_kh),
                             "start_cents": np.broadcast_to(self.start_cents, np.atleast_1d(self.cost_cents).shape),
                             "objective_cents": np.atleast_1d(self.objective_cents)})


def compute_cost_cents(power_kw, price_cents_per_kwh, step_h: float) -> np.ndarray:
    """Energy cost per day, ``sum |p|*price*dt`` over the last axis [cents] (a negative power cools: its electric
    power is ``|p|``)."""
    return (np.abs(np.asarray(power_kw, dtype=float)) * np.asarray(price_cents_per_kwh, dtype=float)).sum(axis=-1) \
        * step_h


def compute_objective(power_kw, price_cents_per_kwh, indoor_temp_c, params: Parameters,
                      starts=0.0, dates=None, bounds=None) -> ObjectiveBreakdown:
    """The objective hvacil optimises and compares (MOF_2 over the counted slots).

    Parameters
    ----------
    power_kw, price_cents_per_kwh : array_like, shape (days, N) or (N,)
        Electric power [kW] and price [cents/kWh] per step.
    indoor_temp_c : array_like, shape (days, N + 1) or (N + 1,)
        ``T[1..N+1]`` [°C].
    params : Parameters
        Comfort band, alpha, horizon convention and step; the equipment's start-up penalty.
    starts : array_like, shape (days,) or scalar
        Starts of an on/off unit in each day (see :func:`count_starts`).
    dates : datetime.date or sequence of them, optional
        The days' dates: a comfort schedule's band depends on the hour and the day type (needed then).
    bounds : pair of array_like, shape (days, N + 1) or (N + 1,), optional
        The band at each temperature [°C], instead of the one the dates give (e.g. a horizon that starts mid-day).
    """
    step_h = params.horizon.step_h
    cost = compute_cost_cents(power_kw, price_cents_per_kwh, step_h)
    if bounds is None:
        bounds = params.comfort.day_bounds(dates, np.shape(indoor_temp_c)[-1] - 1, step_h)
    shape = np.shape(indoor_temp_c)
    lower, upper = (controlled_temps(np.broadcast_to(np.reshape(b, shape) if np.size(b) == np.prod(shape) else b,
                                                     shape), params) for b in bounds)
    discomfort = compute_discomfort_k(controlled_temps(indoor_temp_c, params), lower, upper).sum(axis=-1) * step_h
    start_cents = params.equipment.start_cost_cents * np.asarray(starts, dtype=float)
    if not start_cents.ndim:
        start_cents = float(start_cents)
    return ObjectiveBreakdown(cost, discomfort, cost + params.alpha_cents_per_kh * discomfort + start_cents,
                              start_cents)


def count_starts(on, initially_on=False) -> np.ndarray:
    """Starts in each row of an on/off sequence: steps on after a step off [-].

    ``on`` has shape (days, N) or (N,), values in [0, 1] (a relaxation's fractional
    values count their positive increments); ``initially_on`` is the state before
    the first step, one per row or one for all.
    """
    on = np.asarray(on, dtype=float)
    before = np.broadcast_to(np.asarray(initially_on, dtype=float), on.shape[:-1])[..., None]
    return np.maximum(np.diff(np.concatenate([before, on], axis=-1), axis=-1), 0.0).sum(axis=-1)


def compute_start_discomfort_kh(initial_temp_c, params: Parameters, lower_c=None, upper_c=None) -> np.ndarray:
    """TDC of the given start ``T[1]`` times one step [K·h]: the constant the paper's MOF_2 adds (against the band
    at 00:00, by default the parameters' band without a schedule).

    Only in the paper's convention (slots 1..N); zero in continuous operation.
    """
    if params.horizon.penalises_terminal:
        return np.zeros_like(np.asarray(initial_temp_c, dtype=float))
    if lower_c is None:
        lower_c, upper_c = (b[0] for b in params.comfort.bounds(None, 0, params.horizon.step_h))
    return compute_discomfort_k(initial_temp_c, lower_c, upper_c) * params.horizon.step_h


def evaluate_objective(power_kw, outdoor_temp_c, price_cents_per_kwh, initial_state, params: Parameters,
                       dates=None) -> ObjectiveBreakdown:
    """Simulate given power through the zone model from ``initial_state`` and evaluate the objective.

    ``initial_state`` is a state, shape (n,) for one day or (days, n), or a start
    temperature, a scalar for one day or shape (days,), which puts every node at it.
    """
    model = params.model
    initial = np.asarray(initial_state, dtype=float)
    if initial.ndim < np.asarray(power_kw).ndim:
        initial = model.uniform_state(initial)
    states = model.simulate(initial, outdoor_temp_c, power_kw)
    return compute_objective(power_kw, price_cents_per_kwh, model.indoor_temp_c(states), params, dates=dates)
