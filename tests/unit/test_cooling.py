"""Cooling: the ideal cooler (the paper's heater mirrored), signed power, the LP and MILP with both modes, the rules
both ways, on the packaged summer days."""

import dataclasses

import numpy as np
import pytest

from hvacil.comfort import comfort_projection, greedy_power
from hvacil.control.rules import HysteresisThermostat
from hvacil.data import load_split
from hvacil.equipment import IdealHeater, equipment_from_dict
from hvacil.errors import ConfigError
from hvacil.evaluation.simulation import simulate_controller
from hvacil.experiments.scenario import packaged_scenarios
from hvacil.objective import compute_cost_cents, compute_objective
from hvacil.optimize import DayOptimizer
from hvacil.params import PAPER
from hvacil.plant import Plant

SUMMER = packaged_scenarios()["summer"]
PARAMS = SUMMER.params


@pytest.fixture(scope="module")
def summer_days():
    return [d for split in ("train", "validation", "test") for d in SUMMER.apply(load_split(split, "summer"))]


def test_the_summer_and_year_splits():
    sizes = {s: len(load_split(s, "summer")) for s in ("train", "validation", "test")}
    assert sizes == {"train": 92, "validation": 30, "test": 62}
    assert {d.date.month for s in sizes for d in load_split(s, "summer")} == {6, 7, 8}
    year = {s: load_split(s, "year") for s in ("train", "validation", "test")}
    assert {s: len(d) for s, d in year.items()} == {"train": 367, "validation": 31, "test": 332}
    assert {d.date.month for d in year["test"]} == set(range(1, 12))  # the file ends in November 2017
    dates = [set(d.dates) for d in year.values()]
    assert not (dates[0] & dates[1] or dates[0] & dates[2] or dates[1] & dates[2])  # disjoint
    with pytest.raises(ConfigError, match=r"season='winter' is not allowed; allowed: heating, summer"):
        load_split("train", "winter")


def test_every_summer_days_lp_is_what_its_powers_do_and_equals_the_milp(summer_days, solved_as_simulated):
    """Bar: each packaged summer day's LP optimum, its powers run through the plant and scored by the objective,
    gives the LP's states and objective; the paper's MILP gives the same optimum to 1e-6; heating and cooling never
    in one step."""
    lp, milp = DayOptimizer(PARAMS), DayOptimizer(PARAMS, formulation="milp")
    cooled = 0
    for day in summer_days:
        start = float(day.outdoor_temp_c[0])
        s = solved_as_simulated(lp, PARAMS, day, start)
        assert s.solver_objective_cents == pytest.approx(s.objective_cents, abs=1e-6)
        m = milp.solve(day.outdoor_temp_c, day.price_cents_per_kwh, start, date=day.date)
        assert m.objective_cents == pytest.approx(s.objective_cents, abs=1e-6)
        cooled += int((s.power_kw < -1e-6).any())
    assert cooled > 0.5 * len(summer_days)  # a summer that needs cooling, on most days


def test_cooling_costs_its_electric_power():
    assert compute_cost_cents([2.0, -3.0], [1.0, 2.0], 1.0) == pytest.approx(8.0)
    heater = dataclasses.replace(PARAMS, equipment=IdealHeater())
    plant = Plant(heater)
    plant.begin_day(np.array([30.0]))
    _, applied, changed = plant.step(np.array([26.0]), 0, 30.0, -4.0)
    assert (applied, changed) == (0.0, True)  # a heater cannot cool: held at 0
    plant = Plant(PARAMS)
    plant.begin_day(np.array([30.0]))
    state, applied, changed = plant.step(np.array([26.0]), 0, 30.0, -40.0)
    assert (applied, changed) == (-15.0, True)  # held at the largest cooling power
    assert plant.heat_kw == pytest.approx(-15.0 * 2.5)
    assert state[0] < 26.0


def test_the_rules_cool_above_the_band_and_heat_below_it():
    model, (lower, upper) = PARAMS.model, (PARAMS.comfort.lower_c, PARAMS.comfort.upper_c)
    hot, cold, fine = np.array([27.0]), np.array([17.0]), np.array([21.0])
    cooling = greedy_power(PARAMS, hot, 30.0)
    assert cooling < 0.0
    assert model.indoor_one(model.step_one(hot, 30.0, cooling)) == pytest.approx(upper)  # the least cooling to Tmax
    assert greedy_power(PARAMS, cold, 10.0) > 0.0 and greedy_power(PARAMS, fine, 22.0) == 0.0
    assert greedy_power(dataclasses.replace(PARAMS, equipment=IdealHeater()), hot, 30.0) == 0.0  # a heater rests
    safe = comfort_projection(PARAMS, hot, 30.0, 0.0)
    assert safe == pytest.approx(cooling)  # the projection moves 0 kW to the least cooling
    for state, outdoor in ((hot, 30.0), (fine, 22.0), (cold, 10.0)):
        for request in np.linspace(-15.0, 15.0, 31):
            safe = comfort_projection(PARAMS, state, outdoor, float(request))
            after = model.indoor_one(model.step_one(state, outdoor, safe))
            assert lower - 1e-9 <= after <= upper + 1e-9  # the band is reachable here: always inside it
            if lower <= model.indoor_one(model.step_one(state, outdoor, float(request))) <= upper:
                assert safe == request  # a request that stays inside is left alone


