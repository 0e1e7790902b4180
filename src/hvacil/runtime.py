"""The one decision core of a trained policy: network -> out-of-range fallback -> full-power rule -> comfort rule
-> equipment limits, with numpy alone.

This module and what it imports (``params``, ``model``, ``equipment``, ``comfort``,
``policy``) need numpy and the standard library only, so a controller box installs
``numpy`` and ``hvacil`` without its dependencies (``pip install numpy && pip install
--no-deps hvacil``) and runs a policy trained elsewhere::

    from hvacil.runtime import Runtime

    runtime = Runtime.load("policy.npz")
    decision = runtime.decide(step=7, outdoor_temp_c=-4.2, indoor_temp_c=19.6,
                              prices_cents_per_kwh=day_prices)   # the day's 24 day-ahead prices
    decision.power_kw, decision.setpoint_c

A decision is the network's power, replaced by the one-step greedy rule when an input
lies outside the range the network was trained on, or the day's prices outside the price
regime of its training days (the out-of-distribution fallback),
by Pmax where even Pmax leaves a ``physics`` policy's zone below Tmin, moved by the
equipment's comfort rule (the ideal heater's projection; an on/off unit's comfort
guard, which also keeps its minimum run and rest times), and held within what the
equipment can do. Each of those is reported on the decision, never applied silently.
The closed loop's :class:`~hvacil.control.imitation.ImitationController`, ``hvacil
serve``, the gym environment's policies and the fleet run this same code.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ._version import __version__
from .comfort import band_of_step, comfort_rule, cooling_one, greedy_power, rule_band, tmin_out_of_reach
from .equipment import OnOffStatus
from .estimation import StateTracker
from .errors import DataError, ModelMismatchError
from .params import Parameters
from .policy.features import InputRows, feature_set_of, needs_need_power
from .policy.file import PolicyFile, network_from_file, read_policy_file
from .policy.inference import Network, forward_folded

FALLBACKS = ("greedy", "none")


@dataclass(frozen=True, slots=True)
class OutOfRange:
    """An input outside the range the network was trained on."""

    name: str
    value: float
    low: float
    high: float

    def describe(self) -> str:
        return f"{self.name}={self.value:g} outside the trained range [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True, slots=True)
class RuntimeDecision:
    """One decision of :meth:`Runtime.decide`.

    Attributes
    ----------
    power_kw : float
        Electric power to run during the step [kW].
    network_power_kw : float
        The network's own output, unclipped [kW].
    setpoint_c : float
        The indoor temperature the zone model expects at the end of the step with
        ``power_kw``: the setpoint to give a thermostat that follows the decision [°C].
    max_power_kw : float
        Pmax at this outdoor temperature [kW].
    safety_acted : bool
        The comfort rule moved the power by more than ``ACT_TOLERANCE_KW`` (for an on/off
        unit: moved the command its own rule would have made of the power).
    ood_fallback : bool
        An input was outside the trained range and the fallback rule decided.
    out_of_range : tuple of OutOfRange
        The inputs outside the trained range (empty when all are inside or the policy
        records no ranges).
    full_power_rule : bool
        A ``physics`` policy's zone could not reach Tmin this step even at full power,
        so Pmax ran whatever the network said (:func:`tmin_out_of_reach`).
    price_regime : str or None
        Why the day's prices lie outside the price regime of the training days
        (:class:`~hvacil.policy.inference.PriceRegime`); None inside it or when not recorded.
    estimated_state : tuple of float or None
        The state the decision used where the parameters' ``[measurement]`` estimates it
        from the air temperature (:class:`~hvacil.estimation.StateTracker`) [°C]; None
        where the state was given or is the measured temperature itself.
    estimate_restarted : bool
        The estimate started again from this reading (the first call, or after a gap).
    """

    power_kw: float
    network_power_kw: float
    setpoint_c: float
    max_power_kw: float
    safety_acted: bool
    ood_fallback: bool
    out_of_range: tuple[OutOfRange, ...]
    full_power_rule: bool = False
    price_regime: str | None = None
    estimated_state: tuple[float, ...] | None = None
    estimate_restarted: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"power_kw": self.power_kw, "network_power_kw": self.network_power_kw, "setpoint_c": self.setpoint_c,
                "max_power_kw": self.max_power_kw, "safety_acted": self.safety_acted,
                "ood_fallback": self.ood_fallback, "out_of_range": [r.describe() for r in self.out_of_range],
                "full_power_rule": self.full_power_rule, "price_regime": self.price_regime,
                **({} if self.estimated_state is None else {"estimated_state": list(self.estimated_state),
                                                             "estimate_restarted": self.estimate_restarted})}


class Runtime:
    """A trained policy ready to decide, with numpy only.

    Parameters
    ----------
    network : Network or PolicyFile
        The trained network (:meth:`hvacil.learning.network.MLPPolicy.to_network`, or a
        policy file read by :func:`~hvacil.policy.file.read_policy_file`).
    params : Parameters, optional
        The building it controls; by default the parameters stored with the policy.
    safety : bool
        Apply the equipment's comfort rule (:func:`hvacil.comfort.comfort_rule`): the
        ideal heater's comfort projection, an on/off unit's comfort guard (which also
        applies the unit's minimum run and rest times and its modulation range, so each
        decision then needs ``on`` and ``steps_in_state``). A modulating heat pump has no
        comfort rule: its power is held within its limits.
    fallback : {"greedy", "none"}
        What decides when an input is outside the trained range: the one-step greedy
        rule, or the network anyway ("none"; still reported). The full-power rule runs
        only with ``"greedy"``.
    """

    def __init__(self, network: Network | PolicyFile, params: Parameters | None = None, *, safety: bool = True,
                 fallback: str = "greedy", allow_mismatch: bool = False, name: str | None = None) -> None:
        if fallback not in FALLBACKS:
            raise DataError(f"{name + ': ' if name else ''}fallback={fallback!r} is not allowed; allowed: "
                            f"{', '.join(FALLBACKS)}")
        self.file = network if isinstance(network, PolicyFile) else None
        if self.file is not None:
            network = network_from_file(self.file, params, allow_mismatch)
            if network.params is None:
                raise ModelMismatchError(f"{self.file.path}: the policy records no parameters; give the "
                                         "building's parameters to run it")
        self.network = network
        self.params = params if params is not None else network.params
        self.feature_names: tuple[str, ...] = tuple(network.feature_names)
        self.feature_set = feature_set_of(self.feature_names)
        self.fallback = fallback
        self.rows = InputRows(self.feature_set, self.params)
        self.rule = comfort_rule(self.params) if safety and self.params is not None else None
        self.safety = self.rule is not None
        self._greedy = fallback == "greedy" and self.params is not None
        self._full_power = self._greedy and needs_need_power(self.feature_set)
        self._counted = self.params.horizon.counts_end_of if self.params is not None else None
        #: The comfort band at the end of each step of the day begun last, where it follows a schedule (else None).
        self.band: tuple[np.ndarray, np.ndarray] | None = None
        ranges = network.trained_range()
        #: The range of each input over the training rows, and the same widened by ``OOD_MARGIN``.
        self.trained_low, self.trained_high = network.input_min, network.input_max
        self.input_low, self.input_high = ranges if ranges is not None else (None, None)
        self.regime = network.price_regime
        #: Where the parameters estimate the state from the air temperature: the estimate kept between decisions.
        self.tracker = (StateTracker(self.params.model, self.params.measurement, self.params.horizon.steps)
                        if self.params is not None and self.params.measurement.estimated else None)
        #: Why the day begun last lies outside the training days' price regime (None: inside, or not recorded).
        self.day_outside: str | None = None
        self._day_key: bytes | None = None
        #: The network's power in the last :meth:`step` [kW], None where a rule decided without it.
        self.network_kw: float | None = None

    @classmethod
    def load(cls, path: str | Path, params: Parameters | None = None, **options: Any) -> "Runtime":
        """Read ``path`` (a policy ``.npz``) and make it ready to decide."""
        return cls(read_policy_file(path), params, **options)

    @property
    def version(self) -> str:
        """The model version a building system logs: hvacil version + first 12 hex digits of the file sha256."""
        if self.file is None:
            return f"{__version__}+memory"
        return f"{self.file.metadata.get('hvacil_version', '?')}+{self.file.sha256[:12]}"

    @property
    def steps_per_day(self) -> int:
        return self.params.horizon.steps

    # ------------------------------------------------------------------ the core, step by step
    def begin_day(self, price_cents_per_kwh, step_h: float | None = None, outdoor_forecast_c=None,
                  date: dt.date | None = None) -> None:
        """The day's prices per step (and forecast) [cents/kWh], [°C]: what every step's inputs take from them.
        ``date``: the day's date, needed where the comfort band follows a schedule (its band per step)."""
        if step_h is None:
            step_h = self.params.horizon.step_h
        self.band = None if self.params is None else rule_band(self.params, date)
        self.rows.begin_day(price_cents_per_kwh, step_h, outdoor_forecast_c, self.band)
        self.day_outside = None if self.regime is None else self.regime.outside(price_cents_per_kwh)
        self._day_key = None

    def step(self, step: int, outdoor_temp_c: float, indoor_temp_c: float, state=None, on=None,
             steps_in_state: int = 0, air_temp_c: float | None = None) -> tuple[float, dict | None]:
        """One decision of the day begun with :meth:`begin_day`: the requested power [kW] and its telemetry.

        The request is the network's power, or the fallback's, or Pmax (full-power rule),
        moved by the comfort rule; the equipment's limits are left to the caller (the
        plant, or :meth:`decide`). Telemetry (None when nothing but the network decided):
        ``ood_steps`` = 1 and ``ood_fallback`` on an out-of-range step (``regime_steps`` = 1
        too where the day's prices are outside the training days' regime), ``full_power_rule``
        = 1, and the comfort rule's own keys. ``state`` is the zone's model state (n,)
        [°C], needed by the rules and the zone-model inputs; ``air_temp_c`` the outdoor air temperature the unit's
        limits follow, where ``outdoor_temp_c`` is a sol-air temperature (sun and people folded in; by default the
        same).
        """
        x = self.rows.fill(step, outdoor_temp_c, indoor_temp_c, state, on, steps_in_state, air_temp_c)
        info = None
        self.network_kw = None
        if self.day_outside is not None or (self.input_low is not None and (
                (x < self.input_low).any() or (x > self.input_high).any())):
            if self._greedy:
                power = greedy_power(self.params, state, outdoor_temp_c,
                                     None if self.band is None else float(self.band[0][step]),
                                     None if self.band is None else float(self.band[1][step]), air_temp_c)
                info = {"ood_steps": 1.0, "ood_fallback": 1.0}
            else:
                power = self.network_kw = self.network.decide(x)
                info = {"ood_steps": 1.0, "ood_fallback": 0.0}
            if self.day_outside is not None:
                info["regime_steps"] = 1.0
        elif self._full_power and tmin_out_of_reach(self.rows.need_kw, self.rows.max_power_kw):
            power, info = self.rows.max_power_kw, {"full_power_rule": 1.0}
        else:
            power = self.network_kw = self.network.decide(x)
        if self.rule is not None:
            status = OnOffStatus(bool(on), int(steps_in_state)) if self.rule.needs_status else None
            power, extra = self.rule.decide(state, outdoor_temp_c, power, status, self._counted(step),
                                            band_of_step(self.band, step), self.rows.price_at(step), air_temp_c)
            info = extra if info is None else {**info, **extra}
        return power, info

    # ------------------------------------------------------------------ the deployed API, checked
    def predict(self, inputs: np.ndarray) -> np.ndarray:
        """The network's power for each row of ``inputs`` (rows x features) [kW], unclipped."""
        h = np.asarray(inputs, dtype=np.float64)
        if h.ndim != 2 or h.shape[1] != len(self.feature_names):
            raise DataError(f"inputs must have shape (rows, {len(self.feature_names)})")
        return forward_folded(self.network.weights, self.network.biases, h)

    def inputs(self, *, step: int, outdoor_temp_c: float, indoor_temp_c: float,
               prices_cents_per_kwh: Sequence[float], outdoor_forecast_c: Sequence[float] | None = None,
               state: Sequence[float] | None = None, on: bool | None = None,
               steps_in_state: int | None = None) -> np.ndarray:
        """The network's input vector for one step (the same as the closed loop builds)."""
        x = self._checked(step, outdoor_temp_c, indoor_temp_c, prices_cents_per_kwh, outdoor_forecast_c, state, on,
                          steps_in_state)
        return self.rows.fill(step, float(outdoor_temp_c), float(indoor_temp_c), x, on,
                              0 if steps_in_state is None else int(steps_in_state)).copy()

    def out_of_range(self, row: np.ndarray) -> tuple[OutOfRange, ...]:
        """The inputs of ``row`` outside the trained range (widened by ``OOD_MARGIN`` of its width)."""
        if self.input_low is None:
            return ()
        bad = np.flatnonzero((row < self.input_low) | (row > self.input_high))
        return tuple(OutOfRange(self.feature_names[i], float(row[i]), float(self.trained_low[i]),
                                float(self.trained_high[i])) for i in bad)

    def decide(self, *, step: int, outdoor_temp_c: float, indoor_temp_c: float,
               prices_cents_per_kwh: Sequence[float], outdoor_forecast_c: Sequence[float] | None = None,
               state: Sequence[float] | None = None, on: bool | None = None,
               steps_in_state: int | None = None, day: str | None = None,
               air_temp_c: float | None = None) -> RuntimeDecision:
        """Decide one step from the measurements and the day's prices (and forecast).

        ``step`` is the step of the day (the hour with hourly steps); ``state`` the
        zone's full state where it has more than one node. Without it: where the
        parameters' ``[measurement]`` says ``state = "estimated"``, the Kalman filter's
        estimate from this and the earlier calls' readings (``indoor_temp_c``) and decided
        powers (``day``, an ISO date, tells consecutive days apart); otherwise every node
        at the indoor temperature. ``air_temp_c``: the outdoor air temperature, where the parameters fold sun and
        people into ``outdoor_temp_c`` (a sol-air temperature); a heat pump's limits follow it (default: the same).
        """
        x = self._checked(step, outdoor_temp_c, indoor_temp_c, prices_cents_per_kwh, outdoor_forecast_c, state, on,
                          steps_in_state, day, air_temp_c)
        params, model = self.params, self.params.model
        outdoor = float(outdoor_temp_c)
        air = outdoor if air_temp_c is None else float(air_temp_c)
        tracked = self.tracker is not None and state is None
        restarted = False
        if tracked:
            estimate, restarted = self.tracker.observe(day, int(step), float(indoor_temp_c))
            x = estimate.copy()
            indoor_temp_c = model.indoor_one(x)  # the filtered air temperature, as the closed loop's inputs
        if self.rule is not None and self.rule.needs_status and (on is None or steps_in_state is None):
            raise DataError("the comfort guard of an on/off unit needs its state: give on and steps_in_state "
                            "(or load the runtime with safety=False)")
        steps = 0 if steps_in_state is None else int(steps_in_state)
        request, info = self.step(step, outdoor, float(indoor_temp_c), x, on, steps, air)
        info = info or {}
        row = self.rows.last
        far = self.out_of_range(row) if "ood_steps" in info else ()
        network = self.network_kw if self.network_kw is not None else self.network.decide(row)
        heat_per_kw, _, pmax = params.equipment.limits_one(model, air)
        eer, cmax = cooling_one(params, air)  # a negative power cools, where the unit can
        power = min(max(request, -cmax), pmax)
        # the zone model's input: heat / efficiency
        ideal_power = power * (heat_per_kw if power >= 0.0 else eer) / model.efficiency
        setpoint = model.indoor_one(model.step_one(x, outdoor, ideal_power))
        if tracked:
            self.tracker.decided(outdoor, ideal_power)
        acted = bool(info.get("safety_acted", False) or info.get("guard_acted", False))
        return RuntimeDecision(power_kw=float(power), network_power_kw=network, setpoint_c=float(setpoint),
                               max_power_kw=float(pmax), safety_acted=acted,
                               ood_fallback=bool(info.get("ood_fallback", 0.0)), out_of_range=far,
                               full_power_rule=bool(info.get("full_power_rule", 0.0)),
                               price_regime=self.day_outside,
                               estimated_state=tuple(float(v) for v in x) if tracked else None,
                               estimate_restarted=restarted)

    def _checked(self, step, outdoor_temp_c, indoor_temp_c, prices, forecast, state, on, steps_in_state,
                 day: str | None = None, air_temp_c=None) -> np.ndarray:
        """Check one call's measurements, begin its day where the prices (or forecast) changed; the state."""
        if self.params is None:
            raise ModelMismatchError("the policy records no parameters; give the building's parameters "
                                     "(Runtime(network, params)) to run it")
        measured = [("outdoor_temp_c", outdoor_temp_c), ("indoor_temp_c", indoor_temp_c)]
        if air_temp_c is not None:
            measured.append(("air_temp_c", air_temp_c))
        for name, value in measured:
            if not isinstance(value, (int, float, np.floating, np.integer)) or not math.isfinite(value):
                raise DataError(f"{name}={value!r}; allowed: a finite number [°C]")
        steps = self.steps_per_day
        prices = _day_series("prices_cents_per_kwh", prices, steps)
        if not (isinstance(step, (int, np.integer)) and 0 <= step < steps):
            raise DataError(f"step={step!r}; allowed: an integer 0..{steps - 1}")
        if self.rows.needs_forecast:
            if forecast is None:
                raise DataError("this policy uses the day's outdoor forecast: give outdoor_forecast_c")
            forecast = _day_series("outdoor_forecast_c", forecast, steps)
        else:
            forecast = None
        if self.feature_set == "on-off" and (on is None or steps_in_state is None):
            raise DataError("this policy drives an on/off unit: give on and steps_in_state")
        date = None
        if self.params.comfort.scheduled:
            date = _schedule_date(day)
        key = prices.tobytes() + (b"" if forecast is None else forecast.tobytes()) + str(date).encode()
        if key != self._day_key:
            self.begin_day(prices, outdoor_forecast_c=forecast, date=date)
            self._day_key = key
        model = self.params.model
        if state is None:
            return model.uniform_state(float(indoor_temp_c))
        x = np.asarray(state, dtype=float)
        if x.shape != (model.n_states,) or not np.isfinite(x).all():
            raise DataError(f"state must be {model.n_states} finite temperatures ({', '.join(model.state_names)})")
        return x

    def describe(self) -> dict[str, Any]:
        """What a building system shows about the model: version, inputs, building, training."""
        meta = self.file.metadata if self.file is not None else {}
        return {"version": self.version, "hvacil_version": meta.get("hvacil_version", __version__),
                "sha256": None if self.file is None else self.file.sha256,
                "feature_set": self.feature_set, "feature_names": list(self.feature_names),
                "params": self.params.to_dict(), "trained_ranges": meta.get("input_range"),
                "price_regime": None if self.regime is None else self.regime.to_dict(),
                "runtime_hvacil_version": __version__}


def _schedule_date(day: str | None) -> dt.date:
    """The date of ``day`` (ISO), which a comfort schedule needs to know the band of each step."""
    if day is None:
        raise DataError("the comfort band follows a schedule (comfort.periods): give day, the ISO date of the step "
                        "(e.g. '2017-01-05'), for its band")
    try:
        return dt.date.fromisoformat(str(day))
    except ValueError:
        raise DataError(f"day={day!r}; allowed: an ISO date such as '2017-01-05'") from None


def _day_series(name: str, values: Sequence[float], steps: int) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be {steps} numbers") from None
    if array.shape != (steps,):
        raise DataError(f"{name} must hold the day's {steps} values (one per step), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise DataError(f"{name} holds NaN or infinite values")
    return array
