"""Heating (and cooling) equipment: electric power drawn [kW] -> heat into the zone [kW], and what the plant allows
per step.

Power is signed: a positive power heats, a negative one cools (its electric power is
``|power|``; it pays ``|power| x price``); a unit that cannot cool has a largest cooling
power of 0 (:meth:`cooling_limits`).

Three kinds, chosen per scenario or TOML file (``[equipment] kind = ...``):

- :class:`IdealHeater`, the paper's: heat = ``efficiency`` x power for power in
  [0, ``max_power_kw``], both taken from the zone description; with
  ``cooling_max_power_kw`` > 0 it is also the paper's heater mirrored, an ideal cooler:
  heat removed = ``cooling_efficiency`` x electric power up to that power.
- :class:`HeatPump`: heat = COP(T_out) x power with heat at most Qmax(T_out), both
  fitted to manufacturer data (by default the Carrier 30AW015 air-to-water heat pump
  packaged with hvacil, at a chosen water temperature). With the outdoor temperature
  of every step known the optimisation stays linear.
- :class:`OnOffHeatPump`: the same unit switched on or off each step; when on, heat
  between ``min_modulation`` x Qmax and Qmax; once switched it stays on (off) for at
  least ``min_on_h`` (``min_off_h``); an optional start-up penalty. A true MILP.

Either kind of heat pump may instead take its performance from ``hplib`` (``hplib_model``: a
model of its database of certified units from the Heat Pump Keymark, or ``"Generic"`` with
``hplib_group`` and ``rated_heat_kw``; see :func:`hplib_performance`): hplib's own model
evaluated at each step's outdoor temperature, heating and, for a modulating unit with
``cooling_water_temp_c``, cooling (EER and cooling output falling as the outdoor air warms).

Fit of the curves (:func:`fit_performance_curves`): at the chosen water inlet
temperature, COP and Qmax are each a least-squares quadratic in the outdoor air
temperature through the manufacturer's points at that water temperature. Outside the
points' outdoor range the curves continue along the tangent at the nearer end,
COP held >= 1 and Qmax >= 0 (a real unit there runs at its limit or its electric
backup); part-load COP is taken equal to full-load COP. Errors against the data are
in :attr:`PerformanceCurves.report` and in the docs (guide/equipment).
"""

from __future__ import annotations

import difflib
import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ._lazy import require
from .errors import ConfigError, DataError
from .model import ZoneModel, _check_number, check_range

PERFORMANCE_COLUMNS: tuple[str, ...] = ("source_air_temp_c", "load_water_inlet_temp_c", "heating_capacity_kw",
                                        "electric_power_kw")
#: A command this close to what the unit can do counts as followed (solver round-off is far smaller) [kW].
COMMAND_TOLERANCE_KW = 1e-6
#: The packaged manufacturer data (Carrier 30AW015 via BOPTEST; see hvacil/data/README.md).
CARRIER_30AW015 = "carrier_30aw015_heating_performance.csv"


@dataclass(frozen=True, slots=True)
class PerformanceCurves:
    """COP(T_out) and Qmax(T_out) at one water temperature, quadratic inside the data, tangent outside.

    Attributes
    ----------
    cop_coefficients, capacity_coefficients : tuple of float
        Polynomial coefficients, highest power first (``numpy.polyval``): COP [-], Qmax [kW].
    outdoor_range_c : tuple of float
        Outdoor temperatures of the data points at this water temperature, lowest and highest [°C].
    water_temp_c : float
        Water inlet temperature of the points used [°C].
    points : int
        Number of data points fitted.
    report : dict
        RMSE and largest absolute error against the points: ``cop_rmse``, ``cop_max_error``
        [-], ``capacity_rmse_kw``, ``capacity_max_error_kw`` [kW]; and ``source``.
    """

    cop_coefficients: tuple[float, ...]
    capacity_coefficients: tuple[float, ...]
    outdoor_range_c: tuple[float, float]
    water_temp_c: float
    points: int
    report: dict = field(default_factory=dict, compare=False)

    def _evaluate(self, coefficients, outdoor) -> np.ndarray:
        t = np.asarray(outdoor, dtype=float)
        low, high = self.outdoor_range_c
        inside = np.clip(t, low, high)
        slope = np.polyder(np.asarray(coefficients))
        edge = np.where(t < low, low, high)
        return np.polyval(coefficients, inside) + np.where((t < low) | (t > high),
                                                           np.polyval(slope, edge) * (t - edge), 0.0)

    def at(self, outdoor_temp_c: float) -> tuple[float, float]:
        """COP [-] and Qmax [kW] at one outdoor temperature, in float arithmetic (the real-time path)."""
        t = float(outdoor_temp_c)
        low, high = self.outdoor_range_c
        edge = low if t < low else high if t > high else t
        out = []
        for (a, b, c), floor in ((self.cop_coefficients, 1.0), (self.capacity_coefficients, 0.0)):
            value = (a * edge + b) * edge + c + (2.0 * a * edge + b) * (t - edge)
            out.append(value if value > floor else floor)
        return out[0], out[1]

    def cop(self, outdoor_temp_c) -> np.ndarray:
        """Coefficient of performance at each outdoor temperature [-] (>= 1)."""
        return np.maximum(self._evaluate(self.cop_coefficients, outdoor_temp_c), 1.0)

    def capacity_kw(self, outdoor_temp_c) -> np.ndarray:
        """Largest heat output at each outdoor temperature [kW] (>= 0)."""
        return np.maximum(self._evaluate(self.capacity_coefficients, outdoor_temp_c), 0.0)


