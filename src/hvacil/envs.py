"""gymnasium environments: hvacil's closed loop as a reinforcement-learning benchmark.

One environment per packaged scenario, registered on import as
``hvacil/<scenario>-v0`` (``hvacil/paper-v0``, ``hvacil/heat-pump-on-off-v0``, ...;
:data:`ENV_IDS` lists them)::

    import gymnasium as gym
    import hvacil.envs  # registers the environments

    env = gym.make("hvacil/paper-v0")
    observation, info = env.reset(seed=0)

An episode is ``episode_days`` consecutive real days (one by default), drawn with
gymnasium's seeded generator from a packaged split (``split="train"`` by default: the
306 training days; ``"validation"``, ``"test"``: Jan-Mar 2017 Detroit temperatures with
2020 Michigan prices) or the days you give. The zone starts each
episode at the first day's outdoor temperature at 00:00, as in the paper; in a
continuous-operation scenario the state carries over from day to day inside the
episode. A paper-convention episode ends ``terminated`` (nothing values the state
after its day); a continuous one ends ``truncated``: the building goes on, so a
value estimate should bootstrap from the last state.

Observation: the inputs of one of hvacil's feature sets (default ``paper`` for a
modulating unit, ``on-off`` for an on/off unit; ``prices`` and
``prices+forecast`` see the day's later prices and an outdoor forecast drawn with
the environment's generator), in the units of
:data:`hvacil.policy.features.FEATURE_UNITS`. Action: the electric power to run
for the step [kW], one float in ``[0, Pmax]`` (``[-Cmax, Pmax]`` for a unit that also cools: a
negative power cools, at ``|power|`` electric); the plant holds it within what the
equipment can do at this outdoor temperature (and an on/off unit's minimum run and
rest times) exactly as hvacil's simulator does, and ``info["clipped"]`` says when.

With ``normalize=True`` (what deep-RL libraries expect; stable-baselines3's and
gymnasium's checkers pass without a warning) the action is one float32 in ``[-1, 1]``,
the power ``(a + 1) / 2 * Pmax``, and the observation is float32, each input scaled by
the constants of :mod:`hvacil.policy.scaling` (temperatures ``(x - 10) / 20``, prices
``x / 10``, ...). :class:`hvacil.control.agents.PolicyController` with
``normalize=True`` undoes both, so an agent trained here runs in ``hvacil evaluate``.
``info["power_kw"]`` is always the power in kW.

Where the scenario's ``[measurement]`` says ``state = "estimated"``
(``hvacil/two-node-air-temperature-only-v0``), the observation is built from what a
site sees: a Kalman filter's estimate from the noisy air temperature
(:mod:`hvacil.estimation`; the sensor noise from the environment's generator);
``info["state"]`` stays the zone's own, beside ``info["estimated_state"]`` and
``info["measured_temp_c"]``, and the reward uses the true temperature.

Bad calls raise gymnasium's own error types (which are hvacil ``ConfigError`` s too):
``step`` before ``reset`` or after the episode's end is ``gymnasium.error.ResetNeeded``,
an action that is not one finite power is ``InvalidAction``, an unknown ``reset``
option or an initial temperature outside -60..80 °C is ``gymnasium.error.Error``.

Reward of a step: minus its energy cost [cents], minus alpha times the discomfort of
the temperature it leads to if the objective counts that temperature [cents], minus
the start-up penalty of an on/off unit's start. So an episode's return is minus the
objective hvacil optimises and reports (to round-off).
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from ._lazy import require
from .data import DaySet, episode_air_temps, episode_inputs, hold_hourly, load_split
from .data.gains import apply_site
from .errors import ConfigError
from .comfort import band_next, band_of_step, rule_band
from .estimation import SiteView
from .experiments.scenario import Scenario, packaged_scenarios
from .forecasts import ForecastModel, forecast_model, make_forecast
from .plant import Plant
from .policy.features import InputRows, feature_names, needs_forecast, observation_features
from .policy.scaling import OBSERVATION_BOUND, AgentScaling, max_power_kw, min_power_kw
from .objective import compute_discomfort_k
from .params import Parameters

gym = require("gymnasium", "hvacil.envs")
spaces = gym.spaces
#: The options :meth:`HvacilEnv.reset` takes.
RESET_OPTIONS = ("day", "initial_temp_c")
#: The indoor temperatures an episode may start from [°C].
INITIAL_TEMP_RANGE_C = (-60.0, 80.0)


class EnvOptionError(ConfigError, gym.error.Error):
    """A ``reset`` option that is unknown or out of range (hvacil's ConfigError and gymnasium's Error)."""


class EnvActionError(ConfigError, gym.error.InvalidAction):
    """An action that is not one finite power (hvacil's ConfigError and gymnasium's InvalidAction)."""


class EnvResetNeeded(ConfigError, gym.error.ResetNeeded):
    """``step`` before ``reset`` or after the episode ended (hvacil's ConfigError and gymnasium's ResetNeeded)."""


def env_id(scenario_name: str) -> str:
    """The gymnasium id of a scenario: ``hvacil/<name, spaces and '+' as dashes, dots dropped>-v0``
    (``hvacil/heavy-095-time-of-use-v0``: a dot would read as a file extension to tools that save agents under
    their environment's id, stable-baselines3 among them)."""
    return _dotted_id(scenario_name.replace(".", ""))


def _dotted_id(scenario_name: str) -> str:
    """The id of hvacil 0.3's first releases, dots kept (``hvacil/heavy-0.95-time-of-use-v0``): an alias."""
    slug = re.sub(r"[^\w.]+", "-", scenario_name.strip()).strip("-").lower()
    return f"hvacil/{slug}-v0"


def _deprecated_env(*, scenario: str, old_id: str, **kwargs: Any) -> "HvacilEnv":
    """An environment made under a dotted id: the same environment, with a deprecation warning."""
    import warnings

    warnings.warn(f"{old_id} is deprecated: use {env_id(scenario)} (ids without dots; the dotted ones will be "
                  "removed in hvacil 0.4)", DeprecationWarning, stacklevel=3)
    return HvacilEnv(scenario, **kwargs)


class HvacilEnv(gym.Env):
    """One zone, its equipment and real days, as a gymnasium environment (see the module docstring).

    Parameters
    ----------
    scenario : str or Scenario or Parameters
        A packaged scenario's name, a :class:`Scenario`, or bare parameters (real prices).
    days : DaySet, optional
        The days episodes are drawn from, with the scenario's prices (default: the packaged
        days of ``split``).
    split : {"train", "validation", "test"}, optional
        Which packaged days (:func:`hvacil.data.load_split`): ``"train"`` by default, so an
        agent does not train on the days it is judged on; not with ``days``.
    warm_up_days : int
        Continuous operation: start each episode in the state the greedy rule leaves after
        this many preceding days (cold-started at the first of them; fewer where the list
        has fewer consecutive days before the episode), as a building in operation is;
        0 (the default) starts every node at the first day's outdoor temperature.
    carry_state : bool
        Continuous operation: start each episode after the first in the state (and the
        unit's on/off status) the previous episode ended in, however it ended (a wrapper's
        time limit too), whatever day it starts on; the first episode starts as
        ``warm_up_days`` says. A ``reset`` with ``initial_temp_c`` starts there instead.
    normalize : bool
        A float32 action in ``[-1, 1]`` and float32 observations scaled by documented
        constants (see the module docstring); False (the default): kW and physical units.
    features : str, optional
        Observation feature set (default ``on-off`` for an on/off unit, else ``paper``).
    forecast : str or ForecastModel, optional
        The outdoor forecast of ``prices+forecast`` observations (default ``gaussian``,
        the paper's error).
    episode_days : int
        Consecutive days per episode.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Scenario | Parameters = "paper", days: DaySet | None = None,
                 features: str | None = None, forecast: str | ForecastModel | None = None,
                 episode_days: int = 1, split: str | None = None, warm_up_days: int = 0,
                 carry_state: bool = False, normalize: bool = False) -> None:
        if days is not None and split is not None:
            raise ConfigError(f"give days or split={split!r}, not both (split chooses the packaged days)")
        if isinstance(scenario, str):
            available = packaged_scenarios()
            if scenario not in available:
                raise ConfigError(f"unknown scenario {scenario!r}; allowed: {', '.join(available)}")
            scenario = available[scenario]
        if days is None:  # a scenario's own season's days (the summer for a unit that cools)
            days = load_split("train" if split is None else split,
                              scenario.season if isinstance(scenario, Scenario) else "heating")
        if isinstance(scenario, Scenario):
            params = scenario.params
            days = scenario.apply(days)
        else:
            params = scenario
            days = apply_site(days, params)
        if isinstance(episode_days, bool) or not isinstance(episode_days, int) or episode_days < 1:
            raise ConfigError(f"episode_days={episode_days!r}; allowed: an integer >= 1")
        if isinstance(warm_up_days, bool) or not isinstance(warm_up_days, int) or warm_up_days < 0:
            raise ConfigError(f"warm_up_days={warm_up_days!r}; allowed: an integer >= 0")
        for name, value in (("warm_up_days", warm_up_days), ("carry_state", carry_state)):
            if value and params.horizon.mode != "continuous":
                raise ConfigError(f"{name} is for continuous operation: a paper-convention day starts at its "
                                  "outdoor temperature")
        for name, value in (("carry_state", carry_state), ("normalize", normalize)):
            if not isinstance(value, (bool, np.bool_)):
                raise ConfigError(f"{name}={value!r}; allowed: True or False")
        self.warm_up_days, self.carry_state, self.normalize = warm_up_days, bool(carry_state), bool(normalize)
        self.days = list(days)
        if len(self.days) < episode_days:
            raise ConfigError(f"{len(self.days)} days given; an episode needs {episode_days} consecutive days")
        self.params = params
        self.episode_days = episode_days
        self._plant = Plant(params)
        self.features = observation_features(params, features)
        self._rows = InputRows(self.features, params)
        self._band = None
        if isinstance(forecast, str) or forecast is None:
            forecast = forecast_model(forecast or "gaussian")
        self.forecast = forecast if needs_forecast(self.features) else None
        self.feature_names = feature_names(self.features)
        model = params.model
        self._steps, self._dt = params.horizon.steps, params.horizon.step_h
        self.max_power_kw = max_power_kw(params)
        #: The observation and action scaling where ``normalize`` (None otherwise).
        self.scaling = AgentScaling(self.features, params) if self.normalize else None
        width = len(self.feature_names)
        if self.normalize:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
            self.observation_space = spaces.Box(-OBSERVATION_BOUND, OBSERVATION_BOUND, shape=(width,),
                                                dtype=np.float32)
        else:
            self.action_space = spaces.Box(min_power_kw(params), self.max_power_kw, shape=(1,), dtype=np.float64)
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(width,), dtype=np.float64)
        self._day_index = 0
        self._state = None
        #: What the policy sees of the state: the state itself, or the Kalman filter's estimate ([measurement]).
        self._view = SiteView(model, params.measurement)
        self._seen = None
        self._ended = False

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``options`` may fix ``"day"`` (index of the first day) and ``"initial_temp_c"``."""
        super().reset(seed=seed)
        options = options or {}
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if unknown:
            raise EnvOptionError(f"reset options {', '.join(map(repr, unknown))} are not known; allowed: "
                                 f"{', '.join(RESET_OPTIONS)}")
        last = len(self.days) - self.episode_days
        first = options.get("day")
        if first is None:
            first = int(self.np_random.integers(0, last + 1))
        elif isinstance(first, bool) or not isinstance(first, (int, np.integer)) or not 0 <= first <= last:
            raise EnvOptionError(f"options['day']={first!r}; allowed: an integer 0..{last}")
        start = options.get("initial_temp_c")
        low, high = INITIAL_TEMP_RANGE_C
        if start is not None and (isinstance(start, (bool, np.bool_)) or not isinstance(start, (int, float, np.number))
                                  or not low <= float(start) <= high):
            raise EnvOptionError(f"options['initial_temp_c']={start!r}; allowed: a number from {low:g} to {high:g} "
                                 "[°C]")
        self._first = int(first)
        self._d = 0
        self._ended = False
        carried = None  # carry_state: the state and unit status the last episode ended in (however it ended)
        if self.carry_state and start is None and self._state is not None:
            carried = (self._state.copy(), self._plant.copy_status())
        warm = self._warm_state(self._first) if start is None and carried is None else None
        start = float(self.days[self._first].outdoor_temp_c[0]) if start is None else float(start)
        self._state = self.params.model.uniform_state(start) if warm is None else warm
        self._plant.new_episode()
        if carried is not None:
            self._state = carried[0].copy()
            self._plant.status = carried[1]
        self._view.new_sensor(self.np_random)  # sensor noise (where estimated) from the episode's generator
        self._seen = self._view.start(self._state)
        self._begin_day(reset_state=False)
        return self._observation(), self._info(clipped=False, power=0.0)

    def _warm_state(self, first: int) -> np.ndarray | None:
        """The state the building is in at the start of day ``first`` after ``warm_up_days`` days of the greedy rule
        (cold-started at the first of them), where those days precede it in the day list; None for a cold start."""
        if not self.warm_up_days:
            return None
        from .control.rules import GreedyController
        from .evaluation.simulation import simulate_controller

        before = self.days[max(first - self.warm_up_days, 0):first]
        consecutive = [d for i, d in enumerate(before)
                       if (self.days[first].date - d.date).days == len(before) - i]
        if not consecutive:
            return None
        run = simulate_controller(GreedyController(self.params), consecutive, self.params)
        return np.array(run.state[-1, -1], dtype=float)

    def step(self, action):
        """Run the power ``action`` [kW] (with ``normalize``: ``(a + 1) / 2 * Pmax``) for one step:
        (observation, reward, terminated, truncated, info)."""
        if self._state is None or self._ended:
            raise EnvResetNeeded("call reset() before step()" if self._state is None else
                                 "the episode has ended: call reset() before step()")
        requested = _power(action)
        return self._step_kw(requested if self.scaling is None else self.scaling.power_kw(requested))

    def _step_kw(self, requested: float):
        params, model, k = self.params, self.params.model, self._k
        outdoor, price = float(self._outdoor[k]), float(self._price[k])
        self._state, power, clipped = self._plant.step(self._state, k, outdoor, requested)
        self._seen = self._view.advance(self._state, outdoor, self._plant.heat_kw / model.efficiency)
        start = float(self._plant.started) if self._plant.status is not None else 0.0
        indoor = model.indoor_one(self._state)
        counted = params.horizon.penalises_terminal or k < self._steps - 1
        cost = abs(power) * price * self._dt  # a negative power cools; it draws |power|
        lower, upper = band_next(params, band_of_step(self._band, k))
        discomfort = float(compute_discomfort_k(indoor, lower, upper)) * self._dt if counted else 0.0
        reward = -(cost + params.alpha_cents_per_kh * discomfort + params.equipment.start_cost_cents * start)
        self._k += 1
        terminated = truncated = False
        if self._k == self._steps:
            self._d += 1
            if self._d == self.episode_days:
                # A paper-convention day ends the task (nothing values the state after it); in continuous operation
                # the building goes on: the episode is cut, so a value estimate should bootstrap from here.
                self._ended = True
                if params.horizon.mode == "continuous":
                    truncated = True
                else:
                    terminated = True
                self._k = self._steps - 1  # the observation after the end repeats the last step's inputs
            else:
                self._begin_day(reset_state=not params.horizon.mode == "continuous")
        info = self._info(clipped=bool(clipped), power=power)
        info.update(cost_cents=cost, discomfort_kh=discomfort, starts=start)
        return self._observation(), float(reward), terminated, truncated, info

    # ------------------------------------------------------------------ hvacil controllers in the loop
    def run_controller(self, controller, *, seed: int | None = None, options: dict[str, Any] | None = None
                       ) -> tuple[float, list[float]]:
        """One episode driven by an hvacil :class:`~hvacil.control.base.Controller`; its return and rewards.

        The controller gets what it gets in hvacil's simulator: each day's context
        (prices, the measured start, its forecast drawn with this environment's
        generator) and each step's observation with the full state.
        """
        from .control.base import Observation, day_context, split_decision

        self.reset(seed=seed, options=options)
        rewards: list[float] = []
        hourly = self._dt == 1.0
        while True:
            if self._k == 0:
                day = self.days[self._first + self._d]
                controller.reset(day_context(day, self._seen, controller.forecast, self.np_random, self.params,
                                             self._plant.copy_status()))
            k, model = self._k, self.params.model
            observation = Observation(hour=k if hourly else k * self._dt, step=k,
                                      indoor_temp_c=model.indoor_one(self._seen),
                                      outdoor_temp_c=float(self._outdoor[k]), price_cents_per_kwh=float(self._price[k]),
                                      state=self._seen, on=self._plant.on, steps_in_state=self._plant.steps_in_state,
                                      air_temp_c=float(self._air[k]))
            power, _ = split_decision(controller.decide(observation))
            _, reward, terminated, truncated, _ = self._step_kw(_power([power]))
            rewards.append(reward)
            if terminated or truncated:
                return float(sum(rewards)), rewards

    # ------------------------------------------------------------------ inside
    def _begin_day(self, reset_state: bool) -> None:
        params, model = self.params, self.params.model
        day = self.days[self._first + self._d]
        if reset_state:
            self._state = model.uniform_state(float(day.outdoor_temp_c[0]))
            self._seen = self._view.start(self._state)
            self._plant.new_episode()
        self._outdoor, self._price = episode_inputs(day, params.horizon.hours, self._dt)
        self._air = episode_air_temps(day, params.horizon.hours, self._dt)  # what the equipment follows
        forecast = None
        if self.forecast is not None:
            made = make_forecast(self.forecast, day.outdoor_temp_c, self.np_random, day.solar_gain_k,
                                 params.gains.solar_forecast_sd)[:params.horizon.hours]
            forecast = hold_hourly(made, self._dt)
        self._band = rule_band(params, day.date)
        self._rows.begin_day(self._price, self._dt, forecast, self._band)
        self._plant.begin_day(self._air)
        self._k = 0
        self._date = day.date

    def _observation(self) -> np.ndarray:
        """The policy's inputs from what it sees of the zone (the state, or its estimate)."""
        model, k = self.params.model, self._k
        row = self._rows.fill(k, float(self._outdoor[k]), model.indoor_one(self._seen), self._seen, self._plant.on,
                              self._plant.steps_in_state, float(self._air[k]))
        return row.copy() if self.scaling is None else self.scaling.observation(row)

    def _info(self, clipped: bool, power: float) -> dict[str, Any]:
        info = {"date": str(self._date), "step": self._k, "state": self._state.copy(), "power_kw": power,
                "clipped": clipped}
        if self._view.estimating:
            info.update(estimated_state=np.array(self._seen), measured_temp_c=self._view.reading)
        return info


def _power(action) -> float:
    """The power [kW] of an action: one finite real number (shape (1,) or a scalar), or EnvActionError."""
    if isinstance(action, (str, bytes, bool, np.bool_)):
        raise EnvActionError(f"action {action!r}; allowed: one power [kW], an array of shape (1,)")
    try:
        array = np.asarray(action)
    except (TypeError, ValueError):
        raise EnvActionError(f"action {action!r}; allowed: one power [kW], an array of shape (1,)") from None
    if array.size != 1 or array.ndim > 1 or array.dtype.kind not in "iuf":
        raise EnvActionError(f"action {action!r} (shape {array.shape}, dtype {array.dtype}); allowed: one power "
                             "[kW], an array of shape (1,)")
    power = float(array.reshape(-1)[0])
    if not np.isfinite(power):
        raise EnvActionError(f"action {action!r} is not a finite power")
    return power


def _make_registrations() -> dict[str, str]:
    ids = {}
    for name in packaged_scenarios():
        ids[env_id(name)] = name
    return ids


#: The registered environment ids and the scenario each one runs.
ENV_IDS: dict[str, str] = _make_registrations()


#: The dotted ids of earlier releases, still registered (with a DeprecationWarning), and the id each one became.
DEPRECATED_ENV_IDS: dict[str, str] = {_dotted_id(name): eid for eid, name in ENV_IDS.items()
                                      if _dotted_id(name) != eid}


def register_envs() -> None:
    """Register every packaged scenario with gymnasium (done on import; safe to call again)."""
    for eid, name in ENV_IDS.items():
        if eid not in gym.registry:
            gym.register(id=eid, entry_point="hvacil.envs:HvacilEnv", kwargs={"scenario": name})
    for old, eid in DEPRECATED_ENV_IDS.items():
        if old not in gym.registry:
            gym.register(id=old, entry_point="hvacil.envs:_deprecated_env",
                         kwargs={"scenario": ENV_IDS[eid], "old_id": old})


register_envs()
