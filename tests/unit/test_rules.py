import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hvacil.control import (DayContext, GreedyController, HysteresisThermostat, Observation, SafetyLayer,
                            split_decision)
from hvacil.model import TwoNode
from hvacil.params import PAPER, Horizon


def step_indoor_temp(indoor, outdoor, power, zone):
    """The paper's hourly equation written out by hand, as an independent reference."""
    return zone.inertia * indoor + (1 - zone.inertia) * (outdoor + zone.efficiency / zone.conductance_kw_per_k * power)


def power_to_reach(target, indoor, outdoor, zone):
    """The paper's hourly equation solved by hand for the power that reaches ``target`` in one hour [kW]."""
    ideal = (target - zone.inertia * indoor) / (1 - zone.inertia) - outdoor
    return ideal * zone.conductance_kw_per_k / zone.efficiency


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
    power, info = safe.decide(Observation(hour=hour, indoor_temp_c=indoor, outdoor_temp_c=outdoor,
                                          price_cents_per_kwh=1.0))
    assert info["safety_change_kw"] == pytest.approx(abs(power - requested))
    assert 0.0 <= power <= PAPER.zone.max_power_kw
    need = power_to_reach(19.0, indoor, outdoor, PAPER.zone)
    most = power_to_reach(24.0, indoor, outdoor, PAPER.zone)
    after = float(step_indoor_temp(indoor, outdoor, power, PAPER.zone))
    if need <= PAPER.zone.max_power_kw and most >= 0.0:  # the band is reachable in one hour
        assert 19.0 - 1e-9 <= after <= 24.0 + 1e-9
    if 0.0 <= requested <= PAPER.zone.max_power_kw and 19.0 <= float(
            step_indoor_temp(indoor, outdoor, requested, PAPER.zone)) <= 24.0:
        assert power == requested  # a safe request is left alone


def test_safety_layer_reports_and_leaves_the_uncounted_last_hour_alone():
    safe = SafetyLayer(Constant(0.0), PAPER)
    cold = Observation(hour=5, indoor_temp_c=19.0, outdoor_temp_c=-10.0, price_cents_per_kwh=1.0)
    power, info = safe.decide(cold)
    assert power > 0 and info["safety_acted"]
    last = Observation(hour=23, indoor_temp_c=19.0, outdoor_temp_c=-10.0, price_cents_per_kwh=1.0)
    assert split_decision(safe.decide(last)) == (0.0, {"safety_change_kw": 0.0, "safety_acted": False})
    continuous = SafetyLayer(Constant(0.0), PAPER.replace(horizon=Horizon(mode="continuous")))
    assert continuous.decide(last)[0] > 0  # T[25] counts in continuous operation


def test_rules_act_on_the_full_state_of_a_two_node_house():
    params = PAPER.replace(zone=TwoNode())
    model = params.model
    state = np.array([17.0, 12.0])  # a cold mass pulls the air down: more heat than a one-node guess
    obs = Observation(hour=3, indoor_temp_c=17.0, outdoor_temp_c=-4.0, price_cents_per_kwh=2.0, state=state)
    power = GreedyController(params).decide(obs)
    assert model.indoor_temp_c(model.step(state, -4.0, power)) == pytest.approx(19.0)
    warm_mass = Observation(hour=3, indoor_temp_c=17.0, outdoor_temp_c=-4.0, price_cents_per_kwh=2.0,
                            state=np.array([17.0, 22.0]))
    assert GreedyController(params).decide(warm_mass) < power
    safe, _ = SafetyLayer(Constant(0.0), params).decide(obs)
    assert safe == pytest.approx(power)


def test_thermostat_substeps_follow_the_model():
    # One substep per hour at full power equals one model step at full power.
    thermostat = HysteresisThermostat(PAPER, substeps=1)
    thermostat.reset(CONTEXT)
    assert thermostat.decide(Observation(hour=0, indoor_temp_c=5.0, outdoor_temp_c=-10.0,
                                         price_cents_per_kwh=1.0)) == PAPER.zone.max_power_kw
    quarter = HysteresisThermostat(PAPER.replace(horizon=Horizon(step_h=0.25)), substeps=3)
    assert quarter._fine.step_h == pytest.approx(1 / 12)