def read_performance_csv(path: str | Path | None = None) -> dict[str, np.ndarray]:
    """Manufacturer heating data: one row per test point, the columns of :data:`PERFORMANCE_COLUMNS`.

    ``path=None`` reads the packaged Carrier 30AW015 file. Raises :class:`DataError`
    naming the file, line, column and value for a missing column or a bad number.
    """
    import csv

    if path is None:
        source = resources.files("hvacil.data").joinpath(CARRIER_30AW015)
        name = f"packaged {CARRIER_30AW015}"
        text = source.read_text(encoding="utf-8")
    else:
        name = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as exc:
            raise DataError(f"{name}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows:
        raise DataError(f"{name}: the file is empty; expected a header with {', '.join(PERFORMANCE_COLUMNS)}")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in PERFORMANCE_COLUMNS if c not in header]
    if missing:
        raise DataError(f"{name} line 1: missing column(s) {', '.join(missing)}; found {', '.join(header)}")
    index = {c: header.index(c) for c in PERFORMANCE_COLUMNS}
    values: dict[str, list[float]] = {c: [] for c in PERFORMANCE_COLUMNS}
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        for column, i in index.items():
            cell = row[i].strip() if i < len(row) else ""
            try:
                value = float(cell)
            except ValueError:
                raise DataError(f"{name} line {line}: {column}={cell!r} is not a number") from None
            if not math.isfinite(value) or (column in ("heating_capacity_kw", "electric_power_kw") and value <= 0):
                raise DataError(f"{name} line {line}: {column}={cell!r} is out of range; allowed: a finite "
                                f"number{', > 0' if column.endswith('_kw') else ''}")
            values[column].append(value)
    if not values[PERFORMANCE_COLUMNS[0]]:
        raise DataError(f"{name}: no data rows")
    return {c: np.array(v) for c, v in values.items()}


@functools.lru_cache(maxsize=32)
def fit_performance_curves(water_temp_c: float = 40.0, path: str | None = None) -> PerformanceCurves:
    """Fit COP(T_out) and Qmax(T_out) to the points at ``water_temp_c`` (quadratic least squares).

    Parameters
    ----------
    water_temp_c : float
        Water inlet temperature of the heating circuit [°C]; must be one of the file's
        (30, 40, 50 or 55 °C for the packaged data): hvacil does not interpolate
        between water temperatures.
    path : str, optional
        A manufacturer file with the same columns; default the packaged Carrier 30AW015.
    """
    data = read_performance_csv(path)
    water = data["load_water_inlet_temp_c"]
    chosen = np.isclose(water, water_temp_c)
    name = "packaged Carrier 30AW015 data" if path is None else str(path)
    if not chosen.any():
        allowed = ", ".join(f"{w:g}" for w in np.unique(water))
        raise ConfigError(f"equipment.water_temp_c={water_temp_c!r} is not a water temperature of the {name}; "
                          f"allowed: {allowed}")
    outdoor = data["source_air_temp_c"][chosen]
    capacity = data["heating_capacity_kw"][chosen]
    cop = capacity / data["electric_power_kw"][chosen]
    if np.unique(outdoor).size < 3:
        raise DataError(f"{name}: only {np.unique(outdoor).size} outdoor temperature(s) at water {water_temp_c:g} °C; "
                        "a quadratic fit needs 3")
    cop_c = np.polyfit(outdoor, cop, 2)
    cap_c = np.polyfit(outdoor, capacity, 2)
    cop_err = np.polyval(cop_c, outdoor) - cop
    cap_err = np.polyval(cap_c, outdoor) - capacity
    report = {"source": name, "cop_rmse": float(np.sqrt(np.mean(cop_err ** 2))),
              "cop_max_error": float(np.abs(cop_err).max()),
              "capacity_rmse_kw": float(np.sqrt(np.mean(cap_err ** 2))),
              "capacity_max_error_kw": float(np.abs(cap_err).max())}
    return PerformanceCurves(cop_coefficients=tuple(float(c) for c in cop_c),
                             capacity_coefficients=tuple(float(c) for c in cap_c),
                             outdoor_range_c=(float(outdoor.min()), float(outdoor.max())),
                             water_temp_c=float(water_temp_c), points=int(chosen.sum()), report=report)


