"""State estimation: what a site measures (a noisy air temperature) and the Kalman filter that turns it into the
zone model's state.

A real building measures its air temperature, not the temperature of its mass. With
``[measurement] state = "estimated"`` every controller sees the filter's estimate
``x̂`` instead of the model state ``x``:

- the sensor (:class:`Sensor`): ``y = C x + bias + v``, ``v ~ N(0, sensor_noise_k²)``,
  rounded to ``quantum_k`` (0: not rounded);
- the filter (:class:`KalmanFilter`): predict ``x̂⁻ = A x̂ + B q + E d`` with the heat
  the unit delivered and the measured outdoor temperature, then correct
  ``x̂ = x̂⁻ + K (y - C x̂⁻)``. ``K`` follows the covariance step by step
  (``filter = "time-varying"``, the default: from a start covariance of
  :data:`START_STD_K` per node, so that the unmeasured mass is found within hours,
  then towards the steady gain), or is the steady-state gain from the discrete Riccati
  equation from the start (``"steady"``, ``scipy.linalg.solve_discrete_are``).

Its noise covariances: the process noise ``Q = process_noise_k² I`` (the model's error
per step, per node [K]; the default 0.05 K is a fitted model's; ``hvacil fit-zone``
reports the held-out one-step error it can be taken from, less the sensor's share; a
simulated plant that is the model itself has none, and a small value, e.g. 0.001 K,
lets the filter average the sensor noise away) and the sensor noise ``R = sensor_noise_k² + quantum_k² / 12`` (rounding
to a quantum adds a uniform error of that variance). A sensor bias is not estimated:
it shifts every estimate by itself, as it shifts any thermostat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._lazy import require
from .errors import ConfigError
from .model import ZoneModel

STATE_SOURCES: tuple[str, ...] = ("true", "estimated")
FILTERS: tuple[str, ...] = ("steady", "time-varying")
#: Standard deviation of the time-varying filter's start covariance, per node [K]: a mass temperature a few
#: kelvin from the measured air temperature.
START_STD_K = 2.0


def _number(name: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"measurement.{name}={value!r} must be a finite number [K]")
    if not low <= value <= high:
        raise ConfigError(f"measurement.{name}={value!r} is out of range; allowed: {low:g} to {high:g} [K]")
    return float(value)


@dataclass(frozen=True, kw_only=True, slots=True)
class Measurement:
    """What the controllers see of the zone: the model state itself (``"true"``, the paper's one-node house, whose
    one state is the measured temperature) or a Kalman filter's estimate from a noisy air temperature."""

    state: str = "true"
    sensor_noise_k: float = 0.0
    quantum_k: float = 0.0
    bias_k: float = 0.0
    process_noise_k: float = 0.05
    filter: str = "time-varying"

    def __post_init__(self) -> None:
        if self.state not in STATE_SOURCES:
            raise ConfigError(f"measurement.state={self.state!r} is not allowed; allowed: {', '.join(STATE_SOURCES)}")
        if self.filter not in FILTERS:
            raise ConfigError(f"measurement.filter={self.filter!r} is not allowed; allowed: {', '.join(FILTERS)}")
        for name, low, high in (("sensor_noise_k", 0.0, 10.0), ("quantum_k", 0.0, 5.0), ("bias_k", -10.0, 10.0),
                                ("process_noise_k", 0.0, 10.0)):
            object.__setattr__(self, name, _number(name, getattr(self, name), low, high))
        if self.estimated and self.sensor_variance <= 0.0:
            raise ConfigError('measurement.state = "estimated" needs a sensor_noise_k or quantum_k > 0 (a filter '
                              "weighs the measurement by its noise)")
        if self.estimated and self.process_noise_k <= 0.0:
            raise ConfigError('measurement.state = "estimated" needs process_noise_k > 0 (a model without error '
                              "would never let the measurement correct it)")

    @property
    def estimated(self) -> bool:
        return self.state == "estimated"

    @property
    def sensor_variance(self) -> float:
        """``R``: the sensor noise's variance plus the rounding's [K²]."""
        return self.sensor_noise_k ** 2 + self.quantum_k ** 2 / 12.0

    def to_dict(self) -> dict[str, Any]:
        return {"state": self.state, "sensor_noise_k": self.sensor_noise_k, "quantum_k": self.quantum_k,
                "bias_k": self.bias_k, "process_noise_k": self.process_noise_k, "filter": self.filter}


