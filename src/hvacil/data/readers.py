"""Readers of real hourly data (Kaggle temperatures, long temperature CSVs, day-ahead prices) into HourlySeries."""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Sequence

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError, shown
from ..files import refuse_folder
from ..units import kelvin_to_celsius, usd_per_mwh_to_cents_per_kwh

OnIncomplete = Literal["raise", "drop"]

# Plausible ranges, used to catch unit mix-ups. Outdoor air on Earth stays within
# about -90..+57 °C; a Kelvin reading is then 183..330 K. Day-ahead LMPs in US
# markets are capped at a few thousand $/MWh and rarely fall below -500 $/MWh.
TEMP_C_RANGE = (-90.0, 60.0)
TEMP_K_RANGE = (180.0, 335.0)
PRICE_USD_PER_MWH_RANGE = (-1000.0, 10000.0)
#: Real wholesale prices in $/MWh have a monthly median far above 5 (US day-ahead and real-time markets: tens
#: of $/MWh); the same prices in cents/kWh (10x smaller) or $/kWh (1000x smaller) have one below it.
PRICE_MONTH_MEDIAN_FLOOR_USD_PER_MWH = 5.0
#: No month anywhere averages an outdoor temperature above this [°C] (the hottest monthly means on record are
#: about 39 °C); a higher one is a file in °F or K under a °C header.
TEMP_MONTH_MEAN_CEILING_C = 40.0
#: Months with fewer hours than this in a file are not checked against the two bounds above.
MIN_HOURS_CHECKED = 72

PACKAGED_FILES = {
    "kaggle": "kaggle_temperature_2016-12_2017-11.csv",
    "detroit_2010": "detroit_temperature_hourly_2010.csv",
    "prices": "michigan_dayahead_price_hourly.csv",
}



@dataclass(frozen=True, slots=True)
class HourlySeries:
    """One hourly quantity read from a file.

    Attributes
    ----------
    values : pandas.Series
        Indexed by UTC timestamps (hour starts), strictly increasing; NaN marks a
        value missing in the file (kept only when the reader was asked to).
    quantity : str
        Column name with its unit, ``outdoor_temp_c`` or ``price_cents_per_kwh``.
    source : str
        Where it came from (file and column).
    """

    values: pd.Series
    quantity: str
    source: str

    @property
    def n_missing(self) -> int:
        """Number of hours whose value was empty in the file."""
        return int(self.values.isna().sum())


# --------------------------------------------------------------------------- readers

def _read_table(path: Path) -> pd.DataFrame:
    refuse_folder(path, "a CSV file")
    try:
        # utf-8-sig: a byte-order mark (Excel's "CSV UTF-8") is dropped, not read into the first column name
        table = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True, encoding="utf-8-sig")
        with open(path, encoding="utf-8-sig", newline="") as handle:
            header = next(csv.reader(handle), [])
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except PermissionError:
        raise DataError(f"{path}: cannot read: permission denied") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); save the file as UTF-8 "
                        "(Excel: 'CSV UTF-8')") from None
    except pd.errors.ParserError as exc:
        quote = re.search(r"EOF inside string starting at row (\d+)", str(exc))
        if quote:  # pandas counts rows from 0, header included: the file's line is one more
            raise DataError(f"{path} line {int(quote.group(1)) + 1}: not a readable CSV file: a quote (\") opened "
                            "there is never closed") from None
        raise DataError(f"{path}: not a readable CSV file: {str(exc).strip()}") from None
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: file is empty; expected a header line and hourly rows") from None
    if not isinstance(table.index, pd.RangeIndex) and len(header) > 1:  # a row with more fields than the header:
        _refuse_extra_fields(path, len(header))  # pandas took the first column for an index, and would blame the next
        # (a one-column header is a semicolon-separated file, which the column check names)
    names = [h.strip() for h in header]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise DataError(f"{path}, line 1: column(s) {', '.join(repeated)} appear more than once; allowed: each "
                        "column once (hvacil does not choose between two columns of the same name)")
    if table.empty:
        raise DataError(f"{path}: header only, no data rows; expected hourly rows after line 1")
    return table


