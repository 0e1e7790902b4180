"""Network inputs: the paper's four real-time measurements, optionally with the day's later prices and forecasts,
or with physically meaningful summaries of them (the ``physics`` set)."""

from __future__ import annotations

import numpy as np

from ..comfort import greedy_power_and_max, need_power_and_max, rule_band
from ..errors import ConfigError

#: The paper's four inputs (Algorithm 1, step 2), in order.
PAPER_FEATURES: tuple[str, ...] = ("outdoor_temp_c", "indoor_temp_c", "price_cents_per_kwh", "hour")
#: How many later hours the richer feature sets look at: the rest of a 24-hour day.
AHEAD_HOURS = 23
PRICE_AHEAD = tuple(f"price_ahead_{k}h_cents_per_kwh" for k in range(1, AHEAD_HOURS + 1))
FORECAST_AHEAD = tuple(f"outdoor_forecast_ahead_{k}h_c" for k in range(1, AHEAD_HOURS + 1))
#: What an on/off heat pump's controller needs besides: the zone's last state node (the building mass of a
#: two-node zone, the indoor temperature of a one-node one), whether the unit ran in the previous step, for
#: how long it has been in that state (capped), the power that reaches Tmin next step by the zone model
#: (the greedy rule's, within [0, Pmax]) and Pmax at this outdoor temperature.
ON_OFF_EXTRA = ("mass_temp_c", "on", "hours_in_state", "greedy_power_kw", "max_power_kw")
HOURS_IN_STATE_CAP = 24.0
#: Inputs with a physical meaning, beside the paper's four: the electric power that brings the indoor temperature
#: to Tmin at the end of the step by the zone model (unclipped: negative when the zone stays warm enough without
#: heat, above Pmax when Tmin is out of reach; what the greedy rule would run), and where the price stands against
#: the day's later prices (the rise over the next three hours; how far above the lowest and the mean of the rest
#: of the day). Colder outside means more power needed, whatever the outdoor temperature itself: the network can
#: follow it where it never saw such weather.
PHYSICS_EXTRA = ("need_power_kw", "price_rise_next_3h_cents_per_kwh", "price_above_later_min_cents_per_kwh",
                 "price_above_later_mean_cents_per_kwh")
PRICE_RISE_HOURS = 3
#: The ``physics+prices`` set adds the price of each of the next hours against the price now: where a real-time
#: price jumps or turns negative, when it does matters, not only how far.
PRICE_NEXT_HOURS = 6
PRICE_NEXT = tuple(f"price_in_{k}h_minus_now_cents_per_kwh" for k in range(1, PRICE_NEXT_HOURS + 1))
#: The ``physics+schedule`` set adds the comfort schedule: Tmin at the end of the step, the hours from then until Tmin
#: next changes (at most a day) and by how much it changes then [K], so that the network can heat ahead of an
#: occupied period and let the zone cool ahead of a setback.
SCHEDULE_EXTRA = ("band_lower_c", "hours_to_band_change", "band_change_k")
SCHEDULE_HORIZON_H = 24.0
FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "paper": PAPER_FEATURES,
    "prices": PAPER_FEATURES + PRICE_AHEAD,
    "prices+forecast": PAPER_FEATURES + PRICE_AHEAD + FORECAST_AHEAD,
    "on-off": PAPER_FEATURES + PRICE_AHEAD + ON_OFF_EXTRA,
    "physics": PAPER_FEATURES + PHYSICS_EXTRA,
    "physics+prices": PAPER_FEATURES + PHYSICS_EXTRA + PRICE_NEXT,
    "physics+schedule": PAPER_FEATURES + PHYSICS_EXTRA + PRICE_NEXT + SCHEDULE_EXTRA,
}
#: Where the measurements sit in every set's row (the paper's four come first in each), where the zone model's power
#: to Tmin sits in the ``physics`` sets, and where an on/off unit's state starts in ``on-off``: the one place
#: columns are placed by position.
PRICE_NAME, HOUR_NAME = "price_cents_per_kwh", "hour"
OUTDOOR, INDOOR, PRICE, HOUR = (PAPER_FEATURES.index(n) for n in
                                ("outdoor_temp_c", "indoor_temp_c", "price_cents_per_kwh", "hour"))
