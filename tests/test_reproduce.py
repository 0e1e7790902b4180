from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.experiments.reproduce import FORECAST_MILP, IMITATION, run_reproduce
from hvacil.learning.network import TrainingSettings


def test_reproduction_meets_the_papers_quality_bar():
    """The whole default scenario with the default training (about 10 s on one thread): the quality bars."""
    train, test = load_default_train_days(), load_default_test_days()
    result = run_reproduce(train, test, PAPER, settings=TrainingSettings(), progress=False, log=lambda m: None)
    imitation = result.evaluation.metrics[IMITATION]
    forecast = result.evaluation.metrics[FORECAST_MILP]
    assert imitation.hourly_power_mae_kw <= 0.01  # the bar the faster training must hold (issue 11)
    assert imitation.objective_regret_pct <= 0.5
    assert imitation.daily_cost_mape_pct <= 0.7
    assert imitation.indoor_temp_std_c <= 0.3
    assert imitation.hourly_power_mae_kw < forecast.hourly_power_mae_kw
    assert imitation.daily_cost_mape_pct < forecast.daily_cost_mape_pct
    assert imitation.indoor_temp_std_c < forecast.indoor_temp_std_c
