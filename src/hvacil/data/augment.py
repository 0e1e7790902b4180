"""Days changed on purpose: shifted temperatures, injected price spikes and negative hours.

The stress suite (:mod:`hvacil.experiments.stress`) builds its cases with these from
the test days; ``hvacil label --augment`` adds changed copies of the training days,
labelled by the optimiser like any other day, so that a network sees colder weather
and real-time-like prices before it meets them.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from ..errors import ConfigError
from .days import DaySet

#: Real-time prices reach about 44 cents/kWh; a spike is this many times the day's mean price.
SPIKE_FACTOR = (6.0, 12.0)
SPIKE_HOURS = 2
#: Real-time prices fall to about -21 cents/kWh; negative hours are drawn in this range [cents/kWh].
NEGATIVE_PRICE = (-20.0, -2.0)
NEGATIVE_HOURS = 3
#: Negative hours start between 00:00 and this hour (they come at night, with wind and low load).
NEGATIVE_LAST_START = 5
#: The ``noise`` copies: per day, an hourly AR(1) noise on the log of the prices with a correlation and a spread
#: drawn in these ranges; on a share of the days a spike (1-3 hours at 3-12 times the day's mean price), on another
#: share 1-4 negative hours at any time of day.
NOISE_CORRELATION = (0.0, 0.8)
NOISE_SIGMA = (0.1, 0.6)
NOISE_SPIKE_SHARE, NOISE_SPIKE_HOURS, NOISE_SPIKE_FACTOR = 0.5, (1, 3), (3.0, 12.0)
NOISE_NEGATIVE_SHARE, NOISE_NEGATIVE_HOURS = 0.4, (1, 4)
NEGATIVE_PRICE_NOISE = (-20.0, -1.0)
#: The ``levels`` copies: price levels a household tariff reaches (the packaged day-ahead prices average about 2.3
#: cents/kWh; households pay 20-35), as factors on a day's prices, drawn log-uniformly.
LEVEL_FACTOR = (0.3, 15.0)
#: A ``levels`` time-of-use day: a flat base, its evening peak (17:00-21:00) and night (00:00-07:00) at these factors.
TOU_PEAK_FACTOR, TOU_NIGHT_FACTOR = (1.3, 2.5), (0.5, 0.9)
#: What ``hvacil label --augment`` adds (each a set of changed copies of the days).
AUGMENTATIONS = {
    "cold": "every other day 12 K colder, the others 24 K colder",
    "prices": "a third of the days with a price spike, another third with negative night hours",
    "noise": "every day once more with real-time-like prices: hourly noise, on some days a spike or negative hours "
             "at any time",
    "levels": "every day once more at another price level (its prices x 0.3-15, log-uniform), a third of the days "
              "at a flat price and another third at a time-of-use price, both at such levels: the levels a "
              "household tariff reaches",
}


def shift_temperatures(days: DaySet, kelvin: float) -> DaySet:
    """The days with every outdoor temperature moved by ``kelvin`` [K]."""
    return DaySet(tuple(dataclasses.replace(d, outdoor_temp_c=d.outdoor_temp_c + kelvin) for d in days), days.report)


def map_prices(days: DaySet, change: Callable[[int, np.ndarray], np.ndarray]) -> DaySet:
    """The days with prices ``change(index, prices)`` [cents/kWh]."""
    return DaySet(tuple(dataclasses.replace(d, price_cents_per_kwh=change(i, d.price_cents_per_kwh))
                        for i, d in enumerate(days)), days.report)


def with_spike(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``SPIKE_HOURS`` consecutive hours from a random start at 6-12 times the day's mean price."""
    out = np.array(prices, dtype=float)
    start = int(rng.integers(0, out.size - SPIKE_HOURS + 1))
    out[start:start + SPIKE_HOURS] = out.mean() * rng.uniform(*SPIKE_FACTOR)
    return out


