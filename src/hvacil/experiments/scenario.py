"""Scenarios: parameter sets and price models shipped as TOML, including harder houses and time-of-use prices."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..data import DaySet
from ..errors import ConfigError
from ..params import Parameters, parameters_from_dict

PRICE_MODELS = ("real", "time-of-use")


@dataclass(frozen=True, kw_only=True, slots=True)
class PriceModel:
    """How a scenario's prices derive from the real day-ahead prices.

    ``"real"`` leaves them as they are. ``"time-of-use"`` adds
    ``peak_adder_cents_per_kwh`` in the hours ``peak_start_hour`` to
    ``peak_end_hour - 1`` (EST) of every day: a sharp evening peak on top of the
    real day-ahead price, as residential time-of-use tariffs put one.
    """

    kind: str = "real"
    peak_start_hour: int = 17
    peak_end_hour: int = 21
    peak_adder_cents_per_kwh: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in PRICE_MODELS:
            raise ConfigError(f"scenario.price={self.kind!r} is not allowed; allowed: {', '.join(PRICE_MODELS)}")
        if not 0 <= self.peak_start_hour < self.peak_end_hour <= 24:
            raise ConfigError(f"scenario peak hours {self.peak_start_hour}..{self.peak_end_hour} are out of range; "
                              "allowed: 0 <= peak_start_hour < peak_end_hour <= 24")
        if self.peak_adder_cents_per_kwh < 0:
            raise ConfigError(f"scenario.peak_adder_cents_per_kwh={self.peak_adder_cents_per_kwh!r}; allowed: >= 0")

    def apply(self, days: DaySet) -> DaySet:
        """The days with this model's prices (the real ones are not changed)."""
        if self.kind == "real":
            return days
        adder = np.zeros(24)
        adder[self.peak_start_hour:self.peak_end_hour] = self.peak_adder_cents_per_kwh
        changed = tuple(dataclasses.replace(d, price_cents_per_kwh=d.price_cents_per_kwh + adder[:d.hours])
                        for d in days)
        return DaySet(changed, days.report)


@dataclass(frozen=True, slots=True)
class Scenario:
    """A named experiment setting: parameters and a price model."""

    name: str
    description: str
    params: Parameters
    prices: PriceModel

    def apply(self, days: DaySet) -> DaySet:
        return self.prices.apply(days)


_SCENARIO_KEYS = ("name", "description", "price", "peak_start_hour", "peak_end_hour", "peak_adder_cents_per_kwh")


def scenario_from_dict(data: dict[str, Any], where: str) -> Scenario:
    """A :class:`Scenario` from the TOML layout: ``[scenario]`` plus the parameter sections."""
    data = dict(data)
    head = data.pop("scenario", None)
    if not isinstance(head, dict):
        raise ConfigError(f"{where}: missing section [scenario]")
    for key in head:
        if key not in _SCENARIO_KEYS:
            raise ConfigError(f"{where}: unknown key scenario.{key}; allowed: {', '.join(_SCENARIO_KEYS)}")
    for key in ("name", "description", "price"):
        if key not in head:
            raise ConfigError(f"{where}: missing value scenario.{key}")
    try:
        prices = PriceModel(kind=head["price"], **{k: head[k] for k in _SCENARIO_KEYS[3:] if k in head})
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return Scenario(str(head["name"]), str(head["description"]), parameters_from_dict(data, where), prices)


def read_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read scenario file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, str(path))


def packaged_scenarios() -> dict[str, Scenario]:
    """The scenarios shipped with hvacil, by name, in file-name order."""
    folder = resources.files("hvacil.experiments") / "scenarios"
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            scenario = read_scenario(Path(str(entry)))
            out[scenario.name] = scenario
    return out
