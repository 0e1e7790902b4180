import itertools
import tomllib

import numpy as np
import pytest

from hvacil.control.base import Observation
from hvacil.control.planning import DayOptimumController
from hvacil.control.safety import FeasibilityLayer, SafetyLayer
from hvacil.equipment import (HeatPump, OnOffHeatPump, OnOffStatus, advance_on_off, enforce_on_off, round_on_off,
                              fit_performance_curves, read_performance_csv)
from hvacil.errors import ConfigError, DataError, SolverError
from hvacil.evaluation.simulation import simulate_controller
from hvacil.optimize import DayOptimizer, SolveStatus
from hvacil.params import PAPER, Horizon, parameters_from_dict, to_toml

ON_OFF = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0, min_off_h=2.0,
                                               start_cost_cents=1.5))


def test_curves_follow_the_manufacturer_points_within_the_reported_error():
    data = read_performance_csv()
    assert len(data["source_air_temp_c"]) == 33
    for water in (30.0, 40.0, 50.0, 55.0):
        curves = fit_performance_curves(water)
        at = np.isclose(data["load_water_inlet_temp_c"], water)
        outdoor = data["source_air_temp_c"][at]
        cop = data["heating_capacity_kw"][at] / data["electric_power_kw"][at]
        cop_error = np.abs(curves.cop(outdoor) - cop)
        cap_error = np.abs(curves.capacity_kw(outdoor) - data["heating_capacity_kw"][at])
        assert cop_error.max() == pytest.approx(curves.report["cop_max_error"])
        assert cap_error.max() == pytest.approx(curves.report["capacity_max_error_kw"])
        assert np.sqrt(np.mean(cop_error ** 2)) == pytest.approx(curves.report["cop_rmse"])
    curves = fit_performance_curves(40.0)
    assert curves.report["cop_rmse"] < 0.15 and curves.report["capacity_rmse_kw"] < 1.0
    # Colder means less output and a lower COP, inside the data and beyond it.
    grid = np.linspace(-35.0, 30.0, 131)
    assert (np.diff(curves.cop(grid)) >= 0).all() and (np.diff(curves.capacity_kw(grid)) >= 0).all()
    # Beyond the data the curves continue along the tangent: continuous at the edges.
    low, high = curves.outdoor_range_c
    for edge in (low, high):
        assert curves.capacity_kw(edge - 1e-7) == pytest.approx(curves.capacity_kw(edge + 1e-7), abs=1e-5)
    assert curves.cop(-200.0) == 1.0 and curves.capacity_kw(-200.0) == 0.0


def test_a_water_temperature_the_data_lacks_is_refused():
    with pytest.raises(ConfigError, match=r"water_temp_c=35.0 is not a water temperature .* allowed: 30, 40, 50, 55"):
        HeatPump(water_temp_c=35.0)


def test_a_bad_performance_file_names_line_and_column(tmp_path):
    path = tmp_path / "hp.csv"
    path.write_text("source_air_temp_c,load_water_inlet_temp_c,heating_capacity_kw,electric_power_kw\n"
                    "-7,40,7.6,3.4\n0,40,abc,3.9\n")
    with pytest.raises(DataError, match=r"hp.csv line 3: heating_capacity_kw='abc' is not a number"):
        read_performance_csv(path)
    path.write_text("source_air_temp_c,heating_capacity_kw\n1,2\n")
    with pytest.raises(DataError, match=r"line 1: missing column\(s\) load_water_inlet_temp_c, electric_power_kw"):
        read_performance_csv(path)


def test_equipment_round_trips_through_toml_and_bad_keys_are_named():
    params = ON_OFF
    assert parameters_from_dict(tomllib.loads(to_toml(params))) == params
    assert "equipment" not in PAPER.to_dict()  # files of earlier versions stay as they were
    data = tomllib.loads(to_toml(params))
    data["equipment"]["min_runtime"] = 3
    with pytest.raises(ConfigError, match=r"unknown key\(s\) min_runtime for kind 'on-off-heat-pump'"):
        parameters_from_dict(data)
    data["equipment"] = {"kind": "boiler"}
    with pytest.raises(ConfigError, match=r"equipment.kind='boiler' is not allowed; allowed: ideal, heat-pump"):
        parameters_from_dict(data)
    with pytest.raises(ConfigError, match=r"min_on_h=0.5 is not a whole number of control steps of 1 h"):
        PAPER.replace(equipment=OnOffHeatPump(min_on_h=0.5))
    with pytest.raises(ConfigError, match=r"min_modulation=1.0 is out of range"):
        OnOffHeatPump(min_modulation=1.0)


