"""Scenarios: parameter sets (with their tariffs) shipped as TOML, including harder houses and time-of-use prices."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any


from ..data import SEASONS, DaySet, load_split
from ..data.gains import apply_site
from ..equipment import IdealHeater
from ..errors import ConfigError
from ..learning.labelling import CHAINS
from ..optimize import check_node_limit
from ..params import Parameters, parameters_from_dict, read_toml_text
from ..tariff import Tariff, TariffPeriod

#: The ``price`` key of scenario files before ``[tariff]``: still read (``"time-of-use"`` becomes a tariff adder).
LEGACY_PRICE_MODELS = ("real", "time-of-use")
_LEGACY_PEAK_KEYS = ("peak_start_hour", "peak_end_hour", "peak_adder_cents_per_kwh")


@dataclass(frozen=True, slots=True)
class Scenario:
    """A named experiment setting: parameters, whose tariff (:mod:`hvacil.tariff`) makes the days' prices.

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
    season : {"heating", "summer", "year"}
        Which packaged days the scenario runs on (:func:`hvacil.data.load_split`): the
        paper's heating months (the default), June-August (a unit that cools), or every
        month.
    chain : {"whole", "weekly"}
        How continuous operation's training days are labelled
        (:data:`hvacil.learning.labelling.CHAINS`): one chain (the default), or weekly
        pieces the labelling workers share, which changes the labels near the cuts.
    label_node_limit : int or None
        An on/off unit's labelling MILPs stop after this many branch-and-bound nodes and
        label with their incumbent (:func:`hvacil.learning.labelling.label_days`'s
        ``node_limit``); None: every training day proven optimal. The reference optimum
        of the evaluation is proven either way.
    """

    name: str
    description: str
    params: Parameters
    week_stride: int = 1
    in_default_set: bool = True
    mpc_time_limit_s: float | None = None
    train_week_stride: int | None = None
    season: str = "heating"
    chain: str = "whole"
    label_node_limit: int | None = None

    def __post_init__(self) -> None:
        if self.season not in SEASONS:
            raise ConfigError(f"scenario {self.name!r}: season={self.season!r}; allowed: {', '.join(SEASONS)}")
        if self.chain not in CHAINS:
            raise ConfigError(f"scenario {self.name!r}: chain={self.chain!r}; allowed: {', '.join(CHAINS)}")
        check_node_limit(self.label_node_limit, f"scenario {self.name!r}: label_node_limit")

    @property
    def labelling(self) -> dict[str, Any]:
        """How the scenario's training days are labelled: ``label_days``'s ``chain`` and ``node_limit``."""
        return {"chain": self.chain, "node_limit": self.label_node_limit}

    @property
    def equipment_study(self) -> bool:
        """Whether the scenario studies a unit other than the zone's own ideal heater (or cooler): the equipment
        comparison."""
        return not isinstance(self.params.equipment, IdealHeater)

    def packaged_days(self, split: str) -> DaySet:
        """The packaged days of ``split`` for the scenario's season (before its tariff and gains)."""
        return load_split(split, self.season)

    def season_days(self, train: DaySet, test: DaySet, validation: DaySet) -> tuple[DaySet, DaySet, DaySet]:
        """The (train, test, validation) days a run of the scenario takes, given the packaged heating-season ones:
        those, or the packaged days of the scenario's own season (summer, the whole year)."""
        if self.season == "heating":
            return train, test, validation
        return self.packaged_days("train"), self.packaged_days("test"), self.packaged_days("validation")

    def apply(self, days: DaySet) -> DaySet:
        """The days with the prices of the scenario's tariff and its sun and people (:func:`apply_site`)."""
        return apply_site(days, self.params)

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


_SCENARIO_KEYS = ("name", "description", "week_stride", "in_default_set", "mpc_time_limit_s", "train_week_stride",
                  "season", "chain", "label_node_limit", "price", *_LEGACY_PEAK_KEYS)


def scenario_from_dict(data: dict[str, Any], where: str) -> Scenario:
    """A :class:`Scenario` from the TOML layout: ``[scenario]`` plus the parameter sections."""
    data = dict(data)
    head = data.pop("scenario", None)
    if not isinstance(head, dict):
        raise ConfigError(f"{where}: missing section [scenario]")
    for key in head:
        if key not in _SCENARIO_KEYS:
            raise ConfigError(f"{where}: unknown key scenario.{key}; allowed: {', '.join(_SCENARIO_KEYS)}")
    for key in ("name", "description"):
        if key not in head:
            raise ConfigError(f"{where}: missing value scenario.{key}")
    params = parameters_from_dict(data, where)
    legacy = _legacy_tariff(head, where)
    if legacy is not None:
        if "tariff" in data:
            raise ConfigError(f"{where}: scenario.price and [tariff] both set the prices; keep [tariff]")
        params = params.replace(tariff=legacy)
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
    season = head.get("season", "heating")
    if season not in SEASONS:
        raise ConfigError(f"{where}: scenario.season={season!r} is not allowed; allowed: {', '.join(SEASONS)}")
    chain = head.get("chain", "whole")
    if chain not in CHAINS:
        raise ConfigError(f"{where}: scenario.chain={chain!r} is not allowed; allowed: {', '.join(CHAINS)}")
    nodes = check_node_limit(head.get("label_node_limit"), f"{where}: scenario.label_node_limit")
    return Scenario(str(head["name"]), str(head["description"]), params, week_stride=stride, in_default_set=default,
                    mpc_time_limit_s=None if limit is None else float(limit), train_week_stride=train_stride,
                    season=season, chain=chain, label_node_limit=nodes)


def _legacy_tariff(head: dict, where: str) -> Tariff | None:
    """The tariff of a scenario file's ``price`` key (files before ``[tariff]``): ``"real"`` is the price file,
    ``"time-of-use"`` adds ``peak_adder_cents_per_kwh`` in the hours ``peak_start_hour``..``peak_end_hour - 1``."""
    kind = head.get("price")
    peak = {k: head[k] for k in _LEGACY_PEAK_KEYS if k in head}
    if kind is None:
        if peak:
            raise ConfigError(f"{where}: scenario.{next(iter(peak))} belongs to price = \"time-of-use\"; a "
                              "surcharge on some hours is [tariff] adders")
        return None
    if kind not in LEGACY_PRICE_MODELS:
        raise ConfigError(f"{where}: scenario.price={kind!r} is not allowed; allowed: "
                          f"{', '.join(LEGACY_PRICE_MODELS)} (or leave it out and give a [tariff] table)")
    if kind == "real":
        return Tariff()
    for name in ("peak_start_hour", "peak_end_hour"):
        value = peak.get(name, 0)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: scenario.{name}={value!r}; allowed: a whole hour 0-24 (an integer)")
    adder = peak.get("peak_adder_cents_per_kwh", 0.0)
    if isinstance(adder, bool) or not isinstance(adder, (int, float)) or not adder >= 0 or adder == float("inf"):
        raise ConfigError(f"{where}: scenario.peak_adder_cents_per_kwh={adder!r}; allowed: a finite number >= 0")
    try:
        period = TariffPeriod(start_hour=peak.get("peak_start_hour", 17), end_hour=peak.get("peak_end_hour", 21),
                              cents_per_kwh=adder)
        period.check("tariff.adders[0]")
        return Tariff(adders=(period,) if adder else ())
    except ConfigError as exc:
        raise ConfigError(f"{where}: scenario peak settings: {exc}") from None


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
