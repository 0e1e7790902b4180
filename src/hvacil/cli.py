"""The ``hvacil`` command line: solve a day, sweep alpha, label, train, evaluate, reproduce."""

from __future__ import annotations

import argparse
import datetime as dt
import hashlib
import json
import logging
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ._lazy import require
from ._version import __version__
from .data import (HOURS_PER_DAY, DaySet, build_days, join_days, load_default_test_days, load_default_train_days,
                   load_packaged_days, packaged_coverage, packaged_path, parse_months, read_price_csv,
                   read_temperature_file, read_zone_log)
from .control.base import load_controller_factory
from .data.augment import AUGMENTATIONS, augment_days
from .control.imitation import ImitationController
from .errors import ConfigError, DataError, HvacilError, ModelMismatchError
from .evaluation.report import format_alpha_table, format_extended_table, format_mape_notes, format_paper_table
from .experiments.alpha_sweep import run_alpha_sweep
from .experiments.compare import (COMPARE_SETTINGS, format_compare_table, format_regret_matrix, run_compare,
                                  write_compare)
from .evaluation.metrics import out_of_range_report
from .experiments.controllers import (CONTROLLER_SPECS, DEFAULT_CONTROLLERS, build_controllers, needs_policy,
                                      parse_controller_list)
from .experiments.reproduce import evaluate_controllers, run_reproduce, train_policy, write_report
from .experiments.scenario import packaged_scenarios, read_scenario
from .export import DTYPES as EXPORT_DTYPES, FORMATS as EXPORT_FORMATS, check_onnx_export, export_policy
from .files import check_writable, replaced_folder, write_json_atomic, write_text_atomic
from .forecasts import FORECAST_NAMES, forecast_model
from .policy.features import FEATURE_SETS
from .learning.labelling import ENGINES, label_days, read_labelled_dataset
from .learning.network import LOSSES, SCHEDULES, TrainingSettings, load_policy
from .optimize import FORMULATIONS, DayOptimizer
from .fitting import FIT_MODELS, fit_zone
from .params import PAPER, Parameters, read_parameters, to_toml
from .serve import TOKEN_ENV

DEFAULT_OUT = "hvacil-output"
#: Days of 2017 the default experiment does not use (June-August left out): DAgger's validation days.
VALIDATION_START, VALIDATION_END = dt.date(2017, 4, 1), dt.date(2017, 11, 30)


def _add_data_options(parser: argparse.ArgumentParser, params: bool = True) -> None:
    group = parser.add_argument_group("data (default: the packaged Detroit temperatures and Michigan prices)")
    group.add_argument("--temperature", metavar="FILE", type=_path,
                       help="outdoor temperatures: Kaggle's temperature.csv layout (Kelvin, UTC) or a long CSV "
                            "'timestamp,outdoor_temp_c' with UTC offsets")
    group.add_argument("--city", metavar="NAME", help="column of a Kaggle-layout file (default Detroit)")
    group.add_argument("--prices", metavar="FILE", type=_path,
                       help="day-ahead prices 'timestamp,price_usd_per_mwh' with UTC offsets")
    group.add_argument("--price-year", type=int, metavar="YEAR",
                       help="pair each temperature day with the price day of the same date in YEAR "
                            "(default with your files: the same date)")
    group.add_argument("--price-year-offset", type=int, metavar="N",
                       help="pair each temperature day with the price day of the same date N years later "
                            "(the paper paired 2013-2015 temperatures with 2017-2019 prices: N=4)")
    group.add_argument("--drop-incomplete", action="store_true",
                       help="drop days with missing hours or without a price day, and report how many "
                            "(default: refuse them and list them)")
    group.add_argument("--skip-plausibility-checks", action="store_true",
                       help="accept files that fail the unit checks (a month of prices with a median below 5 "
                            "$/MWh, a month averaging above 40 °C, selected days warmer on average than the "
                            "comfort band's top)")
    if params:
        parser.add_argument("--params", metavar="TOML", type=_path,
                            help="parameter file (zone, comfort, objective, horizon); default: the paper's values")


def _add_floor_area_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--floor-area-m2", type=_number(float, 0, strict_low=True, what=" [m²]"), metavar="M2",
                        help="the building's floor area: results.json then gives BOPTEST's per-area KPIs "
                             "(ener_tot, cost_tot, pele_tot); without it they are null")


def _number(kind: type, low: float | None = None, high: float | None = None, *, strict_low: bool = False,
            what: str = "") -> Callable[[str], float]:
    """An argparse type: ``kind`` (int or float), finite, within the bounds; its error quotes what was typed."""
    if kind is int:
        allowed = "an integer"
    else:
        allowed = "a number"
    if low is not None:
        allowed += f" {'>' if strict_low else '>='} {low:g}"
    if high is not None:
        allowed += f"{' and' if low is not None else ''} <= {high:g}"
    allowed += what

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}") from None
        if kind is float and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed} (finite)")
        if low is not None and (value <= low if strict_low else value < low):
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text!r}; allowed: {allowed}")
        return value

    convert.__name__ = kind.__name__  # argparse names the type in its own messages
    return convert


def _path(text: str) -> Path:
    """An argparse type for file and folder names: not empty (``Path("")`` would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: a file or folder name")
    return Path(text)


def _controllers(text: str) -> tuple[str, ...]:
    """An argparse type for ``--controllers``: the checked list of specs."""
    try:
        return parse_controller_list(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


POSITIVE_INT = _number(int, 1)
COUNT = _number(int, 0)
SEED = _number(int, 0, 2 ** 32 - 1)
POSITIVE = _number(float, 0, strict_low=True)
TEMPERATURE = _number(float, -90, 80, what=" [°C]")


class _Parser(argparse.ArgumentParser):
    """argparse with hvacil's error contract: one line ``hvacil: error: ...`` on standard error, exit status 2."""

    def error(self, message: str):
        command = self.prog.removeprefix("hvacil").strip()
        where = f"hvacil {command}: " if command else ""
        self.exit(2, f"hvacil: error: {where}{_one_line(message)} (see '{self.prog} --help')\n")


