"""Comfort rules of one building: the power that reaches the comfort band next step, and the rules built on it.

The greedy rule, the Tmin-out-of-reach test, the ideal heater's comfort projection,
the on/off unit's comfort guard and their vectorised forms for many zones live here,
once; the runtime, the controllers, the labelling and the fleet call them.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .equipment import OnOffStatus, fixed_cooling
from .errors import ConfigError
from .model import ZoneModel
from .params import Parameters

#: Corrections up to 1 W are counted as not acting: they only undo the network's round-off.
ACT_TOLERANCE_KW = 1e-3


def band_next(params: Parameters, band=None) -> tuple[float, float]:
    """The comfort band at the end of the step [°C]: ``band`` (its lower and upper bound, or sequences of the
    bounds of the coming steps, the first of which is the next), or the parameters' one band. Where the band
    follows a schedule the caller must give it (:meth:`hvacil.params.ComfortBand.bounds`)."""
    if band is None:
        if params.comfort.scheduled:
            raise ConfigError("the comfort band follows a schedule (comfort.periods): a comfort rule needs the band "
                              "in force at the end of the step")
        return params.comfort.lower_c, params.comfort.upper_c
    lower, upper = band
    return float(np.ravel(lower)[0]), float(np.ravel(upper)[0])


def rule_band(params: Parameters, date, steps: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """The comfort band at the end of every step of the day from 00:00 and of the next day (or of as many
    steps past its end as the comfort guard looks ahead, if more), two arrays: index ``k`` is the band at the end
    of step ``k`` [°C]; None where the band does not follow a schedule (the rules then take the parameters' one
    band)."""
    comfort = params.comfort
    if not comfort.scheduled:
        return None
    step_h = params.horizon.step_h
    steps = params.horizon.steps if steps is None else steps
    ahead = max(params.equipment.min_steps(step_h)[1], steps)  # the guard's look ahead, and a day for the inputs
    lower, upper = comfort.bounds(date, steps + ahead, step_h)
    return lower[1:], upper[1:]


def step_bounds(params: Parameters, dates, steps: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Tmin and Tmax at the end of each step of each date, each of shape (days, steps) [°C], where the comfort band
    follows a schedule; None otherwise (the rules take the parameters' one band)."""
    if not params.comfort.scheduled:
        return None
    lower, upper = params.comfort.day_bounds(list(dates), steps, params.horizon.step_h)
    return lower[:, 1:], upper[:, 1:]


