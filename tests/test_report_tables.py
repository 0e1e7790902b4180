"""The printed tables put every number in its own column: the mutants the audit found surviving die here."""

import numpy as np
import pandas as pd

from hvacil.evaluation.metrics import Metrics
from hvacil.evaluation.report import format_alpha_table, format_extended_table, format_paper_table
from hvacil.learning.dagger import DaggerResult


def _metrics(**values) -> Metrics:
    fields = dict.fromkeys(Metrics.__dataclass_fields__, 0.0)
    fields.update(n_days=3, clipped_steps=0, hourly_power_mape_skipped_hours=0, daily_cost_mape_skipped_days=0)
    fields.update(values)
    return Metrics(**fields)


def test_the_paper_table_keeps_mae_before_mape_and_each_metric_in_place():
    m = _metrics(hourly_power_mae_kw=0.0123, hourly_power_mape_pct=4.56, daily_cost_mae_cents=0.789,
                 daily_cost_mape_pct=1.234, indoor_temp_min_c=18.5, indoor_temp_max_c=21.25, indoor_temp_mean_c=19.125,
                 indoor_temp_std_c=0.321)
    line = format_paper_table({"imitation learning": m}).splitlines()[2]
    assert line == "| imitation learning | hvacil | 0.0123 / 4.56 | 0.789 / 1.234 | 18.5-21.2 (19.12) | 0.321 |"
    paper = format_paper_table({"imitation learning": m}).splitlines()[3]
    assert paper == "| imitation learning | paper | 0.02 / 1.7 | 0.5 / 0.7 | 18.8-20.6 (19.1) | 0.23 |"


def test_the_extended_table_columns():
    m = _metrics(discomfort_kh=7.25, energy_kwh=99.0, cost_cents=812.0, objective_cents=864.2,
                 objective_regret_pct=2.5, decision_time_us=3.5, planning_time_ms_per_day=1.25, clipped_steps=4)
    row = format_extended_table({"x": m}).splitlines()[2]
    assert row == "| x | 7.25 | 99.0 | 812.0 | 864.2 | 2.500 | 3.5 | 1.25 | 4 |"


def test_the_alpha_table_puts_fahrenheit_in_brackets_after_celsius():
    table = pd.DataFrame([{"alpha_cents_per_f_h": 4.0, "alpha_cents_per_kh": 7.2, "indoor_temp_min_c": 19.0,
                           "indoor_temp_max_c": 24.0, "energy_cost_cents": 1234.5, "discomfort_kh": 0.5,
                           "paper_indoor_temp_min_c": 18.8, "paper_indoor_temp_max_c": 23.5,
                           "paper_energy_cost_cents": 1300.0}])
    line = format_alpha_table(table, 10).splitlines()[-1]
    assert line == "| 4 | 7.2 | 19.0-24.0 (66.2-75.2) | 1234.5 | 0.50 | 18.8-23.5 | 1300 |"


def test_dagger_keeps_its_best_validation_round_not_its_worst_or_last():
    policies = ["round 0", "round 1", "round 2"]
    history = [{"objective_regret_pct": 3.0}, {"objective_regret_pct": 1.0}, {"objective_regret_pct": 2.0}]
    result = DaggerResult(policy=policies[-1], dataset=None, history=history, policies=policies)
    assert result.best_iteration == 1 and result.best_policy == "round 1"
    no_validation = DaggerResult(policy=policies[-1], dataset=None, history=[{}, {}, {}], policies=policies)
    assert no_validation.best_iteration == 2
    assert np.argmin([h["objective_regret_pct"] for h in history]) == 1