#: hplib's groups of air-source units: 1 regulated (modulating), 4 on/off (hplib's numbering; 2, 3, 5 and 6 draw
#: heat from brine or water, whose temperature is not the outdoor air's).
HPLIB_AIR_GROUPS = (1, 4)
#: The hplib groups with cooling data (hplib models cooling for regulated air/water units only).
HPLIB_COOLING_GROUPS = (1,)
#: The water circuit's temperature rise (heating) or drop (cooling) through the unit in hplib's model [K].
HPLIB_DELTA_T_K = 5.0


@functools.lru_cache(maxsize=64)
def _hplib_unit(model: str, group: int | None, rated_heat_kw: float | None, water_temp_c: float):
    """hplib's ``HeatPump`` for a database model, or its generic unit of ``group`` giving ``rated_heat_kw`` at an
    outdoor -7 °C and the water at ``water_temp_c`` in; and the unit's hplib group."""
    hplib = require("hplib.hplib", "a heat pump from hplib (equipment.hplib_model)")
    where = f"equipment.hplib_model={model!r}"
    if model == "Generic":
        try:
            parameters = hplib.get_parameters("Generic", int(group), -7, water_temp_c + HPLIB_DELTA_T_K,
                                              rated_heat_kw * 1000.0)
        except ValueError as exc:  # hplib: "COP too low! Increase t_in or decrease t_out."
            raise ConfigError(f"{where}, water_temp_c={water_temp_c!r}: hplib refuses the generic unit ({exc})"
                              ) from None
    else:
        parameters = hplib.get_parameters(model)
        if len(parameters) == 0:
            names = hplib.load_database()["Model"].astype(str).tolist()
            close = difflib.get_close_matches(model, names, n=5, cutoff=0.5)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise ConfigError(f"{where} is not a model of hplib's database ({len(names)} units, e.g. "
                              f"'EDLA14D(3)W1'; or 'Generic' with hplib_group and rated_heat_kw){hint}")
        parameters = parameters.iloc[:1]
    unit_group = int(parameters["Group"].array[0])
    if unit_group not in HPLIB_AIR_GROUPS:
        raise ConfigError(f"{where}: hplib group {unit_group} (brine or water source); allowed: an air-source unit "
                          f"(groups {', '.join(map(str, HPLIB_AIR_GROUPS))}): hvacil runs the unit on the outdoor "
                          "air temperature")
    return hplib.HeatPump(parameters), unit_group


