"""Days: hourly series cut into 00:00-24:00 EST days, paired with price days; the packaged scenario's days."""

from __future__ import annotations

import datetime as dt
import functools
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from .._lazy import require
from ..errors import ConfigError, DataError
from .readers import (PACKAGED_FILES, HourlySeries, OnIncomplete, read_kaggle_temperature, read_price_csv,
                      read_temperature_csv)

HOURS_PER_DAY = 24
#: Day-ahead prices and daily episodes run on Eastern Standard Time all year (UTC-5, no DST).
EST = dt.timezone(dt.timedelta(hours=-5), "EST")

@dataclass(frozen=True, slots=True)
class Day:
    """One day 00:00-24:00 EST: 24 hourly outdoor temperatures [°C] and prices [cents/kWh].

    With sun and people (:func:`hvacil.data.gains.apply_gains`), ``outdoor_temp_c`` is the
    sol-air temperature the zone model takes (:meth:`hvacil.model.ZoneModel.sol_air_c`) and
    ``solar_gain_k`` and ``internal_gain_k`` are what the sun and the internal gains add to
    the outdoor temperature in it [K]; ``None`` without them.
    """

    date: dt.date
    outdoor_temp_c: np.ndarray
    price_cents_per_kwh: np.ndarray
    price_date: dt.date | None = None
    solar_gain_k: np.ndarray | None = None
    internal_gain_k: np.ndarray | None = None

    def __post_init__(self) -> None:
        names = ["outdoor_temp_c", "price_cents_per_kwh"]
        names += [n for n in ("solar_gain_k", "internal_gain_k") if getattr(self, n) is not None]
        for name in names:
            arr = np.array(getattr(self, name), dtype=float)
            if arr.ndim != 1 or not np.all(np.isfinite(arr)):
                raise DataError(f"day {self.date}: {name} must be a 1-D array of finite numbers")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.outdoor_temp_c.shape != self.price_cents_per_kwh.shape:
            raise DataError(
                f"day {self.date}: {self.outdoor_temp_c.size} temperatures but "
                f"{self.price_cents_per_kwh.size} prices; both must have one value per hour")
        for name in names[2:]:
            if getattr(self, name).shape != self.outdoor_temp_c.shape:
                raise DataError(f"day {self.date}: {getattr(self, name).size} values of {name} for "
                                f"{self.outdoor_temp_c.size} hours; allowed: one per hour")

    @property
    def hours(self) -> int:
        """Number of hourly slots [h]."""
        return int(self.outdoor_temp_c.size)

    @property
    def air_temp_c(self) -> np.ndarray:
        """The outdoor air temperature of each hour [°C]: ``outdoor_temp_c`` without what the sun and the internal
        gains add to it (the temperature a heat pump's COP and limits follow); ``outdoor_temp_c`` itself without
        them."""
        air = self.outdoor_temp_c
        for gain in (self.solar_gain_k, self.internal_gain_k):
            if gain is not None:
                air = air - gain
        return air


@dataclass(frozen=True, slots=True)
class DayReport:
    """What building days left out, so that nothing is dropped silently."""

    boundary_hours_trimmed: int = 0
    incomplete_days_dropped: tuple[dt.date, ...] = ()
    unpaired_days_dropped: tuple[dt.date, ...] = ()
    #: Hours of the price file outside its full EST days (the temperature file's are ``boundary_hours_trimmed``).
    price_hours_trimmed: int = 0
    #: Days in the selected period left out by the month filter (June-August by default).
    month_filtered_days: tuple[dt.date, ...] = ()
    #: The months left out.
    excluded_months: tuple[int, ...] = ()

    def describe(self) -> str:
        """One line for logs: every day left out and every hour trimmed."""
        parts = [f"{self.boundary_hours_trimmed} temperature hours and {self.price_hours_trimmed} price hours "
                 "outside full EST days trimmed at the file ends"]
        if self.month_filtered_days:
            months = ", ".join(MONTH_NAMES[m - 1] for m in self.excluded_months)
            parts.append(f"{len(self.month_filtered_days)} days of {months} left out (--months to choose)")
        if self.incomplete_days_dropped:
            parts.append(f"{len(self.incomplete_days_dropped)} days with missing hours dropped")
        if self.unpaired_days_dropped:
            parts.append(f"{len(self.unpaired_days_dropped)} days without a price day dropped")
        return "; ".join(parts)


