import pytest

from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.experiments.reproduce import FORECAST_MILP, IMITATION, run_reproduce
from hvacil.learning.network import TrainingSettings


@pytest.mark.slow
def test_reproduction_meets_the_papers_quality_bar():
    """The whole default scenario with the default training (about a minute): the issue's quality bar."""
    train, test = load_default_train_days(), load_default_test_days()
    result = run_reproduce(train, test, PAPER, settings=TrainingSettings(), progress=False, log=lambda m: None)
    imitation = result.evaluation.metrics[IMITATION]
    forecast = result.evaluation.metrics[FORECAST_MILP]
    assert imitation.hourly_power_mae_kw <= 0.02
    assert imitation.daily_cost_mape_pct <= 0.7
    assert imitation.indoor_temp_std_c <= 0.3
    assert imitation.hourly_power_mae_kw < forecast.hourly_power_mae_kw
    assert imitation.daily_cost_mape_pct < forecast.daily_cost_mape_pct
    assert imitation.indoor_temp_std_c < forecast.indoor_temp_std_c
