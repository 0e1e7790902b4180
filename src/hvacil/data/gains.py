"""Sun and people on the days: irradiance from pvlib, internal gains from the occupancy, folded into the sol-air
temperature the zone model takes.

:func:`apply_gains` is applied once to the days every command and scenario runs on, after
the tariff (:func:`hvacil.data.tariffs.apply_tariff`): each day's ``outdoor_temp_c``
becomes ``T_out + w_sol I_sol + w_int Q_int`` (:meth:`hvacil.model.ZoneModel.sol_air_c`),
and the day keeps what sun and people add to it (``solar_gain_k``, ``internal_gain_k``)
for the forecasts and the reports. Irradiance is the hourly mean on the aperture's plane
[W/m²], from four instants in each hour (EST, the days' clock).

Solar geometry, the clear-sky model (Ineichen with the Linke turbidity climatology), the
decomposition of global horizontal irradiance (Erbs) and the transposition onto a tilted
surface (isotropic sky) are pvlib's (Holmgren, Hansen and Mikofski, "pvlib python: a python
package for modeling solar energy systems", JOSS 3(29), 884, 2018); pvlib is the
``[solar]`` extra.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import functools
import warnings
from typing import Sequence

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError
from ..gains import Gains
from ..params import Parameters
from .days import EST, HOURS_PER_DAY, DaySet
from .tariffs import apply_tariff

#: Instants averaged for an hour's irradiance [minutes after the hour].
SUB_HOUR_MINUTES = (7.5, 22.5, 37.5, 52.5)
#: Global horizontal irradiance a measured series may hold [W/m²] (the solar constant is 1361 W/m²).
GHI_RANGE_W_M2 = (0.0, 1400.0)


def _pvlib():
    try:
        import pvlib
    except ImportError:
        raise ConfigError("sun in the model (gains.solar) needs pvlib, which is not installed: pip install "
                          "'hvacil[solar]'") from None
    return pvlib


def _instants(dates: Sequence[dt.date]) -> pd.DatetimeIndex:
    start = [pd.Timestamp(d).tz_localize(EST) for d in dates]
    offsets = pd.to_timedelta(np.add.outer(np.arange(HOURS_PER_DAY) * 60.0, SUB_HOUR_MINUTES).ravel(), unit="min")
    return pd.DatetimeIndex([s + o for s in start for o in offsets])


def _on_plane(pvlib, gains: Gains, times: pd.DatetimeIndex, ghi=None) -> np.ndarray:
    with warnings.catch_warnings():  # pvlib's own deprecation warnings about pandas are not the user's to act on
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        return _on_plane_quiet(pvlib, gains, times, ghi)


def _on_plane_quiet(pvlib, gains: Gains, times: pd.DatetimeIndex, ghi) -> np.ndarray:
    location = pvlib.location.Location(gains.latitude_deg, gains.longitude_deg, tz="Etc/GMT+5", altitude=0.0)
    position = location.get_solarposition(times)
    if ghi is None:
        sky = location.get_clearsky(times, model="ineichen", solar_position=position)
        ghi, dni, dhi = sky["ghi"], sky["dni"], sky["dhi"]
    else:
        parts = pvlib.irradiance.erbs(ghi, position["apparent_zenith"], times)
        dni, dhi = parts["dni"], parts["dhi"]
    if gains.surface_tilt_deg == 0.0:
        plane = np.asarray(ghi, dtype=float)
    else:
        total = pvlib.irradiance.get_total_irradiance(gains.surface_tilt_deg, gains.surface_azimuth_deg,
                                                      position["apparent_zenith"], position["azimuth"],
                                                      dni, ghi, dhi, model="isotropic")
        plane = np.asarray(total["poa_global"], dtype=float)
    return np.nan_to_num(plane, nan=0.0)  # pvlib's NaN: the sun below the horizon, no irradiance


@functools.lru_cache(maxsize=16)
def _clear_sky(gains: Gains, dates: tuple[dt.date, ...]) -> np.ndarray:
    pvlib = _pvlib()
    plane = _on_plane(pvlib, gains, _instants(dates))
    out = plane.reshape(len(dates), HOURS_PER_DAY, len(SUB_HOUR_MINUTES)).mean(axis=-1)
    out.setflags(write=False)
    return out


def clear_sky_irradiance_w_m2(gains: Gains, dates: Sequence[dt.date]) -> np.ndarray:
    """Hourly mean clear-sky irradiance on the gains' surface, shape (days, 24) [W/m²] (hours from 00:00 EST)."""
    return _clear_sky(gains, tuple(dates)).copy()