@dataclass(frozen=True, slots=True)
class DaySet:
    """An ordered collection of Days with their arrays stacked, and the report of how they were built."""

    days: tuple[Day, ...]
    report: DayReport = field(default_factory=DayReport)

    def __len__(self) -> int:
        return len(self.days)

    def __iter__(self):
        return iter(self.days)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return DaySet(self.days[index], self.report)
        return self.days[index]

    @property
    def dates(self) -> list[dt.date]:
        return [d.date for d in self.days]

    @property
    def outdoor_temp_c(self) -> np.ndarray:
        """Outdoor temperatures, shape (days, hours) [°C]."""
        return np.stack([d.outdoor_temp_c for d in self.days]) if self.days else np.empty((0, HOURS_PER_DAY))

    @property
    def price_cents_per_kwh(self) -> np.ndarray:
        """Prices, shape (days, hours) [cents/kWh]."""
        return np.stack([d.price_cents_per_kwh for d in self.days]) if self.days else np.empty((0, HOURS_PER_DAY))

    @property
    def initial_temp_c(self) -> np.ndarray:
        """The paper's initial indoor temperature of each day: the outdoor temperature at 00:00 [°C]."""
        return self.outdoor_temp_c[:, 0].copy()

    def concat(self, other: "DaySet") -> "DaySet":
        """This set followed by ``other``, reports merged."""
        a, b = self.report, other.report
        return DaySet(
            self.days + other.days,
            DayReport(
                a.boundary_hours_trimmed + b.boundary_hours_trimmed,
                a.incomplete_days_dropped + b.incomplete_days_dropped,
                a.unpaired_days_dropped + b.unpaired_days_dropped,
                a.price_hours_trimmed + b.price_hours_trimmed,
                a.month_filtered_days + b.month_filtered_days,
                tuple(sorted(set(a.excluded_months) | set(b.excluded_months))),
            ),
        )

    def to_pandas(self) -> pd.DataFrame:
        """Long table: one row per day and hour."""
        n = len(self.days)
        return pd.DataFrame({
            "date": np.repeat(self.dates, HOURS_PER_DAY),
            "hour": np.tile(np.arange(HOURS_PER_DAY), n),
            "outdoor_temp_c": self.outdoor_temp_c.ravel(),
            "price_cents_per_kwh": self.price_cents_per_kwh.ravel(),
        })


def hold_hourly(values, step_h: float) -> np.ndarray:
    """Hourly values held over every step of their hour, along the last axis (step_h divides an hour)."""
    return np.repeat(np.asarray(values, dtype=float), int(round(1.0 / step_h)), axis=-1)


def episode_inputs(day: Day, hours: int, step_h: float) -> tuple[np.ndarray, np.ndarray]:
    """Outdoor temperature [°C] and price [cents/kWh] per step of the first ``hours`` of ``day``.

    Raises
    ------
    ConfigError
        If the horizon is longer than the day (join consecutive days with :func:`join_days`).
    """
    _check_horizon(day, hours)
    return hold_hourly(day.outdoor_temp_c[:hours], step_h), hold_hourly(day.price_cents_per_kwh[:hours], step_h)


def _check_horizon(day: Day, hours: int) -> None:
    if hours > day.hours:
        raise ConfigError(f"horizon.hours={hours} is longer than day {day.date} ({day.hours} h); an episode "
                          "longer than a day needs consecutive days joined (hvacil.data.join_days)")


def episode_air_temps(day: Day, hours: int, step_h: float) -> np.ndarray:
    """The outdoor air temperature [°C] per step of the first ``hours`` of ``day`` (:attr:`Day.air_temp_c`: what the
    equipment's limits follow where sun and people are folded into ``outdoor_temp_c``)."""
    _check_horizon(day, hours)
    return hold_hourly(day.air_temp_c[:hours], step_h)