def test_the_thermostat_cools_a_hot_day(summer_days):
    hottest = max(summer_days, key=lambda d: d.outdoor_temp_c.max())
    run = simulate_controller(HysteresisThermostat(PARAMS), [hottest], PARAMS)
    assert run.power_kw.min() < 0.0
    assert run.indoor_temp_c[:, 1:].max() < PARAMS.comfort.upper_c + 0.5  # (the start is the outdoor temperature)


def test_the_cooler_in_files():
    unit = equipment_from_dict({"kind": "ideal", "cooling_max_power_kw": 10.0, "cooling_efficiency": 3.0})
    assert unit.cools and unit.to_dict() == {"kind": "ideal", "cooling_max_power_kw": 10.0, "cooling_efficiency": 3.0}
    assert IdealHeater().to_dict() == {"kind": "ideal"} and not IdealHeater().cools  # a heater's file as before
    assert PAPER.to_dict() == dataclasses.replace(PAPER, equipment=IdealHeater()).to_dict()
    for table, message in (({"cooling_max_power_kw": -1.0}, r"equipment.cooling_max_power_kw=-1.0 is out of range"),
                           ({"cooling_max_power_kw": 5.0, "cooling_efficiency": 0.0},
                            r"equipment.cooling_efficiency=0.0 is out of range; allowed: > 0")):
        with pytest.raises(ConfigError, match=message):
            equipment_from_dict({"kind": "ideal", **table})


