"""Comfort schedules: the band per hour and day type, in the objective, the optimiser (LP and MILP), MPC, the rules,
the runtime and the environments."""

import dataclasses
import datetime as dt

import numpy as np
import pytest

from hvacil.comfort import greedy_power, rule_band
from hvacil.control.base import DayContext, Observation
from hvacil.control.rules import GreedyController, HysteresisThermostat
from hvacil.errors import ConfigError, DataError
from hvacil.objective import compute_objective
from hvacil.optimize import DayOptimizer
from hvacil.params import PAPER, ComfortBand, Horizon, parameters_from_dict, read_parameters, to_toml

#: BOPTEST-like: 21-24 °C occupied on weekdays 07-20 h (and weekends 09-22 h), 15-30 °C otherwise.
OCCUPIED = [{"start_hour": 7, "end_hour": 20, "lower_c": 21.0, "upper_c": 24.0, "days": "weekdays"},
            {"start_hour": 9, "end_hour": 22, "lower_c": 21.0, "upper_c": 24.0, "days": "weekends"}]
SCHEDULE = ComfortBand(lower_c=15.0, upper_c=30.0, periods=OCCUPIED)
FRIDAY, SATURDAY = dt.date(2017, 1, 6), dt.date(2017, 1, 7)


def scheduled(params=PAPER, **horizon):
    return params.replace(comfort=SCHEDULE, horizon=dataclasses.replace(params.horizon, **horizon))


def test_the_band_of_each_hour_follows_the_day_type_and_runs_past_midnight():
    lower, upper = SCHEDULE.hourly(FRIDAY)
    np.testing.assert_array_equal(lower, [15.0] * 7 + [21.0] * 13 + [15.0] * 4)
    np.testing.assert_array_equal(upper, [30.0] * 7 + [24.0] * 13 + [30.0] * 4)
    saturday = SCHEDULE.hourly(SATURDAY)[0]
    np.testing.assert_array_equal(saturday, [15.0] * 9 + [21.0] * 13 + [15.0] * 2)
    # T[1..N+1] of a day from step 24 of quarter hours (06:00): the temperature at 07:00 is the occupied band's.
    lower, _ = SCHEDULE.bounds(FRIDAY, 8, 0.25, start_step=24)
    np.testing.assert_array_equal(lower, [15.0] * 4 + [21.0] * 5)
    two_days = SCHEDULE.bounds(FRIDAY, 48, 1.0)[0]
    np.testing.assert_array_equal(two_days[24:], np.r_[saturday, 15.0])  # Saturday, then Sunday 00:00
    assert not ComfortBand().scheduled and (ComfortBand().bounds(None, 3, 1.0)[0] == 19.0).all()
    with pytest.raises(ConfigError, match=r"follows a schedule \(comfort.periods\): its bounds need the date"):
        SCHEDULE.bounds(None, 24, 1.0)


@pytest.mark.parametrize("periods, message", [
    ([{"start_hour": 7, "end_hour": 20, "lower_c": 21.0, "upper_c": 24.0},
      {"start_hour": 19, "end_hour": 22, "lower_c": 20.0, "upper_c": 24.0}],
     r"comfort.periods: hour 19 of a weekday is in 2 periods; allowed: at most one"),
    ([{"start_hour": 7, "end_hour": 20, "lower_c": 25.0, "upper_c": 24.0}],
     r"comfort.periods\[0\].lower_c=25.0 must be below comfort.periods\[0\].upper_c=24.0"),
    ([{"start_hour": 7, "end_hour": 25, "lower_c": 21.0, "upper_c": 24.0}],
     r"comfort.periods\[0\]: hours 7..25 are out of range; allowed: 0 <= start_hour < end_hour <= 24"),
    ([{"start_hour": 7, "end_hour": 20, "lower_c": 21.0}], r"comfort.periods\[0\]: missing value upper_c"),
    ([{"start_hour": 7, "end_hour": 20, "lower_c": 21.0, "upper_c": 24.0, "days": "mondays"}],
     r"comfort.periods\[0\].days='mondays' is not allowed; allowed: all, weekdays, weekends"),
    ([{"start_hour": 7, "end_hour": 20, "lower_c": 500.0, "upper_c": 600.0}],
     r"comfort.periods\[0\].lower_c=500.0 is out of range; allowed: -100 to 200"),
])
def test_bad_periods_name_the_period_and_what_is_allowed(periods, message):
    with pytest.raises(ConfigError, match=message):
        ComfortBand(lower_c=15.0, upper_c=30.0, periods=periods)