def _refuse_extra_fields(path: Path, width: int) -> None:
    """Name the first line with more fields than the header's ``width`` (a decimal comma, most often)."""
    with open(path, encoding="utf-8-sig", newline="") as handle:
        for line, row in enumerate(csv.reader(handle), start=1):
            if len(row) > width:
                raise DataError(f"{path}, line {line}: {len(row)} fields, the header has {width} "
                                f"({shown(','.join(row))}): a decimal comma? hvacil reads comma-separated files "
                                "with '.' as the decimal point")
    raise DataError(f"{path}: rows with more fields than the header's {width}")  # pragma: no cover


def _line(row: int) -> int:
    """File line number of data row ``row`` (line 1 is the header)."""
    return int(row) + 2


def _parse_timestamps(path: Path, text: pd.Series, field_name: str, *, naive_utc: bool,
                      on_the_hour: bool = True) -> pd.DatetimeIndex:
    """Parse timestamps; ``naive_utc`` means the file writes UTC without an offset (Kaggle)."""
    if naive_utc:
        parsed = pd.to_datetime(text, format="%Y-%m-%d %H:%M:%S", errors="coerce")
        bad = parsed.isna().to_numpy()
        allowed = "YYYY-MM-DD HH:MM:SS (UTC, no offset)"
    else:
        has_offset = text.str.contains(r"(?:[+-]\d{2}:?\d{2}|Z)$", regex=True)
        parsed = pd.to_datetime(text.where(has_offset), format="ISO8601", utc=True, errors="coerce")
        bad = parsed.isna().to_numpy()
        allowed = "ISO 8601 with an explicit UTC offset, e.g. 2019-01-01T00:00:00-05:00"
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise DataError(
            f"{path}, line {_line(row)}, field {field_name}: unparsable timestamp {shown(text.iloc[row])}; "
            f"allowed: {allowed}")
    index = pd.DatetimeIndex(parsed)
    if naive_utc:
        index = index.tz_localize("UTC")
    else:
        index = index.tz_convert("UTC")
    off_hour = (index.minute != 0) | (index.second != 0) | (index.microsecond != 0)
    if on_the_hour and off_hour.any():
        row = int(np.flatnonzero(off_hour)[0])
        raise DataError(
            f"{path}, line {_line(row)}, field {field_name}: timestamp {shown(text.iloc[row])} is not on the hour; "
            "allowed: hourly timestamps (minutes and seconds 0)")
    ns = index.asi8
    step = np.diff(ns)
    if (step <= 0).any():
        row = int(np.flatnonzero(step <= 0)[0]) + 1
        earlier = int(np.flatnonzero(ns[:row] == ns[row])[0]) if (ns[:row] == ns[row]).any() else None
        if earlier is not None:
            raise DataError(
                f"{path}, line {_line(row)}, field {field_name}: duplicate timestamp {shown(text.iloc[row])} "
                f"(first at line {_line(earlier)}); allowed: each {'hour' if on_the_hour else 'time'} once")
        raise DataError(
            f"{path}, line {_line(row)}, field {field_name}: timestamp {shown(text.iloc[row])} is earlier than the "
            f"line before ({text.iloc[row - 1]!r}); allowed: increasing timestamps")
    return index


