"""The paper's experiment end to end: label, train, evaluate every controller, and write the report."""

from __future__ import annotations

import dataclasses
import logging
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import pandas as pd

from .._lazy import require
from .._version import __version__
from ..control.base import Controller
from ..control.planning import reference_controller
from ..data import DaySet
from ..evaluation.metrics import BOPTEST_KPIS, Metrics, boptest_kpis, compute_metrics
from ..evaluation.report import (PAPER_RESULTS, format_alpha_table, format_extended_table, format_mape_notes,
                                 format_paper_table, plot_daily_errors, plot_forecast, plot_indoor_temperatures,
                                 plot_outdoor_temperatures, plot_prices)
from ..evaluation.simulation import ClosedLoopResult, simulate_controller
from ..files import write_atomic, write_json_atomic, write_text_atomic
from ..forecasts import ForecastModel, GaussianForecastError, make_forecasts
from ..learning.labelling import LabelledDataset, label_days
from ..learning.network import MLPPolicy, TrainingSettings, train_policy
from ..params import Parameters
from .alpha_sweep import AlphaSweepResult, run_alpha_sweep
from .controllers import DEFAULT_CONTROLLERS, build_controllers
from .scenario import Scenario

_LOG = logging.getLogger(__name__)
OPTIMUM = "optimum"


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Closed-loop runs of several controllers on the same days, and their metrics against the optimum."""

    results: dict[str, ClosedLoopResult]
    metrics: dict[str, Metrics]
    params: Parameters
    seed: int
    phase_times_s: dict[str, float] = field(default_factory=dict)

    def to_pandas(self) -> pd.DataFrame:
        """One row per controller, every metric as a column."""
        return pd.DataFrame([m.to_dict() for m in self.metrics.values()], index=pd.Index(list(self.metrics),
                                                                                         name="controller"))


class PhaseTimer:
    """Wall time of named phases, for the report."""

    def __init__(self, log: Callable[[str], None] | None = None) -> None:
        self.times: dict[str, float] = {}
        self._log = log or _LOG.info

    def run(self, name: str, function, *args, **kwargs):
        start = time.perf_counter()
        self._log(f"[{name}] ...")
        value = function(*args, **kwargs)
        self.times[name] = time.perf_counter() - start
        self._log(f"[{name}] done in {self.times[name]:.1f} s")
        return value


def evaluate_controllers(controllers: Mapping[str, Controller], days: DaySet, params: Parameters, *, seed: int = 0,
                         progress: bool = False) -> Evaluation:
    """Simulate each controller and the perfect-information optimum; compute every metric."""
    optimum = simulate_controller(reference_controller(params, days), days, params, seed=seed)
    results = {name: simulate_controller(c, days, params, seed=seed, progress=progress)
               for name, c in controllers.items()}
    results[OPTIMUM] = optimum
    metrics = {name: compute_metrics(r, optimum, params) for name, r in results.items()}
    return Evaluation(results, metrics, params, seed)


def paper_controllers(policy: MLPPolicy, params: Parameters, forecast: ForecastModel | None = None
                      ) -> dict[str, Controller]:
    """The paper's two methods: imitation learning and the forecast-based MILP.

    ``forecast`` is what the network sees if it was trained on forecast temperatures.
    """
    return build_controllers(DEFAULT_CONTROLLERS, params, policy, forecast)


@dataclass(frozen=True, slots=True)
class ReproduceResult:
    evaluation: Evaluation
    dataset: LabelledDataset
    policy: MLPPolicy
    alpha_sweep: AlphaSweepResult | None
    phase_times_s: dict[str, float]


def run_reproduce(train: DaySet, test: DaySet, params: Parameters, *, settings: TrainingSettings,
                  seed: int = 0, workers: int = 1, progress: bool = True,
                  log: Callable[[str], None] | None = None, alpha_days: DaySet | None = None) -> ReproduceResult:
    """The whole default scenario: alpha sweep, labelling, training, evaluation of every controller."""
    timer = PhaseTimer(log)
    sweep = timer.run("alpha sweep", run_alpha_sweep, alpha_days if alpha_days is not None else train.concat(test),
                      params)
    dataset = timer.run("labelling", label_days, train, params, workers=workers, progress=progress)
    policy = timer.run("training", train_policy, dataset, settings, progress)
    evaluation = timer.run("evaluation", evaluate_controllers, paper_controllers(policy, params), test, params,
                           seed=seed, progress=progress)
    evaluation = dataclasses.replace(evaluation, phase_times_s=timer.times)
    return ReproduceResult(evaluation, dataset, policy, sweep, timer.times)


def write_trajectories(path: Path, results: Mapping[str, ClosedLoopResult]) -> Path:
    """Every controller's closed-loop trajectory as one Parquet file, written atomically.

    One row per controller (named as in the tables), day and step; columns as in
    :meth:`ClosedLoopResult.to_pandas`.
    """
    require("pyarrow", f"writing {Path(path).name} (Parquet)")
    frame = pd.concat([r.to_pandas().assign(controller=name) for name, r in results.items()], ignore_index=True)
    return write_atomic(path, lambda tmp: frame.to_parquet(tmp, index=False))


def write_report(out: Path, evaluation: Evaluation, *, train: DaySet | None = None, test: DaySet | None = None,
                 alpha_sweep: AlphaSweepResult | None = None, policy: MLPPolicy | None = None,
                 extra: dict | None = None, floor_area_m2: float | None = None) -> list[Path]:
    """Write results.json, tables.md and the figures into ``out``; returns the paths written.

    results.json holds every method's metrics and, under ``kpis_boptest``, the same
    under BOPTEST's KPI names (per m² of ``floor_area_m2`` where BOPTEST divides by area).
    """
    out = Path(out)
    written: list[Path] = []
    methods = {name: m.to_dict() for name, m in evaluation.metrics.items()}
    payload = {
        "hvacil_version": __version__,
        "python": platform.python_version(),
        "params": evaluation.params.to_dict(),
        "seed": evaluation.seed,
        "test_days": {"n": len(next(iter(evaluation.results.values())).dates),
                      "first": str(next(iter(evaluation.results.values())).dates[0]),
                      "last": str(next(iter(evaluation.results.values())).dates[-1])},
        "methods": methods,
        "kpis_boptest": {name: boptest_kpis(m, floor_area_m2) for name, m in evaluation.metrics.items()},
        "kpi_definitions": BOPTEST_KPIS,
        "paper": PAPER_RESULTS,
        "phase_wall_time_s": evaluation.phase_times_s,
    }
    if policy is not None:
        payload["training"] = {k: v for k, v in policy.history_.items() if k not in ("train_loss", "val_loss")}
    if alpha_sweep is not None:
        payload["alpha_sweep"] = alpha_sweep.to_pandas().to_dict(orient="records")
    if extra:
        payload.update(extra)
    written.append(write_json_atomic(out / "results.json", payload))
    written.append(write_trajectories(out / "trajectories.parquet", evaluation.results))
    sections = ["# hvacil results", "",
                f"{payload['test_days']['n']} test days, {payload['test_days']['first']} to "
                f"{payload['test_days']['last']}; forecast seed {evaluation.seed}.", "",
                "## The paper's comparison", "", format_paper_table(evaluation.metrics), "",
                format_mape_notes(evaluation.metrics, evaluation.params), "", "## Totals and regret", "",
                format_extended_table(evaluation.metrics), ""]
    if alpha_sweep is not None:
        sections += ["## " + format_alpha_table(alpha_sweep.to_pandas(), alpha_sweep.n_days, evaluation.params), ""]
    if evaluation.phase_times_s:
        sections += ["## Wall time per phase", "", "| phase | s |", "|---|---:|"]
        sections += [f"| {k} | {v:.1f} |" for k, v in evaluation.phase_times_s.items()] + [""]
    written.append(write_text_atomic(out / "tables.md", "\n".join(sections)))
    figures = out / "figures"
    shown = {k: v for k, v in evaluation.results.items() if k != OPTIMUM}
    written += plot_daily_errors(shown, evaluation.results[OPTIMUM], figures)
    written.append(plot_indoor_temperatures(evaluation.results, evaluation.params, figures / "indoor_temperatures.png"))
    if train is not None and test is not None:
        written.append(plot_outdoor_temperatures(train, test, figures / "outdoor_temperatures.png"))
        written.append(plot_prices(train, test, figures / "prices.png"))
    if test is not None:
        made = make_forecasts(GaussianForecastError(), test.outdoor_temp_c, evaluation.seed)
        written.append(plot_forecast(test, made, figures / "forecast_temperatures.png"))
    return written


@dataclass(frozen=True, slots=True)
class ScenarioOutcome:
    """One scenario of the comparison: its evaluation, the DAgger history, the safety layer's count, timings."""

    scenario: Scenario
    evaluation: Evaluation
    dagger_history: list[dict]
    dagger_best_iteration: int
    safety_acted: int
    safety_steps: int
    optimum_equals_greedy_share: float
    wall_time_s: float
    extra: dict = field(default_factory=dict)
