"""Parameter groups (zone model, comfort band, discomfort weight, horizon), the paper's preset and TOML files."""

from __future__ import annotations

import dataclasses
import datetime as dt
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import functools

import numpy as np

from .equipment import EQUIPMENT_CLASSES, Equipment, IdealHeater, equipment_from_dict
from .errors import ConfigError
from .model import ZONE_KINDS, LinearZone, SingleZone, ZoneDescription, ZoneModel, _check_number, check_step_h
from .estimation import Measurement, measurement_from_dict
from .gains import Gains, gains_from_dict
from .tariff import Tariff, tariff_from_dict
from .units import fahrenheit_to_celsius, per_fahrenheit_to_per_kelvin
from .windows import check_window, in_force, is_weekend, separate_windows, window_to_dict

HorizonMode = Literal["paper", "continuous"]
HORIZON_MODES: tuple[str, ...] = ("paper", "continuous")
#: What a plan values: the day, or the next day too (see :class:`Horizon`).
LOOKAHEADS: tuple[str, ...] = ("day", "next-day")


#: The paper's zone description; the name of earlier versions of hvacil.
Zone = SingleZone


#: Comfort bounds an indoor space can be asked to keep (°C, or °F for a model in °F); outside: a unit or typing error.
COMFORT_RANGE_C = (-100.0, 200.0)


def _check_band(where: str, lower_c: Any, upper_c: Any) -> None:
    lower = _check_number(where, "lower_c", lower_c)
    upper = _check_number(where, "upper_c", upper_c)
    for name, value in (("lower_c", lower), ("upper_c", upper)):
        if not COMFORT_RANGE_C[0] <= value <= COMFORT_RANGE_C[1]:
            raise ConfigError(f"{where}.{name}={value!r} is out of range; allowed: {COMFORT_RANGE_C[0]:g} to "
                              f"{COMFORT_RANGE_C[1]:g} (an indoor temperature: °C, or °F in a °F model)")
    if not lower < upper:
        raise ConfigError(f"{where}.lower_c={lower_c!r} must be below {where}.upper_c={upper_c!r}")


@dataclass(frozen=True, kw_only=True, slots=True)
class ComfortPeriod:
    """Hours ``[start_hour, end_hour)`` on ``days`` with their own comfort band [°C] (:mod:`hvacil.windows`)."""

    start_hour: int
    end_hour: int
    lower_c: float
    upper_c: float
    days: str = "all"

    def check(self, where: str) -> None:
        check_window(where, self.start_hour, self.end_hour, self.days)
        _check_band(where, self.lower_c, self.upper_c)

    def to_dict(self) -> dict[str, Any]:
        return window_to_dict(self, lower_c=self.lower_c, upper_c=self.upper_c)


