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

import datetime as dt
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._lazy import require
from .errors import ConfigError
from .model import ZoneModel, check_range

STATE_SOURCES: tuple[str, ...] = ("true", "estimated")
FILTERS: tuple[str, ...] = ("steady", "time-varying")
#: Standard deviation of the time-varying filter's start covariance, per node [K]: a mass temperature a few
#: kelvin from the measured air temperature.
START_STD_K = 2.0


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
            object.__setattr__(self, name, check_range("measurement", name, getattr(self, name), low, high,
                                                       unit=" [K]"))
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


class SiteView:
    """What the controllers see of a simulated zone, step by step: the state itself (``state = "true"``), or the
    filter's estimate from the sensor's reading of the air temperature.

    The closed-loop simulator and the gym environment both step their plant, then this:
    :meth:`start` at an independent episode's start, :meth:`advance` after every step
    (carrying over between days of continuous operation). ``seen`` is a read-only array.
    """

    def __init__(self, model: ZoneModel, measurement: Measurement) -> None:
        self.model = model
        self.measurement = measurement
        self.estimating = measurement.estimated
        self.kalman = KalmanFilter(model, measurement) if self.estimating else None
        self.sensor: Sensor | None = None
        #: The last reading of the air temperature [°C] (None where the state is seen as it is).
        self.reading: float | None = None

    def new_sensor(self, rng: np.random.Generator) -> None:
        """The sensor's noise from now on comes from ``rng`` (the simulator gives each day its own stream)."""
        if self.estimating:
            self.sensor = Sensor(self.measurement, rng)

    def start(self, state: np.ndarray) -> np.ndarray:
        """An independent episode begins in ``state``: what the controllers see of it."""
        if not self.estimating:
            return state
        self.reading = self.sensor.read(self.model.indoor_one(state))
        return _frozen(self.kalman.start(self.reading))

    def advance(self, state: np.ndarray, outdoor_temp_c: float, model_input_kw: float) -> np.ndarray:
        """The plant moved to ``state`` over a step with this outdoor temperature [°C] and zone-model input (heat /
        efficiency) [kW]: what the controllers see now."""
        if not self.estimating:
            return state
        self.kalman.predict(outdoor_temp_c, model_input_kw)
        self.reading = self.sensor.read(self.model.indoor_one(state))
        return _frozen(self.kalman.correct(self.reading))


def _frozen(x: np.ndarray) -> np.ndarray:
    out = x.copy()
    out.flags.writeable = False
    return out


