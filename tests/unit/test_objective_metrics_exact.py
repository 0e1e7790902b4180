"""Hand-computed references for the objective's counted slots and every metric (mutation-testing targets)."""

import warnings

import numpy as np
import pytest

from hvacil.evaluation.metrics import compute_metrics, compute_peak_power_kw
from hvacil.evaluation.simulation import ClosedLoopResult
from hvacil.objective import compute_cost_cents, compute_discomfort_k, compute_objective, controlled_temps, \
    count_starts, counted_indices
from hvacil.params import PAPER, Horizon

CONTINUOUS = PAPER.replace(horizon=Horizon(mode="continuous"))


def test_counted_slots_in_both_conventions():
    temps = np.arange(25.0)  # T[1..25]
    np.testing.assert_array_equal(controlled_temps(temps, PAPER), np.arange(1.0, 24.0))  # T[2..24]
    np.testing.assert_array_equal(controlled_temps(temps, CONTINUOUS), np.arange(1.0, 25.0))  # T[2..25]
    np.testing.assert_array_equal(counted_indices(24, PAPER), np.arange(1, 24))
    np.testing.assert_array_equal(counted_indices(24, CONTINUOUS), np.arange(1, 25))
    np.testing.assert_array_equal(controlled_temps(np.stack([temps, temps + 1]), PAPER)[1], np.arange(2.0, 25.0))


def test_cost_discomfort_and_objective_by_hand():
    power = np.array([[1.0, 2.0, 0.0, 4.0]])
    price = np.array([[3.0, 1.0, 5.0, 2.0]])
    assert compute_cost_cents(power, price, 0.5)[0] == pytest.approx((3 + 2 + 0 + 8) * 0.5)
    np.testing.assert_allclose(compute_discomfort_k([17.5, 19.0, 24.0, 26.0, 21.0], PAPER.comfort.lower_c,
                                                    PAPER.comfort.upper_c), [1.5, 0, 0, 2, 0])
    hours = PAPER.replace(horizon=Horizon(hours=4))
    temps = np.array([[10.0, 18.0, 25.0, 20.0, 30.0]])  # the start (10) and the last (30) do not count
    parts = compute_objective(power, price, temps, hours)
    assert parts.cost_cents[0] == pytest.approx(13.0)
    assert parts.discomfort_kh[0] == pytest.approx(1.0 + 1.0 + 0.0)
    assert parts.objective_cents[0] == pytest.approx(13.0 + 7.2 * 2.0)
    continuous = compute_objective(power, price, temps, hours.replace(horizon=Horizon(hours=4, mode="continuous")))
    assert continuous.discomfort_kh[0] == pytest.approx(2.0 + 6.0)  # T[5] = 30 counts too


def test_starts_counted_from_the_state_before_the_day():
    on = np.array([[0, 1, 1, 0, 1], [1, 1, 0, 0, 1]], dtype=float)
    np.testing.assert_array_equal(count_starts(on), [2, 2])
    np.testing.assert_array_equal(count_starts(on, initially_on=True), [2, 1])  # the second day's first step runs on
    np.testing.assert_array_equal(count_starts(on, initially_on=np.array([True, False])), [2, 2])
    np.testing.assert_array_equal(count_starts(on, initially_on=np.array([False, True])), [2, 1])
    assert count_starts(np.array([0.0, 0.5, 1.0])) == pytest.approx(1.0)  # fractional steps count their increments


def _result(power, temps, price, *, starts=None, decision_s=2e-6, reset_s=0.0, step_h=1.0):
    power = np.asarray(power, dtype=float)
    return ClosedLoopResult(name="x", dates=list(range(power.shape[0])), power_kw=power, requested_power_kw=power,
                            indoor_temp_c=np.asarray(temps, dtype=float), outdoor_temp_c=np.zeros_like(power),
                            price_cents_per_kwh=np.asarray(price, dtype=float), clipped_steps=0,
                            decision_time_s=np.full(power.shape, decision_s), reset_time_s=np.full(power.shape[0],
                                                                                                    reset_s),
                            step_h=step_h, starts=None if starts is None else np.asarray(starts, dtype=float))


