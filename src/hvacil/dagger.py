"""DAgger: run the policy, label the states it visits with the optimum of the rest of the day, retrain."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .controllers import ImitationController, reference_controller
from .dataset import LabelledDataset, build_day_table, label_days
from .datasets import DaySet
from .features import feature_names
from .forecasts import ForecastModel
from .metrics import Metrics, compute_metrics
from .optimize import DayOptimizer
from .params import Parameters
from .policy import MLPPolicy, TrainingSettings
from .progress import progress_bar
from .simulation import simulate_controller


def label_visited_states(days: DaySet, visited_temp_c: np.ndarray, params: Parameters, *, feature_set: str = "paper",
                         forecast: ForecastModel | None = None, seed: int = 0, progress: bool = False
                         ) -> LabelledDataset:
    """Label each visited state (day d, hour h, indoor temperature) with the optimal power from it.

    The label is the first hour of the optimum of the rest of day d (hours h..23,
    real outdoor temperatures and prices, the parameters' horizon convention)
    starting from ``visited_temp_c[d, h]``: what the expert would do there.

    Parameters
    ----------
    days : DaySet
    visited_temp_c : numpy.ndarray, shape (days, hours)
        Indoor temperature at the start of each hour of a closed-loop run [°C].
    params : Parameters
    feature_set, forecast, seed
        As in :func:`hvacil.dataset.label_days`.
    """
    days = list(days)
    hours = days[0].hours
    optimizers = [DayOptimizer(params, formulation="lp", hours=hours - h) for h in range(hours)]
    labels = np.empty((len(days), hours))
    with progress_bar(total=len(days), desc="labelling visited states", unit="day", enabled=progress) as bar:
        for d, day in enumerate(days):
            for h in range(hours):
                plan = optimizers[h].solve(day.outdoor_temp_c[h:], day.price_cents_per_kwh[h:],
                                           float(visited_temp_c[d, h]), date=day.date)
                labels[d, h] = plan.power_kw[0]
            bar.update(1)
    table = build_day_table(days, feature_set, indoor_temp_c=visited_temp_c, power_kw=labels, forecast=forecast,
                            seed=seed)
    return LabelledDataset(table, params, "lp", feature_set)


@dataclass(slots=True)
class DaggerResult:
    """The final policy, the aggregated data set, and metrics after every iteration (0 = expert data only)."""

    policy: MLPPolicy
    dataset: LabelledDataset
    history: list[dict] = field(default_factory=list)
    policies: list[MLPPolicy] = field(default_factory=list)


def _fit(dataset: LabelledDataset, settings: TrainingSettings) -> MLPPolicy:
    # Rows are grouped by date, so a day's expert rows and every round's visited rows
    # fall on the same side of the validation split.
    return MLPPolicy(settings=settings, feature_names=feature_names(dataset.feature_set)).fit(
        dataset.features(), dataset.labels, groups=dataset.groups, params=dataset.params)


def run_dagger(train: DaySet, params: Parameters, *, feature_set: str = "paper", iterations: int = 2,
               settings: TrainingSettings | None = None, validation: DaySet | None = None,
               forecast: ForecastModel | None = None, seed: int = 0, progress: bool = False,
               log: Callable[[str], None] = lambda message: None) -> DaggerResult:
    """DAgger (Ross et al., 2011) with the optimiser as the expert.

    Iteration 0 trains on the expert's own trajectories (the paper's data set).
    Each further iteration runs the current policy in closed loop on the training
    days, labels every visited state with :func:`label_visited_states`, adds those
    rows to the data set (the expert rows are kept) and retrains from scratch.

    Returns
    -------
    DaggerResult
        ``history`` holds, per iteration, the number of rows, the training time and,
        if ``validation`` days are given, the metrics there against the optimum.
    """
    settings = settings or TrainingSettings()
    dataset = label_days(train, params, feature_set=feature_set, forecast=forecast, seed=seed, progress=False)
    result = DaggerResult(policy=None, dataset=dataset)
    reference = None
    if validation is not None:
        reference = simulate_controller(reference_controller(params, validation), validation, params, seed=seed)
    for iteration in range(iterations + 1):
        if iteration > 0:
            rollout = simulate_controller(ImitationController(result.policy, forecast=forecast), train, params,
                                          seed=seed)
            visited = label_visited_states(train, rollout.indoor_temp_c[:, :-1], params, feature_set=feature_set,
                                           forecast=forecast, seed=seed, progress=progress)
            dataset = dataset.concat(visited)
        start = time.perf_counter()
        policy = _fit(dataset, settings)
        entry = {"iteration": iteration, "rows": len(dataset.table), "fit_time_s": time.perf_counter() - start}
        if validation is not None:
            run = simulate_controller(ImitationController(policy, forecast=forecast), validation, params, seed=seed)
            metrics: Metrics = compute_metrics(run, reference, params)
            entry.update({k: v for k, v in metrics.to_dict().items()
                          if k in ("hourly_power_mae_kw", "daily_cost_mape_pct", "objective_regret_pct",
                                   "discomfort_kh", "indoor_temp_std_c")})
        log(f"DAgger iteration {iteration}: " + ", ".join(
            f"{k} {v:.4g}" for k, v in entry.items() if k != "iteration"))
        result.history.append(entry)
        result.policies.append(policy)
        result.policy = policy
        result.dataset = dataset
    return result