NEED = FEATURE_SETS["physics"].index("need_power_kw")
ON_OFF_STATE = FEATURE_SETS["on-off"].index(ON_OFF_EXTRA[0])
if FEATURE_SETS["physics+prices"].index("need_power_kw") != NEED:  # pragma: no cover - guards the tables above
    raise AssertionError("the physics sets place need_power_kw apart")
FEATURE_UNITS = {"outdoor_temp_c": "°C", "indoor_temp_c": "°C", "price_cents_per_kwh": "cents/kWh",
                 "hour": "h since 00:00 EST (start of the step)",
                 **{n: "cents/kWh" for n in PRICE_AHEAD}, **{n: "°C" for n in FORECAST_AHEAD},
                 "mass_temp_c": "°C (last node of the zone state)", "on": "1 if the unit ran in the previous step",
                 "hours_in_state": f"h since the unit last switched, at most {HOURS_IN_STATE_CAP:g}",
                 "greedy_power_kw": "kW (power to reach Tmin next step, within [0, Pmax])",
                 "max_power_kw": "kW (Pmax at the outdoor temperature)",
                 "need_power_kw": "kW (electric power that reaches Tmin next step by the zone model, unclipped)",
                 "price_rise_next_3h_cents_per_kwh": "cents/kWh (highest price of the next 3 h minus the price now)",
                 "price_above_later_min_cents_per_kwh": "cents/kWh (price now minus the lowest later price of the day)",
                 "price_above_later_mean_cents_per_kwh": "cents/kWh (price now minus the mean later price of the day)",
                 **{n: f"cents/kWh (the price {k} h later minus the price now; the day's last price past its end)"
                    for k, n in enumerate(PRICE_NEXT, start=1)},
                 "band_lower_c": "°C (Tmin at the end of the step)",
                 "hours_to_band_change": f"h from the end of the step until Tmin changes, at most "
                                         f"{SCHEDULE_HORIZON_H:g}",
                 "band_change_k": "K (the change of Tmin then; 0 if none within the horizon)"}


def feature_names(feature_set: str) -> tuple[str, ...]:
    """Input names of a feature set: ``paper``, ``prices``, ``prices+forecast``, ``on-off`` or ``physics``."""
    if feature_set not in FEATURE_SETS:
        raise ConfigError(f"unknown feature set {feature_set!r}; allowed: {', '.join(FEATURE_SETS)}")
    return FEATURE_SETS[feature_set]


def feature_set_of(names) -> str:
    """The feature set whose names are ``names``."""
    for key, value in FEATURE_SETS.items():
        if tuple(names) == value:
            return key
    raise ConfigError(f"features {tuple(names)!r} are not one of the feature sets {', '.join(FEATURE_SETS)}")


def needs_need_power(feature_set: str) -> bool:
    """Whether the feature set includes ``need_power_kw`` (its caller computes it from the zone model)."""
    return feature_set in ("physics", "physics+prices", "physics+schedule")


def day_schedules(params, dates, steps: int, step_h: float) -> np.ndarray:
    """:func:`schedule_columns` of every step of each date, shape (days, steps, 3), from the parameters' comfort
    band (its schedule's band of the day and the next, or the one band)."""
    horizon = steps + int(round(SCHEDULE_HORIZON_H / step_h))
    out = []
    for date in dates:
        band = rule_band(params, date, steps)
        lower = np.full(horizon, float(params.comfort.lower_c)) if band is None else band[0]
        out.append(schedule_columns(lower, steps, step_h))
    return np.stack(out) if out else np.empty((0, steps, len(SCHEDULE_EXTRA)))


def needs_schedule(feature_set: str) -> bool:
    """Whether the feature set includes the comfort schedule's inputs (:func:`schedule_columns`)."""
    return feature_set == "physics+schedule"


