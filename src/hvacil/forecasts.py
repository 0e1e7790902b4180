"""Outdoor temperature forecasts for controllers that plan: perfect, the paper's Gaussian error, BOPTEST-style AR(1)."""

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


@dataclass(frozen=True, slots=True)
class AR1ForecastError:
    """Persistent forecast error of BOPTEST's forecast-uncertainty emulator, as an AR(1) process.

    ``e[0] ~ N(F0, K0)``, ``e[h+1] ~ N(F*e[h] + mu, K)`` (means and standard
    deviations in K); the forecast is ``real + e``. The error grows with lead time
    towards the stationary spread ``K / sqrt(1 - F**2)`` around ``mu / (1 - F)``.
    """

    f0: float
    k0: float
    f: float
    k: float
    mu: float = 0.0
    name: str = "ar1"

    def __post_init__(self) -> None:
        if not 0.0 <= self.f < 1.0:
            raise ConfigError(f"AR(1) forecast error f={self.f!r} is out of range; allowed: 0 <= f < 1")
        if self.k0 < 0 or self.k < 0:
            raise ConfigError(f"AR(1) forecast error spreads k0={self.k0!r}, k={self.k!r} must be >= 0")

    def make(self, outdoor_temp_c: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        outdoor = np.asarray(outdoor_temp_c, dtype=float)
        noise = rng.standard_normal(outdoor.shape)
        error = np.empty(outdoor.shape)
        error[0] = self.f0 + self.k0 * noise[0]
        for h in range(1, outdoor.size):
            error[h] = self.f * error[h - 1] + self.mu + self.k * noise[h]
        return outdoor + error

    def lead_time_moments(self, hours: int) -> tuple[np.ndarray, np.ndarray]:
        """Analytic mean and standard deviation of ``e[h]`` for h = 0..hours-1 [K]."""
        mean = np.empty(hours)
        var = np.empty(hours)
        mean[0], var[0] = self.f0, self.k0 ** 2
        for h in range(1, hours):
            mean[h] = self.f * mean[h - 1] + self.mu
            var[h] = self.f ** 2 * var[h - 1] + self.k ** 2
        return mean, np.sqrt(var)


#: BOPTEST's three levels of outdoor temperature forecast uncertainty (F0, K0, F, K, mu).
AR1_LEVELS = {
    "low": AR1ForecastError(f0=0.0, k0=0.6, f=0.92, k=0.4, mu=0.0, name="ar1-low"),
    "medium": AR1ForecastError(f0=0.15, k0=1.2, f=0.93, k=0.6, mu=0.0, name="ar1-medium"),
    "high": AR1ForecastError(f0=-0.58, k0=1.5, f=0.95, k=0.7, mu=-0.015, name="ar1-high"),
}


FORECAST_NAMES = ("perfect", "gaussian", "ar1-low", "ar1-medium", "ar1-high")


def day_rng(seed: int, day_index: int) -> np.random.Generator:
    """The generator of day ``day_index``'s forecast: a day's forecast does not depend on the other days."""
    return np.random.default_rng([seed, day_index])


def make_forecasts(model: ForecastModel, outdoor_temp_c: np.ndarray, seed: int) -> np.ndarray:
    """Forecasts of many days, shape (days, hours) [°C], drawn as closed-loop simulation draws them."""
    return np.stack([model.make(row, day_rng(seed, i)) for i, row in enumerate(np.atleast_2d(outdoor_temp_c))])


def forecast_model(name: str) -> ForecastModel:
    """A forecast model by name: ``perfect``, ``gaussian``, ``ar1-low``, ``ar1-medium``, ``ar1-high``."""
    models = {"perfect": PerfectForecast(), "gaussian": GaussianForecastError(),
              **{m.name: m for m in AR1_LEVELS.values()}}
    if name not in models:
        raise ConfigError(f"unknown forecast model {name!r}; allowed: {', '.join(models)}")
    return models[name]