class StateTracker:
    """The deployed controller's estimate between decisions: a :class:`KalmanFilter` fed, call by call, with the
    site's reading of the air temperature and the power decided for the step before.

    :meth:`observe` before a decision, :meth:`decided` after it. A call for the step after
    the last one (the next step of the same day, or step 0 of the next day) predicts with
    the last step's outdoor temperature and decided power and corrects with the new
    reading; a call for the same step again (a retry) keeps the estimate; any other call
    (the first, or after a gap) starts again from the reading. The estimate assumes the
    decided power ran: a site that ran something else gives ``state`` itself.
    """

    def __init__(self, model: ZoneModel, measurement: Measurement, steps_per_day: int) -> None:
        self.kalman = KalmanFilter(model, measurement)
        self.steps = int(steps_per_day)
        #: (day, step) of the last observation, and the outdoor temperature and zone-model input decided for it.
        self.last: tuple[str | None, int] | None = None
        self.pending: tuple[float, float] | None = None

    def _follows(self, day: str | None, step: int) -> bool:
        if self.last is None or self.pending is None:
            return False
        last_day, last_step = self.last
        if step == last_step + 1:
            return day == last_day
        if step != 0 or last_step != self.steps - 1:
            return False
        if day is None or last_day is None:
            return day is last_day
        return dt.date.fromisoformat(day) - dt.date.fromisoformat(last_day) == dt.timedelta(days=1)

    def observe(self, day: str | None, step: int, reading_c: float) -> tuple[np.ndarray, bool]:
        """The estimate for this step from the site's reading [°C], and whether it started again from the reading."""
        if self.last == (day, step):
            return self.kalman.estimate, False  # the same step again (a retry): its decision is made anew
        restarted = not self._follows(day, step)
        if restarted:
            self.kalman.start(reading_c)
        else:
            self.kalman.predict(*self.pending)
            self.kalman.correct(reading_c)
        self.last, self.pending = (day, step), None
        return self.kalman.estimate, restarted

    def decided(self, outdoor_temp_c: float, model_input_kw: float) -> None:
        """What ran over the step just observed: the outdoor temperature [°C] and the zone-model input (heat /
        efficiency) [kW]."""
        self.pending = (float(outdoor_temp_c), float(model_input_kw))

    def to_dict(self) -> dict[str, Any]:
        """What a service keeps between requests (JSON)."""
        return {"estimate": self.kalman.estimate.tolist(), "covariance": self.kalman.covariance.tolist(),
                "last": None if self.last is None else list(self.last),
                "pending": None if self.pending is None else list(self.pending)}

    def load(self, data: Any, where: str) -> None:
        """Resume from :meth:`to_dict`'s output; a :class:`ConfigError` naming ``where`` if it does not fit."""
        n = self.kalman.model.n_states

        def numbers(value, shape) -> np.ndarray | None:
            try:
                array = np.array(value, dtype=float)
            except (TypeError, ValueError):
                return None
            return array if array.shape == shape and np.isfinite(array).all() else None

        if not isinstance(data, dict):
            raise ConfigError(f"{where}: the estimator's state is {type(data).__name__}; allowed: an object")
        estimate, covariance = numbers(data.get("estimate"), (n,)), numbers(data.get("covariance"), (n, n))
        last, pending = data.get("last"), data.get("pending")
        ok_last = last is None or (isinstance(last, list) and len(last) == 2 and (last[0] is None or isinstance(
            last[0], str)) and isinstance(last[1], int) and not isinstance(last[1], bool) and 0 <= last[1] < self.steps)
        ok_pending = pending is None or numbers(pending, (2,)) is not None
        if estimate is None or covariance is None or not ok_last or not ok_pending:
            raise ConfigError(f"{where}: the estimator's state must hold estimate ({n} numbers), covariance ({n}x{n}), "
                              "last ([day, step] or null) and pending ([outdoor, input] or null)")
        self.kalman.estimate, self.kalman.covariance = estimate, covariance
        self.last = None if last is None else (last[0], int(last[1]))
        self.pending = None if pending is None else (float(pending[0]), float(pending[1]))


#: The least process noise a fit gives the filter [K]: a model that explains the log to the sensor's noise still errs.
MIN_FITTED_PROCESS_NOISE_K = 0.001


def measurement_from_fit(log_model: ZoneModel, one_step_rmse_k: float, sensor_noise_k: float,
                         step_h: float) -> Measurement:
    """The ``[measurement]`` of a house fitted to its log (``hvacil fit-zone --sensor-noise-k``).

    fit-zone's held-out one-step error predicts each reading from the previous one (and the
    model's own mass temperature) over one step of the log (``log_model``, the fitted zone
    on the log's step), so it holds the sensor's noise twice, once carried through the
    air's own decay over that step ``a = C A Cᵀ``, and the model's error once:
    ``rmse² = sensor² (1 + a²) + process²``. What is left is the process noise per log
    step; over the control step ``step_h`` [h] its variance adds up, step by step, to
    ``process² step_h / log step``. At least :data:`MIN_FITTED_PROCESS_NOISE_K`.
    """
    a = float(log_model.c @ log_model.a @ log_model.c)
    left = one_step_rmse_k ** 2 - sensor_noise_k ** 2 * (1.0 + a * a)
    per_log_step = math.sqrt(left) if left > 0 else 0.0
    process = max(per_log_step * math.sqrt(step_h / log_model.step_h), MIN_FITTED_PROCESS_NOISE_K)
    return Measurement(state="estimated", sensor_noise_k=sensor_noise_k, process_noise_k=round(process, 6))
