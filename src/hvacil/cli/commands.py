"""The ``hvacil`` subcommands, each a thin function from parsed arguments to the library's calls and a printout."""

from __future__ import annotations

import argparse
import dataclasses
import functools
import datetime as dt
import json
import logging
import re
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .._lazy import require
from ..data import (HOURS_PER_DAY, DaySet, build_days, join_days, load_default_test_days, load_default_train_days,
                    load_default_validation_days, load_packaged_days, load_split, packaged_coverage, read_price_csv,
                    read_temperature_file, read_zone_log)
from ..data.augment import augment_days
from ..data.checks import check_heating_climate, count_negative_last_prices, report_days
from ..control.plugins import load_controller_factory
from ..equipment import IdealHeater
from ..errors import ConfigError, DataError, ModelMismatchError
from ..evaluation.metrics import out_of_range_reports
from ..evaluation.report import format_alpha_table, format_extended_table, format_mape_notes, format_paper_table
from ..experiments.alpha_sweep import run_alpha_sweep
from ..experiments.compare import format_compare_table, format_regret_matrix, run_compare, write_compare
from ..experiments.controllers import build_controllers, needs_policy, user_specs
from ..experiments.provenance import run_inputs
from ..experiments.reproduce import evaluate_controllers, run_reproduce, write_report
from ..experiments.scenario import packaged_scenarios, read_scenario
from ..experiments.stress import DEFAULT_VARIANTS
from ..export import check_onnx_export, export_policy
from ..files import refuse_overwriting_inputs, replaced_folder, write_json_atomic, write_text_atomic
from ..fitting import fit_zone
from ..forecasts import forecast_model
from ..learning.labelling import label_days, read_labelled_dataset
from ..learning.network import TrainingSettings, load_policy, train_policy
from ..optimize import DayOptimizer
from ..policy.features import needs_forecast
from ..data.gains import apply_site
from ..data.tariffs import check_price_level
from ..estimation import measurement_from_fit
from ..params import PAPER, Parameters, read_parameters, to_toml

DEFAULT_OUT = "hvacil-output"
#: What fit-zone writes beside its --out TOML: the fit's report and figure (``<stem>_fit.json``, ``_fit.png``).
FIT_ZONE_BESIDE = ("_fit.json", "_fit.png")


def policy_file_name(label: str) -> str:
    """The file a trained variant is saved as in a stress folder."""
    return f"policy-{re.sub(r'[^A-Za-z0-9+.]+', '-', label)}.npz"


#: The policies hvacil stress saves beside its tables when it trains them.
STRESS_POLICY_FILES = tuple(policy_file_name(label) for label in DEFAULT_VARIANTS)

def _params(args: argparse.Namespace) -> Parameters:
    return read_parameters(args.params) if args.params else PAPER


def _excluded_months(args: argparse.Namespace, params: Parameters | None = None) -> tuple[int, ...]:
    """Months left out: the complement of ``--months``; by default June-August (the paper's heating months), none
    where the parameters' unit can cool (the whole year)."""
    months = getattr(args, "months", None)
    if months is None:
        return () if params is not None and params.equipment.cools else (6, 7, 8)
    return tuple(m for m in range(1, 13) if m not in months)


def _user_days(args: argparse.Namespace, start=None, end=None, exclude_months=None,
               params: Parameters | None = None) -> DaySet | None:
    if args.temperature is None and args.prices is None:
        if args.city is not None or args.price_year is not None or args.price_year_offset is not None:
            raise DataError("--city, --price-year and --price-year-offset need --temperature and --prices")
        return None
    if args.temperature is None or args.prices is None:
        raise DataError("give both --temperature FILE and --prices FILE (or neither, for the packaged data)")
    exclude = _excluded_months(args, params) if exclude_months is None else exclude_months
    policy = "drop" if args.drop_incomplete else "raise"
    check = not args.skip_plausibility_checks
    temperature = read_temperature_file(args.temperature, args.city, on_incomplete=policy, check_units=check)
    prices = read_price_csv(args.prices, on_incomplete=policy, check_units=check)
    days = build_days(temperature, prices, price_year=args.price_year, price_year_offset=args.price_year_offset,
                      start=start, end=end, exclude_months=exclude, on_incomplete=policy)
    report_days(days)
    if not len(days):
        left = days.report.month_filtered_days
        raise DataError(f"{args.temperature}: no complete day in the selected period"
                        + (f" ({len(left)} day(s) left out by the month filter: --months all keeps them)"
                           if left else "")
                        + ("" if args.price_year is not None or args.price_year_offset is not None else
                           "; days pair with prices of the same date unless --price-year or --price-year-offset "
                           "says otherwise"))
    if params is not None:
        count_negative_last_prices(days, params)
        if check and not params.equipment.cools:  # a unit that cools has something to do in any climate
            check_heating_climate(days, params, str(args.temperature))
    return days


