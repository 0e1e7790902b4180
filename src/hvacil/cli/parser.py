"""The ``hvacil`` argument parser: every subcommand, its options and their types (each error is one line)."""

from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import re
from pathlib import Path
from typing import Callable

from .._version import __version__
from ..data import parse_months
from ..data.augment import AUGMENTATIONS
from ..control.plugins import PluginSpec, parse_option
from ..errors import ConfigError, DataError
from ..experiments.controllers import CONTROLLER_SPECS, DEFAULT_CONTROLLERS, parse_controller_list
from ..experiments.learning_curve import parse_day_counts
from ..rl import ALGORITHMS, DEFAULT_EVALUATIONS, DEFAULT_STEPS, parse_algorithms
from ..export import DTYPES as EXPORT_DTYPES, FORMATS as EXPORT_FORMATS
from ..fitting import FIT_MODELS
from ..forecasts import FORECAST_NAMES
from ..learning.labelling import CHAINS, ENGINES
from ..learning.network import LOSSES, SCHEDULES, TrainingSettings
from ..optimize import FORMULATIONS
from ..policy.features import FEATURE_SETS
from ..experiments.compare import COMPARE_SETTINGS
from ..experiments.scenario import packaged_scenarios
from ..serve import TOKEN_ENV
from . import commands
from .commands import DEFAULT_OUT, EQUIPMENT_OUTDOOR_C

#: What a report folder holds (reproduce, evaluate).
REPORT_FILES = ("results.json", "tables.md", "trajectories.parquet", "figures")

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


def _address(text: str) -> str:
    """An argparse type for ``--scheduler``: a Dask address ``scheme://host:port``, the port 1-65535."""
    found = re.fullmatch(r"(tcp|tls|ucx|ws|wss)://([A-Za-z0-9._-]+|\[[0-9A-Fa-f:]+\]):(\d{1,5})", text.strip())
    if not found or not 1 <= int(found.group(3)) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: a Dask scheduler address such as tcp://host:8786 or "
                                         "tls://host:8786 (a port from 1 to 65535)")
    return text.strip()


def _host_port(text: str) -> str:
    """An argparse type for ``--dashboard``: ``host:port``, the port 1-65535."""
    host, _, port = text.strip().rpartition(":")
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: HOST:PORT such as 127.0.0.1:8787 (a port from 1 to "
                                         "65535)")
    return text.strip()


def _checked_by(parse: Callable[[str], object]) -> Callable[[str], object]:
    """An argparse type from a library parser: its ConfigError becomes argparse's one-line refusal."""

    def argument_type(text: str):
        try:
            return parse(text)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    argument_type.__doc__ = parse.__doc__
    return argument_type


#: ``--controllers``: the checked list of specs; ``--drl``: of algorithms; ``learning-curve --days``: day counts.
_controllers = _checked_by(parse_controller_list)
_algorithms = _checked_by(parse_algorithms)
_day_counts = _checked_by(parse_day_counts)


class _ControllerAction(argparse.Action):
    """``--controller SPEC``: a user's controller, with no options yet."""

    def __call__(self, parser, namespace, values, option_string=None):
        items = list(getattr(namespace, self.dest) or [])
        items.append(PluginSpec(values, {}))
        setattr(namespace, self.dest, items)


class _ControllerOptionAction(argparse.Action):
    """``--controller-option KEY=VALUE``: an option of the ``--controller`` before it (compare) or of the user's
    controller in ``--controllers`` (evaluate)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            key, value = parse_option(values)
        except ConfigError as exc:
            parser.error(str(exc))
        if self.dest == "controller":  # compare: the option belongs to the last --controller
            items = getattr(namespace, "controller", None)
            if not items:
                parser.error(f"--controller-option {values}: give it after the --controller it is for")
            items[-1].options[key] = value
        else:
            options = dict(getattr(namespace, self.dest) or {})
            options[key] = value
            setattr(namespace, self.dest, options)


def _seeds(text: str) -> tuple[int, ...]:
    """An argparse type for ``--seeds``: distinct integers 0..2**32-1, comma-separated."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items or any(not t.isdigit() or int(t) >= 2 ** 32 for t in items) or len(set(items)) != len(items):
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: distinct seeds 0..4294967295, comma-separated")
    return tuple(int(t) for t in items)


def _temperatures(text: str) -> tuple[float, ...]:
    """An argparse type for ``--outdoor``: comma-separated temperatures -90..80 °C."""
    try:
        values = tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        values = ()
    if not values or any(not -90 <= v <= 80 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}; allowed: comma-separated temperatures from -90 to 80 [°C]")
    return values


POSITIVE_INT = _number(int, 1)


COUNT = _number(int, 0)


SEED = _number(int, 0, 2 ** 32 - 1)