def hplib_performance(model: str, outdoor_temp_c, water_temp_c: float, *, cooling: bool = False,
                      group: int | None = None, rated_heat_kw: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """hplib's efficiency and output of an air-source unit at each outdoor temperature: heating COP [-] and heat
    output [kW], or with ``cooling`` EER [-] and heat removed [kW] (0 where hplib switches the unit off).

    The water enters at ``water_temp_c`` (leaves 5 K warmer when heating, colder when cooling). hplib (RE-Lab,
    Hochschule Emden/Leer; MIT) fits each unit of the Heat Pump Keymark (CC BY 4.0) with linear models of COP, EER
    and electric power in the outdoor and water temperatures; its thermal output at a condition is that of the
    unit's certified test there (part load at mild conditions, so as a capacity it is conservative), and where its
    COP would fall to 1 it reports the electric heating rod instead. hvacil takes that output as the most the unit
    delivers in a step and its COP (EER) as the heat per kW at any part load.
    """
    unit, unit_group = _hplib_unit(model, group, rated_heat_kw, float(water_temp_c))
    if cooling and unit_group not in HPLIB_COOLING_GROUPS:
        raise ConfigError(f"equipment.hplib_model={model!r}: hplib has no cooling data for group {unit_group}; "
                          "allowed with cooling_water_temp_c: a regulated air/water unit (group 1)")
    t = np.asarray(outdoor_temp_c, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = unit.simulate(np.atleast_1d(t), float(water_temp_c), np.atleast_1d(t), mode=2 if cooling else 1)
    efficiency = np.asarray(r["EER" if cooling else "COP"], dtype=float).reshape(t.shape)
    output = np.abs(np.asarray(r["P_th"], dtype=float)).reshape(t.shape) / 1000.0
    if cooling and np.isnan(efficiency).any():
        raise ConfigError(f"equipment.hplib_model={model!r}: hplib has no cooling data for this unit; allowed with "
                          "cooling_water_temp_c: a unit with an EER in hplib's database")
    return efficiency, output


@dataclass(frozen=True, slots=True)
class StepLimits:
    """What the equipment allows in each step of an episode, given its outdoor temperatures.

    Attributes
    ----------
    heat_per_kw : numpy.ndarray, shape (steps,)
        Heat delivered per kW of electric power (COP or the heater's efficiency) [-].
    max_power_kw : numpy.ndarray, shape (steps,)
        Largest electric power [kW].
    min_power_kw : numpy.ndarray, shape (steps,)
        Least electric power when running (0 for modulating equipment) [kW].
    """

    heat_per_kw: np.ndarray
    max_power_kw: np.ndarray
    min_power_kw: np.ndarray


def _clip_command(power_kw: float, status, min_power_kw: float, max_power_kw: float, min_on_steps: int = 0,
                  min_off_steps: int = 0) -> tuple[float, bool]:
    """A modulating unit's command: the power held within [0, Pmax]; and whether that changed it."""
    if 0.0 <= power_kw <= max_power_kw:
        return power_kw, False
    return (0.0 if power_kw < 0.0 else max_power_kw), True


def cooling_command(power_kw: float, cooling_max_kw: float) -> tuple[float, bool]:
    """A cooling request's command (a negative power, on a unit that cools): held at the largest cooling power; and
    whether that changed it. The plant's rule and the feasibility layer's."""
    power = max(power_kw, -cooling_max_kw)
    return power, power != power_kw


def fixed_cooling(equipment, model: ZoneModel) -> tuple[float, float]:
    """A unit of fixed limits (the ideal one): its largest cooling power [kW] (0 for a heater) and the zone-model
    input per kW of cooling (EER over the zone's efficiency) [-]; what the batched loops take per building."""
    eer, cmax = equipment.cooling_limits(model, np.zeros(1))
    return float(cmax[0]), float(eer[0]) / model.efficiency


def _no_min_steps(step_h: float) -> tuple[int, int]:
    """A modulating unit has no minimum run or rest time."""
    return 0, 0


def _no_status() -> None:
    """A modulating unit carries no switching state between steps."""
    return None


def _no_cooling(self, model: ZoneModel, outdoor_temp_c) -> tuple[np.ndarray, np.ndarray]:
    """A unit that only heats: heat removed per kW 1 (unused) and a largest cooling power of 0."""
    n = np.asarray(outdoor_temp_c).shape
    return np.ones(n), np.zeros(n)


@dataclass(frozen=True, kw_only=True, slots=True)
class IdealHeater:
    """The paper's heater: heat = the zone's ``efficiency`` x power, power in [0, the zone's ``max_power_kw``].

    Parameters
    ----------
    cooling_max_power_kw : float
        The largest electric power it cools with [kW]; 0 (the default, the paper's) for a
        heater that cannot cool. With it > 0 a negative power ``-P`` removes
        ``cooling_efficiency x P`` of heat (the paper's heater mirrored: an ideal cooler).
    cooling_efficiency : float, optional
        Heat removed per kW of electric power when cooling (an EER) [-]; default the zone's
        ``efficiency``.
    """

    cooling_max_power_kw: float = 0.0
    cooling_efficiency: float | None = None

    kind = "ideal"
    #: Whether its efficiency or limits depend on the outdoor air temperature (a heat pump's do).
    on_off = False
    start_cost_cents = 0.0
    #: The comfort rule a ``+safety`` controller runs (:func:`hvacil.comfort.comfort_rule`).
    comfort_rule = "projection"
    #: Whether the closed loop reports the heat delivered (the ideal heater's is the zone model's input itself).
    reports_heat = False
    #: Whether a thermostat may cycle it inside one control step (no minimum run time).
    cycles_within_step = True
    command = staticmethod(_clip_command)
    min_steps = staticmethod(_no_min_steps)
    new_status = staticmethod(_no_status)

    def __post_init__(self) -> None:
        check_range("equipment", "cooling_max_power_kw", self.cooling_max_power_kw, 0.0, unit=" [kW]")
        if self.cooling_efficiency is not None:
            check_range("equipment", "cooling_efficiency", self.cooling_efficiency, 0.0, low_open=True, unit=" [-]")

    @property
    def cools(self) -> bool:
        """Whether the unit can cool."""
        return self.cooling_max_power_kw > 0.0

    def limits(self, model: ZoneModel, outdoor_temp_c) -> StepLimits:
        n = np.asarray(outdoor_temp_c).shape
        return StepLimits(np.full(n, model.efficiency), np.full(n, model.max_power_kw), np.zeros(n))

    def limits_one(self, model: ZoneModel, outdoor_temp_c: float) -> tuple[float, float, float]:
        """Heat per kW [-], least power when on and Pmax [kW] at one outdoor temperature."""
        return model.efficiency, 0.0, model.max_power_kw

    def cooling_limits(self, model: ZoneModel, outdoor_temp_c) -> tuple[np.ndarray, np.ndarray]:
        """Heat removed per kW of electric power [-] and the largest cooling power [kW] at each outdoor temperature
        (0 where the unit cannot cool)."""
        n = np.asarray(outdoor_temp_c).shape
        eer = model.efficiency if self.cooling_efficiency is None else self.cooling_efficiency
        return np.full(n, float(eer)), np.full(n, float(self.cooling_max_power_kw))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind}
        if self.cools:  # a heater's file stays as it was
            out["cooling_max_power_kw"] = self.cooling_max_power_kw
            if self.cooling_efficiency is not None:
                out["cooling_efficiency"] = self.cooling_efficiency
        return out


class _FittedCurves:
    """Heating performance of a unit: points fitted (``water_temp_c``, ``performance_file``) or hplib's model
    (``hplib_model``, ``hplib_group``, ``rated_heat_kw``), the output times ``capacity_scale``."""

    __slots__ = ()

    @property
    def curves(self) -> PerformanceCurves:
        """The fitted curves (a unit described by points; not one from hplib)."""
        if self.hplib_model is not None:
            raise ConfigError(f"equipment.hplib_model={self.hplib_model!r}: the unit's performance is hplib's "
                              "model, not fitted curves")
        return fit_performance_curves(float(self.water_temp_c), self.performance_file)

    def _hplib(self, outdoor_temp_c, cooling: bool = False) -> tuple[np.ndarray, np.ndarray]:
        water = self.cooling_water_temp_c if cooling else self.water_temp_c
        return hplib_performance(self.hplib_model, outdoor_temp_c, float(water), cooling=cooling,
                                 group=self.hplib_group, rated_heat_kw=self.rated_heat_kw)

    def heating(self, outdoor_temp_c) -> tuple[np.ndarray, np.ndarray]:
        """COP [-] and the largest heat output (scaled) [kW] at each outdoor temperature."""
        if self.hplib_model is not None:
            cop, output = self._hplib(outdoor_temp_c)
        else:
            curves = self.curves
            cop, output = curves.cop(outdoor_temp_c), curves.capacity_kw(outdoor_temp_c)
        return cop, output * self.capacity_scale

    def heating_one(self, outdoor_temp_c: float) -> tuple[float, float]:
        """COP [-] and the largest heat output (scaled) [kW] at one outdoor temperature (the real-time path)."""
        if self.hplib_model is not None:
            cop, output = self._hplib(float(outdoor_temp_c))
            return float(cop), float(output) * self.capacity_scale
        cop, output = self.curves.at(outdoor_temp_c)
        return cop, output * self.capacity_scale

    def cop(self, outdoor_temp_c) -> np.ndarray:
        """COP at each outdoor temperature [-]."""
        return self.heating(outdoor_temp_c)[0]

    def max_heat_kw(self, outdoor_temp_c) -> np.ndarray:
        """Qmax at each outdoor temperature, scaled [kW]."""
        return self.heating(outdoor_temp_c)[1]

    def _hplib_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in ("hplib_model", "hplib_group", "rated_heat_kw", "cooling_water_temp_c"):
            if getattr(self, name, None) is not None:  # omitted when unset: earlier files stay as they were
                out[name] = getattr(self, name)
        return out

    def _check_unit(self) -> None:
        _check_number("equipment", "water_temp_c", self.water_temp_c)
        check_range("equipment", "capacity_scale", self.capacity_scale, 0.0, low_open=True)
        if self.performance_file is not None and not isinstance(self.performance_file, str):
            raise ConfigError(f"equipment.performance_file={self.performance_file!r} must be a path string")
        model = self.hplib_model
        if model is None:
            for name in ("hplib_group", "rated_heat_kw"):
                if getattr(self, name) is not None:
                    raise ConfigError(f"equipment.{name}={getattr(self, name)!r} describes hplib's generic unit; "
                                      "give hplib_model = \"Generic\" too")
            _ = self.curves  # a water temperature the data lacks fails here, not mid-run
            return
        if not isinstance(model, str) or not model.strip():
            raise ConfigError(f"equipment.hplib_model={model!r}; allowed: a model name of hplib's database or "
                              "\"Generic\"")
        if self.performance_file is not None:
            raise ConfigError("equipment: performance_file and hplib_model are two sources of the unit's data; "
                              "give one")
        if model == "Generic":
            group = self.hplib_group
            if isinstance(group, bool) or group not in HPLIB_AIR_GROUPS:
                raise ConfigError(f"equipment.hplib_group={group!r} (hplib_model = \"Generic\"); allowed: "
                                  f"{' or '.join(map(str, HPLIB_AIR_GROUPS))} (hplib's regulated and on/off "
                                  "air/water units)")
            if self.rated_heat_kw is None:
                raise ConfigError("equipment.rated_heat_kw is missing (hplib_model = \"Generic\"); allowed: the "
                                  "unit's heat output at an outdoor -7 °C and the water temperature [kW], > 0")
            check_range("equipment", "rated_heat_kw", self.rated_heat_kw, 0.0, low_open=True, unit=" [kW]")
        else:
            for name in ("hplib_group", "rated_heat_kw"):
                if getattr(self, name) is not None:
                    raise ConfigError(f"equipment.{name}={getattr(self, name)!r}: the unit {model!r} takes it "
                                      "from hplib's database; allowed only with hplib_model = \"Generic\"")
        check_range("equipment", "water_temp_c", self.water_temp_c, 15.0, 65.0, unit=" [°C]")
        self.heating_one(-7.0)  # an unknown model or a refused unit fails here, not mid-run


@dataclass(frozen=True, kw_only=True, slots=True)
class HeatPump(_FittedCurves):
    """A modulating air-to-water heat pump: heat = COP(T_out) x power <= Qmax(T_out).

    Parameters
    ----------
    water_temp_c : float
        Water inlet temperature of the heating circuit the curves are taken at [°C]
        (30, 40, 50 or 55 for the packaged data; 30-40 suits floor heating, 50-55 radiators).
    capacity_scale : float
        Multiplies Qmax (several units, or a larger model of the same series) [-], > 0.
    performance_file : str, optional
        A manufacturer file with the columns of :data:`PERFORMANCE_COLUMNS` instead of the packaged one.
    hplib_model : str, optional
        The unit's performance from hplib (:func:`hplib_performance`) instead: a model of
        its database (an air-source unit), or ``"Generic"``; then any water temperature
        from 15 to 65 °C.
    hplib_group, rated_heat_kw : optional
        For ``"Generic"``: hplib's group (1 regulated air/water, 4 on/off air/water) and
        the heat output at an outdoor -7 °C and the water temperature [kW].
    cooling_water_temp_c : float, optional
        The unit also cools (an hplib unit with cooling data): the chilled water's
        temperature into the unit [°C] (about 12 for fan coils, 23 for floor cooling).
        The heat removed per kW (EER) and the most it removes come from hplib and fall
        as the outdoor air warms; heating and cooling share the unit (one mode per step).
    """

    water_temp_c: float = 40.0
    capacity_scale: float = 1.0
    performance_file: str | None = None
    hplib_model: str | None = None
    hplib_group: int | None = None
    rated_heat_kw: float | None = None
    cooling_water_temp_c: float | None = None

    kind = "heat-pump"
    on_off = False
    start_cost_cents = 0.0
    comfort_rule = "projection"  # the ideal heater's, at the unit's COP, EER and limits
    reports_heat = True
    cycles_within_step = True
    command = staticmethod(_clip_command)
    min_steps = staticmethod(_no_min_steps)
    new_status = staticmethod(_no_status)

    def __post_init__(self) -> None:
        self._check_unit()
        if self.cooling_water_temp_c is not None:
            if self.hplib_model is None:
                raise ConfigError(f"equipment.cooling_water_temp_c={self.cooling_water_temp_c!r}: cooling needs the "
                                  "unit's cooling data; allowed with hplib_model (the Carrier data and "
                                  "performance files describe heating only)")
            check_range("equipment", "cooling_water_temp_c", self.cooling_water_temp_c, 5.0, 30.0, unit=" [°C]")
            self.cooling_limits(None, np.array([30.0]))  # a unit without cooling data fails here, not mid-run

    @property
    def cools(self) -> bool:
        """Whether the unit can cool (an hplib unit given a chilled-water temperature)."""
        return self.cooling_water_temp_c is not None

    def cooling_limits(self, model: ZoneModel, outdoor_temp_c) -> tuple[np.ndarray, np.ndarray]:
        """Heat removed per kW of electric power (EER) [-] and the largest cooling power [kW] at each outdoor
        temperature (0 where hplib has the unit off, or where the unit cannot cool)."""
        if not self.cools:
            return _no_cooling(self, model, outdoor_temp_c)
        eer, removed = self._hplib(outdoor_temp_c, cooling=True)
        on = eer > 0.0
        eer = np.where(on, eer, 1.0)
        return eer, np.where(on, removed * self.capacity_scale / eer, 0.0)

    def limits(self, model: ZoneModel, outdoor_temp_c) -> StepLimits:
        cop, capacity = self.heating(outdoor_temp_c)
        pmax = capacity / cop
        return StepLimits(cop, pmax, np.zeros_like(pmax))

    def limits_one(self, model: ZoneModel, outdoor_temp_c: float) -> tuple[float, float, float]:
        cop, capacity = self.heating_one(outdoor_temp_c)
        return cop, 0.0, capacity / cop

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind, "water_temp_c": self.water_temp_c, "capacity_scale": self.capacity_scale}
        if self.performance_file is not None:
            out["performance_file"] = self.performance_file
        return {**out, **self._hplib_dict()}


