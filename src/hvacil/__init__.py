"""hvacil: MILP-based imitation learning for HVAC control."""

from .datasets import (Day, DaySet, build_days, load_default_test_days, load_default_train_days,
                       read_kaggle_temperature, read_price_csv, read_temperature_csv)
from .errors import ConfigError, DataError, ModelMismatchError, SolverError
from .optimize import DayOptimizer, Schedule, SolveStatus, solve_day, solve_days
from .params import PAPER, ComfortBand, Horizon, Parameters, Zone, read_parameters
from .thermal import simulate_indoor_temp, step_indoor_temp

from ._version import __version__

__all__ = [
    "__version__", "PAPER", "ComfortBand", "ConfigError", "DataError", "Day", "DayOptimizer", "DaySet", "Horizon",
    "ModelMismatchError", "Parameters", "Schedule", "SolveStatus", "SolverError", "Zone", "build_days",
    "load_default_test_days", "load_default_train_days", "read_kaggle_temperature", "read_parameters",
    "read_price_csv", "read_temperature_csv", "simulate_indoor_temp", "solve_day", "solve_days",
    "step_indoor_temp",
]