POSITIVE = _number(float, 0, strict_low=True)


TEMPERATURE = _number(float, -90, 80, what=" [°C]")


SENSOR_NOISE = _number(float, 0, 10, strict_low=True, what=" [K]")


class _Parser(argparse.ArgumentParser):
    """argparse with hvacil's error contract: one line ``hvacil: error: ...`` on standard error, exit status 2."""

    def error(self, message: str):
        command = self.prog.removeprefix("hvacil").strip()
        where = f"hvacil {command}: " if command else ""
        self.exit(2, f"hvacil: error: {where}{_one_line(message)} (see '{self.prog} --help')\n")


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


def _add_drl_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``--drl``, ``--drl-steps`` and ``--drl-checkpoints`` (compare, learning-curve)."""
    parser.add_argument("--drl", type=_algorithms, metavar="LIST", default=(),
                        help=f"{what}: a comma-separated list of {', '.join(ALGORITHMS)}")
    parser.add_argument("--drl-steps", type=POSITIVE_INT, metavar="N",
                        help="environment steps per agent (default: "
                             + ", ".join(f"{n} for {ALGORITHMS[a]}" for a, n in DEFAULT_STEPS.items()) + ")")
    parser.add_argument("--drl-checkpoints", type=POSITIVE_INT, default=DEFAULT_EVALUATIONS, metavar="N",
                        help="checkpoints per agent, evenly spaced; the one with the lowest regret on the validation "
                             "days is the agent (default %(default)s)")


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
    solve.set_defaults(func=commands.cmd_solve)

    unit = sub.add_parser("equipment", help="print the unit's performance at outdoor temperatures",
                          description="Print what the parameters' heating (and cooling) unit can do at each outdoor "
                                      "temperature: heat per kW (COP) and the most heat, its electric power, and "
                                      "where it cools the EER and the most heat it removes.")
    unit.add_argument("--params", metavar="TOML", type=_path,
                      help="parameter file with an [equipment] table; default: the paper's values")
    unit.add_argument("--outdoor", type=_temperatures, metavar="LIST", default=EQUIPMENT_OUTDOOR_C,
                      help="outdoor temperatures [°C], comma-separated; a list that starts below 0 as "
                           "--outdoor=-7,35 (default: "
                           f"{','.join(f'{t:g}' for t in EQUIPMENT_OUTDOOR_C)})")
    unit.add_argument("--format", choices=("table", "json"), default="table", help="output format")
    unit.set_defaults(func=commands.cmd_equipment)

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
    sweep.set_defaults(func=commands.cmd_alpha_sweep, out_kind="folder",
                       writes=("alpha_sweep.csv", "alpha_sweep.json"))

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
    reproduce.set_defaults(func=commands.cmd_reproduce, out_kind="folder",
                           writes=("policy.npz", "dataset.parquet", *REPORT_FILES),
                           needs=("torch", "pyarrow", "matplotlib"))

    label = sub.add_parser("label", help="solve historical days and write the labelled data set (Parquet)",
                           description="Algorithm 1, step 1: solve every selected day and write one row per "
                                       "hour (outdoor, indoor temperature, price, hour -> optimal power).")
    label.add_argument("--out", required=True, type=_path, metavar="FILE", help="Parquet file to write")
    label.add_argument("--workers", type=POSITIVE_INT, default=1,
                       help="worker processes (default 1); the data set is the same for any number")
    label.add_argument("--chain", choices=CHAINS, default="whole",
                       help="continuous operation: label the days as one chain (default) or as independent weekly "
                            "pieces that the workers share, each started from the optimum of the day before it "
                            "(the labels change near the cuts)")
    label.add_argument("--node-limit", type=POSITIVE_INT, metavar="N",
                       help="an on/off unit's MILP: stop each day's branch and bound after N nodes and label with "
                            "its incumbent (the same labels on any machine; the written set records the largest "
                            "gap); default: every day proven optimal")
    label.add_argument("--engine", choices=ENGINES, default="dask",
                       help="with --workers > 1: a Dask LocalCluster (default; needs hvacil[dask]) or a process pool")
    label.add_argument("--scheduler", metavar="ADDRESS", type=_address,
                       help="send the days to a running Dask scheduler (e.g. tcp://host:8786) instead; what it "
                            "exposes is its own (see the docs' deployment page: Dask's TLS security)")
    label.add_argument("--dashboard", metavar="HOST:PORT", type=_host_port,
                       help="with --workers > 1 on Dask: serve the LocalCluster's dashboard there (default: no "
                            "dashboard; it has no authentication, so give a loopback address such as "
                            "127.0.0.1:8787). The scheduler and workers always listen on loopback only")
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
    label.set_defaults(func=commands.cmd_label, out_kind="file", needs=("pyarrow",))

    train = sub.add_parser("train", help="train the imitation network on a labelled data set",
                           description="Algorithm 1, step 2: train the network and save it as one .npz file "
                                       "(weights, scaling, features, parameters, version).")
    train.add_argument("--data", required=True, type=_path, metavar="FILE", help="data set from 'hvacil label'")
    train.add_argument("--out", required=True, type=_path, metavar="FILE", help="model file to write (.npz)")
    train.add_argument("--quiet", **quiet)
    _add_training_options(train)
    train.set_defaults(func=commands.cmd_train, out_kind="file", needs=("torch", "pyarrow"))

    evaluate = sub.add_parser("evaluate", help="run controllers in closed loop on the test days or your files",
                              description="Closed-loop evaluation of a trained network and any of hvacil's "
                                          "controllers (--controllers) against the perfect-information optimum, on "
                                          "the packaged test days or your own files; writes results.json (with "
                                          "its inputs and their sha256), tables.md and figures/.")
    evaluate.add_argument("--model", type=_path, metavar="FILE",
                          help="model from 'hvacil train' (needed by the imitation controllers)")
    evaluate.add_argument("--decision-time-limit", type=POSITIVE, metavar="SECONDS",
                          help="refuse a decision of your own controller that takes longer (default: no limit)")
    evaluate.add_argument("--controllers", type=_controllers, default=DEFAULT_CONTROLLERS, metavar="LIST",
                          help="comma-separated controllers to run (default: %s). Allowed: %s; module:Name or "
                               "file.py:Name for your own"
                               % (",".join(DEFAULT_CONTROLLERS), "; ".join(f"{k} ({v})"
                                                                         for k, v in CONTROLLER_SPECS.items())))
    evaluate.add_argument("--controller-option", action=_ControllerOptionAction, dest="controller_options",
                          metavar="KEY=VALUE",
                          help="a keyword argument for the factory of your own controller in --controllers "
                               "(repeatable; the value read as TOML where it is a number, true/false, a quoted "
                               "string or a list, else as text): --controller-option model=sac.zip")
    evaluate.add_argument("--out", default=DEFAULT_OUT, type=_path, metavar="DIR",
                          help=f"output folder (default {DEFAULT_OUT})")
    evaluate.add_argument("--seed", type=SEED, default=0, help="seeds the forecast errors (default 0)")
    evaluate.add_argument("--allow-mismatch", action="store_true",
                          help="use a model trained for other parameters anyway")
    evaluate.add_argument("--forecast", choices=FORECAST_NAMES,
                          help="forecast the network is given, if it was trained on prices+forecast")
    evaluate.add_argument("--scenario", metavar="NAME", choices=list(packaged_scenarios()),
                          help="run a packaged scenario's building, tariff, sun and people instead of --params: "
                               + ", ".join(packaged_scenarios()))
    evaluate.add_argument("--quiet", **quiet)
    _add_period_options(evaluate)
    _add_data_options(evaluate)
    _add_floor_area_option(evaluate)
    evaluate.set_defaults(func=commands.cmd_evaluate, out_kind="folder", writes=REPORT_FILES,
                          needs=("pyarrow", "matplotlib"))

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
    fit.add_argument("--sensor-noise-k", type=SENSOR_NOISE, metavar="K",
                     help="the air-temperature sensor's noise (standard deviation) [K]: the written file then "
                          "estimates the state from the air temperature ([measurement], a Kalman filter whose "
                          "process noise is the held-out 1-step error less the sensor's share)")
    fit.add_argument("--out", required=True, type=_path, metavar="TOML",
                     help="parameter file to write; FILE_fit.json and FILE_fit.png go beside it")
    fit.set_defaults(func=commands.cmd_fit_zone, out_kind="file", writes_beside=commands.FIT_ZONE_BESIDE,
                     needs=("matplotlib",))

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
    export.set_defaults(func=commands.cmd_export, out_kind="file", needs=("onnx",))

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
    serve.set_defaults(func=commands.cmd_serve, needs=("fastapi", "uvicorn"))

    from ..experiments.stress import STRESS_CASES, STRESS_CONTROLLERS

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
                             "with cold and spiked or negative prices, the 'physics+prices' network on those "
                             "and noisy-price days, and the same on household price levels too (--augment levels)")
    stress.add_argument("--controllers", type=_controllers, default=STRESS_CONTROLLERS, metavar="LIST",
                        help="comma-separated controllers (default: %s; see 'hvacil evaluate --help')"
                             % ",".join(STRESS_CONTROLLERS))
    stress.add_argument("--cases", type=_name_list(STRESS_CASES, "case(s)"), metavar="LIST",
                        help="comma-separated cases (default: all; the hot cases, on summer days, only for a unit "
                             "that cools)")
    stress.add_argument("--params", metavar="TOML", type=_path, help="parameter file; default: the paper's values")
    stress.add_argument("--allow-mismatch", action="store_true", help="use a model trained for other parameters")
    stress.add_argument("--out", default=DEFAULT_OUT + "/stress", type=_path, metavar="DIR",
                        help=f"output folder (default {DEFAULT_OUT}/stress)")
    stress.add_argument("--quiet", **quiet)
    _add_training_options(stress)
    stress.set_defaults(func=commands.cmd_stress, out_kind="folder",
                        writes=("results.json", "tables.md", *commands.STRESS_POLICY_FILES), needs=())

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
                         help="a scenario file of your own (repeatable); without --scenario only your files run")
    compare.add_argument("--decision-time-limit", type=POSITIVE, metavar="SECONDS",
                         help="refuse a decision of your own controller that takes longer (default: no limit)")
    compare.add_argument("--controller", action=_ControllerAction, metavar="SPEC",
                         help="your own controller, evaluated beside hvacil's (repeatable): 'package.module:Name' "
                              "or 'path/to/file.py:Name' (called with the scenario's Parameters), or an entry point "
                              "of the group 'hvacil.controllers'")
    compare.add_argument("--controller-option", action=_ControllerOptionAction, dest="controller",
                         metavar="KEY=VALUE",
                         help="a keyword argument for the factory of the --controller before it (repeatable; the "
                              "value read as TOML where it is a number, true/false, a quoted string or a list, else "
                              "as text): --controller agent.py:Agent --controller-option model=sac.zip")
    _add_drl_options(compare, "also train deep-RL agents (stable-baselines3, the [rl] extra) on each scenario's "
                              "training days and add their rows (slow: minutes per agent; not in the default "
                              "comparison)")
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
    compare.set_defaults(func=commands.cmd_compare, out_kind="folder", writes=("results.json", "tables.md", "figures"),
                         needs=("torch", "matplotlib"))
    curve = sub.add_parser(
        "learning-curve", help="imitation's regret against labelled days, deep RL's against environment steps",
        description="For each scenario: the richest imitation variant trained on N of the training days (drawn "
                    "as whole weeks with each seed) and run on the test days, for every N of --days; with --drl, "
                    "stable-baselines3 agents trained on the training days with checkpoints chosen on the "
                    "validation days, their test regret at every checkpoint. Writes results.json, tables.md and "
                    "figures/learning_curve.png.")
    curve.add_argument("--scenario", action="append", metavar="NAME", choices=list(packaged_scenarios()),
                       help="a packaged scenario with an ideal heater or an on/off heat pump (repeatable; "
                            "default paper)")
    curve.add_argument("--days", type=_day_counts, default=("14", "28", "56", "112", "all"), metavar="LIST",
                       help="training-day counts (default 14,28,56,112,all)")
    curve.add_argument("--seeds", type=_seeds, default=(0,), metavar="LIST",
                       help="seeds of the day draws, the networks and the agents (default 0)")
    _add_drl_options(curve, "deep-RL agents to train as well (the [rl] extra), their test regret at every "
                            "checkpoint")
    curve.add_argument("--node-limit", type=POSITIVE_INT, metavar="N",
                       help="an on/off unit's scenario: label with each day's MILP stopped after N branch-and-bound "
                            "nodes (its incumbent) instead of the scenario's own setting (see 'hvacil label "
                            "--node-limit'); the test regret is against the proven optimum either way")
    curve.add_argument("--workers", type=POSITIVE_INT, default=len(os.sched_getaffinity(0)),
                       help="processes that run the curves' jobs side by side (default: the cores available, "
                            "%(default)s here); the results do not depend on it")
    curve.add_argument("--cache-dir", type=_path, metavar="DIR",
                       help="keep the labelled expert data sets here by content hash and reuse them in later runs")
    curve.add_argument("--out", default=DEFAULT_OUT + "/learning-curve", type=_path, metavar="DIR",
                       help=f"output folder (default {DEFAULT_OUT}/learning-curve)")
    curve.add_argument("--quiet", **quiet)
    curve.set_defaults(func=commands.cmd_learning_curve, out_kind="folder",
                       writes=("results.json", "tables.md", "figures"), needs=("torch", "matplotlib"))
    for name, command in sub.choices.items():
        if name != "serve":  # serve has its own, for its JSON logs
            command.add_argument("--log-level", choices=("debug", "info", "warning", "error"),
                                 help="messages on standard error from this level up (default info; warning "
                                      "with --quiet)")
    return parser


def _one_line(message: str) -> str:
    """A message as one line: control characters (a newline in a file name, say) written as escapes."""
    return "".join(ch if ch.isprintable() or ch == " " else repr(ch)[1:-1] for ch in message)
