"""The extended comparison: every controller in every scenario, against the perfect-information optimum."""

from __future__ import annotations

import logging
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .._version import __version__
from ..control.base import Controller
from ..control.plugins import PluginSpec, plugin_spec
from ..data import DaySet
from ..data.augment import ROBUST_AUGMENT, augment_days
from ..evaluation.metrics import BOPTEST_KPIS, boptest_kpis, regret_pct
from ..objective import compute_objective
from ..evaluation.report import pyplot, save_figure
from ..errors import ConfigError
from ..files import write_json_atomic, write_text_atomic
from ..forecasts import AR1_LEVELS, BOPTEST_LEVELS
from ..learning.dagger import run_dagger
from ..learning.labelling import label_days
from ..learning.network import TrainingSettings, train_policy
from .controllers import build_controller, build_controllers, dry_run
from .heat_pumps import run_equipment_scenario
from .reproduce import ScenarioOutcome, evaluate_controllers
from .scenario import Scenario

IMITATION_PAPER = "imitation (paper inputs)"
IMITATION_DAGGER = "imitation (+prices, DAgger)"
IMITATION_SAFE = "imitation (+prices, DAgger) + safety"
IMITATION_PHYSICS = "imitation (physics, augmented)"
IMITATION_PHYSICS_PRICES = "imitation (physics+prices, augmented+noise)"
IMITATION_PHYSICS_SCHEDULE = "imitation (physics+schedule, augmented+noise)"
#: Where the unit also cools, the richest variant again, behind the comfort projection (both ways): the summer's
#: optimum rides Tmax, where a network's small errors are discomfort.
IMITATION_PHYSICS_PRICES_SAFE = f"{IMITATION_PHYSICS_PRICES} + safety"
#: The augmentation of the physics variant's training days (see :mod:`hvacil.data.augment`).
PHYSICS_AUGMENT = ("cold", "prices")
#: The variant that holds up on real-time-like prices: the next six hours' prices as inputs, noisy price days too.
PHYSICS_PRICES_AUGMENT = ROBUST_AUGMENT
#: Training settings of the comparison: the reproduction's (one-cycle, 200 epochs, one thread).
COMPARE_SETTINGS = TrainingSettings()

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class CompareResult:
    outcomes: list[ScenarioOutcome] = field(default_factory=list)

    def to_pandas(self):
        """Objective regret [%], one row per controller, one column per scenario."""
        import pandas as pd

        return pd.DataFrame({o.scenario.name: {n: m.objective_regret_pct for n, m in o.evaluation.metrics.items()}
                             for o in self.outcomes})


#: The comparison's controllers that need no training, as roster specs, and the names its tables give them.
BASELINES = {"forecast-milp:gaussian": "forecast-based MILP (gaussian)",
             "forecast-milp:ar1-daily-high": "forecast-based MILP (ar1-daily-high)",
             "forecast-milp:boptest-high": "forecast-based MILP (boptest-high)",
             "mpc:perfect": "MPC (perfect forecast)",
             **{f"mpc:{m.name}": f"MPC ({m.name})" for levels in (AR1_LEVELS, BOPTEST_LEVELS) for m in levels.values()},
             "mpc:gaussian": "MPC (gaussian)", "thermostat": "thermostat (hysteresis)", "greedy": "greedy one-step"}


#: What trains more controllers for a scenario: ``(scenario, raw training days, validation days, log)`` -> name ->
#: (controller, summary for results.json); :func:`hvacil.rl.compare_agents` with its options bound.
AgentTrainer = Callable[[Scenario, DaySet, DaySet, Callable[[str], None]], Mapping[str, tuple[Controller, dict]]]


#: Meteorological seasons by month.
SEASON_MONTHS = {"winter (Dec-Feb)": (12, 1, 2), "spring (Mar-May)": (3, 4, 5), "summer (Jun-Aug)": (6, 7, 8),
                 "autumn (Sep-Nov)": (9, 10, 11)}


