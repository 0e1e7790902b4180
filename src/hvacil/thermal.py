"""The single-zone thermal model: one vectorised hourly step and simulations over many days."""

from __future__ import annotations

import numpy as np

from .params import ComfortBand, Parameters, Zone


def step_indoor_temp(indoor_temp_c, outdoor_temp_c, power_kw, zone: Zone) -> np.ndarray:
    """Indoor temperature one hour later (paper eq. formula_input_temperature).

    ``T[t+1] = eps*T[t] + (1-eps)*(Tout[t] + eta*p[t]/A)``, element-wise.

    Parameters
    ----------
    indoor_temp_c : array_like
        Indoor temperature now [°C].
    outdoor_temp_c : array_like
        Outdoor temperature during the hour [°C].
    power_kw : array_like
        Electric power of the heat pump during the hour [kW].
    zone : Zone

    Returns
    -------
    numpy.ndarray
        Indoor temperature at the end of the hour [°C].
    """
    eps = zone.inertia
    return (eps * np.asarray(indoor_temp_c, dtype=float)
            + (1.0 - eps) * (np.asarray(outdoor_temp_c, dtype=float)
                             + zone.heating_gain_k_per_kw * np.asarray(power_kw, dtype=float)))


def simulate_indoor_temp(initial_temp_c, outdoor_temp_c, power_kw, zone: Zone) -> np.ndarray:
    """Indoor temperatures over many days at once under given power.

    Parameters
    ----------
    initial_temp_c : array_like, shape (days,) or scalar
        T[1] of each day [°C].
    outdoor_temp_c : array_like, shape (days, hours) or (hours,)
        Outdoor temperatures [°C].
    power_kw : array_like, same shape as ``outdoor_temp_c``
        Power applied in each hour [kW] (not clipped here).
    zone : Zone

    Returns
    -------
    numpy.ndarray, shape (days, hours + 1) or (hours + 1,)
        T[1..hours+1] [°C]; column 0 is the initial temperature.
    """
    outdoor = np.asarray(outdoor_temp_c, dtype=float)
    power = np.asarray(power_kw, dtype=float)
    if outdoor.shape != power.shape:
        raise ValueError(f"outdoor_temp_c has shape {outdoor.shape} but power_kw has shape {power.shape}")
    squeeze = outdoor.ndim == 1
    outdoor2 = np.atleast_2d(outdoor)
    power2 = np.atleast_2d(power)
    temps = np.empty((outdoor2.shape[0], outdoor2.shape[1] + 1))
    temps[:, 0] = np.broadcast_to(np.asarray(initial_temp_c, dtype=float), outdoor2.shape[:1])
    for hour in range(outdoor2.shape[1]):
        temps[:, hour + 1] = step_indoor_temp(temps[:, hour], outdoor2[:, hour], power2[:, hour], zone)
    return temps[0] if squeeze else temps


def compute_discomfort_k(indoor_temp_c, comfort: ComfortBand) -> np.ndarray:
    """Thermal discomfort TDC (paper eq. formula_discomfort): distance outside the band [K], element-wise."""
    temp = np.asarray(indoor_temp_c, dtype=float)
    return np.maximum(np.maximum(comfort.lower_c - temp, 0.0), temp - comfort.upper_c)


def compute_free_floating_temp(initial_temp_c: float, outdoor_temp_c: float, hours: int, zone: Zone) -> np.ndarray:
    """Analytic indoor temperature with the heat pump off and a constant outdoor temperature [°C].

    ``T[k] = Tout + eps**k * (T[0] - Tout)``: the gap to the outdoor temperature decays geometrically.
    """
    k = np.arange(hours + 1)
    return outdoor_temp_c + zone.inertia ** k * (initial_temp_c - outdoor_temp_c)


def controlled_temps(indoor_temp_c, params: Parameters) -> np.ndarray:
    """Indoor temperatures of the controlled slots: 2..hours (paper) or 2..hours+1 (continuous) [°C].

    Slot 1 is the given start, the same for every controller. Works on one day,
    shape (hours + 1,), or many, shape (days, hours + 1).
    """
    temps = np.asarray(indoor_temp_c, dtype=float)
    return temps[..., 1:] if params.horizon.penalises_terminal else temps[..., 1:-1]
