"""The household's tariff: what one kWh costs in each hour [cents/kWh], from an energy price, surcharges, a network
charge and taxes.

``price(h) = (energy(h) + adder(h) + network) x (1 + tax_percent / 100)``

- ``energy = "file"``: the hourly prices of the price file (``--prices``, or the packaged
  Michigan day-ahead prices): a wholesale day-ahead or real-time market, or a retailer's
  hourly dynamic prices.
- ``energy = "flat"``: ``flat_cents_per_kwh`` in every hour.
- ``energy = "time-of-use"``: ``periods``, each an hour window with its price, that cover
  every hour of a weekday and of a weekend day exactly once.

``adders`` (any energy) put a surcharge on some hours, e.g. a peak window on top of the
day-ahead price; ``network_cents_per_kwh`` is the per-kWh grid fee, ``tax_percent`` the
taxes on the sum (VAT, levies). A window ``[start_hour, end_hour)`` counts hours of the
day in EST (the prices' clock), on ``days`` = ``"all"``, ``"weekdays"`` (Monday-Friday)
or ``"weekends"``.

The default tariff is the price file as it is: the paper's setting, and every parameter
file without a ``[tariff]`` table. A tariff is part of :class:`hvacil.params.Parameters`
(``[tariff]`` in the TOML file); :func:`hvacil.data.tariffs.apply_tariff` turns the days'
file prices into the prices the household pays, which is what the optimiser, the
controllers and the metrics then see.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError
from .model import check_range
from .windows import check_window, describe_window, first_badly_covered, in_force, table_items, window_to_dict

TARIFF_ENERGY: tuple[str, ...] = ("file", "flat", "time-of-use")
#: Prices a household tariff's hour can be given [cents/kWh]: no household pays $2/kWh; beyond is a unit error.
TARIFF_PRICE_RANGE = (-100.0, 200.0)
HOURS_PER_DAY = 24


def _number(name: str, value: Any, low: float, high: float, unit: str) -> float:
    owner, _, key = name.rpartition(".")
    return check_range(owner, key, value, low, high, unit=f" [{unit}]")


@dataclass(frozen=True, kw_only=True, slots=True)
class TariffPeriod:
    """A window of hours ``[start_hour, end_hour)`` on ``days`` with a price [cents/kWh] (:mod:`hvacil.windows`)."""

    start_hour: int
    end_hour: int
    cents_per_kwh: float
    days: str = "all"

    def check(self, where: str) -> None:
        check_window(where, self.start_hour, self.end_hour, self.days)
        _number(f"{where}.cents_per_kwh", self.cents_per_kwh, *TARIFF_PRICE_RANGE, "cents/kWh")

    def to_dict(self) -> dict[str, Any]:
        return window_to_dict(self, cents_per_kwh=self.cents_per_kwh)


def _periods(value: Any, where: str) -> tuple[TariffPeriod, ...]:
    """Periods from TOML (a list of tables) or Python (TariffPeriod objects or dicts)."""
    return tuple(table_items(value, where, ("start_hour", "end_hour", "cents_per_kwh"), ("days",), TariffPeriod,
                             TariffPeriod))


@dataclass(frozen=True, kw_only=True, slots=True)
class Tariff:
    """What the household pays per kWh in each hour (see the module docstring for the formula and units)."""

    energy: str = "file"
    flat_cents_per_kwh: float | None = None
    periods: tuple[TariffPeriod, ...] = ()
    adders: tuple[TariffPeriod, ...] = ()
    network_cents_per_kwh: float = 0.0
    tax_percent: float = 0.0

    def __post_init__(self) -> None:
        if self.energy not in TARIFF_ENERGY:
            raise ConfigError(f"tariff.energy={self.energy!r} is not allowed; allowed: {', '.join(TARIFF_ENERGY)}")
        object.__setattr__(self, "periods", _periods(self.periods, "tariff.periods"))
        object.__setattr__(self, "adders", _periods(self.adders, "tariff.adders"))
        if self.energy == "flat":
            if self.flat_cents_per_kwh is None:
                raise ConfigError('tariff.energy = "flat" needs tariff.flat_cents_per_kwh (the price of every hour)')
            object.__setattr__(self, "flat_cents_per_kwh", _number("tariff.flat_cents_per_kwh",
                                                                   self.flat_cents_per_kwh, *TARIFF_PRICE_RANGE,
                                                                   "cents/kWh"))
        elif self.flat_cents_per_kwh is not None:
            raise ConfigError(f"tariff.flat_cents_per_kwh={self.flat_cents_per_kwh!r} is only for energy = \"flat\" "
                              f"(this tariff's energy is {self.energy!r})")
        if self.energy == "time-of-use":
            gap = first_badly_covered(self.periods, lambda n: n != 1)
            if gap is not None:
                kind, hour, count = gap
                raise ConfigError(f"tariff.periods: hour {hour} of a {kind} is covered by {count} periods; "
                                  "allowed: every hour of a weekday and of a weekend day exactly once")
        elif self.periods:
            raise ConfigError(f"tariff.periods are the prices of energy = \"time-of-use\" (this tariff's energy is "
                              f"{self.energy!r}); a surcharge on some hours is tariff.adders")
        object.__setattr__(self, "network_cents_per_kwh", _number("tariff.network_cents_per_kwh",
                                                                  self.network_cents_per_kwh, 0.0,
                                                                  TARIFF_PRICE_RANGE[1], "cents/kWh"))
        object.__setattr__(self, "tax_percent", _number("tariff.tax_percent", self.tax_percent, 0.0, 100.0,
                                                        "% of the price before tax"))

    @property
    def is_file_prices(self) -> bool:
        """Whether the tariff leaves the price file's prices as they are (the default)."""
        return self == Tariff()

    @property
    def uses_file(self) -> bool:
        """Whether the prices depend on a price file."""
        return self.energy == "file"

    def hourly(self, energy_cents_per_kwh, weekend: bool) -> np.ndarray:
        """The prices the household pays, one per hour from 00:00 EST [cents/kWh], given the file's hourly
        prices [cents/kWh] (ignored unless ``energy = "file"``; their length is the day's hours)."""
        energy = np.array(energy_cents_per_kwh, dtype=float)
        hours = energy.shape[-1]
        if self.energy == "flat":
            energy = np.full(energy.shape, self.flat_cents_per_kwh)
        elif self.energy == "time-of-use":
            energy = np.broadcast_to(self._windows(self.periods, weekend)[:hours], energy.shape).copy()
        energy += self._windows(self.adders, weekend)[:hours]
        return (energy + self.network_cents_per_kwh) * (1.0 + self.tax_percent / 100.0)

    @staticmethod
    def _windows(periods: tuple[TariffPeriod, ...], weekend: bool) -> np.ndarray:
        out = np.zeros(HOURS_PER_DAY)
        for p in in_force(periods, weekend):
            out[p.start_hour:p.end_hour] += p.cents_per_kwh
        return out

    def describe(self) -> str:
        """One line: what the household pays."""
        if self.energy == "flat":
            parts = [f"flat {self.flat_cents_per_kwh:g} cents/kWh"]
        elif self.energy == "time-of-use":
            parts = ["time-of-use " + ", ".join(f"{p.start_hour:02d}-{p.end_hour:02d} h {p.cents_per_kwh:g}"
                                                + ("" if p.days == "all" else f" ({p.days})") for p in self.periods)
                     + " cents/kWh"]
        else:
            parts = ["the price file's hourly prices"]
        parts += [f"+ {p.cents_per_kwh:g} cents/kWh {describe_window(p)}" for p in self.adders]
        if self.network_cents_per_kwh:
            parts.append(f"+ network {self.network_cents_per_kwh:g} cents/kWh")
        if self.tax_percent:
            parts.append(f"+ {self.tax_percent:g} % tax")
        return " ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        """The ``[tariff]`` table (the inverse of :func:`tariff_from_dict`)."""
        out: dict[str, Any] = {"energy": self.energy}
        if self.energy == "flat":
            out["flat_cents_per_kwh"] = self.flat_cents_per_kwh
        if self.periods:
            out["periods"] = [p.to_dict() for p in self.periods]
        if self.adders:
            out["adders"] = [p.to_dict() for p in self.adders]
        out["network_cents_per_kwh"] = self.network_cents_per_kwh
        out["tax_percent"] = self.tax_percent
        return out


_TARIFF_KEYS = ("energy", "flat_cents_per_kwh", "periods", "adders", "network_cents_per_kwh", "tax_percent")


def tariff_from_dict(values: Any) -> Tariff:
    """A :class:`Tariff` from a ``[tariff]`` table: ``energy`` is required, the other keys optional (0, none)."""
    if not isinstance(values, dict):
        raise ConfigError(f"[tariff] must be a table, got {values!r}")
    for key in values:
        if key not in _TARIFF_KEYS:
            raise ConfigError(f"unknown key tariff.{key}; allowed: {', '.join(_TARIFF_KEYS)}")
    if "energy" not in values:
        raise ConfigError(f"missing value tariff.energy; allowed: {', '.join(TARIFF_ENERGY)}")
    return Tariff(**values)