def test_regret_includes_start_penalties_and_the_time_ratio_counts_planning():
    from hvacil.equipment import OnOffHeatPump

    params = PAPER.replace(horizon=Horizon(hours=2), equipment=OnOffHeatPump(start_cost_cents=10.0))
    price = [[1.0, 1.0]]
    temps = [[20.0, 20.0, 20.0]]
    optimum = _result([[1.0, 1.0]], temps, price, starts=[1.0])
    method = _result([[1.0, 1.0]], temps, price, starts=[3.0], decision_s=0.5, reset_s=36.0)
    m = compute_metrics(method, optimum, params)
    assert m.starts == 3.0
    assert m.objective_cents == pytest.approx(2.0 + 30.0)
    assert m.objective_regret_pct == pytest.approx(100.0 * (32.0 - 12.0) / 12.0)
    assert m.time_ratio == pytest.approx((0.5 * 2 + 36.0) / (2 * 3600.0))
    assert m.decision_time_us == pytest.approx(5e5, rel=1e-12)
    assert m.planning_time_ms_per_day == pytest.approx(36000.0, rel=1e-12)
    unknown = compute_metrics(_result([[1.0, 1.0]], temps, price), _result([[1.0, 1.0]], temps, price), params)
    assert unknown.objective_cents == pytest.approx(2.0) and np.isnan(unknown.starts)  # no starts recorded: none
    assert unknown.objective_regret_pct == 0.0  # for the optimum too