def test_the_plant_rule_keeps_minimum_run_and_rest_times():
    on = OnOffStatus(on=True, steps_in_state=1)
    assert enforce_on_off(0.0, on, 1.0, 5.0, 3, 2) == (1.0, True)       # must stay on: runs at its minimum
    assert enforce_on_off(0.0, OnOffStatus(True, 3), 1.0, 5.0, 3, 2) == (0.0, False)
    assert enforce_on_off(4.0, OnOffStatus(False, 1), 1.0, 5.0, 3, 2) == (0.0, True)  # must rest
    assert enforce_on_off(7.0, OnOffStatus(False, 2), 1.0, 5.0, 3, 2) == (5.0, True)  # runs, at most Pmax
    assert enforce_on_off(0.6, OnOffStatus(False, 9), 1.0, 5.0, 3, 2) == (1.0, True)  # >= half the minimum: on
    assert enforce_on_off(0.4, OnOffStatus(False, 9), 1.0, 5.0, 3, 2) == (0.0, True)
    status = OnOffStatus()
    assert advance_on_off(status, True) and status.steps_in_state == 1
    assert not advance_on_off(status, True) and status.steps_in_state == 2


def _feasible(pattern, before_on, before_steps, up, down):
    """Independent check: every run that ends (by a switch) lasted its minimum, history included."""
    current, length = before_on, before_steps
    for value in pattern:
        if value != current:
            if length < (up if current else down):
                return False
            current, length = value, 1
        else:
            length += 1
    return True


@pytest.mark.parametrize("before", [(False, 10 ** 6), (True, 1), (False, 1), (True, 5)])
def test_milp_equals_brute_force_over_every_switching_pattern(test_days, before):
    steps = 6
    params = ON_OFF.replace(horizon=Horizon(mode="continuous", hours=steps))
    day = test_days[10]
    outdoor, price = day.outdoor_temp_c[:steps], day.price_cents_per_kwh[:steps]
    status = OnOffStatus(*before)
    start = 17.5
    milp = DayOptimizer(params).solve(outdoor, price, start, initial_status=OnOffStatus(*before))
    fixed = DayOptimizer(params)
    best = np.inf
    for pattern in itertools.product((0, 1), repeat=steps):
        if not _feasible(pattern, int(before[0]), before[1], 2, 2):
            continue
        try:
            schedule = fixed.solve(outdoor, price, start, initial_status=status, fixed_on=pattern)
        except (ConfigError, SolverError):
            continue
        best = min(best, schedule.objective_cents)
    assert milp.status is SolveStatus.OPTIMAL
    assert milp.objective_cents == pytest.approx(best, rel=1e-7, abs=1e-7)
    assert _feasible([int(v) for v in milp.on], int(before[0]), before[1], 2, 2)
    assert milp.starts == float(np.sum(np.diff(np.concatenate([[before[0]], milp.on])) > 0))


@pytest.mark.parametrize("before", [(False, 10 ** 6), (True, 1), (False, 1), (True, 5)])
def test_rounding_a_relaxation_keeps_the_run_times(before):
    rng = np.random.default_rng(len(before) + before[1])
    for _ in range(50):
        fractional = rng.random(12)
        pattern = round_on_off(fractional, OnOffStatus(*before), 2, 3)
        assert set(pattern) <= {0.0, 1.0} and _feasible([int(v) for v in pattern], int(before[0]), before[1], 2, 3)
        free = OnOffStatus(*before).steps_in_state >= (2 if before[0] else 3)
        if free:  # where the unit may switch, the first step is the rounded value
            assert pattern[0] == float(fractional[0] >= 0.5)