def test_the_summer_env_spans_both_modes_and_passes_the_checker():
    gym = pytest.importorskip("gymnasium")
    import warnings

    from gymnasium.utils.env_checker import check_env

    from hvacil.envs import HvacilEnv

    env = HvacilEnv("summer")
    assert (env.action_space.low[0], env.action_space.high[0]) == (-15.0, 15.0)
    assert {d.date.month for d in env.days} == {6, 7, 8}  # the scenario's own season's training days
    scaled = HvacilEnv("summer", normalize=True)
    assert (scaled.scaling.power_kw(-1.0), scaled.scaling.power_kw(0.0), scaled.scaling.power_kw(1.0)) == (
        -15.0, 0.0, 15.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(scaled, skip_render_check=True)
    _, info = scaled.reset(seed=0, options={"day": 30, "initial_temp_c": 27.0})
    _, reward, *_, info = scaled.step(np.array([-0.5], dtype=np.float32))
    assert info["power_kw"] == pytest.approx(-7.5)
    assert info["cost_cents"] == pytest.approx(7.5 * float(scaled.days[30].price_cents_per_kwh[0]))
    assert gym is not None


def test_the_need_input_of_a_unit_that_cools_is_the_greedy_rules_signed_need():
    from hvacil.comfort import need_power_and_max, need_power_kw

    rng = np.random.default_rng(0)
    states, outdoor = rng.uniform(14.0, 30.0, (200, 1)), rng.uniform(10.0, 34.0, 200)
    vector = need_power_kw(PARAMS, states, outdoor)
    scalar = [need_power_and_max(PARAMS, s, float(t))[0] for s, t in zip(states, outdoor)]
    np.testing.assert_allclose(vector, scalar, atol=1e-12)
    greedy = [greedy_power(PARAMS, s, float(t)) for s, t in zip(states, outdoor)]
    np.testing.assert_allclose(np.clip(vector, -15.0, 15.0), greedy, atol=1e-12)
    assert (vector < 0).any() and (vector > 0).any() and (vector == 0).any()  # both modes and the band between
    heater = dataclasses.replace(PARAMS, equipment=IdealHeater())  # a heater's input as before: unclipped to Tmin
    assert (need_power_kw(heater, states, outdoor) < -1.0).any()


def test_season_regrets_split_the_totals_by_season():
    """Each season's regret is its days' objective against the optimum's on the same days: the seasons' gaps
    (regret x the season's optimum) add up to the whole period's gap."""
    from hvacil.experiments.compare import SEASON_MONTHS, season_regrets
    from hvacil.experiments.controllers import build_controllers
    from hvacil.experiments.reproduce import evaluate_controllers

    year = packaged_scenarios()["whole year"]
    days = year.apply(load_split("test", "year"))
    chosen = type(days)(tuple(d for d in days if d.date.day <= 3 and d.date.month in (2, 3, 7)), days.report)
    evaluation = evaluate_controllers(build_controllers(["greedy", "thermostat"], year.params), chosen, year.params,
                                      progress=False)
    seasons = season_regrets(evaluation, year.params)
    assert list(seasons) == ["winter (Dec-Feb)", "spring (Mar-May)", "summer (Jun-Aug)"]  # no autumn day chosen
    optimum = evaluation.results["optimum"]
    per_day = compute_objective(optimum.power_kw, optimum.price_cents_per_kwh, optimum.indoor_temp_c, year.params,
                                dates=optimum.dates).objective_cents
    months = np.array([d.month for d in optimum.dates])
    for name in ("greedy one-step", "thermostat (hysteresis)"):
        gap = sum(seasons[s][name] / 100.0 * abs(per_day[np.isin(months, SEASON_MONTHS[s])].sum()) for s in seasons)
        assert gap == pytest.approx(evaluation.metrics[name].objective_gap_cents, rel=1e-9)
        assert evaluation.metrics["thermostat (hysteresis)"].objective_cents > 0


def test_a_deployed_policy_cools_with_numpy_alone(tmp_path):
    """The numpy runtime (what serve runs) on the summer house: a signed decision within [-Cmax, Pmax], the
    setpoint it expects below the band's top on a hot afternoon, the comfort projection cooling a too-warm zone."""
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings, train_policy
    from hvacil.runtime import Runtime

    train = SUMMER.apply(load_split("train", "summer"))
    policy = train_policy(label_days(train[:20], PARAMS, progress=False), TrainingSettings(max_epochs=20))
    runtime = Runtime.load(policy.save(tmp_path / "summer.npz"))
    day = train[25]
    prices = day.price_cents_per_kwh
    hot = runtime.decide(step=15, outdoor_temp_c=31.0, indoor_temp_c=25.5, prices_cents_per_kwh=prices)
    assert -15.0 <= hot.power_kw < 0.0  # cools
    assert hot.setpoint_c <= PARAMS.comfort.upper_c + 1e-6  # the projection brings the zone into the band
    model = PARAMS.model
    expected = model.indoor_one(model.step_one(np.array([25.5]), 31.0, hot.power_kw))  # EER = efficiency here
    assert hot.setpoint_c == pytest.approx(expected)
    cool = runtime.decide(step=4, outdoor_temp_c=14.0, indoor_temp_c=18.0, prices_cents_per_kwh=prices)
    assert cool.power_kw > 0.0  # a cold summer night: heats


def test_a_cooling_policy_exports_to_onnx_signed(tmp_path):
    """The ONNX graph of a summer policy gives onnxruntime the numpy runtime's signed powers (cooling rows
    included), and its metadata says the power is held in [-Cmax, Pmax]."""
    pytest.importorskip("onnxruntime")
    import json

    import onnx
    import onnxruntime

    from hvacil.export import export_policy
    from hvacil.learning.labelling import label_days
    from hvacil.learning.network import TrainingSettings, train_policy
    from hvacil.runtime import Runtime

    data = label_days(SUMMER.apply(load_split("train", "summer"))[:15], PARAMS, progress=False)
    path = train_policy(data, TrainingSettings(max_epochs=15)).save(tmp_path / "summer.npz")
    onnx_path = export_policy(path, tmp_path / "summer.onnx")
    rows = data.features()
    session = onnxruntime.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = session.run(None, {session.get_inputs()[0].name: rows})[0]
    expected = Runtime.load(path).predict(rows)
    assert (expected < -0.1).any() and (expected > 0.1).any()  # it heats and cools
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
    props = {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}
    assert json.loads(props["output"])["clip_to"].startswith("[-Cmax, Pmax]")


def test_a_unit_that_cools_under_a_comfort_schedule_aims_at_each_steps_band():
    """With a comfort schedule the cooling need aims at the Tmax in force at the end of each step (24 °C when the
    household is home, the setback's 30 °C otherwise), in labelling and in the closed loop alike."""
    from hvacil.comfort import need_power_and_max, need_power_kw, step_bounds
    from hvacil.learning.labelling import label_days

    scheduled = packaged_scenarios()["two-node + comfort schedule"]
    params = scheduled.params.replace(equipment=IdealHeater(cooling_max_power_kw=15.0))
    summer = scheduled.apply(load_split("test", "summer"))
    hottest = np.argsort([d.outdoor_temp_c.mean() for d in summer])[-3:]
    days = type(summer)(tuple(summer[int(i)] for i in sorted(hottest)))
    lower, upper = step_bounds(params, days.dates, 24)
    assert set(np.unique(upper)) == {24.0, 30.0}
    model = params.model
    state = model.uniform_state(26.0)
    for k in (3, 19):  # 04:00 (setback, Tmax 30 °C) and 20:00 (home, 24 °C), a weekday
        need = need_power_kw(params, state[None, :], np.array([30.0]), lower[0, k:k + 1], upper[0, k:k + 1])[0]
        one = need_power_and_max(params, state, 30.0, float(lower[0, k]), float(upper[0, k]))[0]
        assert need == pytest.approx(one)
        after = model.indoor_one(model.step_one(state, 30.0, need * params.equipment.cooling_limits(
            model, np.array([30.0]))[0][0] / model.efficiency if need < 0 else 0.0))
        if upper[0, k] == 24.0:
            assert need < 0 and after == pytest.approx(24.0)  # cools to the occupied Tmax
        else:
            assert need == 0.0 or after == pytest.approx(30.0)
    data = label_days(days, params, feature_set="physics+schedule", progress=False)
    assert data.n_days == 3 and (np.asarray(data.labels) < 0).any()