def schedule_columns(lower_c, steps: int, step_h: float) -> np.ndarray:
    """The ``physics+schedule`` inputs of each of ``steps`` steps from Tmin at the end of each step [°C], given
    for at least ``steps`` steps and as many after as the horizon looks (:data:`SCHEDULE_HORIZON_H`): shape
    (steps, 3): Tmin, hours until it changes (capped), the change [K]."""
    lower = np.asarray(lower_c, dtype=float)
    window = int(round(SCHEDULE_HORIZON_H / step_h))
    out = np.empty((steps, 3))
    for k in range(steps):
        ahead = lower[k + 1:k + 1 + window]
        changed = np.flatnonzero(ahead != lower[k])
        out[k] = ((lower[k], (changed[0] + 1) * step_h, ahead[changed[0]] - lower[k]) if changed.size else
                  (lower[k], SCHEDULE_HORIZON_H, 0.0))
    return out


def price_position(ahead: np.ndarray, price: np.ndarray, feature_set: str = "physics") -> np.ndarray:
    """The price inputs of ``physics`` (or ``physics+prices``) from the later prices (rows x AHEAD_HOURS) and the
    price now [cents/kWh]."""
    columns = [ahead[:, :PRICE_RISE_HOURS].max(axis=1) - price, price - ahead.min(axis=1), price - ahead.mean(axis=1)]
    if feature_set in ("physics+prices", "physics+schedule"):
        columns.extend((ahead[:, :PRICE_NEXT_HOURS] - np.asarray(price)[..., None]).T)
    return np.column_stack(columns)


def observation_features(params, features: str | None = None) -> str:
    """The inputs an agent observes in the gym environment (and :class:`hvacil.control.agents.PolicyController`
    builds for it): ``features`` if given and allowed, else ``on-off`` for a unit with a switching state (it observes
    its status) and ``paper`` otherwise."""
    switched = params.equipment.new_status() is not None
    chosen = features or ("on-off" if switched else "paper")
    if chosen not in FEATURE_SETS:
        raise ConfigError(f"features={chosen!r}; allowed: {', '.join(FEATURE_SETS)}")
    if chosen == "on-off" and not switched:
        raise ConfigError("features='on-off' needs an on/off heat pump in the parameters")
    return chosen


def needs_forecast(feature_set: str) -> bool:
    """Whether the feature set includes forecast temperatures."""
    return feature_set == "prices+forecast"


def _ahead(day_values: np.ndarray, step: np.ndarray, steps_per_hour: int) -> np.ndarray:
    # The values 1..23 hours later in the same day; past the day's last step its last value
    # is repeated, because a Day holds no later prices or forecasts. Those columns then carry no news.
    last = day_values.shape[1] - 1
    index = np.minimum(step[:, None] + steps_per_hour * np.arange(1, AHEAD_HOURS + 1)[None, :], last)
    return np.take_along_axis(day_values, index, axis=1)


def hours_in_state(steps_in_state, step_h: float):
    """The ``hours_in_state`` input: steps since the last switch times the step, at most the cap [h]."""
    return np.minimum(np.asarray(steps_in_state, dtype=float) * step_h, HOURS_IN_STATE_CAP)