@dataclass(frozen=True, kw_only=True, slots=True)
class OnOffHeatPump(_FittedCurves):
    """:class:`HeatPump` switched on or off per step, with a modulation range and minimum run times.

    Parameters
    ----------
    water_temp_c, capacity_scale, performance_file, hplib_model, hplib_group, rated_heat_kw
        As for :class:`HeatPump` (heating only: cooling with an on/off unit, a mode change
        only through off, is not modelled yet).
    min_modulation : float
        Least heat output when on, as a share of Qmax(T_out) [-], in [0, 1).
    min_on_h, min_off_h : float
        Once switched on (off), the unit stays on (off) at least this long [h], >= 0; a
        whole number of control steps.
    start_cost_cents : float
        Penalty per start, added to the objective [cents], >= 0.
    """

    water_temp_c: float = 40.0
    capacity_scale: float = 1.0
    performance_file: str | None = None
    hplib_model: str | None = None
    hplib_group: int | None = None
    rated_heat_kw: float | None = None
    min_modulation: float = 0.3
    min_on_h: float = 1.0
    min_off_h: float = 1.0
    start_cost_cents: float = 0.0

    kind = "on-off-heat-pump"
    cools = False
    cooling_limits = _no_cooling
    on_off = True
    comfort_rule = "guard"
    reports_heat = True
    cycles_within_step = False

    def __post_init__(self) -> None:
        self._check_unit()
        modulation = check_range("equipment", "min_modulation", self.min_modulation, 0.0, 1.0)
        if modulation >= 1.0:
            raise ConfigError(f"equipment.min_modulation={self.min_modulation!r} is out of range; allowed: >= 0 "
                              "and < 1")
        for name in ("min_on_h", "min_off_h", "start_cost_cents"):
            check_range("equipment", name, getattr(self, name), 0.0)

    def limits(self, model: ZoneModel, outdoor_temp_c) -> StepLimits:
        cop, capacity = self.heating(outdoor_temp_c)
        pmax = capacity / cop
        return StepLimits(cop, pmax, pmax * self.min_modulation)

    def limits_one(self, model: ZoneModel, outdoor_temp_c: float) -> tuple[float, float, float]:
        cop, capacity = self.heating_one(outdoor_temp_c)
        pmax = capacity / cop
        return cop, pmax * self.min_modulation, pmax

    @staticmethod
    def new_status() -> "OnOffStatus":
        """The unit's state at the start of an independent episode: off, free to start."""
        return OnOffStatus()

    @staticmethod
    def command(power_kw: float, status: "OnOffStatus", min_power_kw: float, max_power_kw: float,
                min_on_steps: int, min_off_steps: int) -> tuple[float, bool]:
        """The plant's command for a requested power (:func:`enforce_on_off`)."""
        return enforce_on_off(power_kw, status, min_power_kw, max_power_kw, min_on_steps, min_off_steps)

    def min_steps(self, step_h: float) -> tuple[int, int]:
        """Minimum on and off times in control steps of ``step_h`` [h]."""
        out = []
        for name in ("min_on_h", "min_off_h"):
            steps = getattr(self, name) / step_h
            if abs(steps - round(steps)) > 1e-9:
                raise ConfigError(f"equipment.{name}={getattr(self, name)!r} is not a whole number of control steps "
                                  f"of {step_h:g} h; allowed: a multiple of horizon.step_h")
            out.append(int(round(steps)))
        return out[0], out[1]

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind, "water_temp_c": self.water_temp_c, "capacity_scale": self.capacity_scale,
               "min_modulation": self.min_modulation, "min_on_h": self.min_on_h, "min_off_h": self.min_off_h,
               "start_cost_cents": self.start_cost_cents}
        if self.performance_file is not None:
            out["performance_file"] = self.performance_file
        return {**out, **self._hplib_dict()}