def _parse_values(path: Path, text: pd.Series, field_name: str, *, allow_missing: bool,
                  valid: tuple[float, float], unit: str, hint: str,
                  fill_hint: str = "a number in every hour, or on_incomplete='drop' (--drop-incomplete) to drop "
                                   "the days that contain missing values") -> np.ndarray:
    stripped = text.str.strip()
    missing = (stripped == "") | stripped.str.lower().isin(["nan", "na", "null"])
    values = pd.to_numeric(stripped.where(~missing), errors="coerce").to_numpy(dtype=float)
    unparsable = np.isnan(values) & ~missing.to_numpy()
    unparsable |= np.isinf(values)
    if unparsable.any():
        row = int(np.flatnonzero(unparsable)[0])
        raise DataError(f"{path}, line {_line(row)}, field {field_name}: unparsable number {shown(text.iloc[row])}; "
                        f"allowed: a decimal number in {unit}")
    if missing.any() and not allow_missing:
        rows = np.flatnonzero(missing.to_numpy())
        raise DataError(
            f"{path}, line {_line(rows[0])}, field {field_name}: missing value ({len(rows)} missing in all); "
            f"allowed: {fill_hint}")
    lo, hi = valid
    out = (values < lo) | (values > hi)
    if out.any():
        row = int(np.flatnonzero(out)[0])
        raise DataError(f"{path}, line {_line(row)}, field {field_name}: implausible value {shown(text.iloc[row])}; "
                        f"allowed: {lo:g} to {hi:g} {unit}{hint}")
    return values


def _allow_missing(on_incomplete: str) -> bool:
    """Whether missing values are kept (``"drop"``: the days holding them are dropped later) or refused."""
    if on_incomplete not in ("raise", "drop"):
        raise ConfigError(f"on_incomplete={on_incomplete!r}; allowed: raise, drop")
    return on_incomplete == "drop"


def _check_columns(path: Path, table: pd.DataFrame, required: Sequence[str]) -> None:
    missing = [c for c in required if c not in table.columns]
    if missing:
        found = ", ".join(map(str, table.columns))
        hint = ""
        if len(table.columns) == 1 and ";" in str(table.columns[0]):
            hint = ("; the header is separated by ';' (a spreadsheet export with decimal commas?): hvacil reads "
                    "comma-separated files with '.' as the decimal point")
        raise DataError(f"{path}, line 1: missing column(s) {', '.join(missing)}; found: {found}{hint}")


def read_kaggle_temperature(path: str | Path, city: str = "Detroit", *, on_incomplete: OnIncomplete = "raise"
                            ) -> HourlySeries:
    """Read one city of Kaggle's ``temperature.csv`` ("Historical Hourly Weather Data 2012-2017").

    Parameters
    ----------
    path : str or Path
        The Kaggle file or a file in its layout: header ``datetime,<city>,...``,
        timestamps ``YYYY-MM-DD HH:MM:SS`` in UTC, values in Kelvin [K].
    city : str
        Column to read.
    on_incomplete : {"raise", "drop"}
        An empty value is an error with ``"raise"``; with ``"drop"`` it is kept as
        missing and :func:`build_days` drops (and reports) the days it falls in.

    Returns
    -------
    HourlySeries
        ``outdoor_temp_c`` [°C].
    """
    allow_missing = _allow_missing(on_incomplete)
    path = Path(path)
    table = _read_table(path)
    _check_columns(path, table, ["datetime"])
    if city not in table.columns:
        cities = [c for c in table.columns if c != "datetime"]
        raise DataError(f"{path}, line 1: no column for city {city!r}; allowed: {', '.join(cities)}")
    index = _parse_timestamps(path, table["datetime"], "datetime", naive_utc=True)
    kelvin = _parse_values(path, table[city], city, allow_missing=allow_missing, valid=TEMP_K_RANGE,
                           unit="K", hint=" (Kaggle temperatures are in Kelvin; is this column in °C?)")
    return HourlySeries(pd.Series(kelvin_to_celsius(kelvin), index=index, name="outdoor_temp_c"),
                        "outdoor_temp_c", f"{path} [{city}]")


