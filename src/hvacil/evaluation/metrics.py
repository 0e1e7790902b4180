"""Metrics of a closed-loop run against the perfect-information optimum (DESIGN "Metrics")."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..objective import compute_cost_cents, compute_objective, controlled_temps
from ..params import Parameters
from .simulation import ClosedLoopResult

#: An optimal power at or below this counts as zero for MAPE [kW] (solver round-off is far smaller).
ZERO_POWER_KW = 1e-6
#: A daily optimal cost at or below this counts as zero for MAPE [cents].
ZERO_COST_CENTS = 1e-6
#: An optimal objective within this of zero leaves the regret [%] undefined (NaN; the gap in cents stays) [cents].
ZERO_OBJECTIVE_CENTS = 1e-6


def regret_pct(objective_cents: float, optimal_objective_cents: float) -> float:
    """Objective regret [%]: ``100 (J - J*) / |J*|``, NaN when ``|J*|`` is (nearly) zero.

    Dividing by ``|J*|`` keeps the sign meaning "worse than the optimum" when prices go
    negative and the optimal objective with them; the gap ``J - J*`` in cents
    (``objective_gap_cents``) is defined whatever J* is.
    """
    if abs(optimal_objective_cents) <= ZERO_OBJECTIVE_CENTS:
        return float("nan")
    return 100.0 * (objective_cents - optimal_objective_cents) / abs(optimal_objective_cents)


@dataclass(frozen=True, slots=True)
class Metrics:
    """The paper's metrics plus BOPTEST-style totals, for one method over the test days."""

    hourly_power_mae_kw: float
    hourly_power_mape_pct: float
    hourly_power_mape_skipped_hours: int
    daily_cost_mae_cents: float
    daily_cost_mape_pct: float
    daily_cost_mape_skipped_days: int
    indoor_temp_min_c: float
    indoor_temp_max_c: float
    indoor_temp_mean_c: float
    indoor_temp_std_c: float
    discomfort_kh: float
    energy_kwh: float
    cost_cents: float
    objective_cents: float
    objective_regret_pct: float
    decision_time_us: float
    planning_time_ms_per_day: float
    clipped_steps: int
    n_days: int
    starts: float = float("nan")
    peak_power_kw: float = float("nan")
    time_ratio: float = float("nan")
    #: ``J - J*`` over the days [cents]: defined whatever the sign of the optimum (regret divides it by ``|J*|``).
    objective_gap_cents: float = float("nan")
    #: RMSE of the state estimate the controller saw, per node [K]; None where it saw the model state.
    estimation_rmse_k: dict | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def to_pandas(self) -> pd.DataFrame:
        """One row: every metric as a column."""
        return pd.DataFrame([self.to_dict()])


def compute_daily_power_errors(power_kw: np.ndarray, optimal_power_kw: np.ndarray
                               ) -> tuple[np.ndarray, np.ndarray, int]:
    """Per-day MAE [kW] and MAPE [%] of power per step (eqs. MAE, MAPE; hourly with hourly steps).

    MAPE skips hours whose optimal power is zero; a day with no such hour has MAPE NaN. Power is signed (a negative
    one cools): the error is relative to the optimum's ``|p*|``.
    Returns (mae per day, mape per day, number of hours skipped).
    """
    error = np.abs(power_kw - optimal_power_kw)
    mae = error.mean(axis=1)
    size = np.abs(optimal_power_kw)
    positive = size > ZERO_POWER_KW
    ratio = np.where(positive, error / np.where(positive, size, 1.0), 0.0)
    counts = positive.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mape = np.where(counts > 0, 100.0 * ratio.sum(axis=1) / counts, np.nan)
    return mae, mape, int((~positive).sum())


def compute_daily_costs(result: ClosedLoopResult) -> np.ndarray:
    """Energy cost of each day, C_day [cents] (see :func:`hvacil.objective.compute_cost_cents`)."""
    return compute_cost_cents(result.power_kw, result.price_cents_per_kwh, result.step_h)


