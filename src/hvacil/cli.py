"""The ``hvacil`` command line: solve a day, sweep alpha, and run the imitation-learning pipeline."""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
from pathlib import Path
from typing import Sequence

from . import __version__
from .datasets import (DaySet, build_days, load_default_days, load_default_test_days, load_default_train_days,
                       read_price_csv, read_temperature_file)
from .errors import DataError, HvacilError
from .files import write_json_atomic, write_text_atomic
from .optimize import FORMULATIONS, DayOptimizer
from .params import PAPER, Parameters, read_parameters
from .sweep import run_alpha_sweep
from .units import celsius_to_fahrenheit

DEFAULT_OUT = "hvacil-output"


def _add_data_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("data (default: the packaged Detroit temperatures and Michigan prices)")
    group.add_argument("--temperature", metavar="FILE", type=Path,
                       help="outdoor temperatures: Kaggle's temperature.csv layout (Kelvin, UTC) or a long CSV "
                            "'timestamp,outdoor_temp_c' with UTC offsets")
    group.add_argument("--city", metavar="NAME", help="column of a Kaggle-layout file (default Detroit)")
    group.add_argument("--prices", metavar="FILE", type=Path,
                       help="day-ahead prices 'timestamp,price_usd_per_mwh' with UTC offsets")
    group.add_argument("--price-year", type=int, metavar="YEAR",
                       help="pair each temperature day with the price day of the same date in YEAR "
                            "(default with your files: the same date)")
    group.add_argument("--drop-incomplete", action="store_true",
                       help="drop days with missing hours or without a price day, and report how many "
                            "(default: refuse them and list them)")
    parser.add_argument("--params", metavar="TOML", type=Path,
                        help="parameter file (zone, comfort, objective, horizon); default: the paper's values")


def _params(args: argparse.Namespace) -> Parameters:
    return read_parameters(args.params) if args.params else PAPER


def _user_days(args: argparse.Namespace, start=None, end=None, exclude_months=(6, 7, 8)) -> DaySet | None:
    if args.temperature is None and args.prices is None:
        if args.city is not None or args.price_year is not None:
            raise DataError("--city and --price-year need --temperature and --prices")
        return None
    if args.temperature is None or args.prices is None:
        raise DataError("give both --temperature FILE and --prices FILE (or neither, for the packaged data)")
    policy = "drop" if args.drop_incomplete else "raise"
    temperature = read_temperature_file(args.temperature, args.city, on_incomplete=policy)
    prices = read_price_csv(args.prices, on_incomplete=policy)
    days = build_days(temperature, prices, price_year=args.price_year, start=start, end=end,
                      exclude_months=exclude_months, on_incomplete=policy)
    if policy == "drop":
        print(f"hvacil: {days.report.describe()}", file=sys.stderr)
    if not len(days):
        raise DataError(f"{args.temperature}: no complete day in the selected period")
    return days


def _cmd_solve(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args, start=args.date, end=args.date, exclude_months=())
    if days is None:
        days = load_default_days(args.date)
        if not len(days):
            raise DataError(f"no packaged day {args.date}; the packaged data cover 2010-01-02..2011-01-03 "
                            "and 2016-12-01..2017-11-29")
    day = days[0]
    schedule = DayOptimizer(params, formulation=args.formulation).solve_day(day, args.initial_temp)
    table = schedule.to_pandas()
    summary = {
        "date": day.date.isoformat(), "price_date": day.price_date.isoformat() if day.price_date else None,
        "formulation": args.formulation, "status": schedule.status.value,
        "cost_cents": schedule.cost_cents, "discomfort_kh": schedule.discomfort_kh,
        "objective_cents": schedule.objective_cents, "solve_time_ms": schedule.solve_time_s * 1e3,
        "final_indoor_temp_c": float(schedule.indoor_temp_c[-1]),
    }
    if args.format == "json":
        print(json.dumps({**summary, "hours": table.to_dict(orient="records")}, indent=2))
        return 0
    print(f"{day.date} (prices of {summary['price_date']}), {args.formulation.upper()}, "
          f"status {schedule.status.value}, solved in {summary['solve_time_ms']:.2f} ms")
    print(table.to_string(index=False, float_format=lambda v: f"{v:9.3f}"))
    print(f"cost {schedule.cost_cents:.3f} cents, discomfort {schedule.discomfort_kh:.3f} K·h, "
          f"objective {schedule.objective_cents:.3f} cents, T[25] {summary['final_indoor_temp_c']:.2f} °C")
    return 0