def test_a_schedule_round_trips_through_toml_and_a_band_without_one_writes_as_before(tmp_path):
    params = scheduled()
    path = tmp_path / "schedule.toml"
    path.write_text(to_toml(params))
    assert read_parameters(path) == params
    assert PAPER.to_dict()["comfort"] == {"lower_c": PAPER.comfort.lower_c, "upper_c": PAPER.comfort.upper_c}
    assert parameters_from_dict(PAPER.to_dict()) == PAPER


def test_the_objective_counts_each_temperature_against_its_own_band():
    params = scheduled(mode="continuous")
    temps = np.full(25, 18.0)  # 18 °C all day: 3 K short of the occupied band, inside the setback
    parts = compute_objective(np.zeros(24), np.full(24, 3.0), temps, params, dates=[FRIDAY])
    assert float(parts.discomfort_kh) == pytest.approx(3.0 * 13)  # T at 07:00..19:00, slots 2..25
    saturday = compute_objective(np.zeros(24), np.full(24, 3.0), temps, params, dates=[SATURDAY])
    assert float(saturday.discomfort_kh) == pytest.approx(3.0 * 13)  # 09:00..21:00
    with pytest.raises(ConfigError, match="its bounds need the date"):
        compute_objective(np.zeros(24), np.full(24, 3.0), temps, params)


@pytest.mark.parametrize("mode", ["paper", "continuous"])
def test_the_lp_and_the_milp_find_the_same_optimum_under_a_schedule(test_days, mode):
    params = scheduled(mode=mode)
    day = test_days[4]
    lp = DayOptimizer(params, formulation="lp").solve_day(day)
    milp = DayOptimizer(params, formulation="milp").solve_day(day)
    assert lp.objective_cents == pytest.approx(milp.objective_cents, rel=1e-6, abs=1e-6)
    recomputed = compute_objective(lp.power_kw, lp.price_cents_per_kwh, lp.indoor_temp_c, params, dates=[day.date])
    assert float(recomputed.objective_cents) == pytest.approx(lp.objective_cents)
    assert lp.solver_objective_cents == pytest.approx(lp.objective_cents, rel=1e-7, abs=1e-6)
    # The schedule costs something: the occupied band is 2 K above the paper's 19 °C, the setback 4 K below.
    lower = SCHEDULE.bounds(day.date, 24, 1.0)[0]
    occupied = lower[1:-1] == 21.0 if mode == "paper" else lower[1:] == 21.0
    counted = lp.indoor_temp_c[1:-1] if mode == "paper" else lp.indoor_temp_c[1:]
    assert counted[occupied].min() > 20.5 and counted[~occupied].min() < 19.0


def test_one_optimiser_solves_a_schedule_day_after_day_and_then_a_plain_band_again(test_days):
    params = scheduled()
    optimizer = DayOptimizer(params)
    first = [optimizer.solve_day(d) for d in list(test_days)[:3]]
    again = [DayOptimizer(params).solve_day(d) for d in list(test_days)[:3]]
    for a, b in zip(first, again):
        np.testing.assert_allclose(a.power_kw, b.power_kw, atol=1e-9)
    plain = DayOptimizer(PAPER)
    outdoor, price = np.full(24, -5.0), np.full(24, 3.0)
    banded = plain.solve(outdoor, price, 19.0, band=(np.full(25, 22.0), np.full(25, 24.0)))
    assert banded.indoor_temp_c[1:-1].min() > 21.5
    back = plain.solve(outdoor, price, 19.0)  # the parameters' own band again
    assert back.indoor_temp_c[1:-1].min() == pytest.approx(19.0, abs=0.05)


