import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hvacil.data import Day
from hvacil.errors import SolverError
from hvacil.model import TwoNode
from hvacil.objective import compute_objective, evaluate_objective
from hvacil.optimize import DayOptimizer, SolveStatus, map_highs_status, solve_day, solve_days
from hvacil.params import PAPER, ComfortBand, Horizon, Zone
from hvacil.units import celsius_to_fahrenheit

CONTINUOUS = PAPER.replace(horizon=Horizon(mode="continuous"))
TWO_NODE = PAPER.replace(zone=TwoNode(air_capacity_kwh_per_k=0.6, mass_capacity_kwh_per_k=8.0,
                                      air_mass_resistance_k_per_kw=0.3, air_outdoor_resistance_k_per_kw=4.0,
                                      efficiency=2.5, max_power_kw=15.0))
TWO_NODE_CONTINUOUS = TWO_NODE.replace(horizon=Horizon(mode="continuous"))


def test_lp_and_milp_reach_the_same_optimum_on_every_real_day(train_days, test_days):
    days = list(train_days) + list(test_days)
    assert len(days) >= 200
    lp, milp = DayOptimizer(PAPER, formulation="lp"), DayOptimizer(PAPER, formulation="milp")
    for day in days:
        a, b = lp.solve_day(day), milp.solve_day(day)
        assert a.objective_cents == pytest.approx(b.objective_cents, rel=1e-7), day.date
        assert a.solver_objective_cents == pytest.approx(b.solver_objective_cents, rel=1e-7), day.date


def test_lp_and_milp_agree_in_continuous_operation(test_days):
    lp = solve_days(test_days[:20], CONTINUOUS, formulation="lp")
    milp = solve_days(test_days[:20], CONTINUOUS, formulation="milp")
    for a, b in zip(lp, milp):
        assert a.objective_cents == pytest.approx(b.objective_cents, rel=1e-7)


random_days = st.tuples(
    st.lists(st.floats(-25, 30), min_size=24, max_size=24),
    st.lists(st.floats(0.5, 20), min_size=24, max_size=24),
    st.floats(-25, 30),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_days, st.sampled_from([PAPER, CONTINUOUS]))
