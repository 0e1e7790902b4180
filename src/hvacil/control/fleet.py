"""Controllers for many buildings at once: N observations in, N decisions out, one batched call per step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from ..comfort import PowerToTmin
from ..errors import ConfigError
from ..model import ZoneModel
from ..params import Parameters
from ..plant import FleetPlant
from ..policy.features import (HOUR, INDOOR, NEED, OUTDOOR, PRICE, build_features, day_rows, feature_set_of,
                               needs_forecast, needs_need_power)
from ..policy.inference import BatchForward


@dataclass(slots=True)
class FleetObservation:
    """The measurements of N buildings at the start of the same step (its arrays are views: copy to keep them).

    Attributes
    ----------
    step : int
        Step of the day.
    hour : float
        Time of day [h since 00:00 EST].
    indoor_temp_c, outdoor_temp_c, price_cents_per_kwh : numpy.ndarray, shape (N,)
        [°C], [°C], [cents/kWh].
    state : numpy.ndarray, shape (N, n)
        Each building's model state (the fleet loops see the model state: no estimator) [°C].
    """

    step: int
    hour: float
    indoor_temp_c: np.ndarray
    outdoor_temp_c: np.ndarray
    price_cents_per_kwh: np.ndarray
    state: np.ndarray


@dataclass(frozen=True, slots=True)
class FleetContext:
    """What N episodes may know before their day starts (the batched :class:`~hvacil.control.base.DayContext`).

    Attributes
    ----------
    dates : list
        The date of each episode.
    price_cents_per_kwh : numpy.ndarray, shape (N, steps)
        Day-ahead prices per step [cents/kWh].
    initial_state : numpy.ndarray, shape (N, n)
        Model states at 00:00 [°C].
    step_h : float
    building : numpy.ndarray or None, shape (N,)
        Which of the simulated buildings each episode is (an index into their list), as
        :func:`~hvacil.evaluation.fleet.simulate_fleet` fills it; needed by controllers
        that model each building.
    """

    dates: list
    price_cents_per_kwh: np.ndarray
    initial_state: np.ndarray
    step_h: float = 1.0
    building: np.ndarray | None = None


@runtime_checkable
class FleetController(Protocol):
    """Chooses the power of N buildings per step in one call."""

    name: str

    def reset(self, context: FleetContext) -> None: ...

    def decide(self, observation: FleetObservation) -> np.ndarray:
        """Electric power of each building for the coming step, shape (N,) [kW] (clipped by the simulator)."""


class ImitationFleet:
    """The trained network for N buildings: one batched numpy evaluation per step.

    The same decisions as N unguarded :class:`~hvacil.control.imitation.ImitationController`
    (``fallback="none"``: there is no out-of-range guard here, the network decides
    everywhere), to round-off, with ``dtype=numpy.float64``; ``numpy.float32`` is about
    twice as fast on large fleets and differs by about 1e-6 kW. Forecast feature sets are
    not supported here. The ``physics`` sets need each building's zone model behind
    ``need_power_kw``: give ``buildings`` (the parameters :func:`simulate_fleet` simulates,
    in its order; ideal heaters), and each episode's price inputs are built once per day.
    """

    def __init__(self, policy, name: str = "imitation", dtype=np.float64,
                 buildings: Sequence[Parameters] | None = None) -> None:
        self.policy = policy
        self.name = name
        self.dtype = dtype
        self.feature_set = feature_set_of(policy.feature_names)
        if needs_forecast(self.feature_set):
            raise NotImplementedError("ImitationFleet: forecast feature sets need per-building forecasts")
        self._models = None
        if needs_need_power(self.feature_set):
            if not buildings:
                raise ConfigError(f"ImitationFleet: the {self.feature_set!r} feature set needs each building's "
                                  "zone model: give buildings=[Parameters, ...] in simulate_fleet's order")
            FleetPlant(buildings, "ImitationFleet")  # refuses equipment the batched loops do not model
            self._models = PowerToTmin([b.model for b in buildings], [b.comfort.lower_c for b in buildings], buildings)
        self._prices: np.ndarray | None = None
        self._step_h = 1.0
        self._net: BatchForward | None = None

    def reset(self, context: FleetContext) -> None:
        self._prices = context.price_cents_per_kwh
        self._step_h = context.step_h
        if self._models is not None:
            if context.building is None:
                raise ConfigError(f"ImitationFleet: the {self.feature_set!r} feature set needs FleetContext.building "
                                  "(simulate_fleet fills it)")
            b = np.asarray(context.building, dtype=int)
            if b.min() < 0 or b.max() >= self._models.cb.size:
                raise ConfigError(f"ImitationFleet: FleetContext.building holds {int(b.max())}; the fleet was given "
                                  f"{self._models.cb.size} buildings")
            self._rows = self._models.take(b)
            self._day_rows = day_rows(self.feature_set, self._prices, self._step_h)

    def decide(self, observation: FleetObservation) -> np.ndarray:
        n = observation.indoor_temp_c.size
        if self.feature_set == "paper":
            if self._net is None or self._net.rows != n:
                self._net = self.policy.batch_forward(n, self.dtype)
            net = self._net
            x = net.inputs
            x[:, OUTDOOR] = observation.outdoor_temp_c
            x[:, INDOOR] = observation.indoor_temp_c
            x[:, PRICE] = observation.price_cents_per_kwh
            x[:, HOUR] = observation.hour
            return net().astype(np.float64)
        elif self._models is not None:
            x = self._day_rows[:, observation.step].copy()
            x[:, OUTDOOR], x[:, INDOOR] = observation.outdoor_temp_c, observation.indoor_temp_c
            x[:, NEED] = self._rows(observation.state, observation.outdoor_temp_c)
        else:
            x = build_features(self.feature_set, np.full(n, observation.step), observation.outdoor_temp_c,
                               observation.indoor_temp_c, self._prices, step_h=self._step_h)
        return self.policy.predict(x, dtype=self.dtype)


class GreedyFleet:
    """The one-step greedy rule for N buildings (each with its own zone model): the least power to reach Tmin;
    given ``buildings`` whose units cool, also the least cooling to Tmax."""

    def __init__(self, models: Sequence[ZoneModel], lower_c: float | Sequence[float],
                 name: str = "greedy one-step", buildings: Sequence[Parameters] | None = None) -> None:
        self.name = name
        self._need = PowerToTmin(models, lower_c, buildings)

    def reset(self, context: FleetContext) -> None:
        pass

    def decide(self, observation: FleetObservation) -> np.ndarray:
        return self._need.greedy_power_kw(observation.state, observation.outdoor_temp_c)
