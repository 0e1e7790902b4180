import numpy as np
import pytest

from hvacil.control import ImitationController, forecast_milp_controller, optimum_controller
from hvacil.learning.labelling import label_days
from hvacil.model import TwoNode
from hvacil.objective import compute_objective
from hvacil.optimize import solve_day, solve_days
from hvacil.params import PAPER, Horizon
from hvacil.learning.network import MLPPolicy, TrainingSettings
from hvacil.evaluation.simulation import simulate_controller


def compute_daily_objective(result, params):
    return compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c, params).objective_cents


def test_optimum_in_closed_loop_reproduces_the_optimiser(test_days):
    result = simulate_controller(optimum_controller(PAPER), test_days[:10], PAPER)
    for i, day in enumerate(test_days[:10]):
        schedule = solve_day(day, PAPER)
        np.testing.assert_allclose(result.power_kw[i], schedule.power_kw)
        np.testing.assert_allclose(result.indoor_temp_c[i], schedule.indoor_temp_c, atol=1e-9)
    assert result.clipped_steps == 0


def test_power_is_clipped_and_counted(test_days):
    class Wild:
        name, forecast = "wild", None

        def reset(self, context):
            pass

        def decide(self, observation):
            return [-1.0, 20.0, 3.0][observation.hour % 3]

    result = simulate_controller(Wild(), test_days[:2], PAPER)
    assert result.clipped_steps == 2 * 16
    assert result.power_kw.min() == 0.0 and result.power_kw.max() == 15.0
    assert result.requested_power_kw.min() == -1.0


def test_non_finite_power_is_an_error(test_days):
    class Broken:
        name, forecast = "broken", None

        def reset(self, context):
            pass

        def decide(self, observation):
            return float("nan")

    with pytest.raises(ValueError, match=r"broken asked for power nan on 2017-01-01 step 0"):
        simulate_controller(Broken(), test_days[:1], PAPER)


def test_no_controller_beats_the_optimum_on_any_day(train_days, test_days):
    data = label_days(train_days[:60], PAPER, progress=False)
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=20, patience=10)).fit(
        data.features(), data.labels, groups=data.groups, params=PAPER)
    optimum = compute_daily_objective(simulate_controller(optimum_controller(PAPER), test_days, PAPER), PAPER)
    for controller in (ImitationController(policy), forecast_milp_controller(PAPER)):
        objective = compute_daily_objective(simulate_controller(controller, test_days, PAPER), PAPER)
        assert (objective >= optimum - 1e-7).all(), controller.name


def test_continuous_operation_carries_the_indoor_temperature(test_days):
    params = PAPER.replace(horizon=Horizon(mode="continuous"))
    result = simulate_controller(optimum_controller(params), test_days[:5], params)
    np.testing.assert_array_equal(result.indoor_temp_c[1:, 0], result.indoor_temp_c[:-1, -1])
    schedules = solve_days(test_days[:5], params)
    np.testing.assert_allclose(result.power_kw, np.stack([s.power_kw for s in schedules]), atol=1e-9)


def test_simulating_no_days_is_an_error():
    from hvacil.errors import DataError

    with pytest.raises(DataError, match=r"optimum: no days to simulate"):
        simulate_controller(optimum_controller(PAPER), [], PAPER)


def test_two_node_closed_loop_reproduces_the_optimiser_and_carries_the_mass(test_days):
    params = PAPER.replace(zone=TwoNode(), horizon=Horizon(mode="continuous"))
    result = simulate_controller(optimum_controller(params), test_days[:3], params)
    schedules = solve_days(test_days[:3], params)
    np.testing.assert_allclose(result.power_kw, np.stack([s.power_kw for s in schedules]), atol=1e-7)
    np.testing.assert_allclose(result.state[1:, 0], result.state[:-1, -1])  # both nodes carried over
    assert result.state.shape == (3, 25, 2)
    frame = result.to_pandas()
    assert list(frame.columns[:4]) == ["controller", "date", "step", "hour"] and "mass_temp_c" in frame
    assert len(frame) == 3 * 24


def test_quarter_hour_closed_loop(test_days):
    params = PAPER.replace(horizon=Horizon(step_h=0.25))
    result = simulate_controller(optimum_controller(params), test_days[:2], params)
    assert result.power_kw.shape == (2, 96)
    for i, day in enumerate(test_days[:2]):
        np.testing.assert_allclose(result.power_kw[i], solve_day(day, params).power_kw, atol=1e-9)
    # Hourly inputs are held over their quarter hours.
    np.testing.assert_array_equal(result.outdoor_temp_c[0], np.repeat(test_days[0].outdoor_temp_c, 4))


def test_controller_info_is_collected(test_days):
    from hvacil.control import SafetyLayer

    class Zero:
        name, forecast = "zero", None

        def reset(self, context):
            pass

        def decide(self, observation):
            return 0.0

    result = simulate_controller(SafetyLayer(Zero(), PAPER), test_days[:2], PAPER)
    acted = result.info["safety_acted"]
    assert acted.shape == (2, 24) and acted[:, -1].sum() == 0 and acted.sum() > 10
    np.testing.assert_allclose(result.info["safety_change_kw"], result.power_kw)


def test_mpc_with_a_perfect_forecast_is_optimal_on_quarter_hours_and_two_nodes(test_days):
    from hvacil.control import MPCController
    from hvacil.forecasts import PerfectForecast

    params = PAPER.replace(zone=TwoNode(), horizon=Horizon(step_h=0.25))
    days = test_days[:2]
    mpc = simulate_controller(MPCController(params, PerfectForecast()), days, params)
    optimum = simulate_controller(optimum_controller(params), days, params)
    np.testing.assert_allclose(compute_daily_objective(mpc, params), compute_daily_objective(optimum, params),
                               rtol=1e-7)