def test_lp_equals_milp_on_random_days(data, params):
    outdoor, price, start = data
    lp = DayOptimizer(params, formulation="lp").solve(outdoor, price, start)
    milp = DayOptimizer(params, formulation="milp").solve(outdoor, price, start)
    assert lp.objective_cents == pytest.approx(milp.objective_cents, rel=1e-7, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(random_days)
def test_schedule_temperatures_equal_the_simulator(data):
    outdoor, price, start = data
    for formulation in ("lp", "milp"):
        schedule = DayOptimizer(PAPER, formulation=formulation).solve(outdoor, price, start)
        model = PAPER.model
        simulated = model.indoor_temp_c(model.simulate([start], outdoor, schedule.power_kw))
        np.testing.assert_allclose(schedule.indoor_temp_c, simulated, atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(random_days, st.integers(0, 2**32 - 1))
def test_no_random_feasible_schedule_beats_the_optimum(data, seed):
    outdoor, price, start = data
    optimum = DayOptimizer(PAPER).solve(outdoor, price, start)
    rng = np.random.default_rng(seed)
    # Random schedules, and perturbations of the optimum, all inside [0, Pmax].
    candidates = np.concatenate([
        rng.uniform(0, PAPER.zone.max_power_kw, (200, 24)),
        np.clip(optimum.power_kw + rng.normal(0, 0.5, (200, 24)), 0, PAPER.zone.max_power_kw),
    ])
    objective = evaluate_objective(candidates, np.tile(outdoor, (400, 1)), np.tile(price, (400, 1)),
                                   np.full(400, start), PAPER).objective_cents
    assert objective.min() >= optimum.objective_cents - 1e-9


def test_schedule_objective_matches_the_evaluator(test_days):
    day = test_days[5]
    schedule = solve_day(day, PAPER)
    parts = evaluate_objective(schedule.power_kw, day.outdoor_temp_c, day.price_cents_per_kwh,
                               day.outdoor_temp_c[0], PAPER)
    assert (parts.cost_cents, parts.discomfort_kh, parts.objective_cents) == pytest.approx(
        (schedule.cost_cents, schedule.discomfort_kh, schedule.objective_cents), rel=1e-9)
    assert schedule.solver_objective_cents == pytest.approx(schedule.objective_cents, rel=1e-9)


def test_one_objective_for_schedule_and_metrics(test_days):
    # 2017-01-01: the schedule's objective and the closed-loop metrics count the same slots (2..24);
    # the paper's MOF_2 adds the constant TDC of the cold start at slot 1.
    day = test_days[0]
    schedule = solve_day(day, PAPER)
    parts = compute_objective(schedule.power_kw, schedule.price_cents_per_kwh, schedule.indoor_temp_c, PAPER)
    assert float(parts.objective_cents) == pytest.approx(schedule.objective_cents, rel=1e-12)
    assert schedule.objective_cents == pytest.approx(110.637, abs=1e-3)
    start_tdc = PAPER.comfort.lower_c - day.outdoor_temp_c[0]
    assert schedule.start_discomfort_kh == pytest.approx(start_tdc)
    assert schedule.paper_objective_cents == pytest.approx(schedule.objective_cents + 7.2 * start_tdc)
    assert schedule.paper_objective_cents == pytest.approx(244.197, abs=1e-3)


def test_fahrenheit_and_celsius_formulations_give_the_same_power(test_days):
    fahrenheit = PAPER.replace(zone=Zone(inertia=0.7, efficiency=2.5, conductance_kw_per_k=0.14, max_power_kw=15.0),
                               comfort=ComfortBand(lower_c=66.2, upper_c=75.2), alpha_cents_per_kh=4.0)
    for formulation in ("lp", "milp"):
        for day in test_days[:15]:
            celsius = solve_day(day, PAPER, formulation=formulation)
            in_f = DayOptimizer(fahrenheit, formulation=formulation).solve(
                celsius_to_fahrenheit(day.outdoor_temp_c), day.price_cents_per_kwh,
                float(celsius_to_fahrenheit(day.outdoor_temp_c[0])))
            np.testing.assert_allclose(in_f.power_kw, celsius.power_kw, atol=1e-6)
            assert in_f.objective_cents == pytest.approx(celsius.objective_cents, rel=1e-7)


def test_paper_convention_leaves_the_last_hour_off(test_days):
    for schedule in solve_days(test_days, PAPER):
        assert schedule.power_kw[-1] == 0.0


def test_a_warm_start_needs_no_heat():
    schedule = DayOptimizer(PAPER).solve(np.full(24, 21.0), np.full(24, 3.0), 21.0)
    np.testing.assert_allclose(schedule.power_kw, 0.0, atol=1e-12)
    assert schedule.cost_cents == pytest.approx(0.0, abs=1e-12)
    assert schedule.discomfort_kh == pytest.approx(0.0, abs=1e-12)


def test_holding_the_lower_bound_by_hand():
    # With flat prices and a constant outdoor temperature the optimum holds T at Tmin:
    # from T = Tmin, p = A/eta * (Tmin - Tout) keeps it there (formula_input_temperature).
    schedule = DayOptimizer(PAPER).solve(np.full(24, 0.0), np.full(24, 2.0), 19.0)
    np.testing.assert_allclose(schedule.power_kw[:-1], 0.252 / 2.5 * 19.0, rtol=1e-9)
    np.testing.assert_allclose(schedule.indoor_temp_c[:-1], 19.0, atol=1e-9)


def test_continuous_operation_carries_the_indoor_temperature(test_days):
    schedules = solve_days(test_days[:3], CONTINUOUS)
    assert schedules[1].indoor_temp_c[0] == schedules[0].indoor_temp_c[-1]
    assert schedules[2].indoor_temp_c[0] == schedules[1].indoor_temp_c[-1]
    assert schedules[0].power_kw[-1] > 0  # T[25] counts, so the last hour heats


def test_model_is_reused_and_sized_as_the_paper_says():
    milp = DayOptimizer(PAPER, formulation="milp")
    assert milp.num_integer == 3 * 24
    lp = DayOptimizer(PAPER)
    assert lp.num_integer == 0
    first = lp.solve(np.zeros(24), np.full(24, 2.0), 0.0)
    second = lp.solve(np.full(24, 5.0), np.full(24, 2.0), 0.0)
    fresh = DayOptimizer(PAPER).solve(np.full(24, 5.0), np.full(24, 2.0), 0.0)
    assert second.objective_cents == pytest.approx(fresh.objective_cents, rel=1e-12)
    assert first.objective_cents != second.objective_cents


def test_highs_statuses_are_mapped():
    import highspy

    assert map_highs_status(highspy.HighsModelStatus.kOptimal) is SolveStatus.OPTIMAL
    assert map_highs_status(highspy.HighsModelStatus.kInfeasible) is SolveStatus.INFEASIBLE
    assert map_highs_status(highspy.HighsModelStatus.kTimeLimit) is SolveStatus.TIME_LIMIT
    assert map_highs_status(highspy.HighsModelStatus.kNotset) is SolveStatus.UNKNOWN


def test_a_non_optimal_solve_is_a_solver_error_naming_the_day():
    optimizer = DayOptimizer(PAPER, formulation="milp")
    optimizer._highs.setOptionValue("time_limit", 0.0)
    with pytest.raises(SolverError, match=r"day 2017-01-01: HiGHS ended with status time_limit"):
        optimizer.solve(np.full(24, -10.0), np.full(24, 3.0), -10.0, date="2017-01-01")


def test_bad_inputs_are_refused():
    optimizer = DayOptimizer(PAPER)
    with pytest.raises(ValueError, match=r"expected 24 outdoor temperatures and prices"):
        optimizer.solve(np.zeros(23), np.zeros(23), 0.0)
    with pytest.raises(ValueError, match=r"formulation='qp' is not allowed"):
        DayOptimizer(PAPER, formulation="qp")


def test_shorter_horizon_for_the_rest_of_a_day(test_days):
    day = test_days[0]
    full = solve_day(day, PAPER)
    # Bellman: the rest of the optimal day from its own state at hour 6 is optimal again.
    rest = DayOptimizer(PAPER, hours=18).solve(day.outdoor_temp_c[6:], day.price_cents_per_kwh[6:],
                                              float(full.indoor_temp_c[6]))
    np.testing.assert_allclose(rest.power_kw, full.power_kw[6:], atol=1e-7)


def test_day_rejects_non_finite_values():
    from hvacil.errors import DataError

    with pytest.raises(DataError, match=r"outdoor_temp_c must be a 1-D array of finite numbers"):
        Day(date=None, outdoor_temp_c=[np.nan] * 24, price_cents_per_kwh=[1.0] * 24)


def test_lp_and_milp_agree_on_the_two_node_house(train_days, test_days):
    days = list(train_days)[::10] + list(test_days)[::3]
    for params in (TWO_NODE, TWO_NODE_CONTINUOUS):
        lp, milp = DayOptimizer(params, formulation="lp"), DayOptimizer(params, formulation="milp")
        for day in days:
            a, b = lp.solve_day(day), milp.solve_day(day)
            assert a.objective_cents == pytest.approx(b.objective_cents, rel=1e-7, abs=1e-7), day.date


def test_two_node_optimum_checked_independently(test_days):
    # Simulate the returned power through the model and evaluate the objective from scratch.
    for day in test_days[:10]:
        schedule = solve_day(day, TWO_NODE)
        model = TWO_NODE.model
        states = model.simulate(model.uniform_state(day.outdoor_temp_c[0]), day.outdoor_temp_c, schedule.power_kw)
        np.testing.assert_allclose(schedule.state, states, atol=1e-6)
        temps = states[:, 0]
        tdc = np.maximum(np.maximum(19.0 - temps[1:-1], 0.0), temps[1:-1] - 24.0)
        objective = float(schedule.power_kw @ day.price_cents_per_kwh + 7.2 * tdc.sum())
        assert objective == pytest.approx(schedule.objective_cents, rel=1e-9)
        assert np.all(schedule.power_kw >= -1e-9) and np.all(schedule.power_kw <= 15.0 + 1e-9)


def test_bellman_on_the_two_node_house(test_days):
    day = test_days[2]
    full = solve_day(day, TWO_NODE)
    # The rest of the optimal day from its own full state at hour 6 is optimal again.
    rest = DayOptimizer(TWO_NODE, steps=18).solve(day.outdoor_temp_c[6:], day.price_cents_per_kwh[6:], full.state[6])
    np.testing.assert_allclose(rest.power_kw, full.power_kw[6:], atol=1e-6)


def test_quarter_hour_steps_hold_hourly_prices(test_days):
    params = PAPER.replace(horizon=Horizon(step_h=0.25))
    day = test_days[4]
    schedule = solve_day(day, params)
    assert schedule.power_kw.shape == (96,) and schedule.state.shape == (97, 1)
    np.testing.assert_array_equal(schedule.price_cents_per_kwh, np.repeat(day.price_cents_per_kwh, 4))
    # Cost counts each quarter hour's energy: kW x 0.25 h x cents/kWh.
    assert schedule.cost_cents == pytest.approx(float(schedule.power_kw @ schedule.price_cents_per_kwh) * 0.25)
    # Finer control can only help: any hourly schedule is also a quarter-hour schedule.
    hourly = solve_day(day, PAPER)
    held = np.repeat(hourly.power_kw, 4)
    parts = evaluate_objective(held, schedule.outdoor_temp_c, schedule.price_cents_per_kwh, day.outdoor_temp_c[0],
                               params)
    assert schedule.objective_cents <= float(parts.objective_cents) + 1e-7


def test_any_horizon_length(test_days):
    day = test_days[4]
    half = solve_day(day, PAPER.replace(horizon=Horizon(hours=12)))
    assert half.power_kw.shape == (12,)
    assert half.power_kw[-1] == pytest.approx(0.0, abs=1e-9)  # the paper convention's free last step
    from hvacil.data import join_days
    from hvacil.errors import ConfigError

    with pytest.raises(ConfigError, match=r"horizon.hours=48 is longer than day 2017-01-05 \(24 h\)"):
        solve_day(day, PAPER.replace(horizon=Horizon(hours=48)))
    two_days = solve_day(join_days(test_days[4:6]), PAPER.replace(horizon=Horizon(hours=48)))
    assert two_days.power_kw.shape == (48,)


def test_optimizers_made_in_threads_print_no_banner_and_keep_standard_output(capfd):
    # The banner suppression swaps fd 1; a lock serialises it (a race could not be provoked here to test the lock).
    from concurrent.futures import ThreadPoolExecutor

    from hvacil.optimize import new_highs

    with ThreadPoolExecutor(max_workers=8) as pool:
        made = list(pool.map(lambda _: new_highs(), range(32)))
    assert len(made) == 32
    print("still here")
    out = capfd.readouterr().out
    assert "still here" in out and "HiGHS" not in out


def test_a_long_chain_at_household_prices_that_breaks_the_simplex_is_solved_by_interior_point():
    """150 validation days of the two-node house chained at household prices: HiGHS 1.x's dual simplex ends in
    "Not Set" after postsolve here; the LP is solved again by interior point, to an optimum at least as good as
    any schedule a rule would run."""
    from hvacil.comfort import greedy_power
    from hvacil.data import load_default_validation_days
    from hvacil.data.days import episode_inputs
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.data.tariffs import apply_tariff
    from hvacil.tariff import Tariff

    base = packaged_scenarios()["two-node"].params
    days = load_default_validation_days()
    household = apply_tariff(days, Tariff(energy="file", network_cents_per_kwh=15.0, tax_percent=19.0))
    params = base.replace(horizon=Horizon(mode="continuous", hours=24 * len(days)))
    inputs = [episode_inputs(d, 24, 1.0) for d in household]
    outdoor, price = (np.concatenate([i[j] for i in inputs]) for j in (0, 1))
    optimizer = DayOptimizer(params)
    schedule = optimizer.solve(outdoor, price, 4.3)
    model = params.model
    states = model.simulate(model.uniform_state(4.3), outdoor, schedule.power_kw)
    achieved = compute_objective(schedule.power_kw, price, states @ model.c, params).objective_cents
    assert float(achieved) == pytest.approx(schedule.objective_cents, rel=1e-7)
    x, greedy = model.uniform_state(4.3), []
    for t_out in outdoor:
        greedy.append(greedy_power(params, x, t_out))
        x = model.step_one(x, t_out, greedy[-1])
    rule = model.simulate(model.uniform_state(4.3), outdoor, np.array(greedy)) @ model.c
    assert schedule.objective_cents <= float(compute_objective(np.array(greedy), price, rule, params).objective_cents)