def build_features(feature_set: str, step, outdoor_temp_c, indoor_temp_c, day_price_cents_per_kwh,
                   day_forecast_c=None, *, step_h: float = 1.0, mass_temp_c=None, on=None,
                   steps_in_state=None, greedy_power_kw=None, max_power_kw=None, need_power_kw=None,
                   schedule=None) -> np.ndarray:
    """Input rows of ``feature_set``.

    Parameters
    ----------
    feature_set : str
    step : array_like of int, shape (rows,)
        Step of the day (the hour, 0..23, with hourly steps); the ``hour`` input is
        ``step * step_h`` [h].
    outdoor_temp_c, indoor_temp_c : array_like, shape (rows,)
        Measured now [°C].
    day_price_cents_per_kwh : array_like, shape (rows, steps)
        The day-ahead prices per step of each row's day [cents/kWh].
    day_forecast_c : array_like, shape (rows, steps), optional
        The outdoor forecast per step of each row's day [°C]; needed by ``prices+forecast``.
    step_h : float
        Step length [h].
    mass_temp_c, on, steps_in_state, greedy_power_kw, max_power_kw : array_like, shape (rows,), optional
        Needed by ``on-off``: the zone state's last node [°C], whether the unit ran in
        the previous step, the steps since it last switched, the greedy rule's power
        and Pmax [kW].
    need_power_kw : array_like, shape (rows,), optional
        Needed by ``physics``: the power that reaches Tmin next step, unclipped [kW]
        (:func:`hvacil.comfort.need_power_kw`).
    schedule : array_like, shape (rows, 3), optional
        Needed by ``physics+schedule``: :func:`schedule_columns` of each row's step.

    Returns
    -------
    numpy.ndarray, shape (rows, len(feature_names(feature_set)))
    """
    names = feature_names(feature_set)
    step = np.asarray(step, dtype=int)
    per_hour = int(round(1.0 / step_h))
    prices = np.atleast_2d(np.asarray(day_price_cents_per_kwh, dtype=float))
    columns = [np.asarray(outdoor_temp_c, dtype=float), np.asarray(indoor_temp_c, dtype=float),
               prices[np.arange(step.size), step], step * step_h]
    out = np.column_stack(columns)
    if feature_set == "paper":
        return out
    ahead = _ahead(prices, step, per_hour)
    if needs_need_power(feature_set):
        if need_power_kw is None:
            raise ConfigError(f"feature set {feature_set!r} needs the power that reaches Tmin next step "
                              "(need_power_kw)")
        parts = [out, np.asarray(need_power_kw, dtype=float), price_position(ahead, columns[2], feature_set)]
        if needs_schedule(feature_set):
            if schedule is None:
                raise ConfigError(f"feature set {feature_set!r} needs the comfort schedule's inputs (schedule)")
            parts.append(np.asarray(schedule, dtype=float).reshape(step.size, len(SCHEDULE_EXTRA)))
        return np.column_stack(parts)
    parts = [out, ahead]
    if needs_forecast(feature_set):
        if day_forecast_c is None:
            raise ConfigError(f"feature set {feature_set!r} needs a forecast")
        parts.append(_ahead(np.atleast_2d(np.asarray(day_forecast_c, dtype=float)), step, per_hour))
    if feature_set == "on-off":
        if any(v is None for v in (mass_temp_c, on, steps_in_state, greedy_power_kw, max_power_kw)):
            raise ConfigError("feature set 'on-off' needs the mass temperature, the unit's on/off state, the "
                              "greedy power and Pmax")
        parts.append(np.column_stack([np.asarray(mass_temp_c, dtype=float), np.asarray(on, dtype=float),
                                      hours_in_state(np.asarray(steps_in_state, dtype=float), step_h),
                                      np.asarray(greedy_power_kw, dtype=float), np.asarray(max_power_kw, dtype=float)]))
    result = np.hstack(parts)
    if result.shape[1] != len(names):  # pragma: no cover - guards the tables above
        raise AssertionError("feature table and builder disagree")
    return result


def day_rows(feature_set: str, day_price_cents_per_kwh: np.ndarray, step_h: float = 1.0,
             day_forecast_c: np.ndarray | None = None, day_schedule=None) -> np.ndarray:
    """The inputs of every step of each day, shape (days, steps, features), with the measurements at zero.

    What the days' prices (and forecasts, shape (days, steps) [°C]) say, computed once: a
    decision fills in its step's measurements (:meth:`InputRows.fill`, or the fleet's
    batched rows).
    """
    if needs_forecast(feature_set) and day_forecast_c is None:
        raise ConfigError(f"feature set {feature_set!r} needs a forecast")
    prices = np.atleast_2d(np.asarray(day_price_cents_per_kwh, dtype=float))
    days, steps = prices.shape
    zeros = np.zeros(days * steps)
    extra = {}
    if needs_need_power(feature_set):
        extra = dict(need_power_kw=zeros)
        if needs_schedule(feature_set):
            if day_schedule is None:
                raise ConfigError(f"feature set {feature_set!r} needs the comfort schedule's inputs of the day")
            extra["schedule"] = np.asarray(day_schedule, dtype=float).reshape(days * steps, -1)
    elif feature_set == "on-off":
        extra = dict(mass_temp_c=zeros, on=zeros, steps_in_state=zeros, greedy_power_kw=zeros, max_power_kw=zeros)
    forecast = (None if day_forecast_c is None else
                np.repeat(np.atleast_2d(np.asarray(day_forecast_c, dtype=float)), steps, axis=0))
    return build_features(feature_set, np.tile(np.arange(steps), days), zeros, zeros,
                          np.repeat(prices, steps, axis=0), forecast, step_h=step_h, **extra).reshape(days, steps, -1)