@pytest.mark.parametrize("before", [(False, 10 ** 6), (True, 1)])
def test_the_warm_started_milp_has_the_same_optimum(test_days, before):
    params = ON_OFF.replace(horizon=Horizon(mode="continuous", hours=24))
    cold, warm = DayOptimizer(params), DayOptimizer(params, warm_start=True)
    for day in test_days[8:12]:
        a = cold.solve(day.outdoor_temp_c, day.price_cents_per_kwh, 19.5, initial_status=OnOffStatus(*before))
        b = warm.solve(day.outdoor_temp_c, day.price_cents_per_kwh, 19.5, initial_status=OnOffStatus(*before))
        assert b.status is SolveStatus.OPTIMAL
        assert b.objective_cents == pytest.approx(a.objective_cents, rel=1e-9, abs=1e-7)
    assert warm._relaxed is not None and not DayOptimizer(PAPER, warm_start=True).warm_start  # an LP needs none


def test_the_relaxation_bounds_the_milp_and_the_modulating_lp_bounds_both(test_days):
    for day in test_days[:3]:
        milp = DayOptimizer(ON_OFF).solve_day(day)
        relaxed = DayOptimizer(ON_OFF, relax_on_off=True).solve_day(day)
        assert relaxed.objective_cents <= milp.objective_cents + 1e-7
        assert milp.objective_cents == pytest.approx(milp.solver_objective_cents, rel=1e-9, abs=1e-7)
        # Heat within the unit's limits at each step's outdoor temperature.
        eq = ON_OFF.equipment
        qmax = eq.max_heat_kw(milp.outdoor_temp_c)
        on = milp.on > 0.5
        assert (milp.heat_kw <= qmax + 1e-6).all()
        assert (milp.heat_kw[on] >= eq.min_modulation * qmax[on] - 1e-6).all()
        assert (milp.power_kw[~on] <= 1e-9).all()


def test_the_closed_loop_reproduces_the_optimum_and_the_layer_keeps_commands_feasible(test_days):
    params = ON_OFF.replace(horizon=Horizon(mode="continuous"))
    days = test_days[:3]
    optimum = simulate_controller(DayOptimumController(params), days, params)
    reference = DayOptimumController(params)
    assert optimum.clipped_steps == 0
    # Chained: each day starts from the previous day's end state and the unit's status.
    result = simulate_controller(reference, days, params)
    np.testing.assert_allclose(result.indoor_temp_c[:, 1:],
                               np.stack([s.indoor_temp_c[1:] for s in reference.schedules]), atol=1e-9)
    assert list(result.starts) == [s.starts for s in reference.schedules]

    class Random:
        name, forecast = "random", None

        def __init__(self):
            self.rng = np.random.default_rng(0)

        def reset(self, context):
            pass

        def decide(self, observation: Observation):
            return float(self.rng.uniform(-2.0, 12.0))

    raw = simulate_controller(Random(), days, params)
    layered = simulate_controller(FeasibilityLayer(Random(), params), days, params)
    assert raw.clipped_steps > 0 and layered.clipped_steps == 0
    np.testing.assert_array_equal(raw.power_kw, layered.power_kw)  # the layer applies the plant's own rule
    changes = layered.info["feasibility_change_kw"]
    assert np.isfinite(changes).all() and (changes > 0).any()


def test_a_time_limit_stop_is_reported_never_taken_as_optimal(test_days):
    params = ON_OFF.replace(horizon=Horizon(step_h=0.25), equipment=OnOffHeatPump(capacity_scale=2.0))
    with pytest.raises(SolverError, match=r"status time_limit .* after 0.001 s .*raise time_limit_s"):
        DayOptimizer(params, time_limit_s=0.001).solve_day(test_days[0])
    stopped = DayOptimizer(params, time_limit_s=0.3, accept_time_limit=True).solve_day(test_days[0])
    assert stopped.status in (SolveStatus.TIME_LIMIT, SolveStatus.OPTIMAL)
    if stopped.status is SolveStatus.TIME_LIMIT:
        assert stopped.mip_gap > 0