def _params(args: argparse.Namespace) -> Parameters:
    return read_parameters(args.params) if args.params else PAPER


def _excluded_months(args: argparse.Namespace, default=(6, 7, 8)) -> tuple[int, ...]:
    """Months left out: the complement of ``--months``, or June-August (the paper's choice) by default."""
    months = getattr(args, "months", None)
    if months is None:
        return tuple(default)
    return tuple(m for m in range(1, 13) if m not in months)


def _user_days(args: argparse.Namespace, start=None, end=None, exclude_months=None,
               params: Parameters | None = None) -> DaySet | None:
    if args.temperature is None and args.prices is None:
        if args.city is not None or args.price_year is not None or args.price_year_offset is not None:
            raise DataError("--city, --price-year and --price-year-offset need --temperature and --prices")
        return None
    if args.temperature is None or args.prices is None:
        raise DataError("give both --temperature FILE and --prices FILE (or neither, for the packaged data)")
    exclude = _excluded_months(args) if exclude_months is None else exclude_months
    policy = "drop" if args.drop_incomplete else "raise"
    check = not args.skip_plausibility_checks
    temperature = read_temperature_file(args.temperature, args.city, on_incomplete=policy, check_units=check)
    prices = read_price_csv(args.prices, on_incomplete=policy, check_units=check)
    days = build_days(temperature, prices, price_year=args.price_year, price_year_offset=args.price_year_offset,
                      start=start, end=end, exclude_months=exclude, on_incomplete=policy)
    _report_days(days)
    if not len(days):
        left = days.report.month_filtered_days
        raise DataError(f"{args.temperature}: no complete day in the selected period"
                        + (f" ({len(left)} day(s) left out by the month filter: --months all keeps them)"
                           if left else "")
                        + ("" if args.price_year is not None or args.price_year_offset is not None else
                           "; days pair with prices of the same date unless --price-year or --price-year-offset "
                           "says otherwise"))
    if params is not None and not params.horizon.penalises_terminal:
        last = int((days.price_cents_per_kwh[:, -1] < 0).sum())
        if last:
            logging.getLogger("hvacil.cli").warning(
                f"hvacil: warning: {last} day(s) end with a negative price; in the paper's convention the "
                "temperature after the last hour is not counted, so the optimum heats at full power then (to "
                "about 60 °C with the paper's house). For real-time or negative prices use continuous "
                "operation ([horizon] mode = \"continuous\" in --params), which counts it")
    if check and params is not None:
        mean = float(days.outdoor_temp_c.mean())
        if mean > params.comfort.upper_c:
            raise DataError(f"{args.temperature}: the {len(days)} selected days average {mean:.1f} °C outdoors, "
                            f"above the comfort band's top ({params.comfort.upper_c:g} °C): nothing to heat. Is "
                            "the file in °F? Convert it to °C, or pass --skip-plausibility-checks")
    return days


def _report_days(days: DaySet, packaged: bool = False) -> None:
    """Say what building the days left out or trimmed (nothing is dropped silently).

    For the packaged files only the days the month filter left out are news (their
    partial first and last days are the same every time).
    """
    report = days.report
    log = logging.getLogger("hvacil.cli")
    if packaged:
        if report.month_filtered_days:
            months = ", ".join(str(m) for m in report.excluded_months)
            log.info(f"days: {len(days)} selected; {len(report.month_filtered_days)} days of months {months} left "
                     "out (--months to choose)")
    elif (report.month_filtered_days or report.incomplete_days_dropped or report.unpaired_days_dropped
            or report.boundary_hours_trimmed or report.price_hours_trimmed):
        log.info(f"days: {len(days)} selected; {report.describe()}")


def _packaged_days(args: argparse.Namespace, default: Callable[[], DaySet]) -> DaySet:
    """The packaged days a command runs on: ``default()`` unless --start, --end or --months choose a period."""
    if args.start is None and args.end is None and args.months is None:
        return default()
    return _packaged_period(args.start, args.end, _excluded_months(args))


def _packaged_period(start, end, exclude_months=(6, 7, 8)) -> DaySet:
    days = load_packaged_days(start, end, exclude_months=exclude_months)
    _report_days(days, packaged=True)
    if not len(days):
        left = days.report.month_filtered_days
        raise DataError(f"no packaged day between {start} and {end}"
                        + (f" ({len(left)} left out by the month filter: --months all keeps them)" if left else "")
                        + f"; the packaged data hold the full EST days {packaged_coverage()}")
    return days


def _cmd_solve(args: argparse.Namespace) -> int:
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
    kind = "" if params.equipment.kind == "ideal" else f"{params.equipment.kind}, "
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


def _cmd_alpha_sweep(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args, params=params)
    if days is None:
        days = load_default_train_days().concat(load_default_test_days())
    result = run_alpha_sweep(days, params, args.alpha, formulation=args.formulation)
    table = result.to_pandas()
    out = Path(args.out)
    write_text_atomic(out / "alpha_sweep.csv", table.to_csv(index=False))
    write_json_atomic(out / "alpha_sweep.json", {"n_days": result.n_days, "rows": table.to_dict(orient="records")})
    print(format_alpha_table(table, result.n_days, params))
    print(f"\nwritten: {out / 'alpha_sweep.csv'}, {out / 'alpha_sweep.json'}")
    return 0