class InputRows:
    """One feature set's input row for each step of a day: what the day's prices (and forecast) say, computed once
    by :meth:`begin_day`; :meth:`fill` then writes one step's measurements into its preallocated row.

    Every consumer of a trained policy (the runtime, and through it the closed loop,
    ``hvacil serve`` and the fleet's per-building rules; the gym environment's
    observations) builds its inputs here, so the columns are placed once.

    Parameters
    ----------
    feature_set : str
    params : Parameters, optional
        The building, needed by the sets whose inputs come from its zone model
        (``physics``, ``physics+prices``, ``on-off``).

    Attributes
    ----------
    need_kw, max_power_kw : float
        After :meth:`fill` for a set with zone-model inputs: the power that reaches Tmin
        next step (unclipped) and Pmax [kW] (NaN otherwise).
    """

    def __init__(self, feature_set: str, params=None) -> None:
        self.feature_set = feature_set
        self.names = feature_names(feature_set)
        self.needs_forecast = needs_forecast(feature_set)
        self._need = needs_need_power(feature_set)
        self._on_off = feature_set == "on-off"
        if (self._need or self._on_off) and params is None:
            raise ConfigError(f"feature set {feature_set!r} needs the parameters of its zone model")
        self.params = params
        self._rows: np.ndarray | None = None
        #: The row :meth:`fill` last wrote.
        self.last: np.ndarray | None = None
        self._step_h = 1.0
        self._band: tuple[np.ndarray, np.ndarray] | None = None
        self.need_kw = self.max_power_kw = float("nan")

    def begin_day(self, price_cents_per_kwh, step_h: float = 1.0, outdoor_forecast_c=None, band=None) -> None:
        """The day's prices (and forecast) per step [cents/kWh], [°C]; the measurements are filled per step.
        ``band``: where the comfort band follows a schedule, the band at the end of each step
        (:func:`hvacil.comfort.rule_band`), which the zone-model inputs aim at."""
        steps = np.asarray(price_cents_per_kwh).shape[-1]
        schedule = None
        if needs_schedule(self.feature_set):
            schedule = (day_schedules(self.params, [None], steps, step_h)[0] if band is None
                        else schedule_columns(band[0], steps, step_h))
        self._rows = day_rows(self.feature_set, price_cents_per_kwh, step_h,
                              None if outdoor_forecast_c is None else np.asarray(outdoor_forecast_c)[None, :],
                              schedule)[0]
        self._step_h = step_h
        self._band = band

    def price_at(self, step: int) -> float:
        """The day's price in step ``step`` [cents/kWh] (the row's price input)."""
        return float(self._rows[step][PRICE])

    def fill(self, step: int, outdoor_temp_c: float, indoor_temp_c: float, state=None, on=None,
             steps_in_state: int = 0, air_temp_c: float | None = None) -> np.ndarray:
        """Step ``step``'s input row with the measurements [°C] and, where the set needs them, the zone state
        (n,) [°C] and an on/off unit's status (``air_temp_c``: the outdoor air temperature the unit's limits follow,
        where ``outdoor_temp_c`` is a sol-air temperature). The row is the builder's own: copy it to keep it."""
        x = self.last = self._rows[step]
        x[OUTDOOR] = outdoor_temp_c
        x[INDOOR] = indoor_temp_c
        lower, upper = (None, None) if self._band is None else (float(b[step]) for b in self._band)
        if self._need:
            self.need_kw, self.max_power_kw = need_power_and_max(self.params, state, outdoor_temp_c, lower, upper,
                                                                 air_temp_c)
            x[NEED] = self.need_kw
        elif self._on_off:
            if on is None:
                raise ConfigError("feature set 'on-off' needs an on/off unit's state; the observation has none")
            base = ON_OFF_STATE
            x[base] = float(state[-1])
            x[base + 1] = float(on)
            x[base + 2] = min(steps_in_state * self._step_h, HOURS_IN_STATE_CAP)
            greedy, self.max_power_kw = greedy_power_and_max(self.params, state, outdoor_temp_c, lower,
                                                             air_temp_c=air_temp_c)
            x[base + 3] = greedy
            x[base + 4] = self.max_power_kw
        return x