def season_regrets(evaluation, params) -> dict[str, dict[str, float]]:
    """Objective regret [%] of every controller over the test days of each meteorological season (its days'
    objectives against the optimum's on the same days; in continuous operation both run the whole period as one
    chain): season -> controller -> regret."""
    optimum = evaluation.results["optimum"]
    months = np.array([d.month for d in optimum.dates])
    per_day = {}
    for name, r in evaluation.results.items():
        per_day[name] = np.asarray(compute_objective(r.power_kw, r.price_cents_per_kwh, r.indoor_temp_c, params,
                                                     r.starts if r.starts is not None else 0.0,
                                                     dates=r.dates).objective_cents)
    out = {}
    for season, chosen in SEASON_MONTHS.items():
        mask = np.isin(months, chosen)
        if mask.any():
            best = float(per_day["optimum"][mask].sum())
            out[season] = {name: regret_pct(float(v[mask].sum()), best) for name, v in per_day.items()
                           if name != "optimum"}
    return out


def format_season_table(o: ScenarioOutcome) -> list[str]:
    """Regret per season (rows: controllers, columns: seasons), where the scenario runs the whole year."""
    seasons = o.extra.get("seasons")
    if not seasons:
        return []
    names = list(next(iter(seasons.values())))
    lines = ["| controller | " + " | ".join(f"{s} [%]" for s in seasons) + " |",
             "|---|" + "---:|" * len(seasons)]
    lines += [f"| {n} | " + " | ".join(_pct(seasons[s][n]) for s in seasons) + " |" for n in names]
    return ["Regret per season of the test days:", "", *lines, ""]


def format_agent_notes(o: ScenarioOutcome) -> list[str]:
    """One line per trained agent: its budget, training time, seed and the checkpoint chosen on validation days."""
    lines = []
    for name, a in o.extra.get("agents", {}).items():
        chosen = next(c for c in a["curve"] if c["steps"] == a["chosen_checkpoint_steps"])
        lines.append(f"{name}: seed {a['seed']}, {a['environment_steps']:,} environment steps on the training days "
                     f"in {a['train_wall_time_s']:.0f} s of training (one thread), inputs {a['features']}; the "
                     f"checkpoint at {a['chosen_checkpoint_steps']:,} steps chosen on the validation days (regret "
                     f"there {_pct(chosen['validation_regret_pct'])} %).")
    return lines


def richest_features(params) -> str:
    """The inputs of compare's richest imitation variant: ``physics+prices``, or where the band follows a schedule
    ``physics+schedule`` (the variant also sees it)."""
    return "physics+schedule" if params.comfort.scheduled else "physics+prices"


def build_baselines(params) -> dict[str, Controller]:
    """Controllers that need no training: forecast-based MILP, MPC at every forecast level, rules."""
    return build_controllers(list(BASELINES), params, names=BASELINES)