def join_days(days: Sequence[Day]) -> Day:
    """Consecutive days as one long Day (dated by the first), for horizons beyond 24 h."""
    days = list(days)
    for before, after in zip(days, days[1:]):
        if after.date != before.date + dt.timedelta(days=1):
            raise DataError(f"days {before.date} and {after.date} are not consecutive; a horizon beyond one day "
                            "needs every day in between")
    gains = {}
    for name in ("solar_gain_k", "internal_gain_k"):
        parts = [getattr(d, name) for d in days]
        if any(p is not None for p in parts):
            gains[name] = np.concatenate([np.zeros(d.hours) if p is None else p for d, p in zip(days, parts)])
    return Day(date=days[0].date, outdoor_temp_c=np.concatenate([d.outdoor_temp_c for d in days]),
               price_cents_per_kwh=np.concatenate([d.price_cents_per_kwh for d in days]),
               price_date=days[0].price_date, **gains)


# --------------------------------------------------------------------------- days

MONTH_NAMES = ("January", "February", "March", "April", "May", "June", "July", "August", "September", "October",
               "November", "December")


def parse_months(text: str) -> tuple[int, ...]:
    """Months from ``"1-5,9-12"``, ``"all"`` or ``"1,2,3"`` (1 = January), sorted."""
    if text.strip().lower() == "all":
        return tuple(range(1, 13))
    months: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            lo, _, hi = part.partition("-")
            first, last = int(lo), int(hi or lo)
        except ValueError:
            raise DataError(f"--months {text!r}: {part!r} is not a month or range; allowed: e.g. '1-5,9-12' or "
                            "'all' (1 = January)") from None
        if not 1 <= first <= last <= 12:
            raise DataError(f"--months {text!r}: {part!r} is out of range; allowed: months 1-12, ranges low-high")
        months.update(range(first, last + 1))
    return tuple(sorted(months))


def _daily_table(series: HourlySeries) -> tuple[pd.DataFrame, int]:
    """Values on a (EST date x hour) grid covering the full EST days between the file's ends.

    Returns the grid (NaN where an hour is missing from the file or empty in it) and the
    number of hours trimmed because they belong to days the file covers only in part.
    """
    local = series.values.index.tz_convert(EST).tz_localize(None)
    first, last = local[0], local[-1]
    first_day = first.normalize() if first == first.normalize() else first.normalize() + pd.Timedelta(days=1)
    last_day = last.normalize() if last.hour == HOURS_PER_DAY - 1 else last.normalize() - pd.Timedelta(days=1)
    inside = (local >= first_day) & (local < last_day + pd.Timedelta(days=1))
    trimmed = int((~inside).sum())
    if last_day < first_day:
        return pd.DataFrame(columns=range(HOURS_PER_DAY), dtype=float), trimmed
    grid_index = pd.date_range(first_day, last_day + pd.Timedelta(hours=HOURS_PER_DAY - 1), freq="h")
    values = pd.Series(series.values.to_numpy()[inside], index=local[inside]).reindex(grid_index)
    table = pd.DataFrame(values.to_numpy().reshape(-1, HOURS_PER_DAY),
                         index=pd.date_range(first_day, last_day, freq="D").date)
    return table, trimmed


def _format_dates(dates: Sequence[dt.date], limit: int = 10) -> str:
    shown = ", ".join(str(d) for d in dates[:limit])
    return shown + (f" ... ({len(dates)} in all)" if len(dates) > limit else "")


