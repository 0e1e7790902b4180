"""Unit conversions at the package's edges (°F, Kelvin, $/MWh) into °C, K, kW, cents."""

from __future__ import annotations

import numpy as np

#: Size of one kelvin (= one degree Celsius) in degrees Fahrenheit.
FAHRENHEIT_PER_KELVIN = 1.8
#: Offset between the Kelvin and Celsius scales.
KELVIN_AT_ZERO_CELSIUS = 273.15


def fahrenheit_to_celsius(temp_f):
    """Temperature [°F] to temperature [°C]: (T - 32) / 1.8."""
    return (np.asarray(temp_f, dtype=float) - 32.0) / FAHRENHEIT_PER_KELVIN


def celsius_to_fahrenheit(temp_c):
    """Temperature [°C] to temperature [°F]: 1.8 T + 32."""
    return np.asarray(temp_c, dtype=float) * FAHRENHEIT_PER_KELVIN + 32.0


def kelvin_to_celsius(temp_k):
    """Temperature [K] to temperature [°C]."""
    return np.asarray(temp_k, dtype=float) - KELVIN_AT_ZERO_CELSIUS


def per_fahrenheit_to_per_kelvin(value_per_f: float) -> float:
    """A quantity per °F of temperature difference to the same quantity per K.

    One kelvin spans 1.8 °F, so a conductance of 0.14 kW/°F is 0.252 kW/K and a
    weight of 4 cents/(°F·h) is 7.2 cents/(K·h).
    """
    return float(value_per_f) * FAHRENHEIT_PER_KELVIN


def usd_per_mwh_to_cents_per_kwh(price_usd_per_mwh):
    """Price [$/MWh] to price [cents/kWh]: 100 cents / 1000 kWh, i.e. divide by 10."""
    return np.asarray(price_usd_per_mwh, dtype=float) / 10.0