def run_scenario(scenario: Scenario, train: DaySet, test: DaySet, validation: DaySet, *,
                 settings: TrainingSettings, dagger_iterations: int, seed: int, progress: bool,
                 log: Callable[[str], None], user_controllers: Sequence[str | PluginSpec] = (),
                 dagger_warm_epochs: int = 50, cache_dir=None, labelling_workers: int = 1,
                 decision_time_limit_s: float | None = None, agents: AgentTrainer | None = None,
                 seasonal: bool = False) -> ScenarioOutcome:
    """Train the imitation variants for one scenario and evaluate every controller on its test days.

    ``user_controllers`` are specs for :func:`hvacil.control.plugins.load_controller_factory`
    (or :class:`~hvacil.control.plugins.PluginSpec` s with the options for the factory);
    the controllers their factories make with the scenario's parameters are evaluated
    beside hvacil's own. ``agents``, if given, trains more controllers (deep-RL agents,
    :func:`hvacil.rl.compare_agents`): ``agents(scenario, train, validation, log)`` with the
    raw training days and the scenario's validation days returns name -> (controller,
    summary); each summary goes to results.json. ``seasonal``: the days given are the packaged heating-season
    ones, so a scenario of another season (``season = "summer"``) runs on its own packaged days instead.
    """
    if seasonal:
        train, test, validation = scenario.season_days(train, test, validation)
    if scenario.equipment_study:
        if user_controllers or agents is not None:
            what = "--controller" if user_controllers else "--drl"
            raise ConfigError(f"[{scenario.name}]: {what} is supported on ideal-heater scenarios only")
        return run_equipment_scenario(scenario, train, test, validation, settings=settings,
                                      dagger_iterations=dagger_iterations, seed=seed, progress=progress, log=log,
                                      dagger_warm_epochs=dagger_warm_epochs, cache_dir=cache_dir,
                                      labelling_workers=labelling_workers)
    start = time.perf_counter()
    params = scenario.params
    raw_train = train
    train, test, validation = scenario.select_training(train), scenario.select(test), scenario.select(validation)
    paper_policy = train_policy(label_days(train, params, progress=False, cache_dir=cache_dir, **scenario.labelling),
                                settings)
    dagger = run_dagger(train, params, feature_set="prices", iterations=dagger_iterations, settings=settings,
                        validation=validation, seed=seed, progress=progress, log=log,
                        warm_epochs=dagger_warm_epochs or None, cache_dir=cache_dir)
    physics_policy = train_policy(label_days(augment_days(train, PHYSICS_AUGMENT), params, progress=False,
                                             **scenario.labelling,
                                             feature_set="physics", cache_dir=cache_dir), settings)
    richest = richest_features(params)
    physics_prices_policy = train_policy(label_days(augment_days(train, PHYSICS_PRICES_AUGMENT), params, progress=False,
                                                    **scenario.labelling,
                                                    feature_set=richest, cache_dir=cache_dir), settings)
    # Model selection on the validation days, never on the test days.
    best = dagger.best_iteration
    controllers: dict[str, Controller] = {}
    for spec, policy, name in (("imitation", paper_policy, IMITATION_PAPER),
                               ("imitation", dagger.policies[best], IMITATION_DAGGER),
                               ("imitation+safety", dagger.policies[best], IMITATION_SAFE),
                               ("imitation", physics_policy, IMITATION_PHYSICS),
                               ("imitation", physics_prices_policy,
                                IMITATION_PHYSICS_SCHEDULE if params.comfort.scheduled else IMITATION_PHYSICS_PRICES)):
        controllers[name] = build_controller(spec, params, policy, name=name)
    if params.equipment.cools:
        safe = (f"{IMITATION_PHYSICS_SCHEDULE} + safety" if params.comfort.scheduled
                else IMITATION_PHYSICS_PRICES_SAFE)
        controllers[safe] = build_controller("imitation+safety", params, physics_prices_policy, name=safe)
    controllers.update(build_baselines(params))
    for spec, options in map(plugin_spec, user_controllers):
        controller = build_controller(spec, params, decision_time_limit_s=decision_time_limit_s, options=options)
        if controller.name in controllers or controller.name == "optimum":
            raise ConfigError(f"controller {spec!r}: its name {controller.name!r} is taken by a built-in controller")
        controllers[controller.name] = controller
    extra = {}
    if agents is not None:
        trained = agents(scenario, raw_train, validation, log)
        for name, (controller, _) in trained.items():
            if name in controllers:
                raise ConfigError(f"[{scenario.name}]: the agent's name {name!r} is taken")
            controllers[name] = controller
        extra["agents"] = {name: summary for name, (_, summary) in trained.items()}
    evaluation = evaluate_controllers(controllers, test, params, seed=seed, progress=progress)
    if scenario.season == "year":
        extra["seasons"] = season_regrets(evaluation, params)
    greedy = evaluation.results["greedy one-step"].power_kw
    optimum = evaluation.results["optimum"].power_kw
    share = float(np.mean(np.abs(greedy - optimum) < 1e-6))
    wall = time.perf_counter() - start
    log(f"[{scenario.name}] done in {wall:.0f} s")
    acted = evaluation.results[IMITATION_SAFE].info["safety_acted"]
    return ScenarioOutcome(scenario, evaluation, dagger.history, best, int(np.nansum(acted)), int(acted.size), share,
                           wall, extra=extra)