def test_the_greedy_rule_is_held_within_zero_and_pmax_in_every_form():
    """DESIGN: power to reach T* next step = (T* - 0.7 T - 0.3 T_out) A / ((1 - 0.7) eta) on the paper's house."""
    import numpy as np

    from hvacil.comfort import PowerToTmin, greedy_power_and_max, greedy_power_kw
    from hvacil.params import PAPER

    per_kelvin = 0.252 / (0.3 * 2.5)
    states = np.array([[30.0], [18.9], [-40.0]])  # warm (no heat), a little (0.5 kW-ish), out of reach
    outdoor = np.array([10.0, 14.0, -30.0])
    need = (19.0 - 0.7 * states[:, 0] - 0.3 * outdoor) * per_kelvin
    expected = np.clip(need, 0.0, 15.0)
    assert need[0] < 0 and 0 < need[1] < 1 and need[2] > 15.0
    for i in range(3):
        assert greedy_power_and_max(PAPER, states[i], outdoor[i]) == (pytest.approx(expected[i]), 15.0)
    powers, pmax = greedy_power_kw(PAPER, states, outdoor)
    np.testing.assert_allclose(powers, expected) and np.testing.assert_allclose(pmax, 15.0)
    fleet = PowerToTmin([PAPER.model] * 3, 19.0)
    np.testing.assert_allclose(fleet.greedy_power_kw(states, outdoor), expected)
    taken = fleet.take(np.array([2, 2]))  # the batch's rows name their zones
    np.testing.assert_allclose(taken.greedy_power_kw(states[[2, 2]], outdoor[[2, 2]]), [15.0, 15.0])


def test_the_fleet_plant_holds_requests_within_pmax_and_refuses_what_it_cannot_model():
    import numpy as np

    from hvacil.equipment import HeatPump
    from hvacil.errors import ConfigError
    from hvacil.params import PAPER
    from hvacil.plant import FleetPlant

    plant = FleetPlant([PAPER, PAPER], "fleet")
    batch = plant.batch(np.array([0, 1]))
    batch.begin(np.zeros((2, 24)))
    applied, nxt = np.empty(2), np.empty((2, 1))
    batch.step(np.array([[19.0], [19.0]]), 0, np.array([100.0, -3.0]), nxt, applied)
    assert applied.tolist() == [15.0, 0.0]
    with pytest.raises(ConfigError, match=r"^fleet: building 1 has equipment 'heat-pump'; the batched loop models "
                                          r"the ideal heater only \(use simulate_controller for heat pumps\)$"):
        FleetPlant([PAPER, PAPER.replace(equipment=HeatPump())], "fleet")


def test_the_on_off_guard_reports_its_changes_and_leaves_an_uncounted_step_to_the_plants_rule():
    import numpy as np

    from hvacil.comfort import OnOffComfortGuard
    from hvacil.equipment import OnOffStatus
    from hvacil.experiments.scenario import packaged_scenarios

    params = packaged_scenarios()["heat-pump-on-off"].params
    guard = OnOffComfortGuard(params)
    cold = np.array([18.0, 17.5])
    _, pmin, pmax = params.equipment.limits_one(params.model, -5.0)
    power, info = guard.decide(cold, -5.0, 0.1, OnOffStatus(False, 10))  # off, free to start, the zone too cold
    assert power > 0.1 and info["guard_acted"]  # the plant's own rule would not start for 0.1 kW: the guard did
    assert info == {"feasibility_change_kw": pytest.approx(power - 0.1), "guard_change_kw": pytest.approx(power),
                    "guard_acted": True}
    running = OnOffStatus(True, 1)  # on for one step of its four: it must keep running
    power, info = guard.decide(np.array([22.0, 21.0]), -5.0, 0.0, running, counted=False)
    assert power == pytest.approx(pmin) and info == {"feasibility_change_kw": pytest.approx(pmin),
                                                     "guard_change_kw": 0.0, "guard_acted": False}
    resting = OnOffStatus(False, 1)  # off for one step of its four: it must stay off, even when asked
    assert guard.decide(cold, -5.0, pmax, resting, counted=False)[0] == 0.0