def _household(days: DaySet, params: Parameters, args: argparse.Namespace) -> DaySet:
    """The days as the site sees them: the prices the household pays (the parameters' tariff, after its level
    check), then its sun and people (:func:`hvacil.data.gains.apply_site`)."""
    site = apply_site(days, params)
    if not params.tariff.is_file_prices and not getattr(args, "skip_plausibility_checks", False):
        check_price_level(days, params.tariff, str(getattr(args, "prices", None) or "the packaged prices"), site)
    return site


def _packaged_days(args: argparse.Namespace, default: Callable[[], DaySet], params: Parameters | None = None
                   ) -> DaySet:
    """The packaged days a command runs on: ``default()`` unless --start, --end or --months choose a period (the
    whole year by default where the parameters' unit can cool)."""
    if args.start is None and args.end is None and args.months is None:
        return default()
    return _packaged_period(args.start, args.end, _excluded_months(args, params))


def _packaged_period(start, end, exclude_months=(6, 7, 8)) -> DaySet:
    days = load_packaged_days(start, end, exclude_months=exclude_months)
    report_days(days, packaged=True)
    if not len(days):
        left = days.report.month_filtered_days
        raise DataError(f"no packaged day between {start} and {end}"
                        + (f" ({len(left)} left out by the month filter: --months all keeps them)" if left else "")
                        + f"; the packaged data hold the full EST days {packaged_coverage()}")
    return days


#: ``hvacil equipment``'s outdoor temperatures by default: the heating test points of EN 14511/14825 and summer days.
EQUIPMENT_OUTDOOR_C = (-15.0, -7.0, 2.0, 7.0, 12.0, 25.0, 30.0, 35.0, 40.0)


def cmd_equipment(args: argparse.Namespace) -> int:
    params = _params(args)
    unit, model = params.equipment, params.model
    outdoor = np.array(args.outdoor, dtype=float)
    limits = unit.limits(model, outdoor)
    eer, cmax = unit.cooling_limits(model, outdoor)
    rows = [{"outdoor_temp_c": float(t), "cop": float(c), "max_heat_kw": float(c * p), "max_power_kw": float(p),
             **({"eer": float(e), "max_cooling_kw": float(e * m), "max_cooling_power_kw": float(m)}
                if unit.cools else {})}
            for t, c, p, e, m in zip(outdoor, limits.heat_per_kw, limits.max_power_kw, eer, cmax)]
    if args.format == "json":
        print(json.dumps({"equipment": unit.to_dict(), "rows": rows}, indent=2))
        return 0
    print(f"equipment: {', '.join(f'{k} = {v!r}' for k, v in unit.to_dict().items())}")
    head = "| outdoor [°C] | COP | most heat [kW] | at power [kW] |"
    rule = "|---:|---:|---:|---:|"
    if unit.cools:
        head += " EER | most heat removed [kW] | at power [kW] |"
        rule += "---:|---:|---:|"
    print(head)
    print(rule)
    for r in rows:
        line = f"| {r['outdoor_temp_c']:g} | {r['cop']:.2f} | {r['max_heat_kw']:.2f} | {r['max_power_kw']:.2f} |"
        if unit.cools:
            line += f" {r['eer']:.2f} | {r['max_cooling_kw']:.2f} | {r['max_cooling_power_kw']:.2f} |"
        print(line)
    return 0