Equipment = IdealHeater | HeatPump | OnOffHeatPump
#: Every equipment class, by its TOML ``kind``: a new kind is registered here (and nowhere else outside this
#: module, ``plant`` and ``optimize``).
_KINDS = {"ideal": IdealHeater, "heat-pump": HeatPump, "on-off-heat-pump": OnOffHeatPump}
EQUIPMENT_KINDS: tuple[str, ...] = tuple(_KINDS)
EQUIPMENT_CLASSES: tuple[type, ...] = tuple(_KINDS.values())


def equipment_from_dict(table: dict[str, Any], where: str = "equipment") -> Equipment:
    """The equipment of a TOML ``[equipment]`` table; an unknown kind or key is an error naming it."""
    table = dict(table)
    kind = table.pop("kind", "ideal")
    if kind not in _KINDS:
        raise ConfigError(f"{where}.kind={kind!r} is not allowed; allowed: {', '.join(EQUIPMENT_KINDS)}")
    cls = _KINDS[kind]
    allowed = [f for f in cls.__dataclass_fields__]
    unknown = [k for k in table if k not in allowed]
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)} for kind {kind!r}; allowed: "
                          f"{', '.join(['kind'] + allowed)}")
    return cls(**table)


@dataclass(slots=True)
class OnOffStatus:
    """Whether an on/off unit runs and for how many steps it has been in that state."""

    on: bool = False
    steps_in_state: int = 10 ** 6  # off "forever": free to start


