import numpy as np
import pytest

from hvacil.controllers import ImitationController, forecast_milp_controller, optimum_controller
from hvacil.dataset import label_days
from hvacil.metrics import compute_daily_objective
from hvacil.optimize import solve_day, solve_days
from hvacil.params import PAPER, Horizon
from hvacil.policy import MLPPolicy, TrainingSettings
from hvacil.simulation import simulate_controller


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

    with pytest.raises(ValueError, match=r"broken asked for power nan on 2017-01-01 hour 0"):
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