def _cmd_alpha_sweep(args: argparse.Namespace) -> int:
    params = _params(args)
    days = _user_days(args)
    if days is None:
        days = load_default_train_days().concat(load_default_test_days())
    result = run_alpha_sweep(days, params, args.alpha, formulation=args.formulation)
    table = result.to_pandas()
    out = Path(args.out)
    write_text_atomic(out / "alpha_sweep.csv", table.to_csv(index=False))
    write_json_atomic(out / "alpha_sweep.json", {"n_days": result.n_days, "rows": table.to_dict(orient="records")})
    print(format_alpha_table(table, result.n_days))
    print(f"\nwritten: {out / 'alpha_sweep.csv'}, {out / 'alpha_sweep.json'}")
    return 0


def format_alpha_table(table, n_days: int) -> str:
    """The alpha sweep as a Markdown table beside the paper's values."""
    lines = [f"Effects of alpha over {n_days} days (indoor temperature of slots 2..24)", "",
             "| alpha [c/(°F·h)] | alpha [c/(K·h)] | indoor °C (°F) min-max | energy cost [cents] | "
             "discomfort [K·h] | paper °C min-max | paper cost [cents] |",
             "|---:|---:|---|---:|---:|---|---:|"]
    for row in table.itertuples():
        lo_f, hi_f = celsius_to_fahrenheit([row.indoor_temp_min_c, row.indoor_temp_max_c])
        lines.append(
            f"| {row.alpha_cents_per_f_h:g} | {row.alpha_cents_per_kh:g} | {row.indoor_temp_min_c:.1f}-"
            f"{row.indoor_temp_max_c:.1f} ({lo_f:.1f}-{hi_f:.1f}) | {row.energy_cost_cents:.1f} | "
            f"{row.discomfort_kh:.2f} | {row.paper_indoor_temp_min_c:g}-{row.paper_indoor_temp_max_c:g} | "
            f"{row.paper_energy_cost_cents:g} |")
    return "\n".join(lines)


def _date(text: str) -> dt.date:
    try:
        return dt.date.fromisoformat(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a date; allowed: YYYY-MM-DD") from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hvacil``."""
    parser = argparse.ArgumentParser(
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
    solve.add_argument("--initial-temp", type=float, metavar="DEG_C",
                       help="indoor temperature at 00:00 [°C] (default: the outdoor temperature then)")
    solve.add_argument("--format", choices=("table", "json"), default="table", help="output format")
    _add_data_options(solve)
    solve.set_defaults(func=_cmd_solve)

    sweep = sub.add_parser("alpha-sweep", help="reproduce the paper's table of the effects of alpha",
                           description="Solve every default day (training and test) for alpha = 1..5 "
                                       "cents/(°F·h) and tabulate the indoor temperature range and total "
                                       "energy cost, beside the paper's values.")
    sweep.add_argument("--alpha", type=float, nargs="+", default=[1.0, 2.0, 3.0, 4.0, 5.0],
                       metavar="A", help="alpha values in the paper's unit, cents/(°F·h)")
    sweep.add_argument("--formulation", choices=FORMULATIONS, default="lp", help="'lp' (default) or 'milp'")
    sweep.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                       help=f"where alpha_sweep.csv and alpha_sweep.json go (default {DEFAULT_OUT})")
    _add_data_options(sweep)
    sweep.set_defaults(func=_cmd_alpha_sweep)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hvacil``; returns the exit status (0 ok, 2 bad input or solver failure)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HvacilError as exc:
        print(f"hvacil: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