def plane_irradiance_w_m2(gains: Gains, dates: Sequence[dt.date], ghi_w_m2, source: str = "irradiance") -> np.ndarray:
    """Hourly irradiance on the gains' surface from measured hourly global horizontal irradiance ``ghi_w_m2``
    (shape (days, 24), hours from 00:00 EST) [W/m²]: Erbs' decomposition, then the transposition.

    Each hour's value is taken as constant over the hour.
    """
    ghi = np.asarray(ghi_w_m2, dtype=float)
    dates = list(dates)
    if ghi.shape != (len(dates), HOURS_PER_DAY):
        raise DataError(f"{source}: {ghi.shape} irradiance values for {len(dates)} days; allowed: shape "
                        f"({len(dates)}, 24), one per hour")
    bad = ~np.isfinite(ghi) | (ghi < GHI_RANGE_W_M2[0]) | (ghi > GHI_RANGE_W_M2[1])
    if bad.any():
        day, hour = (int(i) for i in np.argwhere(bad)[0])
        raise DataError(f"{source}: day {dates[day]} hour {hour}: global horizontal irradiance {ghi[day, hour]:g} "
                        f"W/m² is out of range; allowed: {GHI_RANGE_W_M2[0]:g} to {GHI_RANGE_W_M2[1]:g} W/m²")
    if gains.surface_tilt_deg == 0.0:
        return ghi.copy()
    pvlib = _pvlib()
    times = _instants(dates)
    held = np.repeat(ghi.ravel(), len(SUB_HOUR_MINUTES))
    plane = _on_plane(pvlib, gains, times, pd.Series(held, index=times))
    return plane.reshape(len(dates), HOURS_PER_DAY, len(SUB_HOUR_MINUTES)).mean(axis=-1)


def apply_gains(days: DaySet, params: Parameters, solar_w_m2=None) -> DaySet:
    """The days with sun and people folded into their outdoor temperature (see the module docstring).

    Parameters
    ----------
    days : DaySet
        Days with the outdoor temperature as measured (no gains applied yet).
    params : Parameters
        The zone (its aperture) and ``params.gains``; without sun and gains the days come back as they are.
    solar_w_m2 : array_like, shape (days, 24), optional
        Irradiance on the aperture's plane [W/m²] (e.g. from :func:`plane_irradiance_w_m2`); default: the
        clear sky of ``params.gains`` when ``gains.solar = "clear-sky"``.
    """
    gains, model = params.gains, params.model
    if not gains.has_solar and not gains.internal_gain_kw and solar_w_m2 is None:
        return days
    if any(d.solar_gain_k is not None or d.internal_gain_k is not None for d in days):
        raise DataError("these days already have sun and internal gains applied; apply them to the measured days")
    dates = days.dates
    hours = {d.hours for d in days}
    if hours != {HOURS_PER_DAY} and len(days):
        raise DataError(f"days of {sorted(hours)} hours; sun and internal gains are applied to whole 24-h days")
    if solar_w_m2 is None:
        solar = clear_sky_irradiance_w_m2(gains, dates) if gains.has_solar else np.zeros((len(days), HOURS_PER_DAY))
    else:
        solar = np.asarray(solar_w_m2, dtype=float)
        if solar.shape != (len(days), HOURS_PER_DAY):
            raise DataError(f"solar_w_m2 has shape {solar.shape}; allowed: ({len(days)}, 24), one per day and hour")
    internal = np.stack([gains.internal_gains_kw(d) for d in dates]) if len(days) else solar * 0.0
    solar_k = model.sol_air_c(0.0, solar_w_m2=solar)
    internal_k = model.sol_air_c(0.0, internal_gains_kw=internal)
    changed = tuple(dataclasses.replace(d, outdoor_temp_c=d.outdoor_temp_c + s + q, solar_gain_k=s, internal_gain_k=q)
                    for d, s, q in zip(days, solar_k, internal_k))
    return DaySet(changed, days.report)


def apply_site(days: DaySet, params: Parameters) -> DaySet:
    """The days as the parameters' site sees them: the household's prices (:func:`hvacil.data.tariffs.apply_tariff`),
    then the sun and people folded in (:func:`apply_gains`). Every command and scenario runs on these."""
    return apply_gains(apply_tariff(days, params.tariff), params)