def enforce_on_off(power_kw: float, status: OnOffStatus, min_power_kw: float, max_power_kw: float,
                   min_on_steps: int, min_off_steps: int) -> tuple[float, bool]:
    """The command an on/off unit can follow this step, and whether it had to change the request.

    A request of at least half the minimum power means "run" (below: "stay off");
    a unit that has not run (rested) its minimum time keeps its state; running, the
    power is held in [min, max]. This is the plant's own protection and the
    feasibility layer's rule; it does not update ``status`` (see :func:`advance_on_off`).
    """
    want_on = power_kw >= 0.5 * min_power_kw and power_kw > 0.0
    on = want_on
    if status.on and not want_on and status.steps_in_state < min_on_steps:
        on = True
    elif not status.on and want_on and status.steps_in_state < min_off_steps:
        on = False
    applied = min(max(power_kw, min_power_kw), max_power_kw) if on else 0.0
    return applied, abs(applied - power_kw) > COMMAND_TOLERANCE_KW


def advance_on_off(status: OnOffStatus, on: bool) -> bool:
    """Move ``status`` one step with the unit ``on``; returns whether that was a start."""
    started = on and not status.on
    if on == status.on:
        status.steps_in_state += 1
    else:
        status.on, status.steps_in_state = on, 1
    return started


