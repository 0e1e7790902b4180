"""DAgger: run the policy, label the states it visits with the optimum of the rest of the day, retrain."""

from __future__ import annotations

import logging
import dataclasses
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..control.imitation import ImitationController
from ..control.planning import reference_controller
from ..data import DaySet, episode_air_temps, episode_inputs
from ..evaluation.metrics import Metrics, compute_metrics
from ..evaluation.simulation import simulate_controller
from ..forecasts import ForecastModel
from ..errors import ConfigError
from ..optimize import DayOptimizer, needs_mip
from ..params import Parameters
from ..progress import progress_bar
from ..policy.features import needs_forecast
from .labelling import LabelledDataset, build_day_table, label_days, next_day_inputs
from .network import MLPPolicy, TrainingSettings, train_policy

_LOG = logging.getLogger(__name__)


def label_visited_states(days: DaySet, visited_state: np.ndarray, params: Parameters, *, feature_set: str = "paper",
                         forecast: ForecastModel | None = None, seed: int = 0, progress: bool = False
                         ) -> LabelledDataset:
    """Label each visited state (day d, step k, model state) with the optimal power from it.

    The label is the first step of the optimum of the rest of day d (steps k..N-1,
    real outdoor temperatures and prices, the parameters' horizon convention)
    starting from ``visited_state[d, k]``: what the expert would do there.

    Parameters
    ----------
    days : DaySet
    visited_state : numpy.ndarray, shape (days, steps, n) or (days, steps)
        Model state (or, for a one-node zone, indoor temperature) at the start of each
        step of a closed-loop run [°C].
    params : Parameters
    feature_set, forecast, seed
        As in :func:`hvacil.learning.labelling.label_days`.
    """
    if needs_mip(params):
        raise ConfigError(f"DAgger relabels every visited step with a MILP for an on/off unit "
                          f"({params.equipment.kind!r}): not supported; train on the optimum's days")
    days = list(days)
    model = params.model
    visited = np.asarray(visited_state, dtype=float)
    if visited.ndim == 2:
        visited = model.uniform_state(visited)
    steps = params.horizon.steps
    optimizers: dict[int, DayOptimizer] = {}
    labels = np.empty((len(days), steps))
    with progress_bar(total=len(days), desc="labelling visited states", unit="day", enabled=progress) as bar:
        for d, day in enumerate(days):
            outdoor, price = episode_inputs(day, params.horizon.hours, params.horizon.step_h)
            air = episode_air_temps(day, params.horizon.hours, params.horizon.step_h)
            ahead = next_day_inputs(days, d, params)  # the expert plans past midnight where the parameters do
            if ahead is not None:
                outdoor, price = np.concatenate([outdoor, ahead[0]]), np.concatenate([price, ahead[1]])
                air = np.concatenate([air, ahead[2]])
            for k in range(steps):
                length = outdoor.size - k
                if length not in optimizers:
                    optimizers[length] = DayOptimizer(params, formulation="lp", steps=length)
                plan = optimizers[length].solve(outdoor[k:], price[k:], visited[d, k], date=day.date, start_step=k,
                                                air_temp_c=air[k:])
                labels[d, k] = plan.power_kw[0]
            bar.update(1)
    table = build_day_table(days, feature_set, indoor_temp_c=model.indoor_temp_c(visited), power_kw=labels,
                            forecast=forecast, seed=seed, params=params, states=visited)
    return LabelledDataset(table, params, "lp", feature_set,
                           forecast.name if forecast is not None and needs_forecast(feature_set) else None)


@dataclass(frozen=True, slots=True)
class DaggerResult:
    """The final policy, the aggregated data set, and metrics after every iteration (0 = expert data only)."""

    policy: MLPPolicy
    dataset: LabelledDataset
    history: list[dict] = field(default_factory=list)
    policies: list[MLPPolicy] = field(default_factory=list)

    @property
    def best_iteration(self) -> int:
        """The round with the lowest validation regret (model selection on validation days, never test days);
        the last round when no validation days were given."""
        regrets = [h.get("objective_regret_pct") for h in self.history]
        if not regrets or any(r is None for r in regrets):
            return len(self.policies) - 1
        return int(np.argmin(regrets))

    @property
    def best_policy(self) -> MLPPolicy:
        return self.policies[self.best_iteration]


def run_dagger(train: DaySet, params: Parameters, *, feature_set: str = "paper", iterations: int = 2,
               settings: TrainingSettings | None = None, validation: DaySet | None = None,
               forecast: ForecastModel | None = None, seed: int = 0, progress: bool = False,
               log: Callable[[str], None] | None = None, warm_epochs: int | None = 50,
               cache_dir=None) -> DaggerResult:
    """DAgger (Ross et al., 2011) with the optimiser as the expert.

    Iteration 0 trains on the expert's own trajectories (the paper's data set).
    Each further iteration runs the current policy in closed loop on the training
    days, labels every visited state with :func:`label_visited_states`, adds those
    rows to the data set (the expert rows are kept) and retrains: from the previous
    round's network for ``warm_epochs`` epochs at a third of the peak learning rate,
    or from scratch with ``warm_epochs=None``.

    Returns
    -------
    DaggerResult
        ``history`` holds, per iteration, the number of rows, the training time and,
        if ``validation`` days are given, the metrics there against the optimum.
    """
    settings = settings or TrainingSettings()
    log = log or _LOG.info
    if needs_mip(params):
        raise ConfigError(f"DAgger relabels every visited step with a MILP for an on/off unit "
                          f"({params.equipment.kind!r}): not supported; train on the optimum's days")
    dataset = label_days(train, params, feature_set=feature_set, forecast=forecast, seed=seed, progress=False,
                         cache_dir=cache_dir)
    history: list[dict] = []
    policies: list[MLPPolicy] = []
    reference = None
    if validation is not None:
        reference = simulate_controller(reference_controller(params, validation), validation, params, seed=seed)
    for iteration in range(iterations + 1):
        if iteration > 0:
            # The network's own visits, unguarded: those are the states DAgger must label.
            learner = ImitationController(policies[-1], forecast=forecast, fallback="none")
            rollout = simulate_controller(learner, train, params, seed=seed)
            visited = label_visited_states(train, rollout.state[:, :-1], params, feature_set=feature_set,
                                           forecast=forecast, seed=seed, progress=progress)
            dataset = dataset.concat(visited)
        start = time.perf_counter()
        if iteration > 0 and warm_epochs:
            # Later rounds start from the previous network: a short, gentler cycle adapts it to the new rows.
            warm = dataclasses.replace(settings, max_epochs=warm_epochs, learning_rate=settings.learning_rate / 3)
            policy = train_policy(dataset, warm, warm_start=policies[-1])
        else:
            policy = train_policy(dataset, settings)
        entry = {"iteration": iteration, "rows": len(dataset.table), "fit_time_s": time.perf_counter() - start}
        if validation is not None:
            run = simulate_controller(ImitationController(policy, forecast=forecast), validation, params, seed=seed)
            metrics: Metrics = compute_metrics(run, reference, params)
            entry.update({k: v for k, v in metrics.to_dict().items()
                          if k in ("hourly_power_mae_kw", "daily_cost_mape_pct", "objective_regret_pct",
                                   "discomfort_kh", "indoor_temp_std_c")})
        log(f"DAgger iteration {iteration}: " + ", ".join(
            f"{k} {v:.4g}" for k, v in entry.items() if k != "iteration"))
        history.append(entry)
        policies.append(policy)
    return DaggerResult(policy=policies[-1], dataset=dataset, history=history, policies=policies)
