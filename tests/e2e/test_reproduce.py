from hvacil import PAPER, load_default_test_days, load_default_train_days
from hvacil.experiments.controllers import FORECAST_MILP, IMITATION
from hvacil.experiments.reproduce import run_reproduce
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


def test_figures_leave_pyplot_and_the_backend_alone(tmp_path):
    """A notebook's inline backend must survive hvacil writing figures: no pyplot, no matplotlib.use."""
    import subprocess
    import sys

    code = ("import sys; from hvacil.evaluation.report import pyplot, save_figure; "
            "fig, ax = pyplot().subplots(figsize=(2, 2)); ax.plot([0, 1]); "
            f"save_figure(fig, __import__('pathlib').Path({str(tmp_path / 'f.png')!r})); "
            "print('matplotlib.pyplot' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