def _log(args: argparse.Namespace):
    """hvacil's progress messages: its loggers (``hvacil.*``) at the chosen level, on standard error."""
    return logging.getLogger("hvacil.cli").info


class _StderrHandler(logging.StreamHandler):
    """A handler on whatever ``sys.stderr`` is when a message is written (a notebook or a test may swap it)."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def _configure_logging(args: argparse.Namespace) -> None:
    level = getattr(args, "log_level", None) or ("warning" if getattr(args, "quiet", False) else "info")
    logger = logging.getLogger("hvacil")
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
    logger.setLevel(level.upper())
    logger.propagate = False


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


def _cmd_reproduce(args: argparse.Namespace) -> int:
    params = _params(args)
    log = _log(args)
    start = time.perf_counter()
    train, test = load_default_train_days(), load_default_test_days()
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


def _cmd_label(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args, start=args.start, end=args.end, params=params)
    if days is None:
        days = _packaged_days(args, load_default_train_days)
    forecast = forecast_model(args.forecast) if args.forecast else None
    if args.augment:
        n = len(days)
        days = augment_days(days, args.augment, seed=args.seed)
        _log(args)(f"--augment {','.join(args.augment)}: {len(days) - n} changed copies added to the {n} days")
    dataset = label_days(days, params, formulation=args.formulation, workers=args.workers,
                         cache_dir=args.cache_dir, engine=args.engine, scheduler=args.scheduler,
                         progress=not args.quiet, feature_set=args.features, forecast=forecast, seed=args.seed)
    path = dataset.save(args.out)
    print(f"labelled {len(days)} days ({len(dataset.table)} rows) -> {path}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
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
    from .policy.features import feature_set_of, needs_forecast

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


def _file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _run_inputs(args: argparse.Namespace, days: DaySet | None, params: Parameters | None) -> dict:
    """What a run read and how it was configured, for results.json: files with sha256, period, seeds, threads."""
    files = []
    for role in ("temperature", "prices", "params", "model"):
        given = getattr(args, role, None)
        for path in given if isinstance(given, list) else [given]:
            if path is not None and Path(path).is_file():
                files.append({"role": role, "path": str(Path(path).resolve()), "sha256": _file_digest(Path(path))})
    user_data = getattr(args, "temperature", None) is not None
    if not user_data:
        files += [{"role": f"packaged {name}", "path": str(packaged_path(name)),
                   "sha256": _file_digest(packaged_path(name))} for name in ("kaggle", "detroit_2010", "prices")]
    threads = {"cpu_affinity": len(os.sched_getaffinity(0)),
               **{k: os.environ[k] for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS") if k in os.environ}}
    if getattr(args, "threads", None) is not None:
        threads["training_torch"] = args.threads
    months = getattr(args, "months", None)
    return {
        "command": args.command, "hvacil_version": __version__, "files": files,
        "data": "user files" if user_data else "packaged",
        "city": getattr(args, "city", None) or ("Detroit" if not user_data else None),
        "period": {"start": str(args.start) if getattr(args, "start", None) else None,
                   "end": str(args.end) if getattr(args, "end", None) else None,
                   "months": list(months) if months is not None else "all but June-August"},
        "price_year": getattr(args, "price_year", None), "price_year_offset": getattr(args, "price_year_offset", None),
        "days": None if days is None or not len(days) else {"n": len(days), "first": str(days.dates[0]),
                                                           "last": str(days.dates[-1])},
        "params": None if params is None else params.to_dict(), "seed": getattr(args, "seed", None),
        "threads": threads,
    }


def _cmd_evaluate(args: argparse.Namespace) -> int:
    params = _params(args)
    specs = args.controllers
    if needs_policy(specs) and args.model is None:
        raise ConfigError(f"--controllers {','.join(specs)}: the imitation controllers need a trained policy: give "
                          "--model FILE (from 'hvacil train' or 'hvacil reproduce')")
    policy = load_policy(args.model, params, allow_mismatch=args.allow_mismatch) if args.model else None
    days = _user_days(args, start=args.start, end=args.end, params=params)
    if days is None:
        days = _packaged_days(args, load_default_test_days)
    start = time.perf_counter()
    forecast = _policy_forecast(policy, args) if policy is not None else None
    if policy is None and args.forecast:
        raise ConfigError("--forecast sets what a trained policy sees; without --model there is none (MPC takes its "
                          "forecast in its name: mpc:FORECAST)")
    controllers = build_controllers(specs, params, policy, forecast)
    evaluation = evaluate_controllers(controllers, days, params, seed=args.seed, progress=not args.quiet)
    evaluation.phase_times_s["evaluation"] = time.perf_counter() - start
    reports = {}
    for name, controller in controllers.items():
        inner = getattr(controller, "inner", controller)
        if isinstance(inner, ImitationController):
            reports[name] = out_of_range_report(policy, evaluation.results[name])
            if reports[name] is None:
                continue
            reports[name]["fallback"] = inner.fallback
            reports[name]["fallback_steps"] = int(np.nansum(evaluation.results[name].info.get(
                "ood_fallback", np.zeros(1))))
            # steps where Tmin was out of reach at Pmax and Pmax ran (physics sets, guarded)
            reports[name]["full_power_steps"] = int(np.nansum(evaluation.results[name].info.get(
                "full_power_rule", np.zeros(1))))
    for name, ood in reports.items():
        for input_name, seen in (ood or {}).get("inputs", {}).items():
            logging.getLogger("hvacil.cli").warning(
                f"hvacil: warning: {name}: {input_name} outside the trained range "
                f"[{seen['trained_min']:g}, {seen['trained_max']:g}] in {seen['steps']} of {ood['steps']} steps "
                f"(seen {seen['min']:g} to {seen['max']:g}); "
                + ("the greedy rule decided there" if ood["fallback"] == "greedy" else "the network extrapolated "
                   "there"))
    out = Path(args.out)
    with replaced_folder(out) as stage:
        written = write_report(stage, evaluation, test=days, policy=policy, floor_area_m2=args.floor_area_m2,
                               extra={"out_of_range": reports, "inputs": _run_inputs(args, days, params)})
    _print_evaluation(evaluation, out, [out / Path(p).relative_to(stage) for p in written])
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    log = _log(args)
    available = packaged_scenarios()
    chosen = []
    names = args.scenario or [n for n, s in available.items() if s.in_default_set]
    for name in names:
        if name == "all":
            chosen += [s for s in available.values() if s not in chosen]
            continue
        if name not in available:
            raise ConfigError(f"unknown scenario {name!r}; allowed: all, {', '.join(available)}")
        chosen.append(available[name])
    chosen += [read_scenario(path) for path in args.scenario_file or []]
    train = load_default_train_days()
    validation = load_packaged_days(VALIDATION_START, VALIDATION_END)
    # Your files, or a packaged period, are the test days; training and validation stay the default ones.
    test = _user_days(args, start=args.start, end=args.end, params=chosen[0].params if chosen else None)
    where = "your files" if test is not None else "packaged"
    if test is None:
        test = _packaged_days(args, load_default_test_days)
    log(f"{len(chosen)} scenario(s); {len(train)} training, {len(validation)} validation "
        f"(Apr-May, Sep-Nov 2017) and {len(test)} test days ({where}, {test.dates[0]} to {test.dates[-1]})")
    start = time.perf_counter()
    specs = args.controller or []
    for spec in specs:  # refuse a bad controller before minutes of training
        load_controller_factory(spec)
    result = run_compare(chosen, train, test, validation, settings=_settings(args),
                         dagger_iterations=args.dagger_iterations, seed=args.seed, progress=not args.quiet, log=log,
                         user_controllers=specs, workers=args.workers, dagger_warm_epochs=args.dagger_warm_epochs,
                         cache_dir=args.cache_dir)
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


def _cmd_stress(args: argparse.Namespace) -> int:
    from .experiments.stress import format_stress_table, make_stress_cases, run_stress, train_variants, write_stress

    params = _params(args)
    log = _log(args)
    start = time.perf_counter()
    cases = make_stress_cases(args.cases, seed=args.seed)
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
            log("no --model: training the paper's network and the two physics-input networks on augmented days")
            policies, trained = train_variants(params, _settings(args), seed=args.seed, log=log), True
    result = run_stress(policies or None, params, cases, controllers=args.controllers, seed=args.seed, log=log)
    out = Path(args.out)
    with replaced_folder(out) as stage:
        written = write_stress(stage, result, _run_inputs(args, None, params))
        if trained:
            written += [policy.save(stage / f"policy-{re.sub(r'[^A-Za-z0-9+.]+', '-', label)}.npz")
                        for label, policy in policies.items()]
    print("Objective regret [%] against each case's perfect-information optimum\n")
    print(format_stress_table(result))
    print(f"\nwall time {time.perf_counter() - start:.0f} s; written to {out}/: "
          + ", ".join(str(Path(p).relative_to(stage)) for p in written))
    return 0


def _name_list(allowed, what: str):
    """An argparse type for a comma-separated list of names from ``allowed`` (``what``: their kind, plural)."""
    def convert(text: str) -> tuple[str, ...]:
        names = tuple(n.strip() for n in text.split(","))
        unknown = [n for n in names if n not in allowed]
        if unknown or not text.strip():
            raise argparse.ArgumentTypeError(f"{text!r}: unknown {what} {', '.join(map(repr, unknown))}; allowed, "
                                             f"comma-separated: {', '.join(allowed)}")
        return names
    return convert


def _cmd_export(args: argparse.Namespace) -> int:
    out = args.out or args.model.with_suffix(".onnx")
    if out.resolve() == args.model.resolve():
        raise ConfigError(f"--out {out} is the model itself; give another file")
    path = export_policy(args.model, out, fmt=args.format, dtype=args.dtype)
    check = check_onnx_export(args.model, path)
    note = ("onnxruntime not installed: not checked" if check is None
            else f"checked with onnxruntime: max |difference| {check:.1e} kW on 2,000 inputs")
    print(f"exported {args.model} -> {path} ({args.format}, {args.dtype}; {note})")
    return 0


def _cmd_serve(args: argparse.Namespace) -> int:
    from .serve import serve

    serve(args.model, params=read_parameters(args.params) if args.params else None, host=args.host, port=args.port,
          state_dir=args.state_dir, token_file=args.token_file, log_level=args.log_level,
          allow_mismatch=args.allow_mismatch)
    return 0


def _cmd_fit_zone(args: argparse.Namespace) -> int:
    base = _params(args)
    log = read_zone_log(args.log, efficiency=args.efficiency)
    result = fit_zone(log, args.model, efficiency=1.0 if args.efficiency is None else args.efficiency,
                      max_power_kw=args.max_power_kw,
                      held_out_days=args.held_out_days)
    params = base.replace(zone=result.zone)
    out = Path(args.out)
    header = (f"# hvacil fit-zone: {result.kind} model fitted to {log.source} ({log.n_days:.1f} days, "
              f"{log.step_h * 60:g}-min steps); held-out RMSE 1 step {result.rmse_1step_c:.4f} K, "
              f"24 h {result.rmse_24h_c:.4f} K.\n# Comfort, objective and horizon from "
              f"{args.params or 'the paper'}.\n")
    write_text_atomic(out, header + to_toml(params))
    stem = out.with_suffix("")
    report = write_json_atomic(Path(f"{stem}_fit.json"), {**result.summary(), "params_file": str(out)})
    figure = result.plot(Path(f"{stem}_fit.png"))
    print(f"{result.kind} model fitted to {log.source}: {log.n_days:.1f} days at {log.step_h * 60:g} min, "
          f"{result.train_steps} steps to fit, {result.held_out_steps} held out")
    print("| parameter | value | std |\n|---|---:|---:|")
    for name, value in result.parameters.items():
        print(f"| {name} | {value:.6g} | {result.std[name]:.2g} |")
    print(f"RMSE [K]: training simulation {result.rmse_train_sim_c:.4f}, held-out 1 step {result.rmse_1step_c:.4f}, "
          f"held-out 24 h {result.rmse_24h_c:.4f}")
    print(f"written: {out} (parameters for --params), {report}, {figure}")
    return 0


def _add_training_options(parser: argparse.ArgumentParser, defaults: TrainingSettings | None = None) -> None:
    defaults = defaults or TrainingSettings()
    group = parser.add_argument_group("training (4:100:100:1 ReLU network, Adam)")
    group.add_argument("--epochs", type=POSITIVE_INT, default=defaults.max_epochs,
                       help="epochs (one-cycle: exactly, plateau: at most; default %(default)s)")
    group.add_argument("--schedule", choices=SCHEDULES, default=defaults.schedule,
                       help="learning-rate schedule (default %(default)s; 'plateau' with --batch-size 128 "
                            "--learning-rate 0.001 --epochs 1000 is the schedule of hvacil before 0.2)")
    group.add_argument("--patience", type=POSITIVE_INT, default=defaults.patience,
                       help="plateau schedule: stop after this many epochs without a better validation loss "
                            "(default %(default)s)")
    group.add_argument("--batch-size", type=POSITIVE_INT, default=defaults.batch_size, help="default %(default)s")
    group.add_argument("--learning-rate", type=POSITIVE, default=defaults.learning_rate,
                       help="peak (one-cycle) or initial (plateau) Adam step size (default %(default)s)")
    group.add_argument("--threads", type=POSITIVE_INT, default=defaults.threads,
                       help="torch threads for training (default %(default)s: one thread is as fast for this "
                            "small network and never thrashes on a busy machine; results depend on the count)")
    group.add_argument("--loss", choices=LOSSES, default=defaults.loss, help="training loss (default %(default)s)")
    group.add_argument("--members", type=POSITIVE_INT, default=defaults.members,
                       help="networks (seeds SEED, SEED+1, ...) whose mean power is the policy's, saved as one "
                            "network (default %(default)s)")
    group.add_argument("--seed", type=SEED, default=defaults.seed,
                       help="seeds training and the forecast errors (default %(default)s)")


def _months(text: str) -> tuple[int, ...]:
    try:
        return parse_months(text)
    except DataError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--months ")) from None


def _add_period_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--start", type=_date, metavar="DATE", help="first day to use (YYYY-MM-DD)")
    parser.add_argument("--end", type=_date, metavar="DATE", help="last day to use (YYYY-MM-DD)")
    parser.add_argument("--months", type=_months, metavar="LIST",
                        help="months to use, e.g. '1-5,9-12' or 'all' (default: all but June-August, the paper's "
                             "heating months; the days left out are reported)")


def _date(text: str) -> dt.date:
    try:
        return dt.date.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a date; allowed: YYYY-MM-DD") from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hvacil``."""
    parser = _Parser(
        prog="hvacil",
        description="MILP-based imitation learning for HVAC control: optimise heating days on HiGHS, "
                    "learn a real-time controller from the optimum, and compare controllers on real "
                    "Detroit temperatures and Michigan day-ahead prices.")
    parser.add_argument("--version", action="version", version=f"hvacil {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    solve = sub.add_parser("solve", help="print one day's optimal hourly schedule",
                           description="Solve one day's day-ahead optimisation (cost + alpha x discomfort) "
                                       "and print its hourly schedule.")
    solve.add_argument("--date", type=_date, required=True, help="the day (YYYY-MM-DD, EST)")
    solve.add_argument("--formulation", choices=FORMULATIONS, default="lp",
                       help="'lp' (exact, fast; default) or the paper's 'milp'")
    solve.add_argument("--time-limit", type=POSITIVE, metavar="S",
                       help="HiGHS time limit [s]; a stop there prints the incumbent and its MIP gap, marked as "
                            "not proven optimal (default: none, MIP gap 0)")
    solve.add_argument("--initial-temp", type=TEMPERATURE, metavar="DEG_C",
                       help="indoor temperature at 00:00 [°C] (default: the outdoor temperature then)")
    solve.add_argument("--format", choices=("table", "json"), default="table", help="output format")
    _add_data_options(solve)
    solve.set_defaults(func=_cmd_solve)

    sweep = sub.add_parser("alpha-sweep", help="reproduce the paper's table of the effects of alpha",
                           description="Solve every default day (training and test) for alpha = 1..5 "
                                       "cents/(°F·h) and tabulate the indoor temperature range and total "
                                       "energy cost, beside the paper's values.")
    sweep.add_argument("--alpha", type=POSITIVE, nargs="+", default=[1.0, 2.0, 3.0, 4.0, 5.0],
                       metavar="A", help="alpha values in the paper's unit, cents/(°F·h)")
    sweep.add_argument("--formulation", choices=FORMULATIONS, default="lp", help="'lp' (default) or 'milp'")
    sweep.add_argument("--out", default=DEFAULT_OUT, type=_path, metavar="DIR",
                       help=f"where alpha_sweep.csv and alpha_sweep.json go (default {DEFAULT_OUT})")
    _add_data_options(sweep)
    sweep.set_defaults(func=_cmd_alpha_sweep, out_kind="folder")

    quiet = {"action": "store_true", "help": "no progress bars or phase messages"}
    reproduce = sub.add_parser(
        "reproduce", help="the paper's whole experiment on the packaged data (the main job)",
        description="Alpha sweep, labelling of the training days, training of the imitation network, and "
                    "closed-loop evaluation of imitation learning, the forecast-based MILP and the optimum "
                    "on the test days; prints the paper-style tables and writes results.json, tables.md, "
                    "figures/, policy.npz and dataset.parquet to --out.")
    reproduce.add_argument("--out", default=DEFAULT_OUT, type=_path, metavar="DIR",
                           help=f"output folder (default {DEFAULT_OUT})")
    reproduce.add_argument("--workers", type=POSITIVE_INT, default=1, help="processes for labelling (default 1)")
    reproduce.add_argument("--params", metavar="TOML", type=_path, help="parameter file; default: the paper's values")
    reproduce.add_argument("--quiet", **quiet)
    _add_training_options(reproduce)
    _add_floor_area_option(reproduce)
    reproduce.set_defaults(func=_cmd_reproduce, out_kind="folder", needs=("torch", "pyarrow", "matplotlib"))

    label = sub.add_parser("label", help="solve historical days and write the labelled data set (Parquet)",
                           description="Algorithm 1, step 1: solve every selected day and write one row per "
                                       "hour (outdoor, indoor temperature, price, hour -> optimal power).")
    label.add_argument("--out", required=True, type=_path, metavar="FILE", help="Parquet file to write")
    label.add_argument("--workers", type=POSITIVE_INT, default=1,
                       help="worker processes (default 1); the data set is the same for any number")
    label.add_argument("--engine", choices=ENGINES, default="dask",
                       help="with --workers > 1: a Dask LocalCluster (default; needs hvacil[dask]) or a process pool")
    label.add_argument("--scheduler", metavar="ADDRESS",
                       help="send the days to a running Dask scheduler (e.g. tcp://host:8786) instead")
    label.add_argument("--formulation", choices=FORMULATIONS, default="lp", help="'lp' (default) or 'milp'")
    label.add_argument("--features", choices=list(FEATURE_SETS), default="paper",
                       help="network inputs to store: the paper's four (default), plus the day's later prices, "
                            "plus forecast temperatures")
    label.add_argument("--forecast", choices=FORECAST_NAMES, help="forecast model for --features prices+forecast")
    label.add_argument("--seed", type=SEED, default=0, help="seeds the forecasts and --augment (default 0)")
    label.add_argument("--augment", type=_name_list(AUGMENTATIONS, "augmentation(s)"), metavar="LIST",
                       help="add changed copies of the days, labelled like the others (comma-separated): "
                            + "; ".join(f"{k} ({v})" for k, v in AUGMENTATIONS.items()))
    label.add_argument("--cache-dir", type=_path, metavar="DIR",
                       help="reuse a data set labelled before with the same days, parameters and options "
                            "(kept here by content hash)")
    label.add_argument("--quiet", **quiet)
    _add_period_options(label)
    _add_data_options(label)
    label.set_defaults(func=_cmd_label, out_kind="file", needs=("pyarrow",))

    train = sub.add_parser("train", help="train the imitation network on a labelled data set",
                           description="Algorithm 1, step 2: train the network and save it as one .npz file "
                                       "(weights, scaling, features, parameters, version).")
    train.add_argument("--data", required=True, type=_path, metavar="FILE", help="data set from 'hvacil label'")
    train.add_argument("--out", required=True, type=_path, metavar="FILE", help="model file to write (.npz)")
    train.add_argument("--quiet", **quiet)
    _add_training_options(train)
    train.set_defaults(func=_cmd_train, out_kind="file", needs=("torch", "pyarrow"))

    evaluate = sub.add_parser("evaluate", help="run controllers in closed loop on the test days or your files",
                              description="Closed-loop evaluation of a trained network and any of hvacil's "
                                          "controllers (--controllers) against the perfect-information optimum, on "
                                          "the packaged test days or your own files; writes results.json (with "
                                          "its inputs and their sha256), tables.md and figures/.")
    evaluate.add_argument("--model", type=_path, metavar="FILE",
                          help="model from 'hvacil train' (needed by the imitation controllers)")
    evaluate.add_argument("--controllers", type=_controllers, default=DEFAULT_CONTROLLERS, metavar="LIST",
                          help="comma-separated controllers to run (default: %s). Allowed: %s; module:Name or "
                               "file.py:Name for your own"
                               % (",".join(DEFAULT_CONTROLLERS), "; ".join(f"{k} ({v})"
                                                                         for k, v in CONTROLLER_SPECS.items())))
    evaluate.add_argument("--out", default=DEFAULT_OUT, type=_path, metavar="DIR",
                          help=f"output folder (default {DEFAULT_OUT})")
    evaluate.add_argument("--seed", type=SEED, default=0, help="seeds the forecast errors (default 0)")
    evaluate.add_argument("--allow-mismatch", action="store_true",
                          help="use a model trained for other parameters anyway")
    evaluate.add_argument("--forecast", choices=FORECAST_NAMES,
                          help="forecast the network is given, if it was trained on prices+forecast")
    evaluate.add_argument("--quiet", **quiet)
    _add_period_options(evaluate)
    _add_data_options(evaluate)
    _add_floor_area_option(evaluate)
    evaluate.set_defaults(func=_cmd_evaluate, out_kind="folder", needs=("pyarrow", "matplotlib"))

    fit = sub.add_parser(
        "fit-zone", help="fit a zone model (single or two-node) to a building's log",
        description="Fit SingleZone or TwoNode to a log 'timestamp,indoor_temp_c,outdoor_temp_c,heat_kw' (or "
                    "power_kw with --efficiency) at any regular step, by least squares on simulation error; "
                    "report held-out 1-step and 24-h RMSE and the parameters with their uncertainty; write a "
                    "parameter TOML that every command accepts (--params), a JSON report and a plot of measured "
                    "vs simulated indoor temperature.")
    fit.add_argument("--log", required=True, type=_path, metavar="CSV", help="the building's log")
    fit.add_argument("--model", choices=FIT_MODELS, default="two-node", help="zone model (default %(default)s)")
    fit.add_argument("--efficiency", type=POSITIVE, metavar="ETA",
                     help="heat per unit of electric power: converts power_kw, and is stored in the TOML "
                          "(default 1 with heat_kw)")
    fit.add_argument("--max-power-kw", type=POSITIVE, default=15.0, help="the heater's Pmax for the TOML [kW]")
    fit.add_argument("--held-out-days", type=POSITIVE_INT, default=1,
                     help="days at the end kept out of the fit (default 1)")
    fit.add_argument("--params", metavar="TOML", type=_path,
                     help="comfort, objective and horizon for the written file (default: the paper's)")
    fit.add_argument("--out", required=True, type=_path, metavar="TOML",
                     help="parameter file to write; FILE_fit.json and FILE_fit.png go beside it")
    fit.set_defaults(func=_cmd_fit_zone, out_kind="file", needs=("matplotlib",))

    export = sub.add_parser(
        "export", help="export a trained policy for another runtime (ONNX)",
        description="Write a policy as an ONNX model: raw inputs -> power [kW], unclipped, the input and output "
                    "scaling folded in, the policy's metadata in metadata_props. With onnxruntime installed the "
                    "export is checked against numpy on 2,000 inputs drawn in the trained range.")
    export.add_argument("--model", required=True, type=_path, metavar="FILE", help="model from 'hvacil train'")
    export.add_argument("--format", choices=EXPORT_FORMATS, default="onnx", help="(default %(default)s)")
    export.add_argument("--dtype", choices=EXPORT_DTYPES, default="float64",
                        help="number type of the graph (default %(default)s; float32 differs by ~1e-6 kW)")
    export.add_argument("--out", type=_path, metavar="FILE", help="file to write (default: the model's name, .onnx)")
    export.set_defaults(func=_cmd_export, out_kind="file", needs=("onnx",))

    serve = sub.add_parser(
        "serve", help="run a trained policy as an HTTP JSON controller service",
        description="Serve decisions over HTTP (FastAPI on uvicorn): PUT /prices/DATE with the day's day-ahead "
                    "prices, POST /decision with the measured temperatures; GET /healthz, /model, "
                    "/decision/last. Every request but /healthz needs 'Authorization: Bearer TOKEN', the token "
                    f"from --token-file or ${TOKEN_ENV}. State (prices, last decision) is kept in --state-dir, "
                    "written atomically. Logs are JSON lines on standard error.")
    serve.add_argument("--model", required=True, type=_path, metavar="FILE", help="model from 'hvacil train'")
    serve.add_argument("--params", metavar="TOML", type=_path,
                       help="the building's parameters (default: those stored with the model)")
    serve.add_argument("--allow-mismatch", action="store_true", help="use a model trained for other parameters")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default %(default)s)")
    serve.add_argument("--port", type=_number(int, 1, 65535), default=8000, help="port (default %(default)s)")
    serve.add_argument("--state-dir", type=_path, default=Path("hvacil-serve-state"), metavar="DIR",
                       help="folder of the service's state (default %(default)s)")
    serve.add_argument("--token-file", type=_path, metavar="FILE", help=f"file holding the bearer token "
                       f"(default: ${TOKEN_ENV})")
    serve.add_argument("--log-level", choices=("debug", "info", "warning", "error"), default="info")
    serve.set_defaults(func=_cmd_serve, needs=("fastapi", "uvicorn"))

    from .experiments.stress import STRESS_CASES, STRESS_CONTROLLERS

    stress = sub.add_parser(
        "stress", help="every controller on days outside the training data: colder, warmer, other cities, "
                       "price spikes, negative prices",
        description="The stress suite: the default test days shifted colder and warmer, other cities of the "
                    "packaged Kaggle file, and prices with spikes, negative hours and real-time-like noise; every "
                    "controller against each case's perfect-information optimum, with the network's "
                    "out-of-range steps. Cases: " + "; ".join(f"{k} ({v})" for k, v in STRESS_CASES.items()))
    stress.add_argument("--model", type=_path, metavar="FILE", action="append",
                        help="policy to test (repeatable; tables name each by its file name). Default: train the "
                             "paper's network (as 'hvacil reproduce'), the 'physics' network on days augmented "
                             "with cold and spiked or negative prices, and the 'physics+prices' network on those "
                             "and noisy-price days")
    stress.add_argument("--controllers", type=_controllers, default=STRESS_CONTROLLERS, metavar="LIST",
                        help="comma-separated controllers (default: %s; see 'hvacil evaluate --help')"
                             % ",".join(STRESS_CONTROLLERS))
    stress.add_argument("--cases", type=_name_list(STRESS_CASES, "case(s)"), metavar="LIST",
                        help="comma-separated cases (default: all)")
    stress.add_argument("--params", metavar="TOML", type=_path, help="parameter file; default: the paper's values")
    stress.add_argument("--allow-mismatch", action="store_true", help="use a model trained for other parameters")
    stress.add_argument("--out", default=DEFAULT_OUT + "/stress", type=_path, metavar="DIR",
                        help=f"output folder (default {DEFAULT_OUT}/stress)")
    stress.add_argument("--quiet", **quiet)
    _add_training_options(stress)
    stress.set_defaults(func=_cmd_stress, out_kind="folder", needs=())

    compare = sub.add_parser(
        "compare", help="every controller in every scenario (beyond the paper)",
        description="Trains the imitation variants (paper inputs; later prices with DAgger; with a safety "
                    "layer) for each scenario and evaluates them with the forecast-based MILP, MPC at every "
                    "forecast error level, a hysteresis thermostat and the one-step greedy rule against the "
                    "perfect-information optimum. Heat-pump scenarios run MPC (MILP and LP relaxation for an "
                    "on/off unit), the rules and imitation through a feasibility layer. Writes results.json, "
                    "tables.md and figures/regret.png.")
    compare.add_argument("--scenario", action="append", metavar="NAME",
                         help="a packaged scenario (repeatable; 'all' for every one; default: all but the slow "
                              "on/off heat-pump ones): " + ", ".join(packaged_scenarios()))
    compare.add_argument("--scenario-file", action="append", type=_path, metavar="TOML",
                         help="a scenario file of your own (repeatable)")
    compare.add_argument("--controller", action="append", metavar="SPEC",
                         help="your own controller, evaluated beside hvacil's (repeatable): 'package.module:Name' "
                              "or 'path/to/file.py:Name' (called with the scenario's Parameters), or an entry point "
                              "of the group 'hvacil.controllers'")
    compare.add_argument("--workers", type=POSITIVE_INT, default=len(os.sched_getaffinity(0)),
                         help="processes that run scenarios side by side (default: the cores available, "
                              "%(default)s here); the tables do not depend on it")
    compare.add_argument("--cache-dir", type=_path, metavar="DIR",
                         help="keep the labelled expert data sets here by content hash and reuse them in later runs")
    compare.add_argument("--dagger-warm-epochs", type=COUNT, default=50,
                         help="epochs of each later DAgger round, started from the previous round's network "
                              "(default %(default)s; 0 retrains every round from scratch)")
    compare.add_argument("--dagger-iterations", type=COUNT, default=2, help="DAgger rounds after the first (default 2)")
    compare.add_argument("--out", default=DEFAULT_OUT + "/compare", type=_path, metavar="DIR",
                         help=f"output folder (default {DEFAULT_OUT}/compare)")
    compare.add_argument("--quiet", **quiet)
    _add_training_options(compare, COMPARE_SETTINGS)
    _add_period_options(compare)
    _add_data_options(compare, params=False)  # each scenario brings its parameters
    _add_floor_area_option(compare)
    compare.set_defaults(func=_cmd_compare, out_kind="folder", needs=("torch", "matplotlib"))
    for name, command in sub.choices.items():
        if name != "serve":  # serve has its own, for its JSON logs
            command.add_argument("--log-level", choices=("debug", "info", "warning", "error"),
                                 help="messages on standard error from this level up (default info; warning "
                                      "with --quiet)")
    return parser


