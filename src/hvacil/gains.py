"""Sun and people: where the zone's free heat comes from (``[gains]`` in a parameter file).

The zone's *effective aperture* (``solar_aperture_m2`` of the zone, :mod:`hvacil.model`)
turns irradiance on the aperture's plane [W/m²] into heat [kW]; this table says where the
irradiance comes from and how much heat the occupants and their appliances give off:

- ``solar = "none"`` (the default: the paper's zone has no sun) or ``"clear-sky"``: the
  clear-sky irradiance of the site at ``latitude_deg``, ``longitude_deg`` (pvlib's
  Ineichen model with its Linke turbidity climatology), transposed onto a surface of
  ``surface_tilt_deg`` (0 = horizontal: the global horizontal irradiance; 90 = a
  facade) facing ``surface_azimuth_deg`` (180 = south) by pvlib's isotropic model.
  Clear sky is the sunniest the site can be: a stand-in where no measured irradiance
  is at hand (:func:`hvacil.data.gains.plane_irradiance_w_m2` takes measured global
  horizontal irradiance instead).
- ``internal_gain_kw`` x ``occupancy``: the heat of people and appliances [kW] at full
  occupancy, times the occupied fraction per hour, from hour windows
  (:mod:`hvacil.windows`) ``{start_hour, end_hour, fraction, days}``; hours outside
  every window are unoccupied (0).
- ``solar_forecast_sd``: the controllers' forecast of the sun's heat is off by a factor
  ``exp(N(-sd²/2, sd))`` drawn once per day (cloud cover mis-forecast: mean 1), 0 for a
  perfect solar forecast.

Defaults for the site are the packaged data's, Detroit (42.33 N, 83.05 W).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError
from .model import check_range
from .windows import check_window, describe_window, in_force, is_weekend, separate_windows, window_to_dict

SOLAR_SOURCES: tuple[str, ...] = ("none", "clear-sky")
#: The most internal heat a zone's occupants and appliances may give off [kW] (beyond: a unit error, W for kW).
MAX_INTERNAL_GAIN_KW = 100.0


@dataclass(frozen=True, kw_only=True, slots=True)
class OccupancyPeriod:
    """Hours ``[start_hour, end_hour)`` on ``days`` with an occupied ``fraction`` (0-1)."""

    start_hour: int
    end_hour: int
    fraction: float = 1.0
    days: str = "all"

    def check(self, where: str) -> None:
        check_window(where, self.start_hour, self.end_hour, self.days)
        check_range(where, "fraction", self.fraction, 0.0, 1.0, unit=" (a share of full occupancy)")

    def to_dict(self) -> dict[str, Any]:
        return window_to_dict(self, fraction=self.fraction)


@dataclass(frozen=True, kw_only=True, slots=True)
class Gains:
    """Where the zone's free heat comes from (see the module docstring for units and sources)."""

    solar: str = "none"
    latitude_deg: float = 42.33
    longitude_deg: float = -83.05
    surface_tilt_deg: float = 0.0
    surface_azimuth_deg: float = 180.0
    internal_gain_kw: float = 0.0
    occupancy: tuple[OccupancyPeriod, ...] = ()
    solar_forecast_sd: float = 0.0

    def __post_init__(self) -> None:
        if self.solar not in SOLAR_SOURCES:
            raise ConfigError(f"gains.solar={self.solar!r} is not allowed; allowed: {', '.join(SOLAR_SOURCES)}")
        for name, low, high, unit in (("latitude_deg", -90.0, 90.0, " [degrees north]"),
                                      ("longitude_deg", -180.0, 180.0, " [degrees east]"),
                                      ("surface_tilt_deg", 0.0, 90.0, " [degrees from horizontal]"),
                                      ("surface_azimuth_deg", 0.0, 360.0, " [degrees clockwise from north]"),
                                      ("internal_gain_kw", 0.0, MAX_INTERNAL_GAIN_KW, " [kW]"),
                                      ("solar_forecast_sd", 0.0, 2.0, " (relative, of the log of the sun's heat)")):
            object.__setattr__(self, name, check_range("gains", name, getattr(self, name), low, high, unit=unit))
        periods = separate_windows(self.occupancy, "gains.occupancy", ("start_hour", "end_hour"), ("fraction", "days"),
                                   OccupancyPeriod, "windows", "hours outside every window are unoccupied")
        object.__setattr__(self, "occupancy", periods)
        if periods and self.internal_gain_kw == 0.0:
            raise ConfigError("gains.occupancy is given but gains.internal_gain_kw is 0: set the heat of full "
                              "occupancy [kW] (about 0.1 kW a person plus appliances)")

    @property
    def has_solar(self) -> bool:
        return self.solar != "none"

    def occupied_fraction(self, date: dt.date) -> np.ndarray:
        """The occupied fraction of each hour of ``date`` from 00:00 EST, shape (24,)."""
        out = np.zeros(24)
        for p in in_force(self.occupancy, is_weekend(date)):
            out[p.start_hour:p.end_hour] = p.fraction
        return out

    def internal_gains_kw(self, date: dt.date) -> np.ndarray:
        """Heat of people and appliances in each hour of ``date`` [kW], shape (24,)."""
        return self.internal_gain_kw * self.occupied_fraction(date)

    def describe(self) -> str:
        parts = []
        if self.has_solar:
            parts.append(f"clear-sky sun at {self.latitude_deg:g}, {self.longitude_deg:g} on a surface tilted "
                         f"{self.surface_tilt_deg:g}° facing {self.surface_azimuth_deg:g}°")
        if self.internal_gain_kw:
            parts.append(f"internal gains {self.internal_gain_kw:g} kW x occupancy "
                         + ", ".join(f"{describe_window(p)} {p.fraction:g}" for p in self.occupancy))
        return "; ".join(parts) or "no sun, no internal gains"

    def to_dict(self) -> dict[str, Any]:
        """The ``[gains]`` table (the inverse of :func:`gains_from_dict`)."""
        out: dict[str, Any] = {"solar": self.solar, "latitude_deg": self.latitude_deg,
                               "longitude_deg": self.longitude_deg, "surface_tilt_deg": self.surface_tilt_deg,
                               "surface_azimuth_deg": self.surface_azimuth_deg,
                               "internal_gain_kw": self.internal_gain_kw}
        if self.occupancy:
            out["occupancy"] = [p.to_dict() for p in self.occupancy]
        out["solar_forecast_sd"] = self.solar_forecast_sd
        return out


_GAINS_KEYS = ("solar", "latitude_deg", "longitude_deg", "surface_tilt_deg", "surface_azimuth_deg",
               "internal_gain_kw", "occupancy", "solar_forecast_sd")


def gains_from_dict(values: Any) -> Gains:
    """:class:`Gains` from a ``[gains]`` table; every key is optional (the defaults of :class:`Gains`)."""
    if not isinstance(values, dict):
        raise ConfigError(f"[gains] must be a table, got {values!r}")
    for key in values:
        if key not in _GAINS_KEYS:
            raise ConfigError(f"unknown key gains.{key}; allowed: {', '.join(_GAINS_KEYS)}")
    return Gains(**values)
