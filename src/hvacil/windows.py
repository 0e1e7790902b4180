"""Weekly schedules as hour windows: ``[start_hour, end_hour)`` of a day, on all days, weekdays or weekends.

One definition of a window serves every schedule hvacil reads from TOML: the tariff's
time-of-use periods and surcharges (:mod:`hvacil.tariff`), the occupancy behind the
internal gains (:mod:`hvacil.gains`) and the comfort schedule
(:class:`hvacil.params.ComfortBand`). Hours count from 00:00 EST, the clock of the
days (see ``data/README.md``); Monday-Friday are weekdays.
"""

from __future__ import annotations

import datetime as dt
from typing import Any, Callable, Sequence

import numpy as np

from .errors import ConfigError

DAY_TYPES: tuple[str, ...] = ("all", "weekdays", "weekends")
HOURS_PER_DAY = 24


def check_window(where: str, start_hour: Any, end_hour: Any, days: Any) -> None:
    """A :class:`ConfigError` naming ``where`` unless ``0 <= start_hour < end_hour <= 24`` (whole hours) and
    ``days`` is one of :data:`DAY_TYPES`."""
    for name, value in (("start_hour", start_hour), ("end_hour", end_hour)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}.{name}={value!r}; allowed: a whole hour 0-24 (an integer)")
    if not 0 <= start_hour < end_hour <= HOURS_PER_DAY:
        raise ConfigError(f"{where}: hours {start_hour}..{end_hour} are out of range; allowed: "
                          "0 <= start_hour < end_hour <= 24")
    if days not in DAY_TYPES:
        raise ConfigError(f"{where}.days={days!r} is not allowed; allowed: {', '.join(DAY_TYPES)}")


def applies(days: str, weekend: bool) -> bool:
    """Whether a window on ``days`` is in force on a weekend day (``weekend``) or a weekday."""
    return days == "all" or (days == "weekends") == weekend


def in_force(windows: Sequence[Any], weekend: bool) -> list:
    """The ``windows`` (objects with ``days``) in force on a weekend day (``weekend``) or a weekday, in order."""
    return [w for w in windows if applies(w.days, weekend)]


def is_weekend(date: dt.date) -> bool:
    """Saturday or Sunday."""
    return date.weekday() >= 5


def table_items(value: Any, where: str, required: Sequence[str], optional: Sequence[str],
                build: Callable[..., Any], kind: type) -> list:
    """The windows of a TOML list of tables (or of ``kind`` objects), each built by ``build(**table)``: unknown and
    missing keys are errors naming ``where[i]``."""
    shape = "{" + ", ".join(required) + "}"
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f"{where}={value!r} must be a list of tables {shape}")
    out = []
    for i, item in enumerate(value):
        if isinstance(item, dict):
            allowed = (*required, *optional)
            for key in item:
                if key not in allowed:
                    raise ConfigError(f"{where}[{i}]: unknown key {key}; allowed: {', '.join(allowed)}")
            for key in required:
                if key not in item:
                    raise ConfigError(f"{where}[{i}]: missing value {key}")
            item = build(**item)
        if not isinstance(item, kind):
            raise ConfigError(f"{where}[{i}]={item!r} must be a table {shape}")
        item.check(f"{where}[{i}]")
        out.append(item)
    return out


def coverage(windows: Sequence[Any], weekend: bool) -> np.ndarray:
    """How many of ``windows`` (objects with ``start_hour``, ``end_hour``, ``days``) cover each hour of a weekday or
    a weekend day, shape (24,)."""
    covered = np.zeros(HOURS_PER_DAY, dtype=int)
    for w in in_force(windows, weekend):
        covered[w.start_hour:w.end_hour] += 1
    return covered


def first_badly_covered(windows: Sequence[Any], bad: Callable[[np.ndarray], np.ndarray]
                        ) -> tuple[str, int, int] | None:
    """The first hour whose :func:`coverage` count ``bad`` flags (e.g. ``lambda n: n > 1``), on a weekday and then
    on a weekend day: ``("weekday" or "weekend", hour, count)``, or None."""
    for weekend in (False, True):
        covered = coverage(windows, weekend)
        flagged = np.flatnonzero(bad(covered))
        if flagged.size:
            hour = int(flagged[0])
            return ("weekend" if weekend else "weekday"), hour, int(covered[hour])
    return None


def separate_windows(value: Any, where: str, required: Sequence[str], optional: Sequence[str], kind: type,
                     noun: str, outside: str) -> tuple:
    """:func:`table_items` of ``kind`` that may not overlap: a :class:`ConfigError` names the first hour two of them
    (``noun``, e.g. "windows") cover, and says what the hours outside every window have (``outside``)."""
    items = tuple(table_items(value, where, required, optional, kind, kind))
    overlap = first_badly_covered(items, lambda n: n > 1)
    if overlap is not None:
        day_type, hour, count = overlap
        raise ConfigError(f"{where}: hour {hour} of a {day_type} is in {count} {noun}; allowed: at most one "
                          f"({outside})")
    return items


def window_to_dict(w: Any, **values: Any) -> dict[str, Any]:
    """A window's TOML table: its hours, ``values``, and ``days`` unless it is ``"all"``."""
    out = {"start_hour": w.start_hour, "end_hour": w.end_hour, **values}
    return out if w.days == "all" else {**out, "days": w.days}


def describe_window(w: Any) -> str:
    """``"07-22 h"``, with the day type unless ``"all"``."""
    return f"{w.start_hour:02d}-{w.end_hour:02d} h" + ("" if w.days == "all" else f" ({w.days})")
