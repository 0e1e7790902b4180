"""Parameter groups (zone, comfort band, discomfort weight, horizon), the paper's preset and TOML files."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .errors import ConfigError
from .units import fahrenheit_to_celsius, per_fahrenheit_to_per_kelvin

HorizonMode = Literal["paper", "continuous"]
HORIZON_MODES: tuple[str, ...] = ("paper", "continuous")


def _check_number(owner: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{owner}.{name}={value!r} must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{owner}.{name}={value!r} must be a finite number")
    return float(value)


@dataclass(frozen=True, kw_only=True, slots=True)
class Zone:
    """A single heated zone with an inverter heat pump (paper eq. formula_input_temperature).

    Parameters
    ----------
    inertia : float
        eps, the share of the indoor temperature kept from one hour to the next [-], in (0, 1).
    efficiency : float
        eta, heat delivered per unit of electric power [-], > 0.
    conductance_kw_per_k : float
        A, overall thermal conductance of the envelope [kW/K], > 0.
    max_power_kw : float
        Pmax, rated electric power of the heat pump [kW], > 0.
    """

    inertia: float = 0.7
    efficiency: float = 2.5
    conductance_kw_per_k: float = 0.252
    max_power_kw: float = 15.0

    def __post_init__(self) -> None:
        eps = _check_number("zone", "inertia", self.inertia)
        if not 0.0 < eps < 1.0:
            raise ConfigError(f"zone.inertia={self.inertia!r} is out of range; allowed: 0 < inertia < 1")
        for name in ("efficiency", "conductance_kw_per_k", "max_power_kw"):
            value = _check_number("zone", name, getattr(self, name))
            if value <= 0.0:
                raise ConfigError(f"zone.{name}={value!r} is out of range; allowed: > 0")

    @property
    def heating_gain_k_per_kw(self) -> float:
        """Steady-state indoor temperature rise per kW of electric power, eta/A [K/kW]."""
        return self.efficiency / self.conductance_kw_per_k


@dataclass(frozen=True, kw_only=True, slots=True)
class ComfortBand:
    """Indoor temperatures the occupants accept [°C]."""

    lower_c: float = 19.0
    upper_c: float = 24.0

    def __post_init__(self) -> None:
        lower = _check_number("comfort", "lower_c", self.lower_c)
        upper = _check_number("comfort", "upper_c", self.upper_c)
        if not lower < upper:
            raise ConfigError(
                f"comfort.lower_c={self.lower_c!r} must be below comfort.upper_c={self.upper_c!r}")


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
        Number of hourly slots in one optimisation [h].
    """

    mode: HorizonMode = "paper"
    hours: int = 24

    def __post_init__(self) -> None:
        if self.mode not in HORIZON_MODES:
            raise ConfigError(f"horizon.mode={self.mode!r} is not allowed; allowed: {', '.join(HORIZON_MODES)}")
        if isinstance(self.hours, bool) or not isinstance(self.hours, int) or self.hours < 1:
            raise ConfigError(f"horizon.hours={self.hours!r} is out of range; allowed: an integer >= 1")

    @property
    def penalises_terminal(self) -> bool:
        """Whether the temperature after the last slot counts in the objective."""
        return self.mode == "continuous"


@dataclass(frozen=True, kw_only=True, slots=True)
class Parameters:
    """Everything the day-ahead optimisation needs besides the day itself.

    Parameters
    ----------
    zone : Zone
    comfort : ComfortBand
    alpha_cents_per_kh : float
        Weight of thermal discomfort in the objective (MOF_2) [cents/(K·h)], >= 0.
    horizon : Horizon
    """

    zone: Zone = field(default_factory=Zone)
    comfort: ComfortBand = field(default_factory=ComfortBand)
    alpha_cents_per_kh: float = 7.2
    horizon: Horizon = field(default_factory=Horizon)

    def __post_init__(self) -> None:
        for name, kind in (("zone", Zone), ("comfort", ComfortBand), ("horizon", Horizon)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"parameters.{name} must be a {kind.__name__}, got {getattr(self, name)!r}")
        alpha = _check_number("objective", "alpha_cents_per_kh", self.alpha_cents_per_kh)
        if alpha < 0.0:
            raise ConfigError(f"objective.alpha_cents_per_kh={alpha!r} is out of range; allowed: >= 0")

    def replace(self, **changes: Any) -> "Parameters":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The TOML layout as nested dicts (the inverse of :func:`parameters_from_dict`)."""
        return {
            "zone": dataclasses.asdict(self.zone),
            "comfort": dataclasses.asdict(self.comfort),
            "objective": {"alpha_cents_per_kh": self.alpha_cents_per_kh},
            "horizon": dataclasses.asdict(self.horizon),
        }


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
    zone=Zone(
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

_SECTIONS: dict[str, type] = {"zone": Zone, "comfort": ComfortBand, "horizon": Horizon}


def _check_keys(section: str, values: Any, allowed: list[str], where: str) -> None:
    """A TOML table must hold exactly the keys ``allowed``: unknown and missing keys are errors."""
    if not isinstance(values, dict):
        raise ConfigError(f"{where}: [{section}] must be a table, got {values!r}")
    for key in values:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown key {section}.{key}; allowed: {', '.join(allowed)}")
    for key in allowed:
        if key not in values:
            raise ConfigError(f"{where}: missing value {section}.{key}; every key of [{section}] is required")


def _build_section(section: str, kind: type, values: Any, where: str) -> Any:
    _check_keys(section, values, [f.name for f in dataclasses.fields(kind)], where)
    try:
        return kind(**values)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def parameters_from_dict(data: dict[str, Any], where: str = "parameters") -> Parameters:
    """Build :class:`Parameters` from the TOML layout; every key is required and no other is allowed."""
    allowed = ["zone", "comfort", "objective", "horizon"]
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{where}: unknown section [{key}]; allowed: {', '.join(allowed)}")
    for key in allowed:
        if key not in data:
            raise ConfigError(f"{where}: missing section [{key}]")
    parts = {name: _build_section(name, kind, data[name], where) for name, kind in _SECTIONS.items()}
    objective = data["objective"]
    _check_keys("objective", objective, ["alpha_cents_per_kh"], where)
    try:
        return Parameters(alpha_cents_per_kh=objective["alpha_cents_per_kh"], **parts)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def read_parameters(path: str | Path) -> Parameters:
    """Read :class:`Parameters` from a TOML file (layout: see ``to_toml``)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read parameter file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return parameters_from_dict(data, where=str(path))


def to_toml(params: Parameters) -> str:
    """The TOML text that :func:`read_parameters` maps back onto ``params``."""
    lines: list[str] = []
    for section, values in params.to_dict().items():
        lines.append(f"[{section}]")
        for key, value in values.items():
            lines.append(f"{key} = {value!r}" if not isinstance(value, str) else f'{key} = "{value}"')
        lines.append("")
    return "\n".join(lines)
