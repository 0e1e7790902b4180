import dataclasses

import numpy as np
import pytest

from hvacil.control import (ImitationController, Observation,
                                PlanController, forecast_milp_controller)
from hvacil.forecasts import GaussianForecastError, PerfectForecast
from hvacil.data import Day
from hvacil.errors import ConfigError, DataError
from hvacil.objective import compute_objective
from hvacil.params import PAPER
from hvacil.learning.network import MLPPolicy, TrainingSettings
from hvacil.evaluation.simulation import simulate_controller


@pytest.fixture(scope="module")
def tiny_policy(train_days):
    from hvacil.learning.labelling import label_days

    data = label_days(train_days[:40], PAPER, progress=False)
    return MLPPolicy(settings=TrainingSettings(max_epochs=30, patience=10)).fit(
        data.features(), data.labels, groups=data.groups, params=PAPER)


def _swap_future(day: Day, after_hour: int, rng) -> Day:
    outdoor = day.outdoor_temp_c.copy()
    outdoor[after_hour + 1:] = rng.uniform(-20, 20, outdoor.size - after_hour - 1)
    return dataclasses.replace(day, outdoor_temp_c=outdoor)


@dataclasses.dataclass(frozen=True)
class FixedForecast:
    """A forecast that does not depend on the real temperatures."""

    values: np.ndarray
    name: str = "fixed"

    def make(self, outdoor_temp_c, rng):
        return self.values.copy()


def test_imitation_does_not_look_at_the_real_future(tiny_policy, test_days):
    rng = np.random.default_rng(0)
    for day in test_days[:10]:
        hour = int(rng.integers(0, 20))
        swapped = _swap_future(day, hour, rng)
        a = simulate_controller(ImitationController(tiny_policy), [day], PAPER)
        b = simulate_controller(ImitationController(tiny_policy), [swapped], PAPER)
        np.testing.assert_array_equal(a.requested_power_kw[0, :hour + 1], b.requested_power_kw[0, :hour + 1])
        assert not np.array_equal(a.requested_power_kw[0, hour + 2:], b.requested_power_kw[0, hour + 2:])


def test_plan_controller_sees_only_its_forecast(test_days):
    forecast = FixedForecast(np.linspace(-5, 5, 24))
    for day in test_days[:5]:
        swapped = _swap_future(day, 0, np.random.default_rng(1))  # every later temperature changed
        a = simulate_controller(PlanController(PAPER, forecast, formulation="lp"), [day], PAPER)
        b = simulate_controller(PlanController(PAPER, forecast, formulation="lp"), [swapped], PAPER)
        np.testing.assert_array_equal(a.requested_power_kw, b.requested_power_kw)


def test_observations_hold_only_the_present(test_days):
    seen = []

    class Recorder:
        name, forecast = "recorder", None

        def reset(self, context):
            assert context.outdoor_forecast_c is None
            seen.append(context)

        def decide(self, observation):
            seen.append(observation)
            return 0.0

    day = test_days[0]
    simulate_controller(Recorder(), [day], PAPER)
    observations = [o for o in seen if isinstance(o, Observation)]
    assert [o.hour for o in observations] == list(range(24))
    assert [o.outdoor_temp_c for o in observations] == list(day.outdoor_temp_c)
    assert [f.name for f in dataclasses.fields(Observation)] == [
        "hour", "indoor_temp_c", "outdoor_temp_c", "price_cents_per_kwh", "step", "state", "on", "steps_in_state",
        "air_temp_c"]
    assert [o.air_temp_c for o in observations] == list(day.air_temp_c)  # no sun or people: the same temperature
    assert all(o.on is None for o in observations)  # the ideal heater has no on/off state
    # The state is the present one: the indoor temperature is C x of it.
    assert all(o.state[0] == o.indoor_temp_c for o in observations)


def test_gaussian_forecast_error_has_the_papers_statistics():
    model = GaussianForecastError()
    rng = np.random.default_rng(5)
    errors = np.concatenate([model.make(np.zeros(24), rng) for _ in range(5000)])
    assert errors.mean() == pytest.approx(0.5 / 1.8, abs=0.03)
    assert errors.std() == pytest.approx(6 / 1.8, rel=0.02)


def test_forecasts_are_seeded_per_day(test_days):
    a = simulate_controller(forecast_milp_controller(PAPER), test_days[:4], PAPER, seed=7)
    b = simulate_controller(forecast_milp_controller(PAPER), test_days[:4], PAPER, seed=7)
    c = simulate_controller(forecast_milp_controller(PAPER), test_days[:4], PAPER, seed=8)
    d = simulate_controller(forecast_milp_controller(PAPER), test_days[2:4], PAPER, seed=7)
    np.testing.assert_array_equal(a.power_kw, b.power_kw)
    assert not np.array_equal(a.power_kw, c.power_kw)
    assert not np.array_equal(a.power_kw[2:], d.power_kw)  # day index is part of the seed