def test_mpc_preheats_for_the_occupied_band_from_the_schedule_of_its_step(test_days):
    from hvacil.control.planning import MPCController
    from hvacil.evaluation.simulation import simulate_controller
    from hvacil.forecasts import PerfectForecast

    params = scheduled(mode="continuous")
    days = list(test_days)[3:5]
    run = simulate_controller(MPCController(params, PerfectForecast()), days, params)
    weekday = [i for i, d in enumerate(days) if d.date.weekday() < 5][0]
    temps = run.indoor_temp_c[weekday]
    assert temps[7:20].min() > 20.9  # the occupied hours' band is held
    assert temps[3] < 17.0  # the night is set back
    assert run.power_kw[weekday, 6] > run.power_kw[weekday, 2]  # heat before 07:00 to be warm at 07:00


def test_the_rules_aim_at_the_band_in_force_at_the_end_of_their_step():
    params = scheduled()
    band = rule_band(params, FRIDAY)
    assert band[0][6] == 21.0 and band[0][5] == 15.0  # step 6 ends at 07:00
    greedy = GreedyController(params)
    greedy.reset(DayContext(date=FRIDAY, price_cents_per_kwh=np.full(24, 3.0), initial_indoor_temp_c=17.0))
    state = np.array([17.0])
    at = {k: greedy.decide(Observation(hour=k, step=k, indoor_temp_c=17.0, outdoor_temp_c=-5.0,
                                       price_cents_per_kwh=3.0, state=state)) for k in (5, 6)}
    assert at[6] == pytest.approx(greedy_power(params, state, -5.0, 21.0)) and at[6] > at[5]
    assert at[5] == pytest.approx(greedy_power(params, state, -5.0, 15.0))
    with pytest.raises(ConfigError, match="a comfort rule needs the band in force at the end of the step"):
        greedy_power(params, state, -5.0)
    thermostat = HysteresisThermostat(params)
    thermostat.reset(DayContext(date=FRIDAY, price_cents_per_kwh=np.full(24, 3.0), initial_indoor_temp_c=17.0))
    thermostat.decide(Observation(hour=6, step=6, indoor_temp_c=17.0, outdoor_temp_c=-5.0, price_cents_per_kwh=3.0,
                                  state=state))
    assert thermostat.setpoint_c == 21.0 + thermostat.hysteresis_k


def test_the_runtime_needs_the_day_of_a_schedule_and_guards_to_its_band(paper_policy_file, test_days):
    from hvacil.runtime import Runtime

    params = scheduled()
    runtime = Runtime.load(paper_policy_file, params, fallback="none", allow_mismatch=True)
    prices = test_days[0].price_cents_per_kwh
    with pytest.raises(DataError, match=r"give day, the ISO date of the step"):
        runtime.decide(step=6, outdoor_temp_c=-5.0, indoor_temp_c=17.0, prices_cents_per_kwh=prices)
    with pytest.raises(DataError, match=r"day='Friday'; allowed: an ISO date"):
        runtime.decide(step=6, outdoor_temp_c=-5.0, indoor_temp_c=17.0, prices_cents_per_kwh=prices, day="Friday")
    runtime.network.decide = lambda row: 0.0
    early = runtime.decide(step=5, outdoor_temp_c=-5.0, indoor_temp_c=17.0, prices_cents_per_kwh=prices,
                           day="2017-01-06")
    at_seven = runtime.decide(step=6, outdoor_temp_c=-5.0, indoor_temp_c=17.0, prices_cents_per_kwh=prices,
                              day="2017-01-06")
    assert early.setpoint_c == pytest.approx(15.0, abs=1e-6) or early.power_kw == 0.0
    assert at_seven.setpoint_c == pytest.approx(21.0, abs=1e-6) and at_seven.safety_acted