def compute_daily_cost_errors(result: ClosedLoopResult, optimum: ClosedLoopResult
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-day absolute error of the energy cost against the optimum's [cents], the same as a percentage of the
    optimal cost [%] (NaN on days whose optimal cost is ``ZERO_COST_CENTS`` or less: no meaningful denominator), and
    which days have one."""
    cost_opt = compute_daily_costs(optimum)
    error = np.abs(compute_daily_costs(result) - cost_opt)
    counted = cost_opt > ZERO_COST_CENTS
    mape = np.full(error.shape, np.nan)
    mape[counted] = 100.0 * error[counted] / cost_opt[counted]
    return error, mape, counted


def compute_metrics(result: ClosedLoopResult, optimum: ClosedLoopResult, params: Parameters) -> Metrics:
    """All metrics of ``result`` against the perfect-information ``optimum`` on the same days."""
    if result.dates != optimum.dates:
        raise ValueError("result and optimum cover different days")
    mae, mape, skipped_hours = compute_daily_power_errors(result.power_kw, optimum.power_kw)
    cost_error, cost_mape, positive = compute_daily_cost_errors(result, optimum)
    temps = controlled_temps(result.indoor_temp_c, params)
    parts = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params,
                              0.0 if result.starts is None else result.starts, dates=result.dates)
    discomfort = float(parts.discomfort_kh.sum())
    objective = float(parts.objective_cents.sum())
    objective_opt = float(compute_objective(optimum.power_kw, optimum.price_cents_per_kwh, optimum.indoor_temp_c,
                                            params, 0.0 if optimum.starts is None else optimum.starts,
                                            dates=optimum.dates).objective_cents.sum())
    return Metrics(
        hourly_power_mae_kw=float(mae.mean()),
        hourly_power_mape_pct=float(np.nanmean(mape)) if np.isfinite(mape).any() else float("nan"),
        hourly_power_mape_skipped_hours=skipped_hours,
        daily_cost_mae_cents=float(cost_error.mean()),
        daily_cost_mape_pct=float(cost_mape[positive].mean()) if positive.any() else float("nan"),
        daily_cost_mape_skipped_days=int((~positive).sum()),
        indoor_temp_min_c=float(temps.min()),
        indoor_temp_max_c=float(temps.max()),
        indoor_temp_mean_c=float(temps.mean()),
        indoor_temp_std_c=float(temps.std()),  # eq. deviation: population standard deviation
        discomfort_kh=discomfort,
        energy_kwh=float(np.abs(result.power_kw).sum() * result.step_h),
        cost_cents=float(compute_daily_costs(result).sum()),
        objective_cents=objective,
        objective_regret_pct=regret_pct(objective, objective_opt),
        decision_time_us=float(result.decision_time_s.mean() * 1e6),
        planning_time_ms_per_day=float(result.reset_time_s.mean() * 1e3),
        clipped_steps=int(result.clipped_steps),
        n_days=len(result.dates),
        starts=float("nan") if result.starts is None else float(result.starts.sum()),
        peak_power_kw=compute_peak_power_kw(result.power_kw, result.step_h),
        time_ratio=float((result.decision_time_s.sum() + result.reset_time_s.sum())
                         / (result.decision_time_s.size * result.step_h * 3600.0)),
        objective_gap_cents=objective - objective_opt,
        estimation_rmse_k=result.estimation_rmse_k(),
    )


def compute_peak_power_kw(power_kw: np.ndarray, step_h: float) -> float:
    """Largest 15-minute average electric power [kW], as BOPTEST's ``pele_tot`` takes it (before / area).

    Power is constant over each step; windows are the quarter hours from 00:00. A negative power cools and draws
    its magnitude.
    """
    power = np.abs(np.atleast_2d(np.asarray(power_kw, dtype=float)))
    per_quarter = 0.25 / step_h
    if per_quarter <= 1.0 + 1e-9:  # steps of 15 min or longer: each quarter hour lies inside one step
        return float(power.max())
    k = int(round(per_quarter))
    usable = power.shape[1] // k * k
    return float(power[:, :usable].reshape(power.shape[0], -1, k).mean(axis=2).max())


#: BOPTEST's core KPI names (docs/design/source/core_kpi.rst of ibpsa/project1-boptest) and hvacil's counterparts.
BOPTEST_KPIS = {
    "tdis_tot": "thermal discomfort [K·h/zone]: hvacil's discomfort_kh (one zone), over the slots the objective "
                "counts",
    "ener_tot": "HVAC energy [kWh/m²]: energy_kwh / floor area",
    "cost_tot": "operational cost [$/m²]: cost_cents / 100 / floor area",
    "pele_tot": "peak electric demand [kW/m²]: largest 15-minute average power / floor area",
    "time_rat": "computational time ratio [-]: controller time (decisions and day planning) / simulated time, "
                "averaged over the steps",
}


def boptest_kpis(metrics: Metrics, floor_area_m2: float | None = None) -> dict:
    """A method's metrics under BOPTEST's KPI names and units (see :data:`BOPTEST_KPIS`).

    The per-area KPIs need the building's floor area; without it they are None
    (hvacil's zone models have no floor area; the per-building totals are in the
    metrics themselves).
    """
    area = None if floor_area_m2 is None else float(floor_area_m2)
    per_area = (lambda value: None) if area is None else (lambda value: value / area)
    return {"tdis_tot": metrics.discomfort_kh, "ener_tot": per_area(metrics.energy_kwh),
            "cost_tot": per_area(metrics.cost_cents / 100.0), "pele_tot": per_area(metrics.peak_power_kw),
            "time_rat": metrics.time_ratio, "floor_area_m2": area}


def out_of_range_report(policy, result: ClosedLoopResult, margin: float | None = None) -> dict | None:
    """How often a learned controller met inputs outside the range it was trained on, from its trajectory.

    The inputs are rebuilt from the closed loop's record (``paper`` and ``prices``
    feature sets); each input counts outside when it lies beyond its training range
    widened by ``margin`` of that range (as :mod:`hvacil.runtime` decides its
    fallback). Returns None when the policy records no ranges or its inputs cannot be
    rebuilt (forecasts, an on/off unit's state).
    """
    from ..comfort import band_rows, need_power_kw, step_bounds
    from ..policy.features import build_features, day_schedules, feature_set_of, needs_need_power, needs_schedule
    from ..policy.inference import OOD_MARGIN, widened_range

    margin = OOD_MARGIN if margin is None else margin

    feature_set = feature_set_of(policy.feature_names)
    if policy.input_min_ is None or feature_set not in ("paper", "prices", "physics", "physics+prices",
                                                         "physics+schedule"):
        return None
    days, steps = result.power_kw.shape
    step = np.tile(np.arange(steps), days)
    need = None
    if needs_need_power(feature_set):
        if policy.params is None or result.state is None:
            return None
        states = result.state[:, :-1]
        bounds = step_bounds(policy.params, result.dates, steps)
        need = need_power_kw(policy.params, states.reshape(-1, states.shape[-1]), result.outdoor_temp_c.ravel(),
                             *band_rows(bounds), air_temp_c=None if result.air_temp_c is None
                             else result.air_temp_c.ravel())
    schedule = (day_schedules(policy.params, result.dates, steps, result.step_h).reshape(-1, 3)
                if needs_schedule(feature_set) else None)
    rows = build_features(feature_set, step, result.outdoor_temp_c.ravel(), result.indoor_temp_c[:, :-1].ravel(),
                          np.repeat(result.price_cents_per_kwh, steps, axis=0), step_h=result.step_h,
                          need_power_kw=need, schedule=schedule)
    low, high = widened_range(policy.input_min_, policy.input_max_, margin)
    outside = (rows < low) | (rows > high)
    inputs = {}
    for i in np.flatnonzero(outside.any(axis=0)):
        values = rows[outside[:, i], i]
        inputs[policy.feature_names[i]] = {"steps": int(outside[:, i].sum()), "min": float(values.min()),
                                           "max": float(values.max()), "trained_min": float(policy.input_min_[i]),
                                           "trained_max": float(policy.input_max_[i])}
    return {"ood_steps": int(outside.any(axis=1).sum()), "steps": int(rows.shape[0]), "margin": margin,
            "inputs": inputs}


def out_of_range_reports(controllers, results, policy) -> dict[str, dict]:
    """The out-of-range report of every imitation controller of a run (bare or inside a layer), with how many of
    its steps the fallback decided (``fallback_steps``) and how many the full-power rule did (``full_power_steps``).

    Each report's inputs outside their trained range are logged as a warning: nothing
    the network extrapolated goes unsaid.
    """
    from ..control.imitation import ImitationController

    reports = {}
    for name, controller in controllers.items():
        inner = getattr(controller, "inner", controller)
        if not isinstance(inner, ImitationController):
            continue
        report = reports[name] = out_of_range_report(policy, results[name])
        regime = inner.runtime.regime
        outside = [] if regime is None else [
            {"date": str(date), "reason": why} for date, prices in zip(results[name].dates,
                                                                      results[name].price_cents_per_kwh)
            if (why := regime.outside(prices)) is not None]
        if outside:
            logging.getLogger("hvacil.evaluation").warning(
                f"hvacil: warning: {name}: {len(outside)} of {len(results[name].dates)} days have prices outside the "
                f"price regime of the training days (first, {outside[0]['date']}: {outside[0]['reason']}); "
                + ("the greedy rule decided on those days" if inner.fallback == "greedy" else "the network "
                   "extrapolated there") + ". Train on days at this price level (hvacil label --augment levels, or "
                "--params with your tariff)")
        if report is None:  # recorded as such: the policy's inputs cannot be rebuilt from the trajectory
            continue
        info = results[name].info
        report["fallback"] = inner.fallback
        report["fallback_steps"] = int(np.nansum(info.get("ood_fallback", np.zeros(1))))
        # steps where Tmin was out of reach at Pmax and Pmax ran (physics sets, guarded)
        report["full_power_steps"] = int(np.nansum(info.get("full_power_rule", np.zeros(1))))
        report["regime_steps"] = int(np.nansum(info.get("regime_steps", np.zeros(1))))
        report["price_regime"] = None if regime is None else {**regime.to_dict(), "days_outside": outside}
        for input_name, seen in report.get("inputs", {}).items():
            logging.getLogger("hvacil.evaluation").warning(
                f"hvacil: warning: {name}: {input_name} outside the trained range "
                f"[{seen['trained_min']:g}, {seen['trained_max']:g}] in {seen['steps']} of {report['steps']} steps "
                f"(seen {seen['min']:g} to {seen['max']:g}); "
                + ("the greedy rule decided there" if report["fallback"] == "greedy" else "the network extrapolated "
                   "there"))
    return reports