def test_plan_controller_needs_a_forecast():
    controller = PlanController(PAPER, PerfectForecast())
    from hvacil.control import DayContext

    with pytest.raises(DataError, match=r"no forecast in the day context"):
        controller.reset(DayContext(date=None, price_cents_per_kwh=np.ones(24), initial_indoor_temp_c=0.0))


def test_mpc_with_a_perfect_forecast_follows_the_optimum(test_days):
    from hvacil.control import MPCController, optimum_controller

    days = test_days[:5]
    mpc = simulate_controller(MPCController(PAPER, PerfectForecast()), days, PAPER)
    optimum = simulate_controller(optimum_controller(PAPER), days, PAPER)
    np.testing.assert_allclose(mpc.power_kw, optimum.power_kw, atol=1e-6)


def test_mpc_does_not_look_at_the_real_future(test_days):
    from hvacil.control import MPCController

    forecast = FixedForecast(np.linspace(-5, 5, 24))
    rng = np.random.default_rng(4)
    for day in test_days[:4]:
        hour = int(rng.integers(0, 20))
        swapped = _swap_future(day, hour, rng)
        a = simulate_controller(MPCController(PAPER, forecast), [day], PAPER)
        b = simulate_controller(MPCController(PAPER, forecast), [swapped], PAPER)
        np.testing.assert_array_equal(a.requested_power_kw[0, :hour + 1], b.requested_power_kw[0, :hour + 1])


def test_imitation_on_later_prices_does_not_look_at_the_real_future(train_days, test_days):
    from hvacil.learning.labelling import label_days

    data = label_days(train_days[:10], PAPER, progress=False, feature_set="prices")
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=5, patience=5),
                       feature_names=data.feature_names).fit(data.features(), data.labels, groups=data.groups)
    rng = np.random.default_rng(2)
    day = test_days[3]
    swapped = _swap_future(day, 9, rng)
    a = simulate_controller(ImitationController(policy), [day], PAPER)
    b = simulate_controller(ImitationController(policy), [swapped], PAPER)
    np.testing.assert_array_equal(a.requested_power_kw[0, :10], b.requested_power_kw[0, :10])


def test_period_optimum_is_no_worse_than_day_by_day_planning(test_days):
    from hvacil.control import PeriodOptimumController, optimum_controller
    from hvacil.objective import compute_objective

    def compute_daily_objective(result, params):
        return compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c,
                                 params).objective_cents
    from hvacil.params import Horizon

    params = PAPER.replace(horizon=Horizon(mode="continuous"))
    days = test_days[:10]
    period = simulate_controller(PeriodOptimumController(params, days), days, params)
    daily = simulate_controller(optimum_controller(params), days, params)
    assert compute_daily_objective(period, params).sum() <= compute_daily_objective(daily, params).sum() + 1e-7
    np.testing.assert_array_equal(period.indoor_temp_c[1:, 0], period.indoor_temp_c[:-1, -1])


@pytest.mark.parametrize("make", ["greedy", "thermostat", "safety"])
def test_rule_controllers_do_not_look_at_the_real_future(make, tiny_policy, test_days):
    from hvacil.control import GreedyController, HysteresisThermostat, SafetyLayer

    build = {"greedy": lambda: GreedyController(PAPER), "thermostat": lambda: HysteresisThermostat(PAPER),
             "safety": lambda: SafetyLayer(ImitationController(tiny_policy), PAPER)}[make]
    rng = np.random.default_rng(9)
    for day in test_days[:5]:
        hour = int(rng.integers(0, 20))
        swapped = _swap_future(day, hour, rng)
        a = simulate_controller(build(), [day], PAPER)
        b = simulate_controller(build(), [swapped], PAPER)
        np.testing.assert_array_equal(a.requested_power_kw[0, :hour + 1], b.requested_power_kw[0, :hour + 1])


def test_every_controller_runs_on_a_users_own_linear_model(test_days):
    # A three-node model given only as matrices (not one of hvacil's), on half-hour steps.
    from hvacil.control import SafetyLayer
    from hvacil.evaluation.simulation import simulate_controller
    from hvacil.experiments.compare import build_baselines
    from hvacil.control import reference_controller
    from hvacil.model import LinearZone
    from hvacil.params import PAPER, Horizon

    zone = LinearZone(a=[[0.6, 0.25, 0.05], [0.1, 0.85, 0.02], [0.02, 0.03, 0.9]], b=[0.45, 0.05, 0.0],
                      e=[[0.1], [0.03], [0.05]], c=[1.0, 0.0, 0.0], step_h=1.0, efficiency=2.5, max_power_kw=15.0)
    params = PAPER.replace(zone=zone, horizon=Horizon(mode="continuous", step_h=0.5))
    days = test_days[:2]
    controllers = build_baselines(params)
    controllers["greedy + safety"] = SafetyLayer(controllers["greedy one-step"], params)
    reference = simulate_controller(reference_controller(params, days), days, params)
    best = compute_objective(reference.power_kw, reference.price_cents_per_kwh, reference.indoor_temp_c,
                             params).objective_cents.sum()
    for name, controller in controllers.items():
        result = simulate_controller(controller, days, params)
        assert result.state.shape == (2, 49, 3), name
        total = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c,
                                  params).objective_cents.sum()
        assert total >= best - 1e-6, name
    mpc = simulate_controller(controllers["MPC (perfect forecast)"], days, params)
    mpc_total = compute_objective(mpc.power_kw, mpc.price_cents_per_kwh, mpc.indoor_temp_c, params).objective_cents
    assert mpc_total.sum() == pytest.approx(best, rel=0.02)


