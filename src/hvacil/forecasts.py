"""Outdoor temperature forecasts for controllers that plan: perfect, the paper's Gaussian error, AR(1) errors."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .errors import ConfigError
from .units import FAHRENHEIT_PER_KELVIN


class ForecastModel(Protocol):
    """Makes a day's outdoor temperature forecast from the real temperatures and a seeded generator."""

    name: str

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...


@dataclass(frozen=True, slots=True)
class PerfectForecast:
    """The real temperatures: what the optimiser knows only after the day."""

    name: str = "perfect"

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.array(outdoor_temp_c, dtype=float)


@dataclass(frozen=True, slots=True)
class GaussianForecastError:
    """The paper's forecast (eq. error): real + N(mean, sd) per hour, i.i.d.

    Defaults are the paper's 0.5 °F and 6 °F, as temperature differences in K.
    """

    mean_k: float = 0.5 / FAHRENHEIT_PER_KELVIN
    sd_k: float = 6.0 / FAHRENHEIT_PER_KELVIN
    name: str = "gaussian"

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        return outdoor + rng.normal(self.mean_k, self.sd_k, outdoor.shape)


def _check_ar1(what: str, model) -> None:
    if not 0.0 <= model.f < 1.0:
        raise ConfigError(f"{what} f={model.f!r} is out of range; allowed: 0 <= f < 1")
    if model.k0 < 0 or model.k < 0:
        raise ConfigError(f"{what} spreads k0={model.k0!r}, k={model.k!r} must be >= 0")


def _ar1_error(model, noise: np.ndarray) -> np.ndarray:
    """``e[0] = F0 + K0 n[0]``, ``e[h] = F e[h-1] + mu + K n[h]`` along the last axis of standard normal ``noise``."""
    error = np.empty(noise.shape)
    error[..., 0] = model.f0 + model.k0 * noise[..., 0]
    for h in range(1, noise.shape[-1]):
        error[..., h] = model.f * error[..., h - 1] + model.mu + model.k * noise[..., h]
    return error


@dataclass(frozen=True, slots=True)
class AR1ForecastError:
    """A persistent AR(1) forecast error with BOPTEST's parameters, in hvacil's own daily convention.

    ``e[0] ~ N(F0, K0)``, ``e[h+1] ~ N(F*e[h] + mu, K)`` (means and standard
    deviations in K) over the hours from 00:00; the forecast is ``real + e``, drawn
    once per day. The error grows with lead time towards the stationary spread
    ``K / sqrt(1 - F**2)`` around ``mu / (1 - F)``. BOPTEST's own convention (the
    opposite sign, issued anew every hour) is :class:`BoptestForecastError`; this one
    was hvacil's "ar1" forecast before 0.3 and keeps its draws (names ``ar1-daily-*``).
    """

    f0: float
    k0: float
    f: float
    k: float
    mu: float = 0.0
    name: str = "ar1"

    def __post_init__(self) -> None:
        _check_ar1("AR(1) forecast error", self)

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        return outdoor + _ar1_error(self, rng.standard_normal(outdoor.shape))

    def lead_time_moments(self, hours: int) -> tuple[np.ndarray, np.ndarray]:
        """Analytic mean and standard deviation of ``e[h]`` for h = 0..hours-1 [K]."""
        mean = np.empty(hours)
        var = np.empty(hours)
        mean[0], var[0] = self.f0, self.k0 ** 2
        for h in range(1, hours):
            mean[h] = self.f * mean[h - 1] + self.mu
            var[h] = self.f ** 2 * var[h - 1] + self.k ** 2
        return mean, np.sqrt(var)


@dataclass(frozen=True, slots=True)
class BoptestForecastError:
    """BOPTEST's outdoor temperature forecast uncertainty, in BOPTEST's convention.

    As BOPTEST's forecaster does (``forecast/forecaster.py`` and
    ``forecast/error_emulator.py`` of ibpsa/project1-boptest): the error over the
    hourly leads from the current hour is ``e[0] ~ N(F0, K0)``,
    ``e[h+1] ~ N(F*e[h] + mu, K)``, the forecast is ``real - e``, and the error is
    drawn anew whenever the hour changes. :meth:`issue` gives every hour's forecast of
    a day at once (each hour's draw independent of the others, as BOPTEST's re-draw
    makes them); :meth:`make` is the one issued at 00:00. Parameters from BOPTEST's
    ``forecast/forecast_uncertainty_params.json``.
    """

    f0: float
    k0: float
    f: float
    k: float
    mu: float = 0.0
    name: str = "boptest"

    def __post_init__(self) -> None:
        _check_ar1("BOPTEST forecast error", self)

    def _error(self, noise: np.ndarray) -> np.ndarray:
        return _ar1_error(self, noise)

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        return outdoor - self._error(rng.standard_normal(outdoor.shape))

    def issue(self, outdoor_temp_c: np.ndarray, hours: int, rng: np.random.Generator) -> np.ndarray:
        """The forecasts issued at hours ``0..hours-1``: shape (hours, len(outdoor)) [°C].

        Row ``h`` is the forecast made at hour ``h`` of the hours ``h..`` of
        ``outdoor_temp_c`` (hourly values from 00:00, possibly running into the next
        day); entries before ``h`` are NaN.
        """
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        n = outdoor.size
        noise = rng.standard_normal((hours, n))
        out = np.full((hours, n), np.nan)
        for h in range(min(hours, n)):
            out[h, h:] = outdoor[h:] - self._error(noise[h, :n - h])
        return out

    def lead_time_moments(self, hours: int) -> tuple[np.ndarray, np.ndarray]:
        """Analytic mean and standard deviation of the forecast minus the real value at leads 0..hours-1 [K]."""
        mean, sd = AR1ForecastError(self.f0, self.k0, self.f, self.k, self.mu).lead_time_moments(hours)
        return -mean, sd