def _command_actions(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list:
    sub = next(a for a in parser._actions if a.dest == "command")
    return list(sub.choices[args.command]._actions)


def _one_line(message: str) -> str:
    """A message as one line: control characters (a newline in a file name, say) written as escapes."""
    return "".join(ch if ch.isprintable() or ch == " " else repr(ch)[1:-1] for ch in message)


def _ignore_unraisable(unraisable) -> None:
    """After an interrupt: exceptions in clean-up at exit are not reported (see :func:`main`)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hvacil``; returns the exit status.

    0 ok; 1 the operating system refused (disk full, permission); 2 bad input or solver
    failure (a typed hvacil error); 3 an internal error; 130 interrupted (Ctrl-C).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad argument (already reported in one line)
        return int(exc.code or 0)
    for action in _command_actions(parser, args):
        # argparse takes "--opt=--" as no value at all (an empty list) and skips the option's type
        if (isinstance(action, argparse._StoreAction) and action.type is not None and action.nargs is None
                and isinstance(getattr(args, action.dest, None), list)):
            print(f"hvacil: error: hvacil {args.command}: argument {action.option_strings[0]}: '--'; allowed: a value "
                  f"(see 'hvacil {args.command} --help')", file=sys.stderr)
            return 2
    _configure_logging(args)
    try:
        for module in getattr(args, "needs", ()):  # before any work: a missing extra is one line, not a late crash
            require(module, f"hvacil {args.command}")
        if getattr(args, "out_kind", None) and getattr(args, "out", None) is not None:
            check_writable(args.out, args.out_kind)  # before any work too: not a refusal after minutes of it
        return int(args.func(args))
    except HvacilError as exc:
        print(f"hvacil: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hvacil: interrupted; files already written are complete, none is half-written", file=sys.stderr)
        # A library's own clean-up at exit can fail after an interrupt (Dask's, for a LocalCluster stopped while
        # its workers were starting) and would print a traceback after this line: the line is the report.
        sys.unraisablehook = _ignore_unraisable
        return 130
    except BrokenPipeError:  # the reader of the output went away (hvacil solve | head): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the interpreter's final flush does not fail again
        return 1
    except OSError as exc:  # a full disk, a folder without write permission, ...
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"hvacil: error: {_one_line(str(exc.strerror or exc) + where)}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug in hvacil: one line, not a traceback, and how to see more
        print(f"hvacil: internal error: {type(exc).__name__}: {_one_line(str(exc))} (please report it; run with "
              "HVACIL_TRACEBACK=1 for the traceback)", file=sys.stderr)
        if os.environ.get("HVACIL_TRACEBACK"):
            raise
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