def with_negative_hours(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``NEGATIVE_HOURS`` consecutive night hours at -2 to -20 cents/kWh each."""
    out = np.array(prices, dtype=float)
    start = int(rng.integers(0, NEGATIVE_LAST_START + 1))
    out[start:start + NEGATIVE_HOURS] = rng.uniform(*NEGATIVE_PRICE, size=NEGATIVE_HOURS)
    return out


def with_noise(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Real-time-like prices from a day's day-ahead ones (the ``noise`` augmentation).

    The prices times ``exp(e)``, ``e`` an hourly AR(1) series with a correlation and a
    stationary spread drawn per day from :data:`NOISE_CORRELATION` and :data:`NOISE_SIGMA`;
    then, on :data:`NOISE_SPIKE_SHARE` of the days, 1-3 consecutive hours at 3-12 times the
    day's mean price, and on :data:`NOISE_NEGATIVE_SHARE`, 1-4 consecutive hours at -20 to -1
    cents/kWh, both starting at any hour. A broader family than the stress suite's cases.
    """
    base = np.asarray(prices, dtype=float)
    n = base.size
    rho, sigma = rng.uniform(*NOISE_CORRELATION), rng.uniform(*NOISE_SIGMA)
    e = np.empty(n)
    e[0] = rng.normal(0.0, sigma)
    for k in range(1, n):
        e[k] = rho * e[k - 1] + np.sqrt(1.0 - rho ** 2) * rng.normal(0.0, sigma)
    out = base * np.exp(e)
    if rng.random() < NOISE_SPIKE_SHARE:
        hours = int(rng.integers(NOISE_SPIKE_HOURS[0], NOISE_SPIKE_HOURS[1] + 1))
        start = int(rng.integers(0, n - hours + 1))
        out[start:start + hours] = base.mean() * rng.uniform(*NOISE_SPIKE_FACTOR)
    if rng.random() < NOISE_NEGATIVE_SHARE:
        hours = int(rng.integers(NOISE_NEGATIVE_HOURS[0], NOISE_NEGATIVE_HOURS[1] + 1))
        start = int(rng.integers(0, n - hours + 1))
        out[start:start + hours] = rng.uniform(*NEGATIVE_PRICE_NOISE, size=hours)
    return out


def _log_uniform(rng: np.random.Generator, low_high: tuple[float, float]) -> float:
    return float(np.exp(rng.uniform(np.log(low_high[0]), np.log(low_high[1]))))


def at_level(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The day's prices times a factor drawn log-uniformly in :data:`LEVEL_FACTOR`."""
    return np.asarray(prices, dtype=float) * _log_uniform(rng, LEVEL_FACTOR)


def flat_at_level(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Every hour at the day's mean price times a factor drawn as :func:`at_level`'s."""
    base = np.asarray(prices, dtype=float)
    return np.full(base.shape, abs(base.mean()) * _log_uniform(rng, LEVEL_FACTOR))


def time_of_use_at_level(prices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A time-of-use day at a level drawn as :func:`flat_at_level`'s: the evening peak (17:00-21:00) and the night
    (00:00-07:00) at factors of :data:`TOU_PEAK_FACTOR` and :data:`TOU_NIGHT_FACTOR` of that base."""
    out = flat_at_level(prices, rng)
    hours = np.arange(out.size)
    out[(hours >= 17) & (hours < 21)] *= rng.uniform(*TOU_PEAK_FACTOR)
    out[hours < 7] *= rng.uniform(*TOU_NIGHT_FACTOR)
    return out


#: The augmentation of the robust imitation variants' training days: cold spells, shifted prices, noisy prices (the
#: variant that holds up on real-time-like prices).
ROBUST_AUGMENT = ("cold", "prices", "noise")

def augment_days(days: DaySet, kinds: Sequence[str], seed: int = 0) -> DaySet:
    """``days`` followed by the changed copies ``kinds`` name (see :data:`AUGMENTATIONS`).

    Drawn from ``numpy.random.default_rng([seed, 7001])`` (``noise``: ``[seed, 7002]``, ``levels``: ``[seed, 7003]``):
    the same copies every run with the same seed, and other draws than the stress suite's.
    """
    unknown = [k for k in kinds if k not in AUGMENTATIONS]
    if unknown:
        raise ConfigError(f"unknown augmentation(s) {', '.join(map(repr, unknown))}; allowed: "
                          f"{', '.join(AUGMENTATIONS)}")
    rng = np.random.default_rng([seed, 7001])
    out = days
    if "cold" in kinds:
        out = out.concat(shift_temperatures(days[::2], -12.0)).concat(shift_temperatures(days[1::2], -24.0))
    if "prices" in kinds:
        out = out.concat(map_prices(days[::3], lambda i, p: with_spike(p, rng)))
        out = out.concat(map_prices(days[1::3], lambda i, p: with_negative_hours(p, rng)))
    if "noise" in kinds:
        noise_rng = np.random.default_rng([seed, 7002])
        out = out.concat(map_prices(days, lambda i, p: with_noise(p, noise_rng)))
    if "levels" in kinds:
        level_rng = np.random.default_rng([seed, 7003])
        out = out.concat(map_prices(days, lambda i, p: at_level(p, level_rng)))
        out = out.concat(map_prices(days[::3], lambda i, p: flat_at_level(p, level_rng)))
        out = out.concat(map_prices(days[1::3], lambda i, p: time_of_use_at_level(p, level_rng)))
    return out