def band_rows(bounds: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """:func:`step_bounds`'s (Tmin, Tmax) flattened to one value per row of (day, step) (``lower_c``, ``upper_c`` of
    :func:`need_power_kw`); (None, None) where the band does not follow a schedule."""
    return (None, None) if bounds is None else (bounds[0].ravel(), bounds[1].ravel())


def band_of_step(band: tuple[np.ndarray, np.ndarray] | None, step: int):
    """The bounds from the end of ``step`` on, out of :func:`rule_band`'s arrays (views; None for None): the rules
    read the first, the on/off guard as many as its minimum off time."""
    if band is None:
        return None
    return band[0][step:], band[1][step:]


def comfort_projection(params: Parameters, state: np.ndarray, outdoor_temp_c: float, power_kw: float,
                       band=None, air_temp_c: float | None = None) -> float:
    """A modulating unit's power moved so that next step's model temperature stays in the comfort band (``band``:
    see :func:`band_next`): the ideal heater (or cooler), or a heat pump at its COP (EER) and limits.

    The band after one step is reachable within [-Cmax, Pmax] when the power needed for
    Tmin is at most Pmax and the power that would reach Tmax is at least 0; the power
    is moved into that interval, or to its closest feasible end. ``air_temp_c``: the outdoor air temperature the
    unit's limits follow where ``outdoor_temp_c`` is a sol-air temperature (default: ``outdoor_temp_c``).
    """
    model = params.model
    lower, upper = band_next(params, band)
    air = _unit_temp(outdoor_temp_c, air_temp_c)
    heat_per_kw, _, pmax = params.equipment.limits_one(model, air)
    eer, cmax = cooling_one(params, air)
    scale = model.efficiency / heat_per_kw  # zone-model input -> electric power when heating (1 for the ideal heater)
    need = _electric(model.power_to_reach_one(lower, state, outdoor_temp_c) * scale, heat_per_kw, eer)
    most = _electric(model.power_to_reach_one(upper, state, outdoor_temp_c) * scale, heat_per_kw, eer)
    lo = min(max(need, -cmax), pmax)
    hi = min(max(most, -cmax), pmax)
    return min(max(power_kw, lo), max(lo, hi))


def _unit_temp(outdoor_temp_c, air_temp_c):
    """The temperature the unit's limits follow: the outdoor air's where given (``outdoor_temp_c`` is then a sol-air
    temperature), else ``outdoor_temp_c``."""
    return outdoor_temp_c if air_temp_c is None else air_temp_c


def cooling_one(params: Parameters, outdoor_temp_c: float) -> tuple[float, float]:
    """Heat removed per kW and the largest cooling power [kW] at one outdoor temperature (0 if it cannot cool)."""
    if not params.equipment.cools:
        return 1.0, 0.0
    eer, cmax = params.equipment.cooling_limits(params.model, outdoor_temp_c)
    return float(eer), float(cmax)


def _electric(model_power: float, efficiency: float, eer: float) -> float:
    """An ideal unit's signed electric power of a zone-model input (heat / efficiency): heating at the zone's
    efficiency, cooling (negative) at ``eer``."""
    return model_power if model_power >= 0.0 else model_power * efficiency / eer


class ComfortProjection:
    """A modulating unit's comfort rule (:func:`comfort_projection`) with its telemetry.

    Only temperatures the objective counts are guarded: in the paper's convention the
    temperature after the day is not, so the last step is left alone (guarding it would
    buy heating every day that nothing values).
    """

    needs_status = False
    label = "safety"

    def __init__(self, params: Parameters) -> None:
        self.params = params

    def decide(self, state, outdoor_temp_c: float, power_kw: float, status=None, counted: bool = True,
               band=None, price_cents_per_kwh: float | None = None, air_temp_c: float | None = None
               ) -> tuple[float, dict]:
        """The projected power [kW] and its telemetry: ``safety_change_kw`` (from the request) and
        ``safety_acted`` (moved by more than :data:`ACT_TOLERANCE_KW`). ``band``: the comfort band of the coming
        steps (:func:`band_next`). The projection keeps the band whatever the price."""
        if not counted:
            return power_kw, {"safety_change_kw": 0.0, "safety_acted": False}
        safe = comfort_projection(self.params, state, outdoor_temp_c, power_kw, band, air_temp_c)
        change = abs(safe - power_kw)
        return safe, {"safety_change_kw": change, "safety_acted": change > ACT_TOLERANCE_KW}


class OnOffComfortGuard:
    """An on/off unit's command by the plant's rule, then moved so that the zone does not cool below Tmin
    where it could have been prevented.

    The plant's rule (the equipment's ``command``, :func:`hvacil.equipment.enforce_on_off`) decides first. Then, with
    the outdoor temperature held at its measurement and the zone model: a running unit
    gets at least the power that reaches Tmin next step (within Pmax); a unit left off
    although it may run is started (or kept running), at that power but at least its
    least power, when the zone would fall below Tmin without heat before it could next
    start: within its minimum off time if it is switching off now, next step if it is
    already off. The guard never pushes the zone above Tmax: where running even at that
    power would take the next step above Tmax, the unit is left off (a zone that cannot
    store enough heat to rest through its minimum off time would otherwise be heated
    without end). A unit that must stay off (within its minimum off time) stays off.

    Given the step's price, the guard forces heat only where the comfort it buys is worth
    it (:meth:`worth_heating`): alpha x COP x the next step's indoor rise per kW of heat
    [cents/kWh] at least the price; where heat is dearer (a time-of-use peak), the
    plant's command stands and the objective's own trade of cost against discomfort
    decides, as the optimum does (measured on the on/off unit with the evening peak: the
    guard without it bought 36 kWh in the peak, where the optimum buys none).

    Built once per building: the indoor temperature 1..min-off steps ahead with the
    unit off is a fixed linear function of the state and the outdoor temperature, kept
    as Python floats, so a decision costs a few microseconds.
    """

    needs_status = True
    label = "comfort guard"

    def __init__(self, params: Parameters) -> None:
        self.params = params
        equipment, model = params.equipment, params.model
        self.min_on, self.min_off = equipment.min_steps(params.horizon.step_h)
        # Indoor temperature k steps ahead, unit off: (C A^k) x + (C sum_{j<k} A^j e) T_out, for k = 1..min_off.
        rows, gains = [], []
        a_k, gain = np.eye(model.n_states), np.zeros(model.n_states)
        for _ in range(max(self.min_off, 1)):
            gain = model.a @ gain + model.e[:, 0]
            a_k = model.a @ a_k
            rows.append((model.c @ a_k).tolist())
            gains.append(float(model.c @ gain))
        self._coast = list(zip(rows, gains))
        self._heat_gain = float(model.c @ model.b_power) / model.efficiency  # next-step indoor rise per kW of heat

    def __call__(self, state, outdoor_temp_c: float, power_kw: float, status: OnOffStatus, band=None,
                 price_cents_per_kwh: float | None = None, air_temp_c: float | None = None) -> float:
        """The command [kW] for one state (n,), the measured outdoor temperature [°C], the requested power [kW]
        (and the step's price [cents/kWh], see :meth:`worth_heating`; the outdoor air temperature, where the
        first is a sol-air temperature)."""
        return self.apply(state, outdoor_temp_c, power_kw, status, band, price_cents_per_kwh, air_temp_c)[1]

    def worth_heating(self, outdoor_temp_c: float, heat_per_kw: float, price_cents_per_kwh: float | None) -> bool:
        """Whether a kWh of electricity at this price buys comfort worth it: alpha [cents/(K·h)] x COP x the next
        step's indoor rise per kW of heat [K] >= the price [cents/kWh] (always without a price)."""
        if price_cents_per_kwh is None:
            return True
        return self.params.alpha_cents_per_kh * heat_per_kw * self._heat_gain >= price_cents_per_kwh

    def decide(self, state, outdoor_temp_c: float, power_kw: float, status: OnOffStatus, counted: bool = True,
               band=None, price_cents_per_kwh: float | None = None, air_temp_c: float | None = None
               ) -> tuple[float, dict]:
        """The guarded command [kW] and its telemetry: ``feasibility_change_kw`` (from the request),
        ``guard_change_kw`` (from the plant's own command) and ``guard_acted``. A step the objective does not
        count (the paper convention's last) gets the plant's rule alone. ``band``: the bounds of the coming steps
        (the guard looks as many ahead as the unit's minimum off time; see :func:`band_next`)."""
        if counted:
            command, guarded = self.apply(state, outdoor_temp_c, power_kw, status, band, price_cents_per_kwh,
                                          air_temp_c)
        else:
            _, pmin, pmax = self.params.equipment.limits_one(self.params.model,
                                                             _unit_temp(outdoor_temp_c, air_temp_c))
            command, _ = self.params.equipment.command(power_kw, status, pmin, pmax, self.min_on, self.min_off)
            guarded = command
        change = abs(guarded - command)
        return guarded, {"feasibility_change_kw": abs(guarded - power_kw), "guard_change_kw": change,
                         "guard_acted": change > ACT_TOLERANCE_KW}

    def apply(self, state, outdoor_temp_c: float, power_kw: float, status: OnOffStatus, band=None,
              price_cents_per_kwh: float | None = None, air_temp_c: float | None = None) -> tuple[float, float]:
        """The plant's own command and the guarded one [kW] (the first tells whether the guard acted)."""
        params = self.params
        model = params.model
        heat_per_kw, pmin, pmax = params.equipment.limits_one(model,
                                                              _unit_temp(outdoor_temp_c, air_temp_c))
        command, _ = params.equipment.command(power_kw, status, pmin, pmax, self.min_on, self.min_off)
        if not status.on and status.steps_in_state < self.min_off:
            return command, 0.0  # resting: the plant has refused a start
        if not self.worth_heating(outdoor_temp_c, heat_per_kw, price_cents_per_kwh):
            return command, command  # heat dearer than the comfort it buys: the plant's command stands
        lower_next, upper_next = band_next(params, band)
        need = _electric_power_to_tmin(params, state, outdoor_temp_c, heat_per_kw, lower_next)
        if command > 0.0:
            return command, min(max(command, need), pmax)
        x = np.asarray(state, dtype=float).tolist()
        for j, (row, gain) in enumerate(self._coast[:self.min_off if status.on else 1]):
            lower = lower_next if band is None else float(band[0][min(j, len(band[0]) - 1)])
            if sum(r * v for r, v in zip(row, x)) + gain * outdoor_temp_c < lower:
                run = min(max(pmin, need), pmax)
                # The next step at that power: Tmin plus what it adds above the need (heat per kW at the COP).
                warm = lower_next + (run - need) * heat_per_kw * self._heat_gain
                return command, (run if warm <= upper_next else 0.0)
        return command, 0.0


def greedy_power(params: Parameters, state: np.ndarray, outdoor_temp_c: float, lower_c: float | None = None,
                 upper_c: float | None = None, air_temp_c: float | None = None) -> float:
    """The one-step greedy rule's power: the least that reaches Tmin next step, within [0, Pmax(T_out)] [kW]
    (or, for a unit that can cool, the least cooling that reaches Tmax: see :func:`greedy_power_and_max`).

    ``lower_c``, ``upper_c``: Tmin and Tmax at the end of the step [°C] (needed where the band follows a schedule; by
    default the parameters' one band); ``air_temp_c``: the outdoor air temperature the unit's limits follow, where
    ``outdoor_temp_c`` is a sol-air temperature."""
    return greedy_power_and_max(params, state, outdoor_temp_c, lower_c, upper_c, air_temp_c)[0]


def greedy_power_and_max(params: Parameters, state: np.ndarray, outdoor_temp_c: float,
                         lower_c: float | None = None, upper_c: float | None = None,
                         air_temp_c: float | None = None) -> tuple[float, float]:
    """:func:`greedy_power` and Pmax at this outdoor temperature [kW], from one look at the equipment's limits.

    A unit that can cool cools (a negative power) when the zone would end the step above Tmax without it: the least
    cooling that reaches Tmax, within its largest cooling power."""
    need, pmax = need_power_and_max(params, state, outdoor_temp_c, lower_c, upper_c, air_temp_c)
    if need >= 0.0:
        return (pmax if need > pmax else need), pmax
    cmax = cooling_one(params, _unit_temp(outdoor_temp_c, air_temp_c))[1]
    return max(need, -cmax), pmax  # 0 for a unit that cannot cool


def need_power_and_max(params: Parameters, state: np.ndarray, outdoor_temp_c: float,
                       lower_c: float | None = None, upper_c: float | None = None,
                       air_temp_c: float | None = None) -> tuple[float, float]:
    """The electric power that brings one state's indoor temperature to Tmin next step, unclipped, and Pmax [kW].

    For a unit that can cool, where no heat is needed: the cooling (negative) that brings it to Tmax, or 0 where
    the zone stays inside the band without either (see :func:`need_power_kw`). ``air_temp_c``: the outdoor air
    temperature the unit's limits follow, where ``outdoor_temp_c`` is a sol-air temperature."""
    air = _unit_temp(outdoor_temp_c, air_temp_c)
    heat_per_kw, _, pmax = params.equipment.limits_one(params.model, air)
    lower = band_next(params)[0] if lower_c is None else lower_c
    need = _electric_power_to_tmin(params, state, outdoor_temp_c, heat_per_kw, lower)
    if need < 0.0 and params.equipment.cools:
        model = params.model
        upper = band_next(params)[1] if upper_c is None else upper_c
        eer = cooling_one(params, air)[0]
        need = min(_electric(model.power_to_reach_one(upper, state, outdoor_temp_c), model.efficiency, eer), 0.0)
    return need, pmax


def _electric_power_to_tmin(params: Parameters, state, outdoor_temp_c: float, heat_per_kw: float,
                            lower_c: float) -> float:
    """The zone model's power to Tmin next step as electric power at ``heat_per_kw`` (COP) [kW], unclipped."""
    model = params.model
    return model.power_to_reach_one(lower_c, state, outdoor_temp_c) * model.efficiency / heat_per_kw


def tmin_out_of_reach(need_kw: float, pmax_kw: float) -> bool:
    """Whether even Pmax leaves the zone below Tmin at the end of the step (``need_power_and_max``'s two values).

    There a guarded ``physics`` policy runs Pmax whatever its network says. Such states are
    rare in training in continuous operation (the first hours of a cold start: 3 rows of
    19,584 in heavy-0.95 + time-of-use's augmented days) and the optimum ran Pmax in every one of them in
    every labelled set measured (51 of 51 rows of the paper's augmented days), spikes and
    negative prices included; a network left alone there let a cold-started heavy house
    fall to 3 °C.
    """
    return need_kw >= pmax_kw


def need_power_kw(params: Parameters, states: np.ndarray, outdoor_temp_c: np.ndarray, lower_c=None,
                  upper_c=None, air_temp_c=None) -> np.ndarray:
    """The ``need_power_kw`` input of many states (rows, n) under outdoor temperatures (rows,) [kW].

    The electric power that brings the indoor temperature to Tmin at the end of the
    step by the zone model, at the equipment's COP; unclipped (negative when the zone
    stays warm enough without heat). The greedy rule runs it within [0, Pmax]. For a
    unit that can cool it is the greedy rule's signed need: where no heat is needed, the
    cooling power (negative, at its EER) that brings the zone to Tmax, or 0 where the
    zone stays inside the band.
    ``lower_c``, ``upper_c``: Tmin and Tmax at the end of each row's step (rows,) [°C],
    needed where the band follows a schedule (Tmax where the unit cools).
    ``air_temp_c``: the outdoor air temperatures (rows,) the unit's COP and EER follow, where ``outdoor_temp_c`` is
    a sol-air temperature (default: ``outdoor_temp_c``).
    """
    model = params.model
    outdoor = np.asarray(outdoor_temp_c, dtype=float)
    air = np.asarray(_unit_temp(outdoor, air_temp_c), dtype=float)
    states = np.asarray(states, dtype=float)
    lower = band_next(params)[0] if lower_c is None else np.asarray(lower_c, dtype=float)
    ideal = model.power_to_reach(lower, states, outdoor)
    need = ideal * model.efficiency / params.equipment.limits(model, air).heat_per_kw
    if params.equipment.cools:  # no heat needed: the cooling to Tmax, or 0 inside the band
        eer = params.equipment.cooling_limits(model, air)[0]
        upper = band_next(params)[1] if upper_c is None else np.asarray(upper_c, dtype=float)
        cool = np.minimum(model.power_to_reach(upper, states, outdoor) * model.efficiency / eer, 0.0)
        need = np.where(need < 0.0, cool, need)
    return need


def greedy_power_kw(params: Parameters, states: np.ndarray, outdoor_temp_c: np.ndarray, lower_c=None, upper_c=None,
                    air_temp_c=None) -> tuple[np.ndarray, np.ndarray]:
    """The greedy rule's power (within [0, Pmax]) and Pmax of many states (rows, n) [kW] (:func:`need_power_kw`)."""
    pmax = params.equipment.limits(params.model, _unit_temp(outdoor_temp_c, air_temp_c)).max_power_kw
    return np.clip(need_power_kw(params, states, outdoor_temp_c, lower_c, upper_c, air_temp_c), 0.0, pmax), pmax


class PowerToTmin:
    """The electric power that brings each of N zones (ideal units) to Tmin at the end of the step, unclipped:
    ``(Tmin - C A x - C E T_out) / (C B_p)`` per zone, the greedy rule's power before [0, Pmax]; for a zone whose
    unit cools (``buildings`` with ``cooling_max_power_kw``), where no heat is needed, the cooling (negative, at its
    EER) that brings it to Tmax, or 0 inside the band: :func:`need_power_kw` of N zones at once.
    """

    def __init__(self, models: Sequence[ZoneModel], lower_c: float | Sequence[float],
                 buildings: Sequence[Parameters] | None = None) -> None:
        self.ca = np.stack([m.c @ m.a for m in models])
        self.ce = np.array([float(m.c @ m.e[:, 0]) for m in models])
        self.cb = np.array([float(m.c @ m.b_power) for m in models])
        self.lower = np.broadcast_to(np.asarray(lower_c, dtype=float), self.cb.shape)
        self.pmax = np.array([m.max_power_kw for m in models])
        self.upper = self.cmax = self.scale = None
        if buildings is not None and any(b.equipment.cools for b in buildings):
            cooling = np.array([fixed_cooling(b.equipment, b.model) for b in buildings])
            self.upper = np.array([b.comfort.upper_c for b in buildings], dtype=float)
            self.cmax, self.scale = cooling[:, 0], cooling[:, 1]

    def take(self, index: np.ndarray) -> "PowerToTmin":
        """The same for the zones ``index`` names (one per batch row)."""
        out = object.__new__(PowerToTmin)
        out.ca, out.ce, out.cb, out.lower = self.ca[index], self.ce[index], self.cb[index], self.lower[index]
        out.pmax = self.pmax[index]
        out.upper = out.cmax = out.scale = None
        if self.cmax is not None:
            out.upper, out.cmax, out.scale = self.upper[index], self.cmax[index], self.scale[index]
        return out

    def __call__(self, state: np.ndarray, outdoor_temp_c: np.ndarray) -> np.ndarray:
        free = np.einsum("bn,bn->b", self.ca, state) + self.ce * outdoor_temp_c
        need = (self.lower - free) / self.cb
        if self.cmax is None:
            return need
        cool = np.minimum((self.upper - free) / self.cb / self.scale, 0.0)
        return np.where((need < 0.0) & (self.cmax > 0.0), cool, need)

    def greedy_power_kw(self, state: np.ndarray, outdoor_temp_c: np.ndarray) -> np.ndarray:
        """The greedy rule of each zone: its power to Tmin within [0, Pmax] (or its cooling to Tmax, down to -Cmax)
        [kW]."""
        return np.clip(self(state, outdoor_temp_c), 0.0 if self.cmax is None else -self.cmax, self.pmax)


COMFORT_RULES = {"projection": ComfortProjection, "guard": OnOffComfortGuard}


def comfort_rule(params: Parameters) -> ComfortProjection | OnOffComfortGuard | None:
    """The comfort rule the building's equipment takes (its ``comfort_rule``), or None if it has none."""
    kind = params.equipment.comfort_rule
    return None if kind is None else COMFORT_RULES[kind](params)