#: BOPTEST's three levels of outdoor temperature forecast uncertainty (F0, K0, F, K, mu), from its
#: forecast/forecast_uncertainty_params.json.
BOPTEST_LEVELS_PARAMS = {"low": (0.0, 0.6, 0.92, 0.4, 0.0), "medium": (0.15, 1.2, 0.93, 0.6, 0.0),
                         "high": (-0.58, 1.5, 0.95, 0.7, -0.015)}
#: Those levels in hvacil's daily convention (real + e, drawn once a day): hvacil's "ar1" before 0.3.
AR1_LEVELS = {level: AR1ForecastError(*p, name=f"ar1-daily-{level}") for level, p in BOPTEST_LEVELS_PARAMS.items()}
#: The same levels in BOPTEST's own convention (real - e, issued anew every hour).
BOPTEST_LEVELS = {level: BoptestForecastError(*p, name=f"boptest-{level}")
                  for level, p in BOPTEST_LEVELS_PARAMS.items()}


FORECAST_NAMES = ("perfect", "gaussian", *(m.name for m in AR1_LEVELS.values()),
                  *(m.name for m in BOPTEST_LEVELS.values()))


def day_rng(seed: int, day_index: int) -> np.random.Generator:
    """The generator of day ``day_index``'s forecast: a day's forecast does not depend on the other days."""
    return np.random.default_rng([seed, day_index])


def solar_forecast_error_k(model: ForecastModel, solar_gain_k, sd: float, rng: np.random.Generator) -> np.ndarray:
    """What a day's forecast of the sun's heat is off by [K]: the sun's part of the sol-air temperature times
    ``exp(N(-sd²/2, sd)) - 1``, one draw per day (mean 0), drawn after the temperature forecast's; zeros for the
    perfect forecast, without sun or with ``sd = 0`` (no draw then)."""
    solar = np.asarray(solar_gain_k, dtype=float)
    if isinstance(model, PerfectForecast) or sd == 0.0 or not solar.any():
        return np.zeros(solar.shape)
    return solar * np.expm1(rng.normal(-0.5 * sd * sd, sd))


def make_forecast(model: ForecastModel, outdoor_temp_c, rng: np.random.Generator, solar_gain_k=None,
                  solar_sd: float = 0.0) -> np.ndarray:
    """One day's forecast of the (sol-air) outdoor temperature [°C]: the temperature forecast of ``model``, plus the
    solar forecast's error when the day has sun (:func:`solar_forecast_error_k`)."""
    made, solar_error = forecast_parts(model, outdoor_temp_c, rng, solar_gain_k, solar_sd)
    return made + solar_error


def forecast_parts(model: ForecastModel, outdoor_temp_c, rng: np.random.Generator, solar_gain_k=None,
                   solar_sd: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`make_forecast`'s two parts, drawn in its order: the temperature forecast of ``model`` [°C] and the
    solar forecast's error [K] (zeros without sun)."""
    made = model.make(outdoor_temp_c, rng)
    if solar_gain_k is None:
        return made, np.zeros(made.shape)
    return made, solar_forecast_error_k(model, solar_gain_k, solar_sd, rng)[:made.size]


def make_forecasts(model: ForecastModel, outdoor_temp_c: np.ndarray, seed: int, solar_gain_k=None,
                   solar_sd: float = 0.0) -> np.ndarray:
    """Forecasts of many days, shape (days, hours) [°C], drawn as closed-loop simulation draws them."""
    rows = np.atleast_2d(outdoor_temp_c)
    solar = [None] * len(rows) if solar_gain_k is None else np.atleast_2d(solar_gain_k)
    return np.stack([make_forecast(model, row, day_rng(seed, i), sun, solar_sd)
                     for i, (row, sun) in enumerate(zip(rows, solar))])


def forecast_model(name: str) -> ForecastModel:
    """A forecast model by name: ``perfect``, ``gaussian``, ``ar1-daily-{low,medium,high}``, ``boptest-{...}``."""
    models = {"perfect": PerfectForecast(), "gaussian": GaussianForecastError(),
              **{m.name: m for m in AR1_LEVELS.values()}, **{m.name: m for m in BOPTEST_LEVELS.values()}}
    if name not in models:
        hint = ""
        if name in ("ar1-low", "ar1-medium", "ar1-high"):
            hint = (f" ('{name}' was renamed in hvacil 0.3: '{name.replace('ar1-', 'ar1-daily-')}' is the same "
                    f"forecast, '{name.replace('ar1-', 'boptest-')}' is BOPTEST's own convention)")
        raise ConfigError(f"unknown forecast model {name!r}; allowed: {', '.join(models)}{hint}")
    return models[name]