def read_temperature_csv(path: str | Path, *, on_incomplete: OnIncomplete = "raise",
                         check_units: bool = True) -> HourlySeries:
    """Read a long CSV ``timestamp,outdoor_temp_c`` (ISO 8601 with offsets; °C).

    Parameters
    ----------
    path : str or Path
        File with columns ``timestamp`` and ``outdoor_temp_c`` [°C].
    on_incomplete : {"raise", "drop"}
        As in :func:`read_kaggle_temperature`.
    check_units : bool
        Refuse a file with a month averaging above ``TEMP_MONTH_MEAN_CEILING_C`` (a file
        in °F under a °C header).
    """
    allow_missing = _allow_missing(on_incomplete)
    path = Path(path)
    table = _read_table(path)
    _check_columns(path, table, ["timestamp", "outdoor_temp_c"])
    index = _parse_timestamps(path, table["timestamp"], "timestamp", naive_utc=False)
    values = _parse_values(path, table["outdoor_temp_c"], "outdoor_temp_c", allow_missing=allow_missing,
                           valid=TEMP_C_RANGE, unit="°C", hint=" (a value near 273 is Kelvin, not °C)")
    series = pd.Series(values, index=index, name="outdoor_temp_c")
    if check_units:
        grouped = series.groupby(series.index.strftime("%Y-%m"))
        means = grouped.mean()[grouped.count() >= MIN_HOURS_CHECKED]
        hot = means[means > TEMP_MONTH_MEAN_CEILING_C]
        if len(hot):
            raise DataError(f"{path}, field outdoor_temp_c: month {hot.index[0]} averages {hot.iloc[0]:.1f} °C; "
                            f"allowed: monthly means up to {TEMP_MONTH_MEAN_CEILING_C:g} °C (is the file in °F? "
                            "convert it to °C; or skip this check with --skip-plausibility-checks)")
    return HourlySeries(series, "outdoor_temp_c", str(path))


def read_price_csv(path: str | Path, *, on_incomplete: OnIncomplete = "raise", check_units: bool = True
                   ) -> HourlySeries:
    """Read day-ahead prices ``timestamp,price_usd_per_mwh`` and convert them to [cents/kWh].

    Parameters
    ----------
    path : str or Path
        File with columns ``timestamp`` (ISO 8601 with offsets, hour beginning) and
        ``price_usd_per_mwh`` [$/MWh].
    on_incomplete : {"raise", "drop"}
        As in :func:`read_kaggle_temperature`.
    check_units : bool
        Check every calendar month's median price against
        ``PRICE_MONTH_MEDIAN_FLOOR_USD_PER_MWH``: a month of cents/kWh or $/kWh
        values is refused, naming the month (negative and zero prices are allowed).
    """
    allow_missing = _allow_missing(on_incomplete)
    path = Path(path)
    table = _read_table(path)
    _check_columns(path, table, ["timestamp", "price_usd_per_mwh"])
    index = _parse_timestamps(path, table["timestamp"], "timestamp", naive_utc=False)
    usd = _parse_values(path, table["price_usd_per_mwh"], "price_usd_per_mwh", allow_missing=allow_missing,
                        valid=PRICE_USD_PER_MWH_RANGE, unit="$/MWh", hint="")
    if check_units:
        check_price_months(path, pd.Series(usd, index=index))
    return HourlySeries(pd.Series(usd_per_mwh_to_cents_per_kwh(usd), index=index, name="price_cents_per_kwh"),
                        "price_cents_per_kwh", str(path))


def check_price_months(path, usd_per_mwh: pd.Series) -> list[str]:
    """Each calendar month's median price must reach ``PRICE_MONTH_MEDIAN_FLOOR_USD_PER_MWH``; the months checked.

    Raises :class:`DataError` naming the first month below it, its median and the
    unit it looks like.
    """
    grouped = usd_per_mwh.groupby(usd_per_mwh.index.strftime("%Y-%m"))
    months = grouped.median()[grouped.count() >= MIN_HOURS_CHECKED]  # a few hours at a file's edge say little
    if months.empty:  # a short file: all of it as one sample
        months = pd.Series([float(np.nanmedian(usd_per_mwh.to_numpy()))], index=["the whole file"])
    low = months[~(months >= PRICE_MONTH_MEDIAN_FLOOR_USD_PER_MWH)]
    if len(low):
        month, median = low.index[0], float(low.iloc[0])
        month = month if month == "the whole file" else f"month {month}"
        looks = "cents/kWh: multiply by 10" if median >= 0.5 else "$/kWh: multiply by 1000"
        raise DataError(f"{path}, field price_usd_per_mwh: {month} has a median price of {median:g} $/MWh; "
                        f"allowed: a monthly median of at least {PRICE_MONTH_MEDIAN_FLOOR_USD_PER_MWH:g} $/MWh "
                        f"(it looks like {looks}; {len(months)} month{'' if len(months) == 1 else 's'} checked; skip "
                        "this check with --skip-plausibility-checks)")
    return list(months.index)


