"""The plant: what one step does to a building, for every equipment kind.

The closed-loop simulator, the gym environment and the batched fleet simulator all
step a building through this module: the equipment's limits at the step's outdoor
temperature, its command rule (a modulating unit's power held within [0, Pmax]; an
on/off unit's minimum run and rest times and modulation range), the heat it
delivers at its COP and the zone model's next state.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .equipment import advance_on_off, cooling_command, fixed_cooling
from .errors import ConfigError
from .params import Parameters


class Plant:
    """One building's plant over consecutive steps: call :meth:`begin_day`, then :meth:`step` per step.

    Attributes
    ----------
    status : OnOffStatus or None
        The unit's switching state (an on/off unit), moved by every step; None for a
        modulating unit.
    started : bool
        Whether the last step started the unit.
    heat_kw : float
        Heat delivered in the last step [kW].
    """

    __slots__ = ("params", "model", "equipment", "status", "started", "heat_kw", "reports_heat", "_min_on",
                 "_min_off", "_command", "_step", "_efficiency", "_scale", "_pmin", "_pmax", "_cools", "_cool_scale",
                 "_cmax")

    def __init__(self, params: Parameters) -> None:
        self.params = params
        self.model = params.model
        self.equipment = params.equipment
        self.reports_heat = bool(self.equipment.reports_heat)
        self._min_on, self._min_off = self.equipment.min_steps(params.horizon.step_h)
        self._command = self.equipment.command
        self._step = self.model.step_one
        self._efficiency = self.model.efficiency
        self.status = self.equipment.new_status()
        self.started = False
        self.heat_kw = 0.0
        self._cools = bool(self.equipment.cools)

    def new_episode(self) -> None:
        """An independent episode: the unit off and free to start."""
        self.status = self.equipment.new_status()

    @property
    def on(self) -> bool | None:
        """Whether the unit ran in the previous step (None for a modulating unit)."""
        return None if self.status is None else self.status.on

    @property
    def steps_in_state(self) -> int:
        """Steps the unit has been on (or off) since it last switched (0 for a modulating unit)."""
        return 0 if self.status is None else self.status.steps_in_state

    def copy_status(self):
        """A copy of the switching state (what a controller's context carries), or None."""
        return None if self.status is None else type(self.status)(self.status.on, self.status.steps_in_state)

    def begin_day(self, outdoor_temp_c: np.ndarray) -> None:
        """The equipment's limits for each step of the day's outdoor temperatures [°C]."""
        limits = self.equipment.limits(self.model, outdoor_temp_c)
        self._scale = (limits.heat_per_kw / self.model.efficiency).tolist()  # power -> the zone model's input
        self._pmax, self._pmin = limits.max_power_kw.tolist(), limits.min_power_kw.tolist()
        if self._cools:
            eer, cmax = self.equipment.cooling_limits(self.model, outdoor_temp_c)
            self._cool_scale, self._cmax = (eer / self.model.efficiency).tolist(), cmax.tolist()

    def step(self, state: np.ndarray, k: int, outdoor_temp_c: float, power_kw: float
             ) -> tuple[np.ndarray, float, bool]:
        """Run the requested ``power_kw`` in step ``k``: the next state, the power applied [kW], and whether the
        plant had to change the request. A negative power cools, where the unit can (held at its largest cooling
        power); a unit that cannot cool runs 0 instead."""
        if power_kw < 0.0 and self._cools:
            power, changed = cooling_command(power_kw, self._cmax[k])
            scaled = power * self._cool_scale[k]
            self.heat_kw = scaled * self._efficiency
            return self._step(state, outdoor_temp_c, scaled), power, changed
        status = self.status
        power, changed = self._command(power_kw, status, self._pmin[k], self._pmax[k], self._min_on, self._min_off)
        if status is not None:
            self.started = advance_on_off(status, power > 0.0)
        scaled = power * self._scale[k]
        self.heat_kw = scaled * self._efficiency
        return self._step(state, outdoor_temp_c, scaled), power, changed


class FleetPlant:
    """The plant of many buildings stepped in lockstep (the batched loops): modulating ideal units of fixed Pmax,
    heaters or, with ``cooling_max_power_kw``, coolers too (a negative power removes EER x ``|power|``).

    Raises :class:`ConfigError` naming the first building whose equipment has limits
    that depend on the outdoor temperature or a switching state.
    """

    def __init__(self, buildings: Sequence[Parameters], who: str) -> None:
        for i, b in enumerate(buildings):
            if b.equipment.reports_heat or b.equipment.new_status() is not None:
                raise ConfigError(f"{who}: building {i} has equipment {b.equipment.kind!r}; the batched loop models "
                                  "the ideal heater only (use simulate_controller for heat pumps)")
            if b.comfort.scheduled:
                raise ConfigError(f"{who}: building {i} has a comfort schedule (comfort.periods); the batched loop "
                                  "takes one band per building (use simulate_controller)")
        models = [b.model for b in buildings]
        self.a = np.stack([m.a for m in models])
        self.e0 = np.stack([m.e[:, 0] for m in models])
        self.bp = np.stack([m.b_power for m in models])
        #: Pmax of each building [kW].
        self.max_power_kw = np.array([m.max_power_kw for m in models])
        cooling = np.array([fixed_cooling(b.equipment, b.model) for b in buildings])
        #: The largest cooling power of each building [kW] (0 for a heater).
        self.cooling_max_kw = cooling[:, 0]
        #: Heat removed per kW of cooling over the zone's efficiency: cooling's zone-model input per kW [-].
        self.cooling_scale = cooling[:, 1]

    def batch(self, building: np.ndarray) -> "_Batch":
        """The plant of a batch whose rows are the buildings ``building`` names (an index per row)."""
        cools = bool(self.cooling_max_kw[building].any())
        return _Batch(self.a[building], self.e0[building], self.bp[building], self.max_power_kw[building],
                      (self.cooling_max_kw[building], self.cooling_scale[building]) if cools else None)


class _Batch:
    __slots__ = ("a", "e0", "bp", "pmax", "same_a", "a_t", "drive", "cooling", "_input")

    def __init__(self, a, e0, bp, pmax, cooling=None) -> None:
        self.a, self.e0, self.bp, self.pmax = a, e0, bp, pmax
        self.same_a = bool((a == a[:1]).all())  # one building type: a plain matrix product
        self.a_t = np.ascontiguousarray(a[0].T)
        self.cooling = cooling  # (Cmax, cooling scale) per row, or None where no row cools
        self._input = np.empty_like(pmax)

    def begin(self, outdoor_temp_c: np.ndarray) -> None:
        """The outdoor temperatures of every row and step (rows, steps) [°C]: E d of every step, at once."""
        self.drive = outdoor_temp_c[:, :, None] * self.e0[:, None, :]

    def step(self, state: np.ndarray, k: int, power_kw: np.ndarray, next_state: np.ndarray,
             applied_kw: np.ndarray) -> np.ndarray:
        """Step ``k``: the requested powers held within [0, Pmax] (or [-Cmax, Pmax] where the row cools) into
        ``applied_kw``, the next states into ``next_state`` (returned)."""
        if self.cooling is None:
            p = np.minimum(np.maximum(power_kw, 0.0, out=applied_kw), self.pmax, out=applied_kw)  # np.clip costs more
            u = p
        else:
            cmax, scale = self.cooling
            p = np.minimum(np.maximum(power_kw, -cmax, out=applied_kw), self.pmax, out=applied_kw)
            u = np.multiply(p, np.where(p < 0.0, scale, 1.0), out=self._input)  # cooling removes EER x |p|
        if self.same_a:
            np.matmul(state, self.a_t, out=next_state)
        else:
            next_state[:] = np.einsum("bij,bj->bi", self.a, state)
        next_state += self.drive[:, k]
        next_state += self.bp * u[:, None]
        return next_state