@pytest.mark.e2e
def test_the_controller_interface_imports_without_highspy_or_torch():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('highspy', 'torch'):\n"
        "            raise ImportError('blocked: ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import hvacil\n"
        "from hvacil.control.base import Controller, ControllerWrapper, DayContext, Observation, day_context\n"
        "from hvacil.control import GreedyController, SafetyLayer\n"
        "from hvacil.model import TwoNode\n"
        "print(hvacil.PAPER.model.n_states, 'ok')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "1 ok"


def test_mpc_sees_the_next_days_prices_only_after_their_publication(test_days):
    import dataclasses as dc

    from hvacil.control.planning import MPCController
    from hvacil.forecasts import PerfectForecast
    from hvacil.params import Horizon

    params = PAPER.replace(horizon=Horizon(mode="continuous"))
    first, second = test_days[0], test_days[1]
    assert (second.date - first.date).days == 1
    dear = second.price_cents_per_kwh.copy()
    dear[:8] = 80.0  # an expensive next morning: worth heating the house before midnight
    days = [first, dc.replace(second, price_cents_per_kwh=dear)]
    today = simulate_controller(MPCController(params, PerfectForecast()), days, params)
    ahead = simulate_controller(MPCController(params, PerfectForecast(), lookahead="next-day", publication_hour=14),
                                days, params)
    np.testing.assert_allclose(ahead.power_kw[0, :14], today.power_kw[0, :14], atol=1e-9)
    assert np.abs(ahead.power_kw[0, 14:] - today.power_kw[0, 14:]).max() > 0.1
    seen = ahead.info["mpc_next_day"]
    assert not seen[0, :14].any() and seen[0, 14:].all()
    assert not seen[1].any()  # the day after the last simulated one is unknown: plan to the end of today
    with pytest.raises(ConfigError, match="lookahead='week' is not allowed"):
        MPCController(params, PerfectForecast(), lookahead="week")
    # The parameters' horizon.lookahead is every MPC's default (the roster builds them so).
    from hvacil.experiments.controllers import build_controller

    site = params.replace(horizon=Horizon(mode="continuous", lookahead="next-day"))
    assert build_controller("mpc:perfect", site).lookahead == "next-day"
    assert build_controller("mpc:perfect", params).lookahead == "day"


def test_the_roster_builds_every_spec_with_its_layer_and_name(paper_policy):
    """One grammar, KIND[:FORECAST][+LAYER], and the names a comparison gives its rows."""
    from hvacil.control.safety import FeasibilityLayer, SafetyLayer
    from hvacil.experiments.controllers import build_controllers, parse_controller_list
    from hvacil.experiments.scenario import packaged_scenarios

    on_off = packaged_scenarios()["heat-pump-on-off"].params
    built = build_controllers(["mpc:ar1-daily-medium+feasibility", "mpc-relaxed:ar1-daily-medium+feasibility",
                               "greedy+safety", "imitation+feasibility", "thermostat"], on_off, paper_policy,
                              names={"mpc:ar1-daily-medium+feasibility": "MILP-MPC (ar1-daily-medium)"},
                              mpc_time_limit_s=0.5)
    assert list(built) == ["MILP-MPC (ar1-daily-medium)", "LP-relaxation MPC + repair (ar1-daily-medium) + feasibility",
                           "greedy one-step + safety", "imitation learning + feasibility", "thermostat (hysteresis)"]
    milp, relaxed, greedy, imitation, _ = built.values()
    assert isinstance(milp, FeasibilityLayer) and milp.inner.time_limit_s == 0.5 and not milp.inner.relax_on_off
    assert relaxed.inner.relax_on_off and relaxed.inner.time_limit_s is None
    assert isinstance(greedy, SafetyLayer) and greedy.rule.needs_status
    assert isinstance(imitation, FeasibilityLayer) and imitation.inner.fallback == "greedy"
    assert parse_controller_list("greedy+feasibility,mpc:boptest-high+feasibility") == (
        "greedy+feasibility", "mpc:boptest-high+feasibility")
    for bad, message in (("greedy:gaussian", "greedy takes no forecast"),
                         ("mpc:nope+feasibility", "unknown forecast 'nope'"),
                         ("imitation-unguarded+safety", "not offered; use imitation\\+safety")):
        with pytest.raises(ConfigError, match=message):
            parse_controller_list(bad)