def run_compare(scenarios: Sequence[Scenario], train: DaySet, test: DaySet, validation: DaySet, *,
                settings: TrainingSettings = COMPARE_SETTINGS, dagger_iterations: int = 2, seed: int = 0,
                progress: bool = True, log: Callable[[str], None] | None = None,
                user_controllers: Sequence[str | PluginSpec] = (),
                workers: int = 1, dagger_warm_epochs: int = 50, cache_dir=None,
                decision_time_limit_s: float | None = None, agents: AgentTrainer | None = None,
                seasonal: bool = False) -> CompareResult:
    """Every controller × scenario. ``validation`` days choose the DAgger iteration.

    ``cache_dir`` keeps the expert data sets by content hash (see
    :func:`hvacil.learning.labelling.label_days`). ``workers`` > 1 runs scenarios in
    that many processes; every scenario is computed
    the same way in any process (one torch thread, its own seeds), so the tables do not
    depend on the number of workers.
    """
    log = log or _LOG.info
    for scenario in scenarios:  # a user's controller that cannot decide says so before any training
        if user_controllers and not scenario.equipment_study:
            first = scenario.select(test)
            for spec, options in map(plugin_spec, user_controllers):
                dry_run(build_controller(spec, scenario.params, decision_time_limit_s=decision_time_limit_s,
                                         options=options),
                        first[0] if len(first) else test[0], scenario.params)
    kwargs = dict(settings=settings, dagger_iterations=dagger_iterations, seed=seed,
                  user_controllers=tuple(map(plugin_spec, user_controllers)), dagger_warm_epochs=dagger_warm_epochs,
                  cache_dir=cache_dir, decision_time_limit_s=decision_time_limit_s, agents=agents, seasonal=seasonal)
    if workers <= 1 or len(scenarios) <= 1:
        outcomes = []
        for scenario in scenarios:  # one scenario at a time: its labelling may use the workers (Dask)
            log(f"[{scenario.name}] {scenario.description}")
            outcomes.append(run_scenario(scenario, train, test, validation, progress=progress, log=log,
                                         labelling_workers=workers, **kwargs))
        return CompareResult(outcomes)
    log(f"{len(scenarios)} scenarios on {min(workers, len(scenarios))} processes")
    with ProcessPoolExecutor(max_workers=min(workers, len(scenarios))) as pool:
        futures = [pool.submit(run_scenario, scenario, train, test, validation, progress=False, log=_quiet,
                               **kwargs) for scenario in scenarios]
        outcomes = []
        for future in futures:
            outcome = future.result()
            log(f"[{outcome.scenario.name}] done in {outcome.wall_time_s:.0f} s")
            outcomes.append(outcome)
    return CompareResult(outcomes)


def _quiet(message: str) -> None:
    """The log of a worker process: messages come back with the results instead."""


def _pct(value: float) -> str:
    # Round first so that solver round-off (-1e-14 %) does not print as "-0.00".
    return f"{round(value, 2) + 0.0:.2f}"


def format_equipment_table(o: ScenarioOutcome) -> str:
    """A heat-pump scenario: regret, comfort, starts and the decision time of every controller."""
    lines = [f"### {o.scenario.name}", "", o.scenario.description, "",
             f"{o.extra.get('train_days', '?')} training and {o.extra.get('test_days', '?')} test days; labelling "
             f"took {o.extra.get('labelling_s', float('nan')):.0f} s.", "",
             "| controller | power MAE [kW] | indoor °C min-max | discomfort [K·h] | cost [c] | starts | "
             "commands changed by the plant | decision [µs/step] | regret [%] |",
             "|---|---:|---|---:|---:|---:|---:|---:|---:|"]
    for name, m in o.evaluation.metrics.items():
        starts = "—" if m.starts != m.starts else f"{m.starts:.0f}"
        lines.append(f"| {name} | {m.hourly_power_mae_kw:.4f} | {m.indoor_temp_min_c:.1f}-{m.indoor_temp_max_c:.1f} "
                     f"| {m.discomfort_kh:.1f} | {m.cost_cents:.0f} | {starts} | {m.clipped_steps} | "
                     f"{m.decision_time_us:,.0f} | {_pct(m.objective_regret_pct)} |")
    for name, r in o.evaluation.results.items():
        if "mpc_time_limit" in r.info:
            hit = int(np.nansum(r.info["mpc_time_limit"]))
            solve_ms = r.info["mpc_solve_ms"]
            lines += ["", f"{name}: {hit} of {solve_ms.size} decisions stopped at the time limit "
                          f"({o.scenario.mpc_time_limit_s} s; the incumbent was applied); median solve "
                          f"{np.nanmedian(solve_ms):.0f} ms, max {np.nanmax(solve_ms):.0f} ms."]
    if o.dagger_history:
        lines += ["", "| DAgger iteration | rows | validation power MAE [kW] | validation regret [%] |",
                  "|---:|---:|---:|---:|"]
        lines += [f"| {h['iteration']} | {h['rows']} | {h['hourly_power_mae_kw']:.4f} | "
                  f"{_pct(h['objective_regret_pct'])} |" for h in o.dagger_history]
    return "\n".join(lines)