def test_a_node_limit_labels_with_a_feasible_incumbent_and_a_proven_day_is_optimal(test_days, solved_as_simulated):
    params = ON_OFF.replace(horizon=Horizon(mode="continuous", hours=24))
    proven, limited = DayOptimizer(params), DayOptimizer(params, node_limit=1)
    stopped, short = 0, 0.0
    for day in test_days[:6]:
        best = proven.solve(day.outdoor_temp_c, day.price_cents_per_kwh, 19.5, date=day.date)
        s = solved_as_simulated(limited, params, day, 19.5)  # its powers through the plant give its temperatures
        assert s.objective_cents >= best.objective_cents - 1e-7
        short = max(short, s.objective_cents - best.objective_cents)
        assert _feasible([int(v) for v in s.on], 0, 10 ** 6, 2, 2)
        if s.status is SolveStatus.NODE_LIMIT:
            stopped += 1
            assert s.mip_gap > 0
        else:  # proven within the limit: the optimum itself
            assert s.status is SolveStatus.OPTIMAL and s.mip_gap == 0.0
            assert s.objective_cents == pytest.approx(best.objective_cents, rel=1e-9, abs=1e-7)
        again = DayOptimizer(params, node_limit=1).solve(day.outdoor_temp_c, day.price_cents_per_kwh, 19.5)
        np.testing.assert_array_equal(again.power_kw, s.power_kw)  # a node limit is not a clock: the same labels
    assert 0 < stopped < 6  # both outcomes met: some days stop at the root node, others are proven there
    assert short > 1.0  # and the limit does stop short of the optimum somewhere [cents]


@pytest.mark.parametrize("bad", [0, -3, 1.5, True, "100"])
def test_a_node_limit_must_be_a_positive_integer(bad):
    with pytest.raises(ConfigError, match=r"node_limit=.* out of range; allowed: an integer >= 1"):
        DayOptimizer(ON_OFF, node_limit=bad)