def read_temperature_file(path: str | Path, city: str | None = None, *,
                          on_incomplete: OnIncomplete = "raise", check_units: bool = True) -> HourlySeries:
    """Read outdoor temperatures in either supported layout, told apart by the header.

    A header starting with ``datetime`` is Kaggle's layout (Kelvin, UTC; ``city``
    defaults to Detroit); a header ``timestamp,outdoor_temp_c`` is the long layout.
    """
    _allow_missing(on_incomplete)  # a bad option before any file is read
    path = Path(path)
    refuse_folder(path, "a CSV file")
    try:
        with open(path, encoding="utf-8-sig") as handle:
            header = handle.readline().strip().split(",")
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); save the file as UTF-8") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if header and header[0].strip() == "datetime":
        return read_kaggle_temperature(path, city or "Detroit", on_incomplete=on_incomplete)
    if header and header[0].strip().lower() == "datetime":
        raise DataError(f"{path}, line 1: the first column is {header[0].strip()!r}; Kaggle's layout starts "
                        "'datetime,<city>,...' in lower case (Kelvin, UTC), the long layout is "
                        "'timestamp,outdoor_temp_c' (°C, UTC offsets)")
    if city is not None:
        raise DataError(f"{path}, line 1: a city was given but the header is {','.join(header)!r}; "
                        "allowed with a city: Kaggle's layout 'datetime,<city>,...'")
    return read_temperature_csv(path, on_incomplete=on_incomplete, check_units=check_units)




# --------------------------------------------------------------------------- building logs

#: Heat delivered by a residential heating system stays within this range [kW].
HEAT_KW_RANGE = (0.0, 1000.0)
#: Indoor air of an occupied or vacant building [°C].
INDOOR_TEMP_C_RANGE = (-40.0, 60.0)


@dataclass(frozen=True, slots=True)
class ZoneLog:
    """A building's measured log on a regular step: indoor and outdoor temperature and heat delivered.

    Attributes
    ----------
    timestamps : pandas.DatetimeIndex
        Start of each step, UTC.
    step_h : float
        The log's step [h].
    indoor_temp_c, outdoor_temp_c : numpy.ndarray
        Measured at the start of each step [°C].
    heat_kw : numpy.ndarray
        Heat delivered into the zone during each step [kW].
    source : str
    solar_w_m2 : numpy.ndarray or None
        Irradiance on the windows' plane during each step [W/m²], if the log has it.
    occupancy : numpy.ndarray or None
        Occupied fraction of the zone during each step (0-1), if the log has it.
    """

    timestamps: pd.DatetimeIndex
    step_h: float
    indoor_temp_c: np.ndarray
    outdoor_temp_c: np.ndarray
    heat_kw: np.ndarray
    source: str
    solar_w_m2: np.ndarray | None = None
    occupancy: np.ndarray | None = None

    @property
    def n_days(self) -> float:
        """Length of the log [days]."""
        return self.indoor_temp_c.size * self.step_h / 24.0

    def to_pandas(self) -> pd.DataFrame:
        extra = {name: getattr(self, name) for name in ZONE_LOG_GAINS if getattr(self, name) is not None}
        return pd.DataFrame({"indoor_temp_c": self.indoor_temp_c, "outdoor_temp_c": self.outdoor_temp_c,
                             "heat_kw": self.heat_kw, **extra}, index=self.timestamps)


#: A zone log's optional columns of free heat, with the values they may hold: irradiance [W/m²], occupied share.
ZONE_LOG_GAINS = {"solar_w_m2": ((0.0, 1400.0), "W/m²"), "occupancy": ((0.0, 1.0), "(occupied share)")}


