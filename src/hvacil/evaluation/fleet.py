"""Closed loop for many days and buildings in lockstep: one batched decision and one vectorised model step per step."""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from ..control.fleet import FleetContext, FleetController, FleetObservation
from ..data import Day, DaySet, episode_inputs, hold_hourly
from ..errors import ConfigError, DataError
from ..params import Parameters
from ..plant import FleetPlant
from .simulation import ClosedLoopResult


def simulate_fleet(fleet: FleetController, days: DaySet | Sequence[Day], buildings: Sequence[Parameters]
                   ) -> list[ClosedLoopResult]:
    """Run ``fleet`` on every building over ``days``, all episodes of a step in one batch.

    In the paper's convention every (building, day) episode is independent and all of
    them run in lockstep (batch = buildings x days). In continuous operation the days
    are chained, so the batch is the buildings and the days follow one another.
    Buildings may differ in zone model and comfort band but must share the horizon
    (mode, hours, step) and the number of model states. Fleet controllers get no
    forecasts: a :class:`~hvacil.control.fleet.FleetContext` holds the prices and
    start states of every episode of the batch.

    Returns
    -------
    list of ClosedLoopResult
        One per building, with the same numbers as :func:`~hvacil.evaluation.simulation.simulate_controller`
        run on each building alone (to round-off); decision time is the batched call's
        time divided by the batch size.
    """
    days = list(days)
    buildings = list(buildings)
    if not days or not buildings:
        raise DataError(f"{fleet.name}: no days or no buildings to simulate")
    horizon = buildings[0].horizon
    plant = FleetPlant(buildings, "simulate_fleet")
    models = [b.model for b in buildings]
    if any(b.horizon != horizon for b in buildings) or len({m.n_states for m in models}) != 1:
        raise ConfigError("simulate_fleet: every building needs the same horizon (mode, hours, step_h) and the "
                          "same number of model states")
    n_b, n_d, steps, dt = len(buildings), len(days), horizon.steps, horizon.step_h
    n_s = models[0].n_states
    c = np.stack([m.c for m in models])
    short = [d for d in days if d.hours < horizon.hours]
    if short:
        episode_inputs(short[0], horizon.hours, dt)  # raises, naming the day
    outdoor = hold_hourly(np.stack([d.outdoor_temp_c[:horizon.hours] for d in days]), dt)   # (days, steps)
    price = hold_hourly(np.stack([d.price_cents_per_kwh[:horizon.hours] for d in days]), dt)
    dates = [d.date for d in days]
    power = np.zeros((n_b, n_d, steps))
    requested = np.zeros((n_b, n_d, steps))
    states = np.zeros((n_b, n_d, steps + 1, n_s))
    decision_time = np.zeros((n_b, n_d, steps))
    reset_time = np.zeros((n_b, n_d))
    carry = horizon.mode == "continuous"
    # Episodes of one batch: all (building, day) pairs, or per day all buildings when days are chained.
    groups = [list(range(n_d))] if not carry else [[d] for d in range(n_d)]
    end_state = None
    for day_ids in groups:
        b_idx = np.repeat(np.arange(n_b), len(day_ids))
        d_idx = np.tile(np.array(day_ids), n_b)
        if carry and end_state is not None:
            x = end_state.copy()
        else:
            x = np.repeat(outdoor[d_idx, 0][:, None], n_s, axis=1)
        context = FleetContext(dates=[dates[d] for d in d_idx], price_cents_per_kwh=price[d_idx], initial_state=x,
                               step_h=dt, building=b_idx)
        t0 = time.perf_counter()
        fleet.reset(context)
        reset_time[b_idx, d_idx] = (time.perf_counter() - t0) / len(b_idx)
        c_b = c[b_idx]
        batch = plant.batch(b_idx)
        one_hot = (c_b == c_b[:1]).all() and np.count_nonzero(c_b[0]) == 1 and c_b[0].max() == 1.0
        indoor_node = int(np.argmax(c_b[0])) if one_hot else None  # T = x[node]: a view, no product
        out_g, price_g = outdoor[d_idx], price[d_idx]
        batch.begin(out_g)
        x_g = np.empty((len(b_idx), steps + 1, n_s))
        p_g = np.empty((len(b_idx), steps))
        r_g = np.empty((len(b_idx), steps))
        t_g = np.empty(steps)
        x_g[:, 0] = x
        for k in range(steps):
            out_k = out_g[:, k]
            indoor = x[:, indoor_node] if indoor_node is not None else np.einsum("bn,bn->b", c_b, x)
            obs = FleetObservation(step=k, hour=k * dt, indoor_temp_c=indoor,
                                   outdoor_temp_c=out_k, price_cents_per_kwh=price_g[:, k], state=x)
            t0 = time.perf_counter()
            p = fleet.decide(obs)
            t_g[k] = (time.perf_counter() - t0) / len(b_idx)
            if not isinstance(p, np.ndarray) or p.shape != (len(b_idx),):
                p = np.asarray(p, dtype=float)
            if p.shape != (len(b_idx),):
                raise DataError(f"{fleet.name} returned {p.shape[0] if p.ndim else 'one'} powers for {len(b_idx)} "
                                f"buildings at step {k}")
            r_g[:, k] = p
            x = batch.step(x_g[:, k], k, p, x_g[:, k + 1], p_g[:, k])
        if not np.isfinite(r_g).all():  # checked once per batch; the first bad step is named
            bad = np.argwhere(~np.isfinite(r_g))[0]
            raise DataError(f"{fleet.name} asked for power {float(r_g[bad[0], bad[1]])!r} on "
                            f"{days[d_idx[bad[0]]].date} step {bad[1]}")
        power[b_idx, d_idx], requested[b_idx, d_idx], states[b_idx, d_idx] = p_g, r_g, x_g
        decision_time[b_idx, d_idx] = t_g
        end_state = x
    results = []
    for b, model in enumerate(models):
        clipped = int(((requested[b] < -plant.cooling_max_kw[b]) | (requested[b] > plant.max_power_kw[b])).sum())
        results.append(ClosedLoopResult(
            name=fleet.name, dates=list(dates), power_kw=power[b], requested_power_kw=requested[b],
            indoor_temp_c=states[b] @ model.c, outdoor_temp_c=outdoor, price_cents_per_kwh=price,
            clipped_steps=clipped, decision_time_s=decision_time[b], reset_time_s=reset_time[b], state=states[b],
            state_names=model.state_names, step_h=dt))
    return results