def test_scalar_limits_equal_the_vector_ones():
    grid = np.linspace(-40.0, 40.0, 81)
    for equipment in (HeatPump(capacity_scale=1.5), OnOffHeatPump(water_temp_c=55.0), PAPER.equipment):
        limits = equipment.limits(PAPER.model, grid)
        one = np.array([equipment.limits_one(PAPER.model, t) for t in grid])
        np.testing.assert_allclose(one[:, 0], limits.heat_per_kw, rtol=1e-12)
        np.testing.assert_allclose(one[:, 1], limits.min_power_kw, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(one[:, 2], limits.max_power_kw, rtol=1e-12)


def test_the_on_off_controller_sees_exactly_the_inputs_it_was_trained_on(test_days):
    from hvacil.control.imitation import ImitationController
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import MLPPolicy, TrainingSettings

    days = test_days[20:22]
    data = label_days(days, ON_OFF, feature_set="on-off", progress=False)
    policy = MLPPolicy(settings=TrainingSettings(max_epochs=1), feature_names=data.feature_names).fit(
        data.features(), data.labels, groups=data.groups, params=ON_OFF)
    imitation = ImitationController(policy)
    optimum = DayOptimumController(ON_OFF)
    rows = []

    class Probe:  # follows the optimum and records what the network would be fed
        name, forecast = "probe", optimum.forecast

        def reset(self, context):
            imitation.reset(context)
            optimum.reset(context)

        def decide(self, observation):
            rows.append(imitation.runtime.rows.fill(observation.step, observation.outdoor_temp_c,
                                                    observation.indoor_temp_c, observation.state, observation.on,
                                                    observation.steps_in_state).copy())
            return optimum.decide(observation)

    simulate_controller(Probe(), days, ON_OFF)
    np.testing.assert_allclose(np.array(rows), data.features(), rtol=1e-9, atol=1e-9)


def test_what_models_the_ideal_heater_only_refuses_a_heat_pump(test_days):
    from hvacil.control.fleet import GreedyFleet
    from hvacil.control.safety import SafetyLayer
    from hvacil.control.rules import GreedyController
    from hvacil.evaluation.fleet import simulate_fleet
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.learning.dagger import run_dagger

    with pytest.raises(ConfigError, match="simulate_fleet: building 0 has equipment 'on-off-heat-pump'"):
        simulate_fleet(GreedyFleet([ON_OFF.model], 19.0), test_days[:1], [ON_OFF])
    modulating = packaged_scenarios()["heat-pump"].params
    assert SafetyLayer(GreedyController(modulating), modulating).rule.label == "safety"  # the projection at its COP
    with pytest.raises(ConfigError, match="DAgger relabels every visited step with a MILP"):
        run_dagger(test_days[:2], ON_OFF)


def _guard(state_c, outdoor_c, power_kw, status, params=ON_OFF):
    from hvacil.comfort import OnOffComfortGuard
    return OnOffComfortGuard(params)(np.array([state_c]), outdoor_c, power_kw, status)


def test_the_comfort_guard_forces_heat_only_where_its_comfort_is_worth_the_price():
    """alpha x COP x the next step's indoor rise per kW of heat is what a kWh buys in comfort [cents/kWh]: at a
    lower price the guard starts a unit the zone needs; at a higher one (a peak) the plant's command stands; without
    a price (the rule alone) it always acts."""
    from hvacil.comfort import OnOffComfortGuard
    from hvacil.params import ComfortBand

    wide = ON_OFF.replace(comfort=ComfortBand(lower_c=19.0, upper_c=50.0))
    guard = OnOffComfortGuard(wide)
    cop = ON_OFF.equipment.limits_one(ON_OFF.model, -5.0)[0]
    rise = ON_OFF.model.b_power[0] / ON_OFF.model.efficiency * cop  # one node: indoor rise per kW of electricity
    worth = wide.alpha_cents_per_kh * rise
    assert guard.worth_heating(-5.0, cop, worth - 1e-6) and not guard.worth_heating(-5.0, cop, worth + 1e-6)
    state, off = np.array([25.0]), OnOffStatus(False, 5)  # 25 °C -> 16 °C next hour unheated: it should start
    _, pmin, _ = ON_OFF.equipment.limits_one(ON_OFF.model, -5.0)
    assert guard(state, -5.0, 0.0, off) >= pmin and guard(state, -5.0, 0.0, off, price_cents_per_kwh=worth / 2) > 0.0
    assert guard(state, -5.0, 0.0, off, price_cents_per_kwh=2 * worth) == 0.0  # dearer than the comfort: left off


def test_the_comfort_guard_keeps_a_unit_on_that_could_not_coast_its_rest_time():
    # ON_OFF: one node, hourly, inertia 0.7; min on 2 h, min off 2 h; Tmin 19 °C. A wide band first (Tmax 50 °C).
    from hvacil.params import ComfortBand
    wide = ON_OFF.replace(comfort=ComfortBand(lower_c=19.0, upper_c=50.0))
    cop, pmin, pmax = ON_OFF.equipment.limits_one(ON_OFF.model, -5.0)
    min_on, min_off = ON_OFF.equipment.min_steps(1.0)
    assert (min_on, min_off) == (2, 2)
    eps, outdoor, conductance = 0.7, -5.0, 0.252   # DESIGN: T+ = eps T + (1 - eps)(T_out + heat / A)

    def coast(temp, steps):  # the zone with the unit off: T -> Tout + eps^k (T - Tout)
        return outdoor + eps ** steps * (temp - outdoor)

    def at_least_power(temp):  # one hour at the unit's least power
        return eps * temp + (1 - eps) * (outdoor + pmin * cop / conductance)

    # 30 °C coasts one hour above 19 °C (19.5) but not two (12.2): a unit asked to stop keeps running.
    assert coast(30.0, 1) > 19.0 > coast(30.0, 2)
    kept = _guard(30.0, outdoor, 0.0, OnOffStatus(True, 5), wide)
    assert kept == pytest.approx(pmin)
    # With Tmax 24 °C its least power would take the zone above it (to 26.0 °C): the guard lets it stop,
    # rather than heat a zone that can never store enough to rest for two hours.
    assert at_least_power(30.0) > 24.0
    assert _guard(30.0, outdoor, 0.0, OnOffStatus(True, 5)) == 0.0
    # 45 °C coasts both hours above 19 °C (30.0, 19.5): it may stop.
    assert coast(45.0, 2) > 19.0
    assert _guard(45.0, outdoor, 0.0, OnOffStatus(True, 5), wide) == 0.0
    # Already off and rested: only the next step counts (it can start again then).
    assert _guard(30.0, outdoor, 0.0, OnOffStatus(False, 5), wide) == 0.0
    # 25 °C -> 16.0 °C next hour: start, at the least power, which stays below 24 °C.
    assert coast(25.0, 1) < 19.0 and at_least_power(25.0) < 24.0
    assert _guard(25.0, outdoor, 0.0, OnOffStatus(False, 5)) == pytest.approx(pmin)
    # Within its rest time it stays off, however cold: the plant would refuse a start.
    assert _guard(10.0, outdoor, 0.0, OnOffStatus(False, 1)) == 0.0


def test_the_comfort_guard_runs_at_least_the_power_that_reaches_tmin():
    from hvacil.comfort import need_power_and_max
    outdoor = -5.0
    _, pmin, pmax = ON_OFF.equipment.limits_one(ON_OFF.model, outdoor)
    for temp in (17.0, 18.5, 19.5):
        need = need_power_and_max(ON_OFF, np.array([temp]), outdoor)[0]
        started = _guard(temp, outdoor, 0.0, OnOffStatus(False, 9))
        assert started == pytest.approx(min(max(need, pmin), pmax))
        # A running unit asked for less than the need gets the need; asked for more, keeps its request.
        assert _guard(temp, outdoor, pmin, OnOffStatus(True, 9)) == pytest.approx(min(max(need, pmin), pmax))
        assert _guard(temp, outdoor, pmax, OnOffStatus(True, 9)) == pytest.approx(pmax)
    # Out of reach: Pmax, never more.
    assert _guard(-20.0, outdoor, 0.0, OnOffStatus(False, 9)) == pytest.approx(pmax)


def test_the_comfort_guard_only_sends_commands_the_plant_accepts():
    rng = np.random.default_rng(3)
    params = ON_OFF.replace(horizon=Horizon(step_h=0.25), equipment=OnOffHeatPump(min_on_h=1.0, min_off_h=0.5))
    min_on, min_off = params.equipment.min_steps(0.25)
    from hvacil.comfort import OnOffComfortGuard
    guard = OnOffComfortGuard(params)
    for _ in range(2000):
        outdoor = float(rng.uniform(-25.0, 15.0))
        status = OnOffStatus(bool(rng.integers(2)), int(rng.integers(1, 8)))
        state = np.array([float(rng.uniform(5.0, 30.0))])
        request = float(rng.uniform(-3.0, 12.0))
        command = guard(state, outdoor, request, status)
        _, pmin, pmax = params.equipment.limits_one(params.model, outdoor)
        applied, changed = enforce_on_off(command, status, pmin, pmax, min_on, min_off)
        assert not changed and applied == command
        model = params.model
        cop = params.equipment.limits_one(model, outdoor)[0]

        def next_temp(power, model=model, state=state, outdoor=outdoor, cop=cop):
            return model.indoor_one(model.step_one(state, outdoor, power * cop / model.efficiency))

        # Whenever the unit may run and the zone would be below Tmin next step without heat, it runs, unless
        # its least power would take the zone above Tmax; and what the guard changes never does.
        may_run = status.on or status.steps_in_state >= min_off
        if may_run and next_temp(0.0) < 19.0 and next_temp(pmin) <= 24.0:
            assert command > 0
        plant, _ = enforce_on_off(request, status, pmin, pmax, min_on, min_off)
        if abs(command - plant) > 1e-12:
            assert next_temp(command) <= 24.0 + 1e-9


def test_the_comfort_guard_layer_reports_its_moves_and_refuses_other_equipment(test_days):
    from hvacil.control.rules import GreedyController
    from hvacil.experiments.scenario import packaged_scenarios
    params = packaged_scenarios()["heat-pump-on-off"].params   # two nodes, 15-minute steps, continuous
    days = test_days[:3]
    plain = simulate_controller(FeasibilityLayer(GreedyController(params), params), days, params)
    layer = SafetyLayer(GreedyController(params), params)
    assert layer.name == "greedy one-step + comfort guard"
    guarded = simulate_controller(layer, days, params)
    assert guarded.clipped_steps == 0
    moved = guarded.info["guard_change_kw"]
    assert (moved > 0).any() and np.array_equal(guarded.info["guard_acted"] > 0, moved > 1e-3)
    # The greedy rule stops a unit whose rest time then chills the zone: the guard keeps it warm.
    def shortfall(result):  # below Tmin after the first day's warm-up from the cold start
        return np.maximum(19.0 - result.indoor_temp_c[1:], 0.0).sum()

    assert shortfall(plain) > 1.0 and shortfall(guarded) < 0.1 * shortfall(plain)
    # The same layer on the ideal heater is its comfort projection.
    assert SafetyLayer(GreedyController(PAPER), PAPER).name == "greedy one-step + safety"


def test_the_comfort_guard_leaves_the_uncounted_last_step_to_the_plant():
    # The paper's convention counts no temperature after the day: guarding its last step would buy heat for nothing.
    class Off:
        name, forecast = "off", None

        def reset(self, context):
            pass

        def decide(self, observation):
            return 0.0

    def command(params, step):
        observation = Observation(hour=step, step=step, indoor_temp_c=15.0, outdoor_temp_c=-5.0,
                                  price_cents_per_kwh=3.0, on=False, steps_in_state=9)
        return SafetyLayer(Off(), params).decide(observation)

    assert ON_OFF.horizon.mode == "paper" and command(ON_OFF, 23)[0] == 0.0
    assert command(ON_OFF, 22)[0] > 0.0
    continuous = ON_OFF.replace(horizon=Horizon(mode="continuous"))
    power, info = command(continuous, 23)
    assert power > 0.0 and info["guard_acted"] and info["guard_change_kw"] == power


def test_the_comfort_guard_equals_a_step_by_step_reference_on_a_two_node_house():
    # The guard's closed-form coast (C A^k x + C sum A^j e T_out) against stepping the zone model one step at a time.
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.comfort import OnOffComfortGuard
    params = packaged_scenarios()["heat-pump-on-off"].params   # two nodes, 15 minutes, 1 h on and off
    model, equipment = params.model, params.equipment
    min_on, min_off = equipment.min_steps(0.25)
    assert (min_on, min_off) == (4, 4)
    guard = OnOffComfortGuard(params)

    def reference(state, outdoor, request, status):
        cop, pmin, pmax = equipment.limits_one(model, outdoor)
        command, _ = enforce_on_off(request, status, pmin, pmax, min_on, min_off)
        need = model.power_to_reach_one(19.0, state, outdoor) * model.efficiency / cop
        if command > 0:
            return min(max(command, need), pmax)
        if not status.on and status.steps_in_state < min_off:
            return 0.0
        x = state
        for _ in range(min_off if status.on else 1):
            x = model.step_one(x, outdoor, 0.0)
            if model.indoor_one(x) < 19.0:
                run = min(max(pmin, need), pmax)
                warm = model.indoor_one(model.step_one(state, outdoor, run * cop / model.efficiency))
                return run if warm <= 24.0 else 0.0
        return 0.0

    rng = np.random.default_rng(5)
    acted = 0
    for _ in range(3000):
        state = np.array([rng.uniform(15.0, 26.0), rng.uniform(15.0, 26.0)])
        outdoor = float(rng.uniform(-25.0, 12.0))
        status = OnOffStatus(bool(rng.integers(2)), int(rng.integers(1, 9)))
        request = float(rng.choice([0.0, rng.uniform(0.0, 10.0)]))
        got = guard(state, outdoor, request, status)
        assert got == pytest.approx(reference(state, outdoor, request, status), abs=1e-9)
        acted += got > 0.0 and request == 0.0
    assert acted > 100