def test_the_batched_fleet_refuses_a_schedule(test_days):
    from hvacil.control.fleet import GreedyFleet
    from hvacil.evaluation.fleet import simulate_fleet

    params = scheduled()
    with pytest.raises(ConfigError, match=r"building 0 has a comfort schedule \(comfort.periods\)"):
        simulate_fleet(GreedyFleet([params.model], params.comfort.lower_c), list(test_days)[:1], [params])


def test_the_period_optimum_takes_each_days_band_across_a_gap():
    from hvacil.control.planning import period_band

    params = scheduled(mode="continuous")
    days = [type("D", (), {"date": FRIDAY})(), type("D", (), {"date": FRIDAY + dt.timedelta(days=7)})()]
    lower, _ = period_band(params, days)
    one = SCHEDULE.bounds(FRIDAY, 24, 1.0)[0]
    np.testing.assert_array_equal(lower, np.r_[one[:-1], one])  # two Fridays, a week apart
    assert period_band(PAPER.replace(horizon=Horizon(mode="continuous")), days) is None


def test_the_schedule_inputs_say_the_band_the_hours_to_its_change_and_the_change():
    from hvacil.policy.features import SCHEDULE_HORIZON_H, day_schedules, schedule_columns

    lower = np.r_[[15.0] * 6, [21.0] * 13, [15.0] * 29]  # the end of steps 0..47: 21 °C from 07:00 to 19:00
    columns = schedule_columns(lower, 24, 1.0)
    np.testing.assert_allclose(columns[0], [15.0, 6.0, 6.0])  # at 01:00, 6 h until the band rises by 6 K
    np.testing.assert_allclose(columns[5], [15.0, 1.0, 6.0])
    np.testing.assert_allclose(columns[6], [21.0, 13.0, -6.0])  # from 07:00, 13 h until it falls back
    np.testing.assert_allclose(columns[20], [15.0, SCHEDULE_HORIZON_H, 0.0])  # no change within a day
    params = scheduled()
    friday = day_schedules(params, [FRIDAY], 24, 1.0)[0]
    np.testing.assert_allclose(friday[6], [21.0, 13.0, -6.0])
    np.testing.assert_allclose(friday[19], [15.0, 13.0, 6.0])  # from Friday 20:00 to Saturday 09:00
    plain = day_schedules(PAPER, [None], 24, 1.0)[0]
    assert (plain[:, 0] == PAPER.comfort.lower_c).all() and (plain[:, 1] == SCHEDULE_HORIZON_H).all()


def test_a_schedule_policy_labels_and_runs_with_the_same_inputs(test_days):
    from hvacil.learning.labelling import label_days
    from hvacil.policy.features import InputRows, feature_names

    params = scheduled(mode="continuous")
    days = list(test_days)[3:6]
    data = label_days(days, params, feature_set="physics+schedule", progress=False)
    names = feature_names("physics+schedule")
    table = data.table
    rows = InputRows("physics+schedule", params)
    day = days[1]
    rows.begin_day(np.repeat(day.price_cents_per_kwh, 1), 1.0, band=rule_band(params, day.date))
    ours = table[table["date"] == day.date]
    for k in (0, 6, 19):
        state = np.array([ours["indoor_temp_c"].iloc[k], 18.0])
        x = rows.fill(k, float(ours["outdoor_temp_c"].iloc[k]), float(ours["indoor_temp_c"].iloc[k]), state)
        for name in ("band_lower_c", "hours_to_band_change", "band_change_k"):
            assert x[names.index(name)] == pytest.approx(ours[name].iloc[k]), (k, name)
        lower = rule_band(params, day.date)[0][k]  # the power to reach the band at the end of the step, not its top
        assert x[names.index("need_power_kw")] == pytest.approx(
            params.model.power_to_reach_one(lower, state, float(ours["outdoor_temp_c"].iloc[k]))
            * params.model.efficiency / params.equipment.limits_one(params.model, 0.0)[0])
    # A building without a schedule: the band never changes within the day's look.
    plain = InputRows("physics+schedule", PAPER)
    plain.begin_day(day.price_cents_per_kwh, 1.0)
    x = plain.fill(3, -2.0, 19.5, np.array([19.5]))
    assert [x[names.index(n)] for n in ("band_lower_c", "hours_to_band_change", "band_change_k")] == \
        [PAPER.comfort.lower_c, 24.0, 0.0]
    from hvacil.policy.features import day_rows
    with pytest.raises(ConfigError, match=r"feature set 'physics\+schedule' needs the comfort schedule's inputs "
                                          r"of the day"):
        day_rows("physics+schedule", day.price_cents_per_kwh[None, :])