def measurement_from_dict(values: Any) -> Measurement:
    """A :class:`Measurement` from a ``[measurement]`` table (every key optional; the defaults of the class)."""
    if not isinstance(values, dict):
        raise ConfigError(f"[measurement] must be a table, got {values!r}")
    allowed = ("state", "sensor_noise_k", "quantum_k", "bias_k", "process_noise_k", "filter")
    for key in values:
        if key not in allowed:
            raise ConfigError(f"unknown key measurement.{key}; allowed: {', '.join(allowed)}")
    return Measurement(**values)


class Sensor:
    """The air-temperature sensor of :class:`Measurement`: noise, bias and rounding, from its own random stream."""

    def __init__(self, measurement: Measurement, rng: np.random.Generator) -> None:
        self.noise, self.quantum, self.bias = measurement.sensor_noise_k, measurement.quantum_k, measurement.bias_k
        self.rng = rng

    def read(self, air_temp_c: float) -> float:
        """The reading of a true air temperature [°C]."""
        y = air_temp_c + self.bias + (self.rng.normal(0.0, self.noise) if self.noise else 0.0)
        return round(y / self.quantum) * self.quantum if self.quantum else y


def steady_state_gain(model: ZoneModel, process_variance: np.ndarray, sensor_variance: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The steady-state Kalman gain ``K`` (n,) and the prior covariance ``P`` (n, n) of the discrete Riccati
    equation ``P = A P Aᵀ - A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q`` (``scipy.linalg.solve_discrete_are``)."""
    linalg = require("scipy.linalg", "the steady-state Kalman gain")
    c = model.c[None, :]
    p = linalg.solve_discrete_are(model.a.T, c.T, np.asarray(process_variance, dtype=float),
                                  np.array([[sensor_variance]]))
    gain = (p @ c.T)[:, 0] / (float((c @ p @ c.T)[0, 0]) + sensor_variance)
    return gain, p


class KalmanFilter:
    """The zone's state estimate from the measured air temperature (see the module docstring).

    Call :meth:`start` with the first reading, then per step :meth:`predict` with the
    step's heat input and outdoor temperature and :meth:`correct` with the next reading;
    :attr:`estimate` is ``x̂`` (n,) [°C].
    """

    def __init__(self, model: ZoneModel, measurement: Measurement) -> None:
        self.model = model
        self.q = np.eye(model.n_states) * measurement.process_noise_k ** 2
        self.r = measurement.sensor_variance
        self.steady = measurement.filter == "steady"
        if self.steady:
            self.gain, self.prior = steady_state_gain(model, self.q, self.r)
        self.covariance = np.eye(model.n_states) * START_STD_K ** 2
        self.estimate = model.uniform_state(0.0)

    def start(self, reading_c: float) -> np.ndarray:
        """Begin from one reading: every node at it (nothing else is known of the mass) [°C]."""
        self.estimate = self.model.uniform_state(float(reading_c))
        self.covariance = np.eye(self.model.n_states) * START_STD_K ** 2
        return self.estimate

    def predict(self, outdoor_temp_c: float, model_input_kw: float) -> np.ndarray:
        """``x̂⁻ = A x̂ + B q + E d`` over one step: the zone model's input (heat / efficiency) [kW] and the
        outdoor temperature [°C]."""
        self.estimate = self.model.step_one(self.estimate, outdoor_temp_c, model_input_kw)
        if not self.steady:
            a = self.model.a
            self.covariance = a @ self.covariance @ a.T + self.q
        return self.estimate

    def correct(self, reading_c: float) -> np.ndarray:
        """``x̂ = x̂⁻ + K (y - C x̂⁻)`` with the reading ``y`` [°C]."""
        c = self.model.c
        if self.steady:
            gain = self.gain
        else:
            pc = self.covariance @ c
            gain = pc / float(c @ pc + self.r)
            self.covariance = self.covariance - np.outer(gain, pc)
        self.estimate = self.estimate + gain * (reading_c - self.model.indoor_one(self.estimate))
        return self.estimate