def build_days(temperature: HourlySeries, prices: HourlySeries, *, price_year: int | None = None,
               price_year_offset: int | None = None, start: dt.date | str | None = None,
               end: dt.date | str | None = None, exclude_months: Iterable[int] = (6, 7, 8),
               on_incomplete: OnIncomplete = "raise") -> DaySet:
    """Cut hourly series into Days of 00:00-24:00 EST and pair each with a price day.

    Parameters
    ----------
    temperature : HourlySeries
        Outdoor temperatures [°C].
    prices : HourlySeries
        Day-ahead prices [cents/kWh].
    price_year, price_year_offset : int, optional
        Exactly one: the temperature day D is paired with the price day of the same
        month and day in year ``price_year``, or in year ``D.year + price_year_offset``.
        Without either, prices of the same date are used.
    start, end : date or ISO string, optional
        First and last temperature date to keep (inclusive).
    exclude_months : iterable of int
        Months (1-12) to leave out; by default June-August, as in the paper.
    on_incomplete : {"raise", "drop"}
        A selected day with a missing hour, or without a complete price day to pair
        with, is an error listing the days (``"raise"``), or is dropped and counted in
        the returned report (``"drop"``).
    """
    if price_year is not None and price_year_offset is not None:
        raise DataError("give price_year or price_year_offset, not both")
    if on_incomplete not in ("raise", "drop"):
        raise DataError(f"on_incomplete={on_incomplete!r} is not allowed; allowed: raise, drop")
    excluded = set()
    for month in exclude_months:
        if isinstance(month, bool) or not isinstance(month, (int, np.integer)) or not 1 <= month <= 12:
            raise DataError(f"exclude_months contains {month!r}; allowed: integers 1-12")
        excluded.add(int(month))
    start_date = _as_date(start, "start")
    end_date = _as_date(end, "end")

    temps, trimmed_t = _daily_table(temperature)
    price_table, trimmed_p = _daily_table(prices)
    in_period = [d for d in temps.index if (start_date is None or d >= start_date)
                 and (end_date is None or d <= end_date)]
    dates = [d for d in in_period if d.month not in excluded]
    filtered = tuple(d for d in in_period if d.month in excluded)
    temps = temps.loc[dates] if dates else temps.iloc[:0]

    incomplete = [d for d, row in zip(dates, temps.to_numpy()) if np.isnan(row).any()]
    if incomplete and on_incomplete == "raise":
        raise DataError(f"{temperature.source}: {len(incomplete)} selected day(s) with missing hours: "
                        f"{_format_dates(incomplete)}; fill the gaps in the file, or use on_incomplete='drop' "
                        "(--drop-incomplete) to drop these days")

    complete_prices = {d for d, row in zip(price_table.index, price_table.to_numpy()) if not np.isnan(row).any()}
    days: list[Day] = []
    unpaired: list[dt.date] = []
    for date, row in zip(dates, temps.to_numpy()):
        if np.isnan(row).any():
            continue
        year = price_year if price_year is not None else date.year + (price_year_offset or 0)
        try:
            price_date = date.replace(year=year)
        except ValueError:  # 29 February in a year that has none
            unpaired.append(date)
            continue
        if price_date not in complete_prices:
            unpaired.append(date)
            continue
        days.append(Day(date=date, outdoor_temp_c=row, price_date=price_date,
                        price_cents_per_kwh=price_table.loc[price_date].to_numpy(dtype=float)))
    if unpaired and on_incomplete == "raise":
        raise DataError(f"{prices.source}: no complete price day for {len(unpaired)} selected day(s): "
                        f"{_format_dates(unpaired)}; choose the price year the days pair with (--price-year YEAR or "
                        "--price-year-offset N), or use on_incomplete='drop' "
                        "(--drop-incomplete) to drop these days")
    return DaySet(tuple(days), DayReport(trimmed_t, tuple(incomplete), tuple(unpaired), trimmed_p, filtered,
                                         tuple(sorted(excluded)) if filtered else ()))


def _as_date(value: dt.date | str | None, name: str) -> dt.date | None:
    if value is None or isinstance(value, dt.date):
        return value
    try:
        return dt.date.fromisoformat(str(value))
    except ValueError:
        raise DataError(f"{name}={value!r} is not a date; allowed: YYYY-MM-DD") from None


# --------------------------------------------------------------------------- packaged data

def packaged_path(name: str) -> Path:
    """Path of a packaged real data file: ``kaggle``, ``detroit_2010`` or ``prices``."""
    if name not in PACKAGED_FILES:
        raise DataError(f"no packaged data file {name!r}; allowed: {', '.join(PACKAGED_FILES)}")
    return Path(str(resources.files("hvacil") / "data" / PACKAGED_FILES[name]))


@functools.lru_cache(maxsize=None)
def _packaged_series(name: str) -> HourlySeries:
    """A packaged file read once per process (Detroit for the Kaggle file)."""
    if name == "prices":
        return read_price_csv(packaged_path(name))
    if name == "kaggle":
        return read_kaggle_temperature(packaged_path(name), "Detroit")
    return read_temperature_csv(packaged_path(name))


