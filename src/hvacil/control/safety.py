"""A safety layer for any controller: keep the next step's model temperature in the comfort band."""

from __future__ import annotations

from typing import Any, Mapping

from ..params import Parameters
from .base import Controller, ControllerWrapper, Observation
from .rules import observed_state


class SafetyLayer(ControllerWrapper):
    """Projects a controller's power so that the next step's model temperature stays in the comfort band.

    The band after one step is reachable within [0, Pmax] when the power needed for
    Tmin is at most Pmax and the power that would reach Tmax is at least 0. Then the
    power is moved into that interval; otherwise into the closest feasible end.
    Only temperatures the objective counts are guarded: in the paper's convention
    the temperature after the day is not, so the last step is left alone (guarding
    it would buy heating every day that nothing values).

    Every decision's info holds ``safety_change_kw`` (how far it moved the power)
    and ``safety_acted`` (moved by more than ``ACT_TOLERANCE_KW``).
    """

    #: Corrections up to 1 W are counted as not acting: they only undo the network's round-off.
    ACT_TOLERANCE_KW = 1e-3

    def __init__(self, inner: Controller, params: Parameters, name: str | None = None) -> None:
        super().__init__(inner, name or f"{inner.name} + safety")
        self.params = params
        self.model = params.model

    def act(self, observation: Observation, power_kw: float, info: Mapping[str, Any]
            ) -> tuple[float, Mapping[str, Any]]:
        horizon = self.params.horizon
        if not horizon.penalises_terminal and observation.step == horizon.steps - 1:
            return power_kw, {**info, "safety_change_kw": 0.0, "safety_acted": False}
        model, comfort = self.model, self.params.comfort
        state = observed_state(model, observation)
        need = model.power_to_reach_one(comfort.lower_c, state, observation.outdoor_temp_c)
        most = model.power_to_reach_one(comfort.upper_c, state, observation.outdoor_temp_c)
        lo = min(max(need, 0.0), model.max_power_kw)
        hi = min(max(most, 0.0), model.max_power_kw)
        safe = min(max(power_kw, lo), max(lo, hi))
        change = abs(safe - power_kw)
        return safe, {**info, "safety_change_kw": change, "safety_acted": change > self.ACT_TOLERANCE_KW}