def cmd_solve(args: argparse.Namespace) -> int:
    params = _params(args)
    hours = params.horizon.hours
    span = max(1, -(-hours // HOURS_PER_DAY))  # whole days the horizon needs
    last = args.date + dt.timedelta(days=span - 1)
    days = _user_days(args, start=args.date, end=last, exclude_months=(), params=params)
    packaged = days is None
    if packaged:
        days = load_packaged_days(args.date, last, exclude_months=())
    if len(days) < span or days[0].date != args.date:
        what = f"no {'packaged ' if packaged else ''}day {args.date}" if span == 1 else (
            f"no {span} consecutive {'packaged ' if packaged else ''}days from {args.date} (horizon.hours={hours})")
        raise DataError(what + (f"; the packaged data hold the full EST days {packaged_coverage()} (a day "
                                "runs 00:00-24:00 EST; the files' first and last days are partial)"
                                if packaged else ""))
    days = _household(days, params, args)
    day = join_days(list(days)[:span]) if span > 1 else days[0]
    if args.time_limit is not None and not args.time_limit > 0:
        raise ConfigError(f"--time-limit={args.time_limit!r}; allowed: a number of seconds > 0")
    schedule = DayOptimizer(params, formulation=args.formulation, time_limit_s=args.time_limit,
                            accept_time_limit=args.time_limit is not None).solve_day(day, args.initial_temp)
    table = schedule.to_pandas()
    summary = {
        "date": day.date.isoformat(), "price_date": day.price_date.isoformat() if day.price_date else None,
        "zone_model": params.zone.model, "state_names": list(schedule.state_names), "step_h": schedule.step_h,
        "horizon_hours": hours, "horizon_mode": params.horizon.mode,
        "formulation": args.formulation, "status": schedule.status.value,
        "cost_cents": schedule.cost_cents, "discomfort_kh": schedule.discomfort_kh,
        "objective_cents": schedule.objective_cents, "paper_objective_cents": schedule.paper_objective_cents,
        "solve_time_ms": schedule.solve_time_s * 1e3, "mip_gap": schedule.mip_gap,
        "initial_state_c": schedule.state[0].tolist(), "final_state_c": schedule.state[-1].tolist(),
        "final_indoor_temp_c": float(schedule.indoor_temp_c[-1]),
        "equipment": params.equipment.kind,
        **({} if schedule.on is None else {"starts": schedule.starts, "start_cents": schedule.start_cents}),
    }
    if args.format == "json":
        print(json.dumps({**summary, "steps": table.to_dict(orient="records")}, indent=2))
        return 0
    kind = "" if params.equipment == IdealHeater() else f"{params.equipment.kind}, "
    print(f"{day.date} (prices of {summary['price_date']}), {params.zone.model} zone, {kind}"
          f"{schedule.step_h:g} h steps, {'MILP' if schedule.on is not None else args.formulation.upper()}, "
          f"status {schedule.status.value}, solved in {summary['solve_time_ms']:.2f} ms"
          + (f" (stopped at the time limit: MIP gap {schedule.mip_gap:.3%}, not proven optimal)"
             if schedule.status.value == "time_limit" else ""))
    print(table.to_string(index=False, float_format=lambda v: f"{v:9.3f}"))
    print(f"cost {schedule.cost_cents:.3f} cents, discomfort {schedule.discomfort_kh:.3f} K·h, "
          f"objective {schedule.objective_cents:.3f} cents (counted slots; the paper's MOF_2 with slot 1: "
          f"{schedule.paper_objective_cents:.3f}), final indoor {summary['final_indoor_temp_c']:.2f} °C"
          + ("" if schedule.on is None else f"; {schedule.starts:.0f} start(s)"))
    return 0


def cmd_alpha_sweep(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args, params=params)
    if days is None:
        days = load_default_train_days().concat(load_default_test_days())
    days = _household(days, params, args)
    result = run_alpha_sweep(days, params, args.alpha, formulation=args.formulation)
    table = result.to_pandas()
    out = Path(args.out)
    with replaced_folder(out) as stage:  # the CSV and the JSON as one set: never a new one beside an old one
        write_text_atomic(stage / "alpha_sweep.csv", table.to_csv(index=False))
        write_json_atomic(stage / "alpha_sweep.json", {"n_days": result.n_days,
                                                       "rows": table.to_dict(orient="records")})
    print(format_alpha_table(table, result.n_days, params))
    print(f"\nwritten: {out / 'alpha_sweep.csv'}, {out / 'alpha_sweep.json'}")
    return 0


def _log(args: argparse.Namespace):
    """hvacil's progress messages: its loggers (``hvacil.*``) at the chosen level, on standard error."""
    return logging.getLogger("hvacil.cli").info


def _settings(args: argparse.Namespace) -> TrainingSettings:
    return TrainingSettings(max_epochs=args.epochs, patience=args.patience, batch_size=args.batch_size,
                            learning_rate=args.learning_rate, seed=args.seed, loss=args.loss,
                            schedule=args.schedule, threads=args.threads, members=args.members)


def _print_evaluation(evaluation, out: Path, written) -> None:
    print("\nThe paper's comparison (test days, against the perfect-information optimum)\n")
    print(format_paper_table(evaluation.metrics))
    print("\n" + format_mape_notes(evaluation.metrics, evaluation.params) + "\n")
    print(format_extended_table(evaluation.metrics))
    if evaluation.phase_times_s:
        print("\nwall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in evaluation.phase_times_s.items()))
    print(f"\nwritten to {out}/: " + ", ".join(str(Path(p).relative_to(out)) for p in written))


def cmd_reproduce(args: argparse.Namespace) -> int:
    params = _params(args)
    log = _log(args)
    start = time.perf_counter()
    train, test = (_household(d, params, args) for d in (load_default_train_days(), load_default_test_days()))
    log(f"default scenario: {len(train)} training days (Detroit 2010 and Dec 2016, 2019 prices), "
        f"{len(test)} test days (Jan-Mar 2017, 2020 prices)")
    result = run_reproduce(train, test, params, settings=_settings(args), seed=args.seed, workers=args.workers,
                           progress=not args.quiet, log=log)
    out = Path(args.out)
    with replaced_folder(out) as stage:  # the whole set, or none of it: never two runs mixed
        result.policy.save(stage / "policy.npz")
        result.dataset.save(stage / "dataset.parquet")
        evaluation = result.evaluation
        evaluation.phase_times_s["total"] = time.perf_counter() - start
        written = write_report(stage, evaluation, train=train, test=test, alpha_sweep=result.alpha_sweep,
                               policy=result.policy, floor_area_m2=args.floor_area_m2,
                               extra={"inputs": _run_inputs(args, test, params)})
    written = [out / Path(p).relative_to(stage) for p in [stage / "policy.npz", stage / "dataset.parquet", *written]]
    print(format_alpha_table(result.alpha_sweep.to_pandas(), result.alpha_sweep.n_days, params))
    _print_evaluation(evaluation, out, written)
    return 0


def cmd_label(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args, start=args.start, end=args.end, params=params)
    if days is None:
        days = _packaged_days(args, load_default_train_days, params)
    days = _household(days, params, args)
    if args.scheduler is not None and args.engine == "processes":
        raise ConfigError(f"--scheduler {args.scheduler} sends the days to a Dask scheduler; --engine processes runs "
                          "a local process pool: give one of them")
    if args.dashboard is not None and args.scheduler is not None:
        raise ConfigError(f"--dashboard {args.dashboard} is the local cluster's; with --scheduler {args.scheduler} the "
                          "dashboard is that scheduler's own")
    if args.forecast and not needs_forecast(args.features):
        raise ConfigError(f"--forecast {args.forecast}: the {args.features!r} features use no forecast; leave "
                          "--forecast out (it is for --features prices+forecast)")
    forecast = forecast_model(args.forecast) if args.forecast else None
    if args.augment:
        n = len(days)
        days = augment_days(days, args.augment, seed=args.seed)
        _log(args)(f"--augment {','.join(args.augment)}: {len(days) - n} changed copies added to the {n} days")
    dataset = label_days(days, params, formulation=args.formulation, workers=args.workers,
                         cache_dir=args.cache_dir, engine=args.engine, scheduler=args.scheduler,
                         dashboard=args.dashboard, chain=args.chain, node_limit=args.node_limit,
                         progress=not args.quiet, feature_set=args.features, forecast=forecast, seed=args.seed)
    path = dataset.save(args.out)
    gap = f"; node limit {dataset.node_limit}, largest MIP gap {dataset.max_mip_gap:.2%}" if dataset.node_limit else ""
    print(f"labelled {len(days)} days ({len(dataset.table)} rows{gap}) -> {path}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    dataset = read_labelled_dataset(args.data)
    policy = train_policy(dataset, _settings(args), progress=not args.quiet)
    path = policy.save(args.out)
    h = policy.history_
    print(f"trained on {h['train_rows']} rows ({h['val_days']} validation days held out): best validation loss "
          f"{h['best_val_loss']:.3e} at epoch {h['best_epoch'] + 1} of {h['epochs_run']}, "
          f"{h['fit_time_s']:.1f} s -> {path}")
    return 0


def _policy_forecast(policy, args: argparse.Namespace):
    """The forecast a policy is evaluated with: the one it was trained on, checked against ``--forecast``."""
    from ..policy.features import feature_set_of

    uses = needs_forecast(feature_set_of(policy.feature_names))
    if not uses:
        if args.forecast:
            raise ConfigError(f"--forecast {args.forecast}: the policy {args.model} does not use forecasts (its "
                              f"inputs are the '{feature_set_of(policy.feature_names)}' set); leave --forecast out")
        return None
    trained = policy.forecast
    if args.forecast and trained and args.forecast != trained and not args.allow_mismatch:
        raise ModelMismatchError(f"--forecast {args.forecast}: the policy {args.model} was trained on the "
                                 f"'{trained}' forecast; give --forecast {trained}, or --allow-mismatch to evaluate it "
                                 "with another one")
    name = args.forecast or trained
    if name is None:
        raise ConfigError(f"the policy {args.model} uses forecast temperatures and does not record which; give "
                          "--forecast NAME")
    return forecast_model(name)


def _run_inputs(args: argparse.Namespace, days: DaySet | None, params: Parameters | None) -> dict:
    """The run's provenance for results.json (:func:`hvacil.experiments.provenance.run_inputs`)."""
    files = {}
    for role in ("temperature", "prices", "params", "model"):
        given = getattr(args, role, None)
        files[role] = given if isinstance(given, list) else [given]
    return run_inputs(args.command, files=files, user_data=getattr(args, "temperature", None) is not None,
                      city=getattr(args, "city", None), start=getattr(args, "start", None),
                      end=getattr(args, "end", None), months=getattr(args, "months", None),
                      price_year=getattr(args, "price_year", None),
                      price_year_offset=getattr(args, "price_year_offset", None), days=days, params=params,
                      seed=getattr(args, "seed", None), training_threads=getattr(args, "threads", None))


def cmd_evaluate(args: argparse.Namespace) -> int:
    scenario = packaged_scenarios()[args.scenario] if args.scenario is not None else None
    if scenario is not None and args.params:
        raise ConfigError(f"--scenario {args.scenario!r} brings its own parameters: give --scenario or --params, "
                          "not both")
    params = scenario.params if scenario is not None else _params(args)
    specs = args.controllers
    if needs_policy(specs) and args.model is None:
        raise ConfigError(f"--controllers {','.join(specs)}: the imitation controllers need a trained policy: give "
                          "--model FILE (from 'hvacil train' or 'hvacil reproduce')")
    policy = load_policy(args.model, params, allow_mismatch=args.allow_mismatch) if args.model else None
    days = _user_days(args, start=args.start, end=args.end, params=params)
    if days is None:
        season = scenario.season if scenario is not None else "heating"
        days = _packaged_days(args, lambda: load_split("test", season), params)
    days = _household(days, params, args)
    start = time.perf_counter()
    forecast = _policy_forecast(policy, args) if policy is not None else None
    if policy is None and args.forecast:
        raise ConfigError("--forecast sets what a trained policy sees; without --model there is none (MPC takes its "
                          "forecast in its name: mpc:FORECAST)")
    options = {}
    if args.controller_options:
        yours = user_specs(specs)
        if len(yours) != 1:
            raise ConfigError(f"--controller-option {', '.join(sorted(args.controller_options))}: --controllers "
                              f"names {len(yours)} controllers of your own ({', '.join(yours) or 'none'}); the "
                              "options are for exactly one (hvacil compare takes options per --controller)")
        options = {yours[0]: args.controller_options}
    controllers = build_controllers(specs, params, policy, forecast,
                                    decision_time_limit_s=args.decision_time_limit, options=options)
    evaluation = evaluate_controllers(controllers, days, params, seed=args.seed, progress=not args.quiet)
    evaluation.phase_times_s["evaluation"] = time.perf_counter() - start
    reports = out_of_range_reports(controllers, evaluation.results, policy)
    out = Path(args.out)
    with replaced_folder(out) as stage:
        written = write_report(stage, evaluation, test=days, policy=policy, floor_area_m2=args.floor_area_m2,
                               extra={"out_of_range": reports, "inputs": _run_inputs(args, days, params)})
    _print_evaluation(evaluation, out, [out / Path(p).relative_to(stage) for p in written])
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    log = _log(args)
    available = packaged_scenarios()
    chosen = []
    # --scenario-file alone runs your files only; neither option runs the default set
    names = args.scenario or ([] if args.scenario_file else [n for n, s in available.items() if s.in_default_set])
    for name in names:
        if name == "all":
            chosen += [s for s in available.values() if s not in chosen]
            continue
        if name not in available:
            raise ConfigError(f"unknown scenario {name!r}; allowed: all, {', '.join(available)}")
        chosen.append(available[name])
    chosen += [read_scenario(path) for path in args.scenario_file or []]
    train = load_default_train_days()
    validation = load_default_validation_days()
    # Your files, or a packaged period, are the test days; training and validation stay the default ones.
    test = _user_days(args, start=args.start, end=args.end, params=chosen[0].params if chosen else None)
    where = "your files" if test is not None else "packaged"
    if test is None:
        test = _packaged_days(args, load_default_test_days)
    log(f"{len(chosen)} scenario(s); {len(train)} training, {len(validation)} validation "
        f"(Apr-May, Sep-Nov 2017) and {len(test)} test days ({where}, {test.dates[0]} to {test.dates[-1]})")
    start = time.perf_counter()
    specs = args.controller or []
    for spec, _ in specs:  # refuse a bad controller before minutes of training (run_compare then tries one decision)
        load_controller_factory(spec)
    agents = None
    steps = _drl_budgets(args)
    if steps is not None:
        from ..rl import compare_agents

        agents = functools.partial(compare_agents, args.drl, steps, args.seed, args.drl_checkpoints)
    result = run_compare(chosen, train, test, validation, settings=_settings(args),
                         dagger_iterations=args.dagger_iterations, seed=args.seed, progress=not args.quiet, log=log,
                         user_controllers=specs, workers=args.workers, dagger_warm_epochs=args.dagger_warm_epochs,
                         cache_dir=args.cache_dir, decision_time_limit_s=args.decision_time_limit, agents=agents,
                         seasonal=where == "packaged")
    with replaced_folder(Path(args.out)) as stage:
        written = [Path(args.out) / Path(p).relative_to(stage)
                   for p in write_compare(stage, result, floor_area_m2=args.floor_area_m2,
                                          inputs=_run_inputs(args, test, None))]
    print("Objective regret [%] against the perfect-information optimum (test days)\n")
    print(format_regret_matrix(result))
    print("\n" + format_compare_table(result))
    print(f"\nwall time {time.perf_counter() - start:.0f} s; written to {args.out}/: "
          + ", ".join(str(Path(p).relative_to(args.out)) for p in written))
    return 0


def _drl_budgets(args: argparse.Namespace) -> dict[str, int] | None:
    """The environment steps of each ``--drl`` agent (``--drl-steps``, else each algorithm's default), after checking
    that stable-baselines3 is installed; None without ``--drl`` (where ``--drl-steps`` is refused)."""
    if not args.drl:
        if args.drl_steps:
            raise ConfigError("--drl-steps sets the budget of the --drl agents: give --drl sac,ppo too")
        return None
    from ..rl import agent_budgets

    require("stable_baselines3", f"hvacil {args.command} --drl")
    return agent_budgets(args.drl, args.drl_steps)


def cmd_learning_curve(args: argparse.Namespace) -> int:
    from ..experiments.learning_curve import check_curve_request, format_curve_tables, write_curves
    from ..rl import run_learning_curves

    log = _log(args)
    available = packaged_scenarios()
    chosen = [available[name] for name in dict.fromkeys(args.scenario or ["paper"])]
    if args.node_limit is not None:
        chosen = [dataclasses.replace(s, label_node_limit=args.node_limit) for s in chosen]
    train, validation, test = load_default_train_days(), load_default_validation_days(), load_default_test_days()
    for scenario in chosen:  # before any work
        check_curve_request(scenario, scenario.season_days(train, test, validation)[0], args.days)
    steps = _drl_budgets(args)
    start = time.perf_counter()
    log(f"{len(chosen)} scenario(s), day counts {','.join(args.days)}, seeds {','.join(map(str, args.seeds))}"
        + (f", agents {','.join(args.drl)}" if args.drl else ""))
    results = run_learning_curves(chosen, train, validation, test, day_counts=args.days, seeds=args.seeds,
                                  algorithms=args.drl, steps=steps,
                                  evaluations=args.drl_checkpoints, cache_dir=args.cache_dir, workers=args.workers,
                                  log=log)
    results["wall_time_s"] = time.perf_counter() - start
    results["inputs"] = _run_inputs(args, test, None)
    with replaced_folder(Path(args.out)) as stage:
        written = [Path(args.out) / Path(p).relative_to(stage) for p in write_curves(stage, results)]
    print(format_curve_tables(results))
    print(f"\nwall time {results['wall_time_s']:.0f} s; written to {args.out}/: "
          + ", ".join(str(Path(p).relative_to(args.out)) for p in written))
    return 0


def cmd_stress(args: argparse.Namespace) -> int:
    from ..experiments.stress import format_stress_table, make_stress_cases, run_stress, train_variants, write_stress

    params = _params(args)
    log = _log(args)
    start = time.perf_counter()
    cases = {name: _household(days, params, args)
             for name, days in make_stress_cases(args.cases, seed=args.seed, cools=params.equipment.cools).items()}
    policies, trained = {}, False
    if needs_policy(args.controllers):
        if args.model:
            labels = [Path(m).stem for m in args.model]
            if len(set(labels)) != len(labels):
                raise ConfigError(f"--model: two files share the name {labels!r}; a table tells them apart by it")
            policies = {label if len(labels) > 1 else None: load_policy(m, params, allow_mismatch=args.allow_mismatch)
                        for label, m in zip(labels, args.model)}
        else:
            require("torch", "training the default policies (or give --model FILE)")
            log("no --model: training the paper's network and the three physics-input networks on augmented days")
            policies, trained = train_variants(params, _settings(args), seed=args.seed, log=log), True
    result = run_stress(policies or None, params, cases, controllers=args.controllers, seed=args.seed, log=log)
    out = Path(args.out)
    with replaced_folder(out) as stage:
        written = write_stress(stage, result, _run_inputs(args, None, params))
        if trained:
            written += [policy.save(stage / policy_file_name(label)) for label, policy in policies.items()]
    print("Objective regret [%] against each case's perfect-information optimum\n")
    print(format_stress_table(result))
    print(f"\nwall time {time.perf_counter() - start:.0f} s; written to {out}/: "
          + ", ".join(str(Path(p).relative_to(stage)) for p in written))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    out = args.out or args.model.with_suffix(".onnx")
    refuse_overwriting_inputs([(f"--out {out}", out)], [("--model", args.model)])
    path = export_policy(args.model, out, fmt=args.format, dtype=args.dtype)
    check = check_onnx_export(args.model, path)
    note = ("onnxruntime not installed: not checked" if check is None
            else f"checked with onnxruntime: max |difference| {check:.1e} kW on 2,000 inputs")
    print(f"exported {args.model} -> {path} ({args.format}, {args.dtype}; {note})")
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from ..serve import serve

    serve(args.model, params=read_parameters(args.params) if args.params else None, host=args.host, port=args.port,
          state_dir=args.state_dir, token_file=args.token_file, log_level=args.log_level,
          allow_mismatch=args.allow_mismatch)
    return 0


def cmd_fit_zone(args: argparse.Namespace) -> int:
    base = _params(args)
    log = read_zone_log(args.log, efficiency=args.efficiency)
    result = fit_zone(log, args.model, efficiency=1.0 if args.efficiency is None else args.efficiency,
                      max_power_kw=args.max_power_kw,
                      held_out_days=args.held_out_days)
    params = base.replace(zone=result.zone)
    if "internal_gain_kw" in result.parameters:  # the level of full occupancy; the schedule is the user's [gains]
        params = params.replace(gains=dataclasses.replace(params.gains,
                                                          internal_gain_kw=result.parameters["internal_gain_kw"]))
    if args.sensor_noise_k is not None:  # the house measures its air temperature only: a Kalman filter for it
        params = params.replace(measurement=measurement_from_fit(
            result.zone.discretise(result.step_h), result.rmse_1step_c, args.sensor_noise_k, params.horizon.step_h))
    out = Path(args.out)
    header = (f"# hvacil fit-zone: {result.kind} model fitted to {log.source} ({log.n_days:.1f} days, "
              f"{log.step_h * 60:g}-min steps); held-out RMSE 1 step {result.rmse_1step_c:.4f} K, "
              f"24 h {result.rmse_24h_c:.4f} K.\n# Comfort, objective and horizon from "
              f"{args.params or 'the paper'}.\n")
    write_text_atomic(out, header + to_toml(params))
    stem = out.with_suffix("")
    report_suffix, figure_suffix = FIT_ZONE_BESIDE
    report = write_json_atomic(Path(f"{stem}{report_suffix}"), {**result.summary(), "params_file": str(out)})
    figure = result.plot(Path(f"{stem}{figure_suffix}"))
    print(f"{result.kind} model fitted to {log.source}: {log.n_days:.1f} days at {log.step_h * 60:g} min, "
          f"{result.train_steps} steps to fit, {result.held_out_steps} held out")
    print("| parameter | value | std |\n|---|---:|---:|")
    for name, value in result.parameters.items():
        print(f"| {name} | {value:.6g} | {result.std[name]:.2g} |")
    print(f"RMSE [K]: training simulation {result.rmse_train_sim_c:.4f}, held-out 1 step {result.rmse_1step_c:.4f}, "
          f"held-out 24 h {result.rmse_24h_c:.4f}")
    if args.sensor_noise_k is not None:
        m = params.measurement
        print(f"[measurement]: the air temperature only, sensor noise {m.sensor_noise_k:g} K, process noise "
              f"{m.process_noise_k:g} K per {params.horizon.step_h:g} h step (the held-out 1-step RMSE less the "
              "sensor's share)")
    if "internal_gain_kw" in result.parameters and not params.gains.occupancy:
        print("[gains] internal_gain_kw written; give [gains] occupancy (the hours the zone is occupied) for the "
              "controllers to expect the gains")
    if result.zone.solar_aperture_m2 and not params.gains.has_solar:
        print('[zone] solar_aperture_m2 written; set [gains] solar = "clear-sky" (and the site) for the controllers '
              "to expect the sun")
    print(f"written: {out} (parameters for --params), {report}, {figure}")
    return 0