def load_default_train_days() -> DaySet:
    """The default training days: Detroit 2010 and December 2016, June-August left out, with 2019 prices.

    Every full EST day before 2017-01-01 in the packaged files, paired with the 2019
    day-ahead price of the same calendar date (306 days).
    """
    prices = _packaged_series("prices")
    old = build_days(_packaged_series("detroit_2010"), prices, price_year=2019, end=dt.date(2016, 12, 31))
    recent = build_days(_packaged_series("kaggle"), prices, price_year=2019, end=dt.date(2016, 12, 31))
    return old.concat(recent)


#: The days of 2017 the default experiment does not use (June-August left out): the validation days.
VALIDATION_PERIOD = (dt.date(2017, 4, 1), dt.date(2017, 11, 30))


def load_default_validation_days() -> DaySet:
    """The default validation days: Detroit April-May and September-November 2017 with 2020 prices (150 days).

    Neither training nor test days: model selection (DAgger's round, a variant) is made
    on them, never on the test days.
    """
    return load_packaged_days(*VALIDATION_PERIOD)


def load_default_test_days() -> DaySet:
    """The default test days: Detroit 2017-01-01 to 2017-03-31 with 2020 prices of the same dates (90 days)."""
    return build_days(_packaged_series("kaggle"), _packaged_series("prices"), price_year=2020,
                      start=dt.date(2017, 1, 1), end=dt.date(2017, 3, 31))


#: The packaged splits: the days a model is trained on, selected on, and judged on.
SPLITS: tuple[str, ...] = ("train", "validation", "test")
#: The seasons the packaged splits cover: the paper's heating months, the summer a unit that cools runs in, and
#: the whole year.
SEASONS: tuple[str, ...] = ("heating", "summer", "year")
#: The summer splits [first, last] (June-August): Detroit 2010 with 2019 prices to train; 2017 with 2020 prices,
#: June to select on and July-August to judge on.
SUMMER_PERIODS = {"train": (dt.date(2010, 6, 1), dt.date(2010, 8, 31)),
                  "validation": (dt.date(2017, 6, 1), dt.date(2017, 6, 30)),
                  "test": (dt.date(2017, 7, 1), dt.date(2017, 8, 31))}
#: The whole-year splits: every packaged day of Detroit 2010 (and the first days of 2011) with 2019 prices to
#: train, December 2016 (2019 prices) to select on, 2017 from January to the file's end in November (2020 prices)
#: to judge on.
YEAR_PERIODS = {"train": (None, dt.date(2016, 11, 30)),
                "validation": (dt.date(2016, 12, 1), dt.date(2016, 12, 31)),
                "test": (dt.date(2017, 1, 1), None)}


def load_split(split: str, season: str = "heating") -> DaySet:
    """The packaged days of ``split``: ``"train"`` (:func:`load_default_train_days`), ``"validation"``
    (:func:`load_default_validation_days`) or ``"test"`` (:func:`load_default_test_days`); with
    ``season="summer"`` the June-August days of :data:`SUMMER_PERIODS` (92 training, 30 validation, 62 test
    days); with ``season="year"`` every month, :data:`YEAR_PERIODS` (367, 31 and 332 days)."""
    loaders = {"train": load_default_train_days, "validation": load_default_validation_days,
               "test": load_default_test_days}
    if split not in loaders:
        raise ConfigError(f"split={split!r} is not allowed; allowed: {', '.join(SPLITS)}")
    if season not in SEASONS:
        raise ConfigError(f"season={season!r} is not allowed; allowed: {', '.join(SEASONS)}")
    if season != "heating":
        return load_packaged_days(*(SUMMER_PERIODS if season == "summer" else YEAR_PERIODS)[split], exclude_months=())
    return loaders[split]()


def load_kaggle_city_days(city: str, start: dt.date | str, end: dt.date | str, price_year: int = 2020) -> DaySet:
    """Days of another city of the packaged Kaggle file (Chicago, Toronto; Detroit too) with ``price_year`` prices."""
    temperature = read_kaggle_temperature(packaged_path("kaggle"), city)
    return build_days(temperature, _packaged_series("prices"), price_year=price_year, start=start, end=end)