def read_zone_log(path: str | Path, *, efficiency: float | None = None) -> ZoneLog:
    """Read a building log ``timestamp,indoor_temp_c,outdoor_temp_c,heat_kw`` (or ``power_kw``).

    Parameters
    ----------
    path : str or Path
        CSV with ISO 8601 timestamps with UTC offsets at a regular step that divides
        an hour (1 h, 30 min, 15 min, ...), indoor and outdoor temperature [°C] and
        either ``heat_kw`` (heat delivered [kW]) or ``power_kw`` (electric power [kW]);
        optionally ``solar_w_m2`` (irradiance on the windows' plane [W/m²]) and
        ``occupancy`` (the occupied share, 0-1), which :func:`hvacil.fitting.fit_zone`
        turns into the zone's solar aperture and its internal-gain level.
    efficiency : float, optional
        Heat per unit of electric power [-]; required with ``power_kw`` (heat = efficiency x power),
        not used with ``heat_kw``.

    Raises
    ------
    DataError
        Unreadable file, missing columns or values, unparsable or implausible values,
        duplicate, decreasing or irregular timestamps (gaps), a step that does not divide an hour.
    """
    path = Path(path)
    table = _read_table(path)
    _check_columns(path, table, ["timestamp", "indoor_temp_c", "outdoor_temp_c"])
    if ("heat_kw" in table.columns) == ("power_kw" in table.columns):
        raise DataError(f"{path}, line 1: need exactly one of the columns heat_kw or power_kw; "
                        f"found: {', '.join(map(str, table.columns))}")
    if len(table) < 3:
        raise DataError(f"{path}: {len(table)} data rows; a log needs many days of rows")
    index = _parse_timestamps(path, table["timestamp"], "timestamp", naive_utc=False, on_the_hour=False)
    steps = np.asarray((index[1:] - index[:-1]).total_seconds(), dtype=float) / 3600.0
    step_h = float(steps[0])
    irregular = np.flatnonzero(np.abs(steps - step_h) > 1e-9)
    if irregular.size:
        row = int(irregular[0]) + 1
        raise DataError(f"{path}, line {_line(row)}, field timestamp: step of {steps[row - 1] * 60:g} min after "
                        f"line {_line(row - 1)}, but the log starts with {step_h * 60:g} min steps; allowed: one "
                        "regular step, no gaps (fill or cut the log)")
    per_hour = 1.0 / step_h
    if abs(per_hour - round(per_hour)) > 1e-9:  # also every step above an hour (0 < per_hour < 1)
        raise DataError(f"{path}: step of {step_h * 60:g} min; allowed: a step that divides an hour "
                        "(60, 30, 20, 15, 10, ... min)")
    fill = "a number in every row of a log (fill or cut the log)"
    indoor = _parse_values(path, table["indoor_temp_c"], "indoor_temp_c", allow_missing=False,
                           valid=INDOOR_TEMP_C_RANGE, unit="°C", hint="", fill_hint=fill)
    outdoor = _parse_values(path, table["outdoor_temp_c"], "outdoor_temp_c", allow_missing=False,
                            valid=TEMP_C_RANGE, unit="°C", hint=" (a value near 273 is Kelvin, not °C)", fill_hint=fill)
    if "heat_kw" in table.columns:
        heat = _parse_values(path, table["heat_kw"], "heat_kw", allow_missing=False, valid=HEAT_KW_RANGE,
                             unit="kW", hint="", fill_hint=fill)
    else:
        if efficiency is None or not efficiency > 0:
            raise DataError(f"{path}: the log gives power_kw; give the heater's efficiency (> 0, heat per unit of "
                            f"electric power), got {efficiency!r}")
        heat = efficiency * _parse_values(path, table["power_kw"], "power_kw", allow_missing=False,
                                          valid=HEAT_KW_RANGE, unit="kW", hint="", fill_hint=fill)
    gains = {name: _parse_values(path, table[name], name, allow_missing=False, valid=valid, unit=unit, hint="",
                                 fill_hint=fill)
             for name, (valid, unit) in ZONE_LOG_GAINS.items() if name in table.columns}
    return ZoneLog(index, step_h, indoor, outdoor, heat, str(path), **gains)
