import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hvacil.controllers import DayContext, Observation
from hvacil.params import PAPER, Horizon
from hvacil.rules import GreedyController, HysteresisThermostat, SafetyLayer, compute_power_to_reach
from hvacil.thermal import step_indoor_temp

CONTEXT = DayContext(date=None, price_cents_per_kwh=np.ones(24), initial_indoor_temp_c=0.0)


def test_greedy_lands_on_the_lower_bound():
    greedy = GreedyController(PAPER)
    power = greedy.decide(Observation(hour=3, indoor_temp_c=17.0, outdoor_temp_c=-4.0, price_cents_per_kwh=2.0))
    assert step_indoor_temp(17.0, -4.0, power, PAPER.zone) == pytest.approx(19.0)
    assert greedy.decide(Observation(hour=3, indoor_temp_c=23.0, outdoor_temp_c=20.0, price_cents_per_kwh=2.0)) == 0


def test_thermostat_runs_full_power_when_cold_and_off_when_warm():
    thermostat = HysteresisThermostat(PAPER)
    thermostat.reset(CONTEXT)
    cold = thermostat.decide(Observation(hour=0, indoor_temp_c=5.0, outdoor_temp_c=-10.0, price_cents_per_kwh=1.0))
    assert 0.0 < cold <= PAPER.zone.max_power_kw
    warm = thermostat.decide(Observation(hour=1, indoor_temp_c=22.0, outdoor_temp_c=15.0, price_cents_per_kwh=1.0))
    assert warm == 0.0


def test_thermostat_cycles_inside_its_band():
    thermostat = HysteresisThermostat(PAPER)
    thermostat.reset(CONTEXT)
    temp = 19.5
    duty = []
    for hour in range(24):
        power = thermostat.decide(Observation(hour=hour, indoor_temp_c=temp, outdoor_temp_c=-5.0,
                                              price_cents_per_kwh=1.0))
        duty.append(power / PAPER.zone.max_power_kw)
        temp = float(step_indoor_temp(temp, -5.0, power, PAPER.zone))
    # On/off at full power, averaged over each hour: partly on, and the zone stays near the band.
    assert 0.0 < np.mean(duty) < 1.0
    assert 16.0 < temp < 24.0


class Constant:
    name, forecast = "constant", None

    def __init__(self, power):
        self.power = power

    def reset(self, context):
        pass

    def decide(self, observation):
        return self.power


@settings(max_examples=300, deadline=None)
@given(st.floats(-30, 40), st.floats(-25, 30), st.floats(-5, 20), st.integers(0, 22))
def test_safety_layer_never_leaves_a_reachable_band(indoor, outdoor, requested, hour):
    safe = SafetyLayer(Constant(requested), PAPER)
    power = safe.decide(Observation(hour=hour, indoor_temp_c=indoor, outdoor_temp_c=outdoor, price_cents_per_kwh=1.0))
    assert 0.0 <= power <= PAPER.zone.max_power_kw
    need = compute_power_to_reach(19.0, indoor, outdoor, PAPER)
    most = compute_power_to_reach(24.0, indoor, outdoor, PAPER)
    after = float(step_indoor_temp(indoor, outdoor, power, PAPER.zone))
    if need <= PAPER.zone.max_power_kw and most >= 0.0:  # the band is reachable in one hour
        assert 19.0 - 1e-9 <= after <= 24.0 + 1e-9
    if 0.0 <= requested <= PAPER.zone.max_power_kw and 19.0 <= float(
            step_indoor_temp(indoor, outdoor, requested, PAPER.zone)) <= 24.0:
        assert power == requested  # a safe request is left alone


def test_safety_layer_counts_and_leaves_the_uncounted_last_hour_alone():
    safe = SafetyLayer(Constant(0.0), PAPER)
    cold = Observation(hour=5, indoor_temp_c=19.0, outdoor_temp_c=-10.0, price_cents_per_kwh=1.0)
    assert safe.decide(cold) > 0 and safe.acted == 1
    last = Observation(hour=23, indoor_temp_c=19.0, outdoor_temp_c=-10.0, price_cents_per_kwh=1.0)
    assert safe.decide(last) == 0.0 and safe.acted == 1 and safe.steps == 2
    continuous = SafetyLayer(Constant(0.0), PAPER.replace(horizon=Horizon(mode="continuous")))
    assert continuous.decide(last) > 0  # T[25] counts in continuous operation