def round_on_off(on, status: OnOffStatus, min_on_steps: int, min_off_steps: int) -> np.ndarray:
    """A switching pattern the unit can follow from ``status``: each step's value rounded (>= 0.5: on), except where
    the unit has not yet run (rested) its minimum time, which keeps its state; as 0/1 floats."""
    current = OnOffStatus(status.on, status.steps_in_state)
    out = np.zeros(len(on))
    for k, value in enumerate(np.asarray(on, dtype=float)):
        want = bool(value >= 0.5)
        if want != current.on and current.steps_in_state < (min_on_steps if current.on else min_off_steps):
            want = current.on
        out[k] = float(want)
        advance_on_off(current, want)
    return out


def trace_on_off(on, status: OnOffStatus) -> tuple[np.ndarray, np.ndarray, OnOffStatus]:
    """The unit's state seen at the start of each step of an on/off sequence.

    Returns whether it ran in the previous step and for how many steps it had been in
    that state, per step (what an :class:`~hvacil.control.base.Observation` carries),
    and its status after the last step.
    """
    current = OnOffStatus(status.on, status.steps_in_state)
    on_before = np.zeros(len(on))
    in_state = np.zeros(len(on), dtype=np.int64)
    for k, value in enumerate(np.asarray(on) > 0.5):
        on_before[k], in_state[k] = current.on, current.steps_in_state
        advance_on_off(current, bool(value))
    return on_before, in_state, current