def format_compare_table(result: CompareResult) -> str:
    """One Markdown table per scenario: the paper's metrics plus discomfort and regret."""
    blocks = []
    for o in result.outcomes:
        if o.scenario.equipment_study:
            blocks.append(format_equipment_table(o))
            continue
        # where the controllers saw a Kalman filter's estimate: its error per node beside the regret
        nodes = next((list(m.estimation_rmse_k) for m in o.evaluation.metrics.values() if m.estimation_rmse_k), [])
        lines = [f"### {o.scenario.name}", "", o.scenario.description, "",
                 "| controller | power MAE [kW] | power MAPE [%] | cost MAE [c] | cost MAPE [%] | indoor °C min-max | "
                 "σ [K] | discomfort [K·h] | cost [c] | regret [%] |" + "".join(f" estimate RMSE {n} [K] |"
                                                                                for n in nodes),
                 "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|" + "---:|" * len(nodes)]
        for name, m in o.evaluation.metrics.items():
            rmse = m.estimation_rmse_k or {}
            lines.append(f"| {name} | {m.hourly_power_mae_kw:.4f} | {m.hourly_power_mape_pct:.2f} | "
                         f"{m.daily_cost_mae_cents:.2f} | {m.daily_cost_mape_pct:.2f} | "
                         f"{m.indoor_temp_min_c:.1f}-{m.indoor_temp_max_c:.1f} | {m.indoor_temp_std_c:.2f} | "
                         f"{m.discomfort_kh:.1f} | {m.cost_cents:.0f} | {_pct(m.objective_regret_pct)} |"
                         + "".join(f" {rmse[n]:.3f} |" if n in rmse else " — |" for n in nodes))
        share = 100 * o.safety_acted / max(o.safety_steps, 1)
        lines += ["", f"Safety layer acted (moved power by > 1 W) in {o.safety_acted} of {o.safety_steps} hours "
                      f"({share:.1f} %). "
                      f"The optimum's power equals the greedy rule's in {100 * o.optimum_equals_greedy_share:.1f} % "
                      f"of hours. DAgger iteration used: {o.dagger_best_iteration} (best validation regret).", ""]
        notes = format_agent_notes(o)
        lines += [*notes, ""] if notes else []
        lines += format_season_table(o)
        lines += ["| DAgger iteration | rows | validation power MAE [kW] | validation regret [%] |",
                  "|---:|---:|---:|---:|"]
        lines += [f"| {h['iteration']} | {h['rows']} | {h['hourly_power_mae_kw']:.4f} | "
                  f"{_pct(h['objective_regret_pct'])} |" for h in o.dagger_history]
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def format_regret_matrix(result: CompareResult) -> str:
    """Objective regret [%], controllers as rows, scenarios as columns."""
    names = list(dict.fromkeys(n for o in result.outcomes for n in o.evaluation.metrics))
    head = "| controller | " + " | ".join(o.scenario.name for o in result.outcomes) + " |"
    lines = [head, "|---|" + "---:|" * len(result.outcomes)]
    for name in names:
        cells = [_pct(o.evaluation.metrics[name].objective_regret_pct) if name in o.evaluation.metrics else "—"
                 for o in result.outcomes]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_compare(out: Path, result: CompareResult, floor_area_m2: float | None = None,
                  inputs: dict | None = None) -> list[Path]:
    """results.json (with BOPTEST-named KPIs, see :func:`~hvacil.evaluation.metrics.boptest_kpis`), tables.md and
    figures/regret.png of a comparison."""
    out = Path(out)
    payload = {"hvacil_version": __version__, "kpi_definitions": BOPTEST_KPIS, "scenarios": {}}
    if inputs is not None:
        payload["inputs"] = inputs  # what the run read (files and their sha256), period, seed, threads
    for o in result.outcomes:
        payload["scenarios"][o.scenario.name] = {
            "description": o.scenario.description,
            "params": o.scenario.params.to_dict(),
            "tariff": o.scenario.params.tariff.describe(),
            "methods": {name: m.to_dict() for name, m in o.evaluation.metrics.items()},
            "kpis_boptest": {name: boptest_kpis(m, floor_area_m2) for name, m in o.evaluation.metrics.items()},
            "dagger": {"history": o.dagger_history, "chosen_iteration": o.dagger_best_iteration},
            "safety": {"acted_hours": o.safety_acted, "hours": o.safety_steps},
            "optimum_equals_greedy_share": o.optimum_equals_greedy_share,
            "wall_time_s": o.wall_time_s,
            **({"run": o.extra} if o.extra else {}),
        }
    written = [write_json_atomic(out / "results.json", payload)]
    text = "# hvacil compare\n\n## Objective regret [%] against the optimum\n\n" + format_regret_matrix(result)
    text += "\n\n## Per scenario\n\n" + format_compare_table(result) + "\n"
    written.append(write_text_atomic(out / "tables.md", text))
    written.append(plot_regret(result, out / "figures" / "regret.png"))
    for o in result.outcomes:
        if o.scenario.params.equipment.cools:
            slug = "".join(ch if ch.isalnum() else "_" for ch in o.scenario.name)
            written.append(plot_hottest_day(o, out / "figures" / f"{slug}_hottest_day.png"))
    return written


