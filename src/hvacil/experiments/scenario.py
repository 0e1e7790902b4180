"""Scenarios: parameter sets and price models shipped as TOML, including harder houses and time-of-use prices."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..data import DaySet
from ..equipment import IdealHeater
from ..errors import ConfigError
from ..params import Parameters, parameters_from_dict, read_toml_text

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
        for name in ("peak_start_hour", "peak_end_hour"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"scenario.{name}={value!r}; allowed: a whole hour 0-24 (an integer)")
        adder = self.peak_adder_cents_per_kwh
        if isinstance(adder, bool) or not isinstance(adder, (int, float)) or not math.isfinite(adder):
            raise ConfigError(f"scenario.peak_adder_cents_per_kwh={adder!r}; allowed: a finite number >= 0")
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
    """A named experiment setting: parameters and a price model.

    Attributes
    ----------
    week_stride : int
        Use one run of 7 consecutive days in every ``week_stride`` (1: every day) of the
        training, validation and test days: keeps an expensive scenario (an on/off unit's
        MILP) within a run's budget while days within a week stay consecutive (in
        continuous operation the state carries over the gap between weeks).
    in_default_set : bool
        Whether ``hvacil compare`` without ``--scenario`` runs it.
    mpc_time_limit_s : float or None
        HiGHS's time limit per MPC decision where MPC solves a MILP [s]; stops are counted.
    train_week_stride : int or None
        The training days' own stride (one week in ``train_week_stride``); by default
        ``week_stride``. A learned controller on an on/off unit needs more days than the
        test needs (labelling them is the run's cost).
    """

    name: str
    description: str
    params: Parameters
    prices: PriceModel
    week_stride: int = 1
    in_default_set: bool = True
    mpc_time_limit_s: float | None = None
    train_week_stride: int | None = None

    @property
    def equipment_study(self) -> bool:
        """Whether the scenario studies a unit other than the zone's own ideal heater (the equipment comparison)."""
        return self.params.equipment != IdealHeater()

    def apply(self, days: DaySet) -> DaySet:
        return self.prices.apply(days)

    def select(self, days: DaySet) -> DaySet:
        """The scenario's days (see ``week_stride``), with the scenario's prices."""
        return _every_week(self.apply(days), self.week_stride)

    def select_training(self, days: DaySet) -> DaySet:
        """The scenario's training days (see ``train_week_stride``), with the scenario's prices."""
        return _every_week(self.apply(days), self.week_stride if self.train_week_stride is None
                           else self.train_week_stride)


def _every_week(days: DaySet, stride: int) -> DaySet:
    """One run of 7 consecutive days in every ``stride``."""
    if stride == 1:
        return days
    return DaySet(tuple(d for i, d in enumerate(days) if (i // 7) % stride == 0), days.report)


_SCENARIO_KEYS = ("name", "description", "price", "peak_start_hour", "peak_end_hour", "peak_adder_cents_per_kwh",
                  "week_stride", "in_default_set", "mpc_time_limit_s", "train_week_stride")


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
        prices = PriceModel(kind=head["price"], **{k: head[k] for k in _SCENARIO_KEYS[3:6] if k in head})
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    stride = head.get("week_stride", 1)
    train_stride = head.get("train_week_stride")
    for key, value in (("week_stride", stride), ("train_week_stride", train_stride)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise ConfigError(f"{where}: scenario.{key}={value!r} is out of range; allowed: an integer >= 1")
    default = head.get("in_default_set", True)
    if not isinstance(default, bool):
        raise ConfigError(f"{where}: scenario.in_default_set={default!r} must be true or false")
    limit = head.get("mpc_time_limit_s")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit > 0):
        raise ConfigError(f"{where}: scenario.mpc_time_limit_s={limit!r} is out of range; allowed: a number > 0")
    return Scenario(str(head["name"]), str(head["description"]), parameters_from_dict(data, where), prices,
                    week_stride=stride, in_default_set=default,
                    mpc_time_limit_s=None if limit is None else float(limit), train_week_stride=train_stride)


def read_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file."""
    path = Path(path)
    try:
        data = tomllib.loads(read_toml_text(path, "scenario file"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, str(path))


def packaged_scenarios() -> dict[str, Scenario]:
    """The scenarios shipped with hvacil, by name, in the order of their file numbers."""
    folder = resources.files("hvacil.experiments") / "scenarios"
    out = {}
    def order(entry):  # "10_..." after "9_...": by the number before the first underscore
        head = entry.name.split("_", 1)[0]
        return (int(head) if head.isdigit() else 10 ** 9, entry.name)

    for entry in sorted(folder.iterdir(), key=order):
        if entry.name.endswith(".toml"):
            scenario = read_scenario(Path(str(entry)))
            out[scenario.name] = scenario
    return out