def test_an_on_off_units_inputs_aim_at_the_scheduled_band(test_days):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.policy.features import FEATURE_SETS, InputRows

    params = scheduled().replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0))
    rows = InputRows("on-off", params)
    rows.begin_day(test_days[0].price_cents_per_kwh, 1.0, band=rule_band(params, FRIDAY))
    x = rows.fill(6, -5.0, 17.0, np.array([17.0]), on=False, steps_in_state=3)
    greedy = x[FEATURE_SETS["on-off"].index("greedy_power_kw")]
    assert greedy == pytest.approx(greedy_power(params, np.array([17.0]), -5.0, 21.0)) and greedy > 0.0


def test_the_schedule_inputs_count_hours_at_quarter_hours_and_look_exactly_one_day_ahead():
    from hvacil.policy.features import SCHEDULE_HORIZON_H, day_schedules, schedule_columns

    quarter = np.r_[[15.0] * 7, [18.0] * 4, [21.0] * 300]  # 15 °C to 02:00, 18 °C for an hour, then 21 °C
    columns = schedule_columns(quarter, 96, 0.25)
    np.testing.assert_allclose(columns[0], [15.0, 1.75, 3.0])  # the first change, not the second, 1.75 h on
    np.testing.assert_allclose(columns[7], [18.0, 1.0, 3.0])
    edge = np.r_[15.0, [15.0] * 23, 21.0, [21.0] * 30]  # a change exactly 24 h after the end of step 0
    assert schedule_columns(edge, 1, 1.0)[0].tolist() == [15.0, 24.0, 6.0]
    beyond = np.r_[15.0, [15.0] * 24, 21.0, [21.0] * 30]  # 25 h: beyond the horizon
    assert schedule_columns(beyond, 1, 1.0)[0].tolist() == [15.0, SCHEDULE_HORIZON_H, 0.0]
    params = scheduled(step_h=0.25)
    friday = day_schedules(params, [FRIDAY], 96, 0.25)[0]
    np.testing.assert_allclose(friday[26], [15.0, 0.25, 6.0])  # step 26 ends at 06:45, a quarter hour before 07:00
    assert day_schedules(params, [], 96, 0.25).shape == (0, 96, 3)


def test_the_learned_controller_and_the_gym_env_follow_the_schedule(paper_policy, test_days):
    pytest.importorskip("gymnasium")
    from hvacil.envs import HvacilEnv
    from hvacil.evaluation.simulation import simulate_controller
    from hvacil.experiments.controllers import build_controller

    params = scheduled(mode="continuous")
    days = list(test_days)[3:5]
    weekday = [i for i, d in enumerate(days) if d.date.weekday() < 5][0]
    guarded = simulate_controller(build_controller("imitation+safety", params, paper_policy), days, params)
    assert guarded.indoor_temp_c[weekday, 7:20].min() > 20.99  # the runtime's rule holds the occupied band
    env = HvacilEnv(params, days=type(test_days)(tuple(days[weekday:weekday + 1])), episode_days=1)
    env.reset(seed=0)
    rewards = []
    for _ in range(24):
        _, reward, *_ = env.step([0.0])  # no heat: the discomfort is the schedule's band at the end of each step
        rewards.append(reward)
    lower = SCHEDULE.bounds(days[weekday].date, 24, 1.0)[0]
    assert rewards[6] < rewards[5]  # the 21 °C band from 07:00 costs more than the 15 °C setback before it
    assert lower[7] == 21.0 and lower[6] == 15.0