def plot_hottest_day(o: ScenarioOutcome, path: Path) -> Path:
    """The test day on which the optimum cools most: indoor temperature, power and price of the optimum, greedy
    and the best imitation variant, hour by hour (a pre-cooled afternoon shows as cooling ahead of the peak)."""
    plt = pyplot()
    results = o.evaluation.results
    optimum = results["optimum"]
    day = int(np.argmax(np.clip(-optimum.power_kw, 0.0, None).sum(axis=1)))
    imitation = min((n for n in o.evaluation.metrics if n.startswith("imitation")),
                    key=lambda n: o.evaluation.metrics[n].objective_regret_pct)
    fig, (top, middle, bottom) = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    steps = np.arange(optimum.power_kw.shape[1]) * optimum.step_h
    band = o.scenario.params.comfort
    for name in ("optimum", "greedy one-step", imitation):
        r = results[name]
        top.plot(np.append(steps, steps[-1] + r.step_h), r.indoor_temp_c[day], label=name)
        middle.step(steps, r.power_kw[day], where="post", label=name)
    ends = np.append(steps, steps[-1] + optimum.step_h)
    sol_air = optimum.air_temp_c is not None  # sun and people folded in: the zone's outdoor is the sol-air one
    top.plot(ends, np.append(optimum.outdoor_temp_c[day], optimum.outdoor_temp_c[day][-1]), "k:",
             label="outdoor (sol-air)" if sol_air else "outdoor")
    if sol_air:
        top.plot(ends, np.append(optimum.air_temp_c[day], optimum.air_temp_c[day][-1]), ":", color="grey",
                 label="outdoor air")
    lower, upper = band.bounds(optimum.dates[day], steps.size, optimum.step_h)  # the band at T[0..N]
    top.step(ends, upper, where="post", color="grey", lw=0.8)
    top.step(ends, lower, where="post", color="grey", lw=0.8)
    top.set_ylabel("°C")
    top.set_title(f"{o.scenario.name}: {optimum.dates[day]}, the test day the optimum cools most", fontsize=9)
    top.legend(fontsize=7)
    middle.axhline(0.0, color="grey", lw=0.8)
    middle.set_ylabel("power [kW] (< 0 cools)")
    bottom.step(steps, optimum.price_cents_per_kwh[day], where="post", color="k")
    bottom.set_ylabel("price [cents/kWh]")
    bottom.set_xlabel("hour (EST)")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_regret(result: CompareResult, path: Path) -> Path:
    """Objective regret per controller, one panel per scenario (log scale)."""
    plt = pyplot()
    names = [n for n in dict.fromkeys(n for o in result.outcomes for n in o.evaluation.metrics) if n != "optimum"]
    fig, axes = plt.subplots(1, len(result.outcomes), figsize=(3.2 * len(result.outcomes), 4.8), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, o in zip(axes, result.outcomes):
        # A controller a scenario did not run is drawn at zero length; a regret < 0.001 % at 0.001.
        values = [max(o.evaluation.metrics[n].objective_regret_pct, 1e-3) if n in o.evaluation.metrics else 0.0
                  for n in names]
        ax.barh(range(len(names)), values)
        ax.set_xscale("log")
        ax.set_title(o.scenario.name, fontsize=9)
        ax.set_xlabel("regret [%], log (< 0.001 drawn at 0.001)", fontsize=8)
    axes[0].set_yticks(range(len(names)), names, fontsize=8)
    return save_figure(fig, path)