@dataclass(frozen=True, kw_only=True, slots=True)
class ComfortBand:
    """Indoor temperatures the occupants accept [°C]: one band all day, or a schedule.

    ``periods`` are hour windows (weekdays, weekends or all days) with their own band,
    e.g. the occupied hours; every other hour has ``lower_c``..``upper_c`` (e.g. the
    night or away setback). The band of an hour holds for the indoor temperatures
    from its start to its end: the temperature at 07:00 counts against the band of
    07:00-08:00, so a 21 °C band from 07:00 asks for the heat before it.
    """

    lower_c: float = 19.0
    upper_c: float = 24.0
    periods: tuple[ComfortPeriod, ...] = ()

    def __post_init__(self) -> None:
        _check_band("comfort", self.lower_c, self.upper_c)
        periods = separate_windows(self.periods, "comfort.periods", ("start_hour", "end_hour", "lower_c", "upper_c"),
                                   ("days",), ComfortPeriod, "periods",
                                   "hours outside every period have comfort.lower_c..upper_c")
        object.__setattr__(self, "periods", periods)

    @property
    def scheduled(self) -> bool:
        """Whether the band changes with the hour (``periods``)."""
        return bool(self.periods)

    def hourly(self, date: dt.date | None) -> tuple[np.ndarray, np.ndarray]:
        """The band of each hour of ``date`` from 00:00 EST [°C], two arrays of shape (24,)."""
        lower, upper = np.full(24, float(self.lower_c)), np.full(24, float(self.upper_c))
        if not self.periods:
            return lower, upper
        if date is None:
            raise ConfigError("the comfort band follows a schedule (comfort.periods): its bounds need the date")
        for p in in_force(self.periods, is_weekend(date)):
            lower[p.start_hour:p.end_hour] = p.lower_c
            upper[p.start_hour:p.end_hour] = p.upper_c
        return lower, upper

    def bounds(self, date: dt.date | None, steps: int, step_h: float, start_step: int = 0
               ) -> tuple[np.ndarray, np.ndarray]:
        """The band in force at the indoor temperatures ``T`` at ``(start_step + j) * step_h`` hours after 00:00 of
        ``date``, ``j = 0..steps`` (``T[1..N+1]`` of a day from ``start_step``) [°C], two arrays of shape
        (steps + 1,); past midnight the next days' bands. ``date`` may be None for a band without a schedule."""
        if not self.periods:
            return np.full(steps + 1, float(self.lower_c)), np.full(steps + 1, float(self.upper_c))
        if date is None:
            self.hourly(None)  # the schedule's own error
        hours = np.floor((start_step + np.arange(steps + 1)) * step_h + 1e-9).astype(int)
        lower, upper = np.empty(steps + 1), np.empty(steps + 1)
        for offset in range(int(hours[-1]) // 24 + 1):
            here = hours // 24 == offset
            if here.any():
                day_lower, day_upper = self.hourly(date + dt.timedelta(days=offset))
                lower[here], upper[here] = day_lower[hours[here] % 24], day_upper[hours[here] % 24]
        return lower, upper

    def day_bounds(self, dates, steps: int, step_h: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`bounds` of ``T[1..N+1]`` of each of ``dates``, shape (days, N + 1) (or (N + 1,) for one date, or
        for None or any dates without a schedule) [°C]."""
        if dates is None or not self.scheduled:
            return self.bounds(None if not self.scheduled else dates, steps, step_h)
        if isinstance(dates, (list, tuple, np.ndarray)):
            pairs = [self.bounds(d, steps, step_h) for d in dates]
            return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])
        return self.bounds(dates, steps, step_h)

    def to_dict(self) -> dict[str, Any]:
        """The [comfort] table; ``periods`` only where there is a schedule (files of earlier versions)."""
        out: dict[str, Any] = {"lower_c": self.lower_c, "upper_c": self.upper_c}
        if self.periods:
            out["periods"] = [p.to_dict() for p in self.periods]
        return out


@dataclass(frozen=True, kw_only=True, slots=True)
class Horizon:
    """How a day's optimisation treats its ends.

    Parameters
    ----------
    mode : {"paper", "continuous"}
        ``"paper"``: slots 1..24, T[1] given, discomfort summed over slots 1..24, so
        the last hour's power only moves T[25], which nothing penalises.
        ``"continuous"``: T[1] is carried over from the previous day and discomfort
        is summed over slots 2..25, so the end of the day is not free.
    hours : int
        Length of one optimisation and one closed-loop episode, from 00:00 [h].
    step_h : float
        Control and model time step [h]; divides an hour (1, 0.5, 0.25, ...). Hourly
        prices and outdoor temperatures are held over their hour.
    lookahead : {"day", "next-day"}
        What a plan values: ``"day"``, the day itself (the paper); ``"next-day"`` (in
        continuous operation), the next day too, as a site can once the next day's
        day-ahead prices are published (14:00 EST the day before): each labelled day is
        solved together with the next one and keeps its own part (the optimum of a
        chain that does not run its building's stored heat down at midnight), and MPC
        plans to the end of the next day from the publication hour on. Left out of files
        when ``"day"``.
    """

    mode: HorizonMode = "paper"
    hours: int = 24
    step_h: float = 1.0
    lookahead: str = "day"

    def __post_init__(self) -> None:
        if self.mode not in HORIZON_MODES:
            raise ConfigError(f"horizon.mode={self.mode!r} is not allowed; allowed: {', '.join(HORIZON_MODES)}")
        if isinstance(self.hours, bool) or not isinstance(self.hours, int) or self.hours < 1:
            raise ConfigError(f"horizon.hours={self.hours!r} is out of range; allowed: an integer >= 1")
        object.__setattr__(self, "step_h", check_step_h(self.step_h))
        if self.lookahead not in LOOKAHEADS:
            raise ConfigError(f"horizon.lookahead={self.lookahead!r} is not allowed; allowed: {', '.join(LOOKAHEADS)}")
        if self.lookahead == "next-day" and (self.mode != "continuous" or self.hours != 24):
            raise ConfigError('horizon.lookahead = "next-day" needs mode = "continuous" and hours = 24 (days that '
                              "chain into the next one)")

    def to_dict(self) -> dict[str, Any]:
        """The [horizon] table; ``lookahead`` only where it is not the default (files of earlier versions)."""
        values = dataclasses.asdict(self)
        if values["lookahead"] == "day":
            del values["lookahead"]
        return values

    @property
    def looks_past_midnight(self) -> bool:
        return self.lookahead == "next-day"

    @property
    def steps(self) -> int:
        """Number of control steps in one optimisation."""
        return int(round(self.hours / self.step_h))

    @property
    def penalises_terminal(self) -> bool:
        """Whether the temperature after the last slot counts in the objective."""
        return self.mode == "continuous"

    def counts_end_of(self, step: int) -> bool:
        """Whether the objective counts the temperature at the end of ``step`` (0-based): every step's in
        continuous operation, all but the last one's in the paper convention."""
        return self.penalises_terminal or step != self.steps - 1


@functools.lru_cache(maxsize=64)
def _zone_model(zone: ZoneDescription, step_h: float) -> ZoneModel:
    return zone.discretise(step_h)


@dataclass(frozen=True, kw_only=True, slots=True)
class Parameters:
    """Everything the day-ahead optimisation needs besides the day itself.

    Parameters
    ----------
    zone : SingleZone, TwoNode or LinearZone
        The building (see :mod:`hvacil.model`).
    comfort : ComfortBand
    alpha_cents_per_kh : float
        Weight of thermal discomfort in the objective (MOF_2) [cents/(K·h)], >= 0.
    horizon : Horizon
    equipment : IdealHeater, HeatPump or OnOffHeatPump
        What turns electric power into heat (see :mod:`hvacil.equipment`); the
        default is the paper's ideal heater with the zone's efficiency and Pmax.
    tariff : Tariff
        What the household pays per kWh (see :mod:`hvacil.tariff`); the default is the
        price file's prices as they are (the paper's).
    measurement : Measurement
        What the controllers see of the zone (see :mod:`hvacil.estimation`): the model
        state itself (the default), or a Kalman filter's estimate from a noisy air
        temperature.
    gains : Gains
        Where sun and internal gains come from (see :mod:`hvacil.gains`); the default has none.
    """

    zone: ZoneDescription = field(default_factory=SingleZone)
    comfort: ComfortBand = field(default_factory=ComfortBand)
    alpha_cents_per_kh: float = 7.2
    horizon: Horizon = field(default_factory=Horizon)
    equipment: Equipment = field(default_factory=IdealHeater)
    tariff: Tariff = field(default_factory=Tariff)
    measurement: Measurement = field(default_factory=Measurement)
    gains: Gains = field(default_factory=Gains)
    _model: ZoneModel = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, kind in (("zone", tuple(ZONE_KINDS.values())), ("comfort", ComfortBand),
                           ("horizon", Horizon), ("equipment", EQUIPMENT_CLASSES), ("tariff", Tariff),
                           ("measurement", Measurement), ("gains", Gains)):
            if not isinstance(getattr(self, name), kind):
                allowed = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
                raise ConfigError(f"parameters.{name} must be a {allowed}, got {getattr(self, name)!r}")
        alpha = _check_number("objective", "alpha_cents_per_kh", self.alpha_cents_per_kh)
        if alpha < 0.0:
            raise ConfigError(f"objective.alpha_cents_per_kh={alpha!r} is out of range; allowed: >= 0")
        # The zone model on the horizon's step, built once per zone and step (a user's matrices must be
        # resampleable to it); kept on the parameters, as every decision asks for it.
        object.__setattr__(self, "_model", _zone_model(self.zone, self.horizon.step_h))
        self.equipment.min_steps(self.horizon.step_h)  # an on/off unit's run times must be whole steps
        w_sol, w_int = self.model.gain_weights
        if self.gains.has_solar and w_sol == 0.0:
            raise ConfigError(f"gains.solar={self.gains.solar!r} but the zone lets no sun in (zone.solar_aperture_m2 "
                              "is 0, or E's second column is 0): set the zone's effective aperture [m²]")
        if self.gains.internal_gain_kw and w_int == 0.0:
            raise ConfigError("gains.internal_gain_kw is set but the zone's E has no internal-gains column (a linear "
                              "zone's E needs three columns: outdoor, solar, internal gains)")

    @property
    def model(self) -> ZoneModel:
        """The zone's :class:`~hvacil.model.ZoneModel` on the horizon's step (built once per zone and step)."""
        return self._model

    def replace(self, **changes: Any) -> "Parameters":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The TOML layout as nested dicts (the inverse of :func:`parameters_from_dict`)."""
        return {
            "zone": _zone_dict(self.zone),
            "comfort": self.comfort.to_dict(),
            "objective": {"alpha_cents_per_kh": self.alpha_cents_per_kh},
            "horizon": self.horizon.to_dict(),
            # The ideal heater is written as no table: files and policies of earlier versions stay the same.
            **({} if self.equipment == IdealHeater() else {"equipment": self.equipment.to_dict()}),
            **({} if self.tariff.is_file_prices else {"tariff": self.tariff.to_dict()}),
            **({} if self.measurement == Measurement() else {"measurement": self.measurement.to_dict()}),
            **({} if self.gains == Gains() else {"gains": self.gains.to_dict()}),
        }

    def same_building(self, other: "Parameters") -> bool:
        """Whether ``other`` describes the same building and objective, whatever its tariff and its measurement: a
        policy sees the prices as inputs (and guards itself against price levels it never saw), and the state it
        is given, estimated or not, so neither is a mismatch."""
        return self.replace(tariff=other.tariff, measurement=other.measurement) == other


# The paper's Table "main parameters" and Section V give A = 0.14 kW/°F, a comfort
# band of 66.2-75.2 °F and alpha = 4 cents/(°F·h). A temperature difference of 1 K
# is 1.8 °F, so per-°F quantities are multiplied by 1.8: A = 0.252 kW/K and
# alpha = 7.2 cents/(K·h); the band is (66.2 - 32)/1.8 = 19 °C to (75.2 - 32)/1.8 = 24 °C.
# Results are rounded to 12 digits so that binary round-off (0.14*1.8 = 0.25200000000000006)
# does not make the preset differ from the same values typed into a TOML file.
PAPER_CONDUCTANCE_KW_PER_F = 0.14
PAPER_ALPHA_CENTS_PER_F_H = 4.0
PAPER_COMFORT_F = (66.2, 75.2)

PAPER = Parameters(
    zone=SingleZone(
        inertia=0.7,
        efficiency=2.5,
        conductance_kw_per_k=round(per_fahrenheit_to_per_kelvin(PAPER_CONDUCTANCE_KW_PER_F), 12),
        max_power_kw=15.0,
    ),
    comfort=ComfortBand(
        lower_c=round(float(fahrenheit_to_celsius(PAPER_COMFORT_F[0])), 12),
        upper_c=round(float(fahrenheit_to_celsius(PAPER_COMFORT_F[1])), 12),
    ),
    alpha_cents_per_kh=round(per_fahrenheit_to_per_kelvin(PAPER_ALPHA_CENTS_PER_F_H), 12),
    horizon=Horizon(mode="paper", hours=24),
)

def _zone_dict(zone: ZoneDescription) -> dict[str, Any]:
    """The [zone] table; a zone without solar aperture is written without the key, as before there was one."""
    values = {"model": zone.model, **dataclasses.asdict(zone)}
    if values.get("solar_aperture_m2") == 0.0:
        del values["solar_aperture_m2"]
    return values


_SECTIONS: dict[str, type] = {"comfort": ComfortBand, "horizon": Horizon}
#: Keys that may be left out of a TOML file, with the value they then take (older files stay valid).
_OPTIONAL = {"horizon": {"step_h": 1.0, "lookahead": "day"}, "comfort": {"periods": ()}}


def _check_keys(section: str, values: Any, allowed: list[str], where: str, optional: tuple[str, ...] = ()) -> None:
    """A TOML table must hold exactly the keys ``allowed``: unknown and missing keys are errors."""
    if not isinstance(values, dict):
        raise ConfigError(f"{where}: [{section}] must be a table, got {values!r}")
    for key in values:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown key {section}.{key}; allowed: {', '.join(allowed)}")
    for key in allowed:
        if key not in values and key not in optional:
            raise ConfigError(f"{where}: missing value {section}.{key}; every key of [{section}] is required"
                              + (f" except {', '.join(optional)}" if optional else ""))


def _build_section(section: str, kind: type, values: Any, where: str) -> Any:
    optional = _OPTIONAL.get(section, {})
    _check_keys(section, values, [f.name for f in dataclasses.fields(kind)], where, tuple(optional))
    try:
        return kind(**values)
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"{where}: [{section}]: {exc}") from None


def _build_zone(values: Any, where: str):
    if not isinstance(values, dict):
        raise ConfigError(f"{where}: [zone] must be a table, got {values!r}")
    values = dict(values)
    kind_name = values.pop("model", "single")
    if kind_name not in ZONE_KINDS:
        raise ConfigError(f"{where}: zone.model={kind_name!r} is not allowed; allowed: {', '.join(ZONE_KINDS)}")
    kind = ZONE_KINDS[kind_name]
    names = [f.name for f in dataclasses.fields(kind)]
    optional = ("step_h",) if kind is LinearZone else ("solar_aperture_m2",)
    _check_keys("zone", values, names, where, optional)
    try:
        return kind(**values)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def parameters_from_dict(data: dict[str, Any], where: str = "parameters") -> Parameters:
    """Build :class:`Parameters` from the TOML layout; every key is required and no other is allowed."""
    allowed = ["zone", "comfort", "objective", "horizon", "equipment", "tariff", "measurement", "gains"]
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown section [{key}]; allowed: {', '.join(allowed)}")
    for key in allowed[:4]:  # [equipment], [tariff], [measurement], [gains] are optional: the ideal heater, the
        # price file's prices, the model state seen as it is, no sun and no people
        if key not in data:
            raise ConfigError(f"{where}: missing section [{key}]")
    parts = {name: _build_section(name, kind, data[name], where) for name, kind in _SECTIONS.items()}
    parts["zone"] = _build_zone(data["zone"], where)
    objective = data["objective"]
    _check_keys("objective", objective, ["alpha_cents_per_kh"], where)
    if "equipment" in data:
        if not isinstance(data["equipment"], dict):
            raise ConfigError(f"{where}: [equipment] must be a table, got {data['equipment']!r}")
        try:
            parts["equipment"] = equipment_from_dict(data["equipment"])
        except (ConfigError, TypeError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
    for section, build in (("tariff", tariff_from_dict), ("measurement", measurement_from_dict),
                           ("gains", gains_from_dict)):
        if section in data:
            try:
                parts[section] = build(data[section])
            except (ConfigError, TypeError) as exc:
                raise ConfigError(f"{where}: {exc}") from None
    try:
        return Parameters(alpha_cents_per_kh=objective["alpha_cents_per_kh"], **parts)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def read_parameters(path: str | Path) -> Parameters:
    """Read :class:`Parameters` from a TOML file (layout: see ``to_toml``)."""
    path = Path(path)
    text = read_toml_text(path, "parameter file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return parameters_from_dict(data, where=str(path))


def read_toml_text(path: Path, what: str) -> str:
    """A TOML file's text (UTF-8, a byte-order mark allowed), or a :class:`ConfigError` saying why not."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: the {what} is not UTF-8 text (byte {exc.start}: {exc.reason}); TOML files are "
                          "UTF-8") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what}: {exc.strerror or exc}") from None


def to_toml(params: Parameters) -> str:
    """The TOML text that :func:`read_parameters` maps back onto ``params``."""
    lines: list[str] = []
    for section, values in params.to_dict().items():
        lines.append(f"[{section}]")
        for key, value in values.items():
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    return repr(value)
