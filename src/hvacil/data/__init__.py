"""Data in: real hourly series read from files, cut into Days, paired with prices; the packaged days."""

from .days import (EST, HOURS_PER_DAY, SEASONS, SPLITS, SUMMER_PERIODS, VALIDATION_PERIOD, Day, DayReport, DaySet,
                   build_days, episode_air_temps, episode_inputs, hold_hourly, join_days, load_default_days,
                   load_default_test_days, load_default_train_days, load_default_validation_days, load_packaged_days,
                   load_split, packaged_coverage, packaged_path, parse_months)
from .readers import (HourlySeries, ZoneLog, read_kaggle_temperature, read_price_csv, read_temperature_csv,
                      read_temperature_file, read_zone_log)

__all__ = [
    "EST", "HOURS_PER_DAY", "SEASONS", "SPLITS", "SUMMER_PERIODS", "VALIDATION_PERIOD",
    "load_default_validation_days", "load_split",
    "Day", "DayReport", "DaySet", "HourlySeries", "build_days", "episode_air_temps", "episode_inputs",
    "hold_hourly", "join_days", "load_default_days", "load_default_test_days", "load_default_train_days",
    "load_packaged_days", "packaged_coverage", "packaged_path", "parse_months", "read_kaggle_temperature",
    "read_price_csv", "read_temperature_csv", "read_temperature_file", "ZoneLog", "read_zone_log",
]