def test_a_zero_optimum_gives_no_regret_figure_not_a_crash():
    params = PAPER.replace(horizon=Horizon(hours=2))
    temps = [[20.0, 20.0, 20.0]]
    optimum = _result([[0.0, 0.0]], temps, [[1.0, 1.0]])
    method = _result([[1.0, 0.0]], temps, [[1.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing to average is not a numpy warning for the user
        m = compute_metrics(method, optimum, params)
    assert np.isnan(m.objective_regret_pct) and np.isnan(m.daily_cost_mape_pct)
    assert np.isnan(m.hourly_power_mape_pct)
    assert m.daily_cost_mape_skipped_days == 1 and m.hourly_power_mape_skipped_hours == 2


def test_peak_power_at_every_step_length():
    assert compute_peak_power_kw(np.array([[1.0, 7.0, 2.0]]), 0.25) == 7.0  # 15-min steps: the step itself
    assert compute_peak_power_kw(np.array([[1.0, 7.0, 2.0]]), 0.5) == 7.0
    assert compute_peak_power_kw(np.array([[1.0, -9.0, 2.0]]), 1.0) == 9.0  # cooling draws |power| (it gave 2)
    five = np.zeros((2, 12))
    five[1, 3:6] = [3.0, 6.0, 9.0]  # the second quarter hour of the second day averages 6
    assert compute_peak_power_kw(five, 1 / 12) == pytest.approx(6.0)
    ragged = np.zeros((1, 7))
    ragged[0, 6] = 30.0  # a partial last quarter hour is not averaged over missing minutes
    assert compute_peak_power_kw(ragged, 1 / 12) == 0.0


def test_every_total_by_hand_at_quarter_hour_steps_and_a_negative_optimum():
    params = PAPER.replace(horizon=Horizon(hours=1, step_h=0.25))
    temps = [[20.0] * 5, [20.0] * 5]
    price = [[-4.0, -4.0, -4.0, -4.0], [2.0, 2.0, 2.0, 2.0]]
    optimum = _result([[8.0, 8.0, 8.0, 8.0], [0.0, 0.0, 0.0, 0.0]], temps, price, step_h=0.25)
    method = _result([[4.0, 4.0, 4.0, 4.0], [2.0, 0.0, 0.0, 0.0]], temps, price, step_h=0.25, decision_s=0.9,
                     reset_s=3.0)
    method = type(method)(**{**{f: getattr(method, f) for f in method.__dataclass_fields__}, "clipped_steps": 3})
    m = compute_metrics(method, optimum, params)
    assert m.energy_kwh == pytest.approx((16.0 + 2.0) * 0.25)
    assert m.cost_cents == pytest.approx(-16.0 + 1.0)  # -4 c x 4 kW x 1 h, then 2 c x 2 kW x 0.25 h
    optimum_objective = -32.0
    assert m.objective_gap_cents == pytest.approx(-15.0 - optimum_objective)
    assert m.objective_regret_pct == pytest.approx(100.0 * 17.0 / 32.0)  # worse than a negative optimum: > 0
    assert m.time_ratio == pytest.approx((0.9 * 8 + 3.0 * 2) / (8 * 0.25 * 3600.0))
    assert m.peak_power_kw == 4.0 and m.clipped_steps == 3 and m.n_days == 2
    assert m.daily_cost_mape_skipped_days == 2  # optimal costs -32 and 0: neither is a positive denominator
    assert np.isnan(m.daily_cost_mape_pct)


def test_a_tiny_optimum_has_no_regret_and_the_threshold_is_inclusive():
    from hvacil.evaluation.metrics import ZERO_OBJECTIVE_CENTS, regret_pct

    assert np.isnan(regret_pct(1.0, ZERO_OBJECTIVE_CENTS)) and np.isnan(regret_pct(1.0, -ZERO_OBJECTIVE_CENTS))
    assert regret_pct(2.0 * ZERO_OBJECTIVE_CENTS, 1.5 * ZERO_OBJECTIVE_CENTS) == pytest.approx(100.0 / 3.0)


def test_the_objective_breakdown_carries_its_start_penalties():
    from hvacil.equipment import OnOffHeatPump

    params = PAPER.replace(horizon=Horizon(hours=2), equipment=OnOffHeatPump(start_cost_cents=10.0))
    parts = compute_objective(np.array([[1.0, 0.0]]), np.array([[2.0, 2.0]]), np.array([[20.0, 20.0, 20.0]]), params,
                              np.array([3.0]))
    np.testing.assert_allclose(parts.start_cents, [30.0])
    np.testing.assert_allclose(parts.objective_cents, [2.0 + 30.0])
    assert compute_objective(np.array([1.0, 0.0]), np.array([2.0, 2.0]), np.array([20.0] * 3), params,
                             2.0).start_cents == 20.0


def test_evaluate_objective_takes_a_full_state_or_a_start_temperature():
    """A two-node house from a state with a cold mass, for one day and for a batch, against the model by hand."""
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.objective import evaluate_objective

    params = packaged_scenarios()["two-node"].params.replace(horizon=Horizon(mode="paper"))
    model = params.model
    rng = np.random.default_rng(3)
    power, outdoor, price = rng.uniform(0, 8, 24), rng.uniform(-10, 5, 24), rng.uniform(1, 6, 24)
    state = np.array([20.0, 12.0])
    temps = model.indoor_temp_c(model.simulate(state, outdoor, power))
    expected = compute_objective(power, price, temps, params)
    one = evaluate_objective(power, outdoor, price, state, params)
    assert one.objective_cents == pytest.approx(expected.objective_cents, abs=1e-12)
    batch = evaluate_objective(power[None], outdoor[None], price[None], state[None], params)
    assert batch.objective_cents[0] == pytest.approx(expected.objective_cents, abs=1e-12)
    start = evaluate_objective(power, outdoor, price, 20.0, params)  # every node at 20 °C
    uniform = compute_objective(power, price, model.indoor_temp_c(model.simulate(np.array([20.0, 20.0]), outdoor,
                                                                                  power)), params)
    assert start.objective_cents == pytest.approx(uniform.objective_cents, abs=1e-12)
    assert start.objective_cents != pytest.approx(one.objective_cents)


def test_the_breakdown_and_the_metrics_as_tables():
    from hvacil.equipment import OnOffHeatPump

    params = PAPER.replace(horizon=Horizon(hours=2), equipment=OnOffHeatPump(start_cost_cents=10.0))
    parts = compute_objective([[1.0, 2.0], [0.0, 1.0]], [[1.0, 2.0], [3.0, 1.0]],
                              [[20.0, 18.0, 20.0], [20.0, 20.0, 25.0]], params, starts=[1.0, 0.0])
    table = parts.to_pandas()
    assert list(table.columns) == ["cost_cents", "discomfort_kh", "start_cents", "objective_cents"]
    np.testing.assert_allclose(table.to_numpy(), [[5.0, 1.0, 10.0, 15.0 + params.alpha_cents_per_kh],
                                                  [1.0, 0.0, 0.0, 1.0]])
    one = compute_objective([1.0, 2.0], [1.0, 2.0], [20.0, 18.0, 20.0], params, starts=2.0).to_pandas()
    assert one.shape == (1, 4) and one["start_cents"].iloc[0] == 20.0
    optimum = _result([[1.0, 1.0]], [[20.0, 20.0, 20.0]], [[1.0, 1.0]])
    metrics = compute_metrics(optimum, optimum, PAPER.replace(horizon=Horizon(hours=2)))
    frame = metrics.to_pandas()
    assert frame.shape == (1, len(metrics.to_dict())) and list(frame.columns) == list(metrics.to_dict())
    assert frame["cost_cents"].iloc[0] == 2.0 and frame["objective_regret_pct"].iloc[0] == 0.0


def test_sub_hourly_discomfort_start_penalty_and_peak_by_hand():
    from hvacil.equipment import OnOffHeatPump
    from hvacil.objective import compute_start_discomfort_kh

    half = PAPER.replace(horizon=Horizon(hours=1, step_h=0.5), equipment=OnOffHeatPump(start_cost_cents=10.0))
    parts = compute_objective([2.0, 0.0], [3.0, 3.0], [20.0, 17.0, 30.0], half)  # T[2] = 17 counts, 2 K for 0.5 h
    assert parts.discomfort_kh == pytest.approx(1.0) and parts.cost_cents == pytest.approx(3.0)
    assert parts.start_cents == 0.0  # no starts given: none
    assert parts.objective_cents == pytest.approx(3.0 + PAPER.alpha_cents_per_kh * 1.0)
    np.testing.assert_allclose(compute_start_discomfort_kh(np.array([16.0, 20.0]), half), [1.5, 0.0])
    chained = half.replace(horizon=Horizon(hours=1, step_h=0.5, mode="continuous"))
    zero = compute_start_discomfort_kh(np.array([16.0, 20.0, 30.0]), chained)
    assert zero.shape == (3,) and not zero.any()
    # Largest quarter-hour mean: 7.5-minute steps are averaged in pairs, 15-minute and longer steps are their own.
    eighth = np.array([[0.0, 10.0, 4.0, 4.0, 10.0, 0.0, 1.0, 2.0]])
    assert compute_peak_power_kw(eighth, 0.125) == pytest.approx(5.0)
    assert compute_peak_power_kw(eighth, 0.25) == 10.0 and compute_peak_power_kw([3.0, 7.0], 1.0) == 7.0


def test_a_power_or_a_cost_at_the_zero_threshold_counts_as_zero():
    """MAPE skips optimal powers and costs at or below the thresholds: exactly at them is skipped too."""
    from hvacil.evaluation.metrics import ZERO_COST_CENTS, ZERO_POWER_KW, compute_daily_cost_errors, \
        compute_daily_power_errors

    mae, mape, skipped = compute_daily_power_errors(np.array([[1.0, 2.0]]), np.array([[ZERO_POWER_KW, 1.0]]))
    assert skipped == 1 and mape[0] == pytest.approx(100.0) and mae[0] == pytest.approx((1.0 - 1e-6 + 1.0) / 2)
    price = ZERO_COST_CENTS / 2.0  # two hours of 1 kW: an optimal day's cost of exactly ZERO_COST_CENTS
    optimum = _result([[1.0, 1.0]], [[20.0] * 3], [[price, price]])
    method = _result([[2.0, 1.0]], [[20.0] * 3], [[price, price]])
    error, cost_mape, counted = compute_daily_cost_errors(method, optimum)
    assert not counted[0] and np.isnan(cost_mape[0]) and error[0] == pytest.approx(price)
