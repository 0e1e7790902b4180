import numpy as np
import pytest

from hvacil.evaluation.metrics import compute_daily_power_errors, compute_metrics
from hvacil.params import PAPER
from hvacil.evaluation.simulation import ClosedLoopResult


def _result(name, power, temps, price):
    power = np.asarray(power, dtype=float)
    return ClosedLoopResult(name=name, dates=list(range(power.shape[0])), power_kw=power, requested_power_kw=power,
                            indoor_temp_c=np.asarray(temps, dtype=float), outdoor_temp_c=np.zeros_like(power),
                            price_cents_per_kwh=np.asarray(price, dtype=float), clipped_steps=0,
                            decision_time_s=np.full(power.shape, 2e-6), reset_time_s=np.zeros(power.shape[0]))


def test_power_mape_skips_zero_optimum_hours():
    optimal = np.array([[2.0, 0.0, 4.0, 0.0]])
    method = np.array([[1.0, 0.5, 5.0, 0.0]])
    mae, mape, skipped = compute_daily_power_errors(method, optimal)
    assert mae[0] == pytest.approx((1 + 0.5 + 1 + 0) / 4)
    assert mape[0] == pytest.approx(100 * (0.5 + 0.25) / 2)
    assert skipped == 2


def test_all_metrics_on_a_hand_computed_example():
    # Two days of 2 hours; paper convention: controlled slots are 2..hours (here just slot 2).
    price = [[2.0, 4.0], [1.0, 1.0]]
    optimum = _result("optimum", [[1.0, 0.0], [2.0, 2.0]], [[0, 19.0, 18.0], [0, 19.0, 19.0]], price)
    method = _result("m", [[1.5, 0.0], [2.0, 1.0]], [[0, 18.5, 18.0], [0, 20.0, 19.0]], price)
    m = compute_metrics(method, optimum, PAPER)
    assert m.hourly_power_mae_kw == pytest.approx(((0.5 + 0) / 2 + (0 + 1) / 2) / 2)
    assert m.hourly_power_mape_pct == pytest.approx((50.0 + 25.0) / 2)  # day 1 skips its zero hour
    assert m.hourly_power_mape_skipped_hours == 1
    # costs: optimum 2 and 4, method 3 and 3
    assert m.daily_cost_mae_cents == pytest.approx(1.0)
    assert m.daily_cost_mape_pct == pytest.approx((50.0 + 25.0) / 2)
    assert (m.indoor_temp_min_c, m.indoor_temp_max_c, m.indoor_temp_mean_c) == (18.5, 20.0, 19.25)
    assert m.indoor_temp_std_c == pytest.approx(0.75)
    assert m.discomfort_kh == pytest.approx(0.5)
    assert m.energy_kwh == pytest.approx(4.5) and m.cost_cents == pytest.approx(6.0)
    objective = 6.0 + PAPER.alpha_cents_per_kh * 0.5
    assert m.objective_regret_pct == pytest.approx(100 * (objective - 6.0) / 6.0)
    assert m.decision_time_us == pytest.approx(2.0, rel=1e-12)


def test_metrics_refuse_different_days():
    one_day = _result("a", [[1.0]], [[0, 19]], [[1.0]])
    two_days = _result("b", [[1.0], [1.0]], [[0, 19], [0, 19]], [[1.0], [1.0]])
    with pytest.raises(ValueError, match="^result and optimum cover different days$"):
        compute_metrics(one_day, two_days, PAPER)


def test_peak_power_is_the_largest_quarter_hour_average():
    from hvacil.evaluation.metrics import compute_peak_power_kw

    hourly = np.array([[1.0, 4.0, 2.0], [3.0, 0.0, 0.5]])
    assert compute_peak_power_kw(hourly, 1.0) == 4.0
    five_min = np.zeros((1, 12))
    five_min[0, 1] = 9.0  # one 5-min step at 9 kW: its quarter hour averages 3 kW
    five_min[0, 6:9] = 2.5  # a whole quarter hour at 2.5 kW
    assert compute_peak_power_kw(five_min, 1 / 12) == pytest.approx(3.0)


def test_boptest_kpis_under_their_names_and_units():
    from hvacil.evaluation.metrics import Metrics, boptest_kpis

    fields = dict.fromkeys(Metrics.__dataclass_fields__, 0.0)
    fields.update(discomfort_kh=12.5, energy_kwh=900.0, cost_cents=4500.0, peak_power_kw=15.0, time_ratio=2e-9)
    metrics = Metrics(**fields)
    assert boptest_kpis(metrics, 150.0) == {"tdis_tot": 12.5, "ener_tot": 6.0, "cost_tot": 0.3, "pele_tot": 0.1,
                                            "time_rat": 2e-9, "floor_area_m2": 150.0}
    bare = boptest_kpis(metrics)
    assert bare["ener_tot"] is None and bare["cost_tot"] is None and bare["pele_tot"] is None
    assert bare["tdis_tot"] == 12.5


def test_daily_cost_mape_is_the_error_over_the_optimal_cost():
    from hvacil.evaluation.metrics import compute_daily_cost_errors

    price = [[2.0, 4.0]]
    optimum = _result("optimum", [[1.0, 0.0]], [[0, 19.0, 19.0]], price)  # 2 cents
    method = _result("m", [[1.0, 1.0]], [[0, 19.0, 19.0]], price)  # 6 cents: 4 too many, 200 %
    error, mape, counted = compute_daily_cost_errors(method, optimum)
    assert error.tolist() == [4.0] and mape.tolist() == [200.0] and counted.tolist() == [True]