#: Hot sites of pvlib's sample data: a typical meteorological year (NREL's TMY3 for Greensboro, North Carolina;
#: TMY2 for Miami, Florida; each month taken from a typical year of the site's record), read with pvlib's readers.
TMY_SITES = {"Greensboro NC": ("723170TYA.CSV", "tmy3"), "Miami FL": ("12839.tm2", "tmy2")}


def load_tmy_days(site: str, like: DaySet) -> DaySet:
    """The days of ``like`` (their dates and prices) with the outdoor temperatures [°C] of ``site``'s typical
    meteorological year on the same month, day and hour (:data:`TMY_SITES`; needs pvlib, ``hvacil[solar]``).

    A TMY hour is labelled by its end (TMY3's 01:00 is the hour from 00:00 EST; pvlib labels TMY2's records by
    their start already): each step takes the hour that begins with it. The sites keep local standard time
    (EST, as the packaged days).
    """
    if site not in TMY_SITES:
        raise ConfigError(f"unknown TMY site {site!r}; allowed: {', '.join(TMY_SITES)}")
    pvlib = require("pvlib", f"the {site} stress case (pvlib's TMY data)")
    name, kind = TMY_SITES[site]
    path = Path(pvlib.__file__).parent / "data" / name
    if kind == "tmy3":
        data, _ = pvlib.iotools.read_tmy3(path, coerce_year=2001, map_variables=True)
        values, starts = data["temp_air"].to_numpy(dtype=float), data.index - pd.Timedelta(hours=1)
    else:
        data, _ = pvlib.iotools.read_tmy2(path)
        values, starts = data["DryBulb"].to_numpy(dtype=float) / 10.0, data.index  # tenths of °C
    by_hour = {(t.month, t.day, t.hour): v for t, v in zip(starts, values)}
    out = []
    for day in like:
        keys = [(day.date.month, day.date.day, h) for h in range(day.hours)]
        missing = [k for k in keys if k not in by_hour]
        if missing:
            raise DataError(f"{site} ({name}): no TMY value for {day.date:%m-%d} hour {missing[0][2]}")
        out.append(Day(date=day.date, outdoor_temp_c=np.array([by_hour[k] for k in keys]),
                       price_cents_per_kwh=day.price_cents_per_kwh.copy(), price_date=day.price_date))
    return DaySet(tuple(out))


def load_packaged_days(start: dt.date | str | None = None, end: dt.date | str | None = None,
                       exclude_months: Iterable[int] = (6, 7, 8)) -> DaySet:
    """Packaged days in [start, end] with the default scenario's pairing.

    Detroit 2010-2011 and December 2016 take 2019 prices, 2017 takes 2020 prices,
    each of the same calendar date.
    """
    start_date, end_date = _as_date(start, "start"), _as_date(end, "end")
    prices = _packaged_series("prices")
    pieces = [("detroit_2010", 2019, None, None), ("kaggle", 2019, None, dt.date(2016, 12, 31)),
              ("kaggle", 2020, dt.date(2017, 1, 1), None)]
    out = DaySet(())
    for source, year, lo, hi in pieces:
        lo = max(filter(None, (lo, start_date)), default=None)
        hi = min(filter(None, (hi, end_date)), default=None)
        if lo is not None and hi is not None and lo > hi:
            continue
        out = out.concat(build_days(_packaged_series(source), prices, price_year=year, start=lo, end=hi,
                                    exclude_months=exclude_months))
    return out


@functools.lru_cache(maxsize=None)
def packaged_coverage() -> str:
    """The full EST days of the packaged temperature files: ``2010-01-02..2011-01-03 and 2016-12-01..2017-11-28``."""
    spans = []
    for name in ("detroit_2010", "kaggle"):
        table, _ = _daily_table(_packaged_series(name))
        complete = [d for d, row in zip(table.index, table.to_numpy()) if not np.isnan(row).any()]
        spans.append(f"{complete[0]}..{complete[-1]}")
    return " and ".join(spans)


def load_default_days(date: dt.date | str) -> DaySet:
    """The packaged day of ``date`` (any month) with the default scenario's pairing."""
    return load_packaged_days(date, date, exclude_months=())
