import dataclasses

import numpy as np
import pytest

from hvacil.control import GreedyController, ImitationController
from hvacil.control.fleet import FleetObservation, GreedyFleet, ImitationFleet
from hvacil.errors import ConfigError
from hvacil.evaluation.fleet import simulate_fleet
from hvacil.evaluation.simulation import simulate_controller
from hvacil.learning.labelling import label_days
from hvacil.learning.network import MLPPolicy, TrainingSettings
from hvacil.model import TwoNode
from hvacil.params import PAPER, Horizon


@pytest.fixture(scope="module")
def policies(train_days):
    out = {}
    for feature_set in ("paper", "prices"):
        data = label_days(train_days[:40], PAPER, progress=False, feature_set=feature_set)
        out[feature_set] = MLPPolicy(settings=TrainingSettings(max_epochs=5),
                                     feature_names=data.feature_names).fit(data.features(), data.labels,
                                                                           groups=data.groups, params=PAPER)
    return out


@pytest.mark.parametrize("feature_set", ["paper", "prices"])
def test_batched_imitation_equals_the_one_at_a_time_loop(policies, test_days, feature_set):
    policy = policies[feature_set]
    days = test_days[:15]
    [batched] = simulate_fleet(ImitationFleet(policy), days, [PAPER])
    alone = simulate_controller(ImitationController(policy, fallback="none"), days, PAPER)
    np.testing.assert_allclose(batched.requested_power_kw, alone.requested_power_kw, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(batched.indoor_temp_c, alone.indoor_temp_c, rtol=1e-9, atol=1e-9)
    assert batched.clipped_steps == alone.clipped_steps


@pytest.mark.parametrize("mode", ["paper", "continuous"])
def test_batched_physics_prices_imitation_models_each_building(train_days, test_days, mode):
    """Two different houses in one batch: each row's power to Tmin from its own zone model, the day's price inputs
    from its own prices; the same decisions as the closed loop run on each house alone."""
    from hvacil.data.augment import augment_days

    data = label_days(train_days[:6], PAPER, progress=False, feature_set="physics+prices")
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=3), feature_names=data.feature_names).fit(
        data.features(), data.labels, groups=data.groups, params=PAPER)
    heavy = dataclasses.replace(PAPER.zone, inertia=0.9)
    houses = [PAPER.replace(horizon=Horizon(mode=mode)), PAPER.replace(zone=heavy, horizon=Horizon(mode=mode))]
    days = augment_days(test_days[:4], ["noise"], seed=1)[4:]  # noisy prices: the price inputs move every hour
    batched = simulate_fleet(ImitationFleet(policy, buildings=houses), days, houses)
    for house, result in zip(houses, batched):
        alone = simulate_controller(ImitationController(policy, fallback="none", params=house), days, house)
        np.testing.assert_allclose(result.requested_power_kw, alone.requested_power_kw, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(result.indoor_temp_c, alone.indoor_temp_c, rtol=1e-9, atol=1e-9)
    assert not np.allclose(batched[0].requested_power_kw, batched[1].requested_power_kw)
    with pytest.raises(ConfigError, match="needs each building's zone model: give buildings="):
        ImitationFleet(policy)


@pytest.mark.parametrize("rows", [1, 7, 3000])
def test_batch_forward_is_the_network_to_round_off(policies, rows):
    policy = policies["paper"]
    rng = np.random.default_rng(rows)
    x = np.column_stack([rng.normal(-5, 8, rows), rng.normal(20, 2, rows), rng.uniform(-5, 30, rows),
                         rng.integers(0, 24, rows)])
    net = policy.batch_forward(rows)
    net.inputs[:, :4] = x
    np.testing.assert_allclose(net(), policy.predict(x), rtol=1e-12, atol=1e-12)
    out = net()
    assert net() is out and out.dtype == np.float64  # one buffer, overwritten by each call
    net32 = policy.batch_forward(rows, np.float32)
    assert net32.inputs.dtype == np.float32 and all(w.dtype == h.dtype == np.float32 for w, h in net32._hidden)
    net32.inputs[:, :4] = x
    out32 = net32()
    assert out32.dtype == np.float32 and net32() is out32
    np.testing.assert_allclose(out32, policy.predict(x), rtol=0, atol=1e-4)


def test_fleet_decisions_are_not_overwritten_by_the_next_step(policies):
    fleet = ImitationFleet(policies["paper"])
    n = 5
    def observe(indoor):
        return FleetObservation(step=3, hour=3.0, indoor_temp_c=np.full(n, indoor), outdoor_temp_c=np.full(n, -5.0),
                                price_cents_per_kwh=np.full(n, 3.0), state=np.full((n, 1), indoor))
    first = fleet.decide(observe(17.0))
    kept = first.copy()
    second = fleet.decide(observe(23.0))
    np.testing.assert_array_equal(first, kept)
    assert not np.allclose(first, second)
    assert first.dtype == np.float64


def test_many_different_buildings_in_continuous_operation(test_days):
    houses = [PAPER.replace(zone=TwoNode(air_capacity_kwh_per_k=ca, mass_capacity_kwh_per_k=cm),
                            horizon=Horizon(mode="continuous"))
              for ca, cm in ((0.4, 5.0), (0.6, 8.0), (1.0, 20.0))]
    days = test_days[:4]
    fleet = GreedyFleet([h.model for h in houses], 19.0)
    results = simulate_fleet(fleet, days, houses)
    for house, batched in zip(houses, results):
        alone = simulate_controller(GreedyController(house), days, house)
        np.testing.assert_allclose(batched.power_kw, alone.power_kw, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(batched.state, alone.state, rtol=1e-9, atol=1e-9)
    assert not np.allclose(results[0].power_kw, results[2].power_kw)  # the houses really differ


def test_fleet_buildings_must_share_the_horizon(test_days):
    with pytest.raises(ConfigError, match=r"same horizon"):
        simulate_fleet(GreedyFleet([PAPER.model] * 2, 19.0), test_days[:1],
                       [PAPER, PAPER.replace(horizon=Horizon(step_h=0.5))])


def test_a_non_finite_fleet_decision_is_named(test_days):
    from hvacil.errors import DataError

    class Broken:
        name = "broken fleet"

        def reset(self, contexts):
            pass

        def decide(self, observation):
            out = np.zeros(observation.indoor_temp_c.size)
            if observation.step == 5:
                out[1] = np.nan
            return out

    with pytest.raises(DataError, match=r"broken fleet asked for power nan on 2017-01-02 step 5"):
        simulate_fleet(Broken(), test_days[:3], [PAPER])


def test_a_fleet_that_cools_decides_as_each_building_alone():
    """Summer days, a heater and two reversible houses of different EER in one batch: the greedy fleet and the
    physics+prices imitation fleet give each building the closed loop's own decisions (cooling to Tmax, at its
    EER, held at -Cmax), and the heater stays at 0 where the others cool."""
    from hvacil.data import load_split
    from hvacil.equipment import IdealHeater

    summer = load_split("test", "summer")
    hot = summer[int(np.argmax([d.outdoor_temp_c.max() for d in summer])) - 1:][:3]
    houses = [PAPER.replace(equipment=IdealHeater(cooling_max_power_kw=c, cooling_efficiency=e),
                            horizon=Horizon(mode="continuous"))
              for c, e in ((15.0, 2.5), (0.4, 4.0))] + [PAPER.replace(horizon=Horizon(mode="continuous"))]
    data = label_days(load_split("train", "summer")[:8], houses[0], progress=False, feature_set="physics+prices")
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=3), feature_names=data.feature_names).fit(
        data.features(), data.labels, groups=data.groups, params=houses[0])
    greedy = simulate_fleet(GreedyFleet([h.model for h in houses], 19.0, buildings=houses), hot, houses)
    learned = simulate_fleet(ImitationFleet(policy, buildings=houses), hot, houses)
    for house, g, i in zip(houses, greedy, learned):
        alone = simulate_controller(GreedyController(house), hot, house)
        np.testing.assert_allclose(g.power_kw, alone.power_kw, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(g.state, alone.state, rtol=1e-9, atol=1e-9)
        net = simulate_controller(ImitationController(policy, fallback="none", params=house), hot, house)
        np.testing.assert_allclose(i.requested_power_kw, net.requested_power_kw, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(i.power_kw, net.power_kw, rtol=1e-9, atol=1e-9)
        assert i.clipped_steps == net.clipped_steps
    assert (greedy[0].power_kw < -1e-3).any() and greedy[1].power_kw.min() == pytest.approx(-0.4)  # held at -Cmax
    assert greedy[2].power_kw.min() == 0.0
