"""Heat pumps from hplib's database of certified units: heating and cooling performance at each outdoor
temperature, the reversible unit in the LP, the plant and the rules, the TOML keys and their errors."""

import dataclasses
import json

import numpy as np
import pytest

hplib = pytest.importorskip("hplib.hplib")

from hvacil.comfort import greedy_power  # noqa: E402
from hvacil.control.base import Observation  # noqa: E402
from hvacil.data import load_split  # noqa: E402
from hvacil.equipment import HeatPump, OnOffHeatPump, equipment_from_dict, hplib_performance  # noqa: E402
from hvacil.errors import ConfigError  # noqa: E402
from hvacil.evaluation.simulation import simulate_controller  # noqa: E402
from hvacil.experiments.controllers import build_controllers  # noqa: E402
from hvacil.objective import compute_objective  # noqa: E402
from hvacil.optimize import DayOptimizer  # noqa: E402
from hvacil.params import PAPER  # noqa: E402
from hvacil.plant import Plant  # noqa: E402

#: A reversible regulated air/water unit of hplib's database (Daikin, 9.4 kW heating / 12.8 kW cooling reference).
DAIKIN = "EDLA14D(3)W1"
UNIT = HeatPump(hplib_model=DAIKIN, water_temp_c=35.0, cooling_water_temp_c=12.0, capacity_scale=1.5)
PARAMS = dataclasses.replace(PAPER, equipment=UNIT)


def _row(model):
    db = hplib.load_database()
    return db[db["Model"] == model].iloc[0]


def test_heating_cop_is_hplibs_linear_model_of_the_unit():
    """hplib's COP of a regulated air/water unit is p1 T_in + p2 T_out + p3 + p4 T_amb with the outdoor air as T_in
    and T_amb and the water leaving 5 K warmer than it enters (hplib's documentation); hvacil's unit reads it so."""
    row = _row(DAIKIN)
    t = np.array([-7.0, 2.0, 7.0, 12.0])
    cop, heat = hplib_performance(DAIKIN, t, 35.0)
    expected = row["p1_COP [-]"] * t + row["p2_COP [-]"] * 40.0 + row["p3_COP [-]"] + row["p4_COP [-]"] * t
    np.testing.assert_allclose(cop, expected, rtol=1e-12)
    assert (heat > 0).all() and (cop > 1).all()
    limits = UNIT.limits(PAPER.model, t)
    np.testing.assert_allclose(limits.heat_per_kw * limits.max_power_kw, 1.5 * heat, rtol=1e-12)


def test_cooling_eer_falls_as_the_outdoor_air_warms_and_the_unit_stops_where_hplib_stops_it():
    row = _row(DAIKIN)
    t = np.arange(25.0, 42.0)  # hplib stops the unit where its EER falls below 1 (42 °C for this one)
    eer, removed = hplib_performance(DAIKIN, t, 12.0, cooling=True)
    expected = row["p1_EER [-]"] * t + row["p2_EER [-]"] * 7.0 + row["p3_EER [-]"] + row["p4_EER [-]"] * t
    np.testing.assert_allclose(eer, expected, rtol=1e-12)
    assert (np.diff(eer) < 0).all() and (removed > 0).all()
    eer_hot, cmax_hot = UNIT.cooling_limits(PAPER.model, np.array([30.0, 50.0]))
    assert cmax_hot[0] > 0 and cmax_hot[1] == 0.0  # at 50 °C hplib's EER is below 1: off
    assert UNIT.cools and not HeatPump().cools


@pytest.fixture(scope="module")
def days():
    return list(load_split("test", "summer"))[:20] + list(load_split("test"))[:10]


def test_the_reversible_units_lp_is_what_its_powers_do(days, solved_as_simulated):
    """Each day's LP optimum, its powers run through the plant (the unit's COP, EER and capacities at each hour's
    outdoor temperature) and scored by the objective, gives the LP's states and objective; one mode per step."""
    lp = DayOptimizer(PARAMS)
    cooled = heated = 0
    for day in days:
        s = solved_as_simulated(lp, PARAMS, day, 21.5)
        cooled += int((s.power_kw < -1e-6).any())
        heated += int((s.power_kw > 1e-6).any())
    assert cooled >= 10 and heated >= 10


def test_the_lp_cools_at_each_hours_own_capacity_from_a_hot_start():
    """From 30 °C indoors on a day from 26 to 38 °C outdoors the optimum cools at full power until the zone is back
    in the band: each hour's largest cooling power, the one hplib gives at that hour's outdoor temperature (a
    capacity taken at another temperature would show here)."""
    outdoor = 32.0 + 6.0 * np.sin(np.linspace(-np.pi / 2, 3 * np.pi / 2, 24))
    small = dataclasses.replace(UNIT, capacity_scale=0.3)  # too small to cool the zone back in one hour
    s = DayOptimizer(dataclasses.replace(PAPER, equipment=small)).solve(outdoor, np.full(24, 3.0), 30.0)
    _, cmax = small.cooling_limits(PAPER.model, outdoor)
    # still above the band after the step (the last step's end lies past the horizon): full power
    full = s.indoor_temp_c[1:-1] > PAPER.comfort.upper_c + 1e-6
    assert full[0]
    np.testing.assert_allclose(s.power_kw[:-1][full], -cmax[:-1][full], rtol=1e-9)


def test_the_greedy_rule_cools_with_the_units_eer():
    t_out = 32.0
    eer, cmax = UNIT.cooling_limits(PAPER.model, np.array([t_out]))
    state = PAPER.model.uniform_state(25.0)
    power = greedy_power(PARAMS, state, t_out)
    assert -cmax[0] <= power < 0
    plant = Plant(PARAMS)
    plant.begin_day(np.array([t_out]))
    after, applied, _ = plant.step(state, 0, t_out, power)
    assert PAPER.model.indoor_one(after) == pytest.approx(PAPER.comfort.upper_c, abs=1e-9)  # exactly to Tmax


def test_the_feasibility_layer_lets_the_unit_cool(days):
    """greedy + feasibility on summer days: the layer passes cooling within the unit's largest cooling power (it
    once clipped every negative power to 0, and the zone overheated), and holds a larger request at it."""
    controllers = build_controllers(["greedy+feasibility"], PARAMS, names={"greedy+feasibility": "greedy"})
    result = simulate_controller(controllers["greedy"], days[:8], PARAMS)
    discomfort = compute_objective(result.power_kw, result.price_cents_per_kwh, result.indoor_temp_c,
                                   PARAMS).discomfort_kh
    assert (result.power_kw < -1e-3).any() and np.sum(discomfort) < 1e-6
    layer = controllers["greedy"]
    _, cmax = UNIT.cooling_limits(PAPER.model, np.array([33.0]))
    observation = Observation(hour=0, indoor_temp_c=26.0, outdoor_temp_c=33.0, price_cents_per_kwh=3.0)
    assert layer.act(observation, -0.5 * cmax[0], {})[0] == pytest.approx(-0.5 * cmax[0])
    assert layer.act(observation, -2.0 * cmax[0], {})[0] == pytest.approx(-cmax[0])


@pytest.mark.parametrize("indoor_c, outdoor_c", [(17.0, -7.0), (26.0, 33.0), (21.0, 12.0)])
def test_the_comfort_projection_keeps_the_heat_pump_in_the_band_at_its_cop_and_eer(indoor_c, outdoor_c):
    """Whatever the request, the projected power lands the next temperature in the band (at Tmin from below, at Tmax
    from above: the least change), by the unit's own COP or EER, within its limits."""
    from hvacil.comfort import comfort_projection

    state = PAPER.model.uniform_state(indoor_c)
    plant = Plant(PARAMS)
    plant.begin_day(np.array([outdoor_c]))
    for request in (-50.0, -0.2, 0.0, 0.3, 50.0):
        power = comfort_projection(PARAMS, state, outdoor_c, request)
        after, applied, changed = plant.step(state, 0, outdoor_c, power)
        assert not changed and applied == power
        t = PAPER.model.indoor_one(after)
        assert PAPER.comfort.lower_c - 1e-9 <= t <= PAPER.comfort.upper_c + 1e-9
        if indoor_c > 24.0 or indoor_c < 19.0:
            assert t == pytest.approx(PAPER.comfort.upper_c if indoor_c > 24.0 else PAPER.comfort.lower_c, abs=1e-9) \
                or abs(request) == 50.0


def test_the_unit_in_files_and_its_errors():
    assert equipment_from_dict(UNIT.to_dict()) == UNIT
    generic = {"kind": "heat-pump", "hplib_model": "Generic", "hplib_group": 1, "rated_heat_kw": 8.0}
    unit = equipment_from_dict(generic)
    assert unit.heating_one(-7.0)[1] == pytest.approx(8.0, rel=1e-6)  # rated at -7 °C and the water temperature
    assert equipment_from_dict({"kind": "on-off-heat-pump", "hplib_model": "Generic", "hplib_group": 4,
                                "rated_heat_kw": 8.0}).on_off
    assert "hplib_model" not in HeatPump().to_dict()  # an earlier file's unit writes as before
    cases = [({"hplib_model": "EDLA14D3W1"}, r"not a model of hplib's database .*close names: EDLA14D\(3\)W1"),
             ({"hplib_model": "Generic", "hplib_group": 2, "rated_heat_kw": 5.0}, r"hplib_group=2 .*allowed: 1 or 4"),
             ({"hplib_model": "Generic", "hplib_group": 1}, r"rated_heat_kw is missing"),
             ({"hplib_model": DAIKIN, "rated_heat_kw": 5.0}, r"takes it from hplib's database"),
             ({"rated_heat_kw": 5.0}, r"give hplib_model = \"Generic\" too"),
             ({"cooling_water_temp_c": 12.0}, r"cooling needs the unit's cooling data"),
             ({"hplib_model": DAIKIN, "cooling_water_temp_c": 40.0}, r"cooling_water_temp_c=40.0 is out of range"),
             ({"hplib_model": DAIKIN, "water_temp_c": 80.0}, r"water_temp_c=80.0 is out of range"),
             ({"hplib_model": DAIKIN, "performance_file": "x.csv"}, r"two sources of the unit's data"),
             ({"hplib_model": "Generic", "hplib_group": 4, "rated_heat_kw": 8.0, "cooling_water_temp_c": 12.0},
              r"no cooling data for group 4")]
    for keys, message in cases:
        with pytest.raises(ConfigError, match=message):
            HeatPump(**keys)
    no_eer = next(m for m in hplib.load_database().query("Group == 1")["Model"]
                  if np.isnan(_row(m)["p1_EER [-]"]))
    with pytest.raises(ConfigError, match="no cooling data for this unit"):
        HeatPump(hplib_model=no_eer, cooling_water_temp_c=12.0)
    with pytest.raises(ConfigError, match="unknown key.*cooling_water_temp_c"):
        equipment_from_dict({"kind": "on-off-heat-pump", "cooling_water_temp_c": 12.0})
    assert OnOffHeatPump().cools is False


def test_the_equipment_command_prints_the_units_performance(capsys):
    from pathlib import Path

    from hvacil.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "daikin_edla14d3w1.toml"
    assert main(["equipment", "--params", str(example), "--outdoor=-7,35", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    unit = equipment_from_dict({"kind": "heat-pump", "hplib_model": DAIKIN, "water_temp_c": 40.0,
                                "cooling_water_temp_c": 12.0})
    cop, heat = unit.heating(np.array([-7.0, 35.0]))
    eer, cmax = unit.cooling_limits(PAPER.model, np.array([-7.0, 35.0]))
    np.testing.assert_allclose([r["cop"] for r in rows], cop)
    np.testing.assert_allclose([r["max_heat_kw"] for r in rows], heat)
    np.testing.assert_allclose([r["max_cooling_kw"] for r in rows], eer * cmax)
    assert main(["equipment", "--outdoor=-7"]) == 0
    out = capsys.readouterr().out
    assert "| -7 | 2.50 | 37.50 | 15.00 |" in out and "EER" not in out  # the paper's heater: no cooling columns
    assert main(["equipment", "--outdoor=-7,hot"]) == 2
    err = capsys.readouterr().err
    assert "argument --outdoor: '-7,hot'; allowed: comma-separated temperatures" in err and len(err.splitlines()) == 1


SUNNY = dataclasses.replace(PARAMS, zone=dataclasses.replace(PAPER.zone, solar_aperture_m2=3.0))


@pytest.fixture(scope="module")
def sunny_days(days):
    """Summer and winter test days with sun through 3 m² of windows: a clear-sky-like bell of irradiance."""
    from hvacil.data import DaySet
    from hvacil.data.gains import apply_gains

    bell = np.clip(np.sin(np.linspace(-np.pi / 2, 3 * np.pi / 2, 24) + 0.3), 0.0, None) * 700.0
    chosen = DaySet(tuple(days[:6] + days[-4:]), None)
    return list(apply_gains(chosen, SUNNY, solar_w_m2=np.tile(bell, (len(chosen), 1))))


def test_a_sunny_days_air_temperature_is_the_measured_one(days, sunny_days):
    """The sun is folded into the outdoor temperature the zone takes; the air temperature the unit follows is the
    measured one, to the last bit of the subtraction."""
    for measured, sunny in zip(days[:6] + days[-4:], sunny_days):
        assert (sunny.outdoor_temp_c - measured.outdoor_temp_c).max() > 5.0  # the sun adds several kelvin
        np.testing.assert_allclose(sunny.air_temp_c, measured.outdoor_temp_c, atol=1e-12)
    assert measured.air_temp_c is measured.outdoor_temp_c  # without gains: the same array


def test_a_sunny_heat_pumps_lp_reads_its_cop_and_eer_at_the_outdoor_air(sunny_days, solved_as_simulated):
    """With sun, each day's optimum run through the plant (the unit at the air temperature, the zone at the sol-air
    one) gives its states and objective; its heat is the power times the COP (EER) at the air temperature, which
    differs from the one at the sol-air temperature by more than the check's tolerance."""
    lp = DayOptimizer(SUNNY)
    differs = 0
    for day in sunny_days:
        s = solved_as_simulated(lp, SUNNY, day, 21.5)
        limits = UNIT.limits(PAPER.model, day.air_temp_c)
        eer, _ = UNIT.cooling_limits(PAPER.model, day.air_temp_c)
        per_kw = np.where(s.power_kw >= 0.0, limits.heat_per_kw, eer)
        np.testing.assert_allclose(s.heat_kw, s.power_kw * per_kw, atol=1e-9)
        at_sol_air = np.where(s.power_kw >= 0.0, UNIT.limits(PAPER.model, day.outdoor_temp_c).heat_per_kw,
                              UNIT.cooling_limits(PAPER.model, day.outdoor_temp_c)[0])
        differs += int(np.abs(s.power_kw * (at_sol_air - per_kw)).max() > 1e-3)
    assert differs >= 5


def test_a_sunny_heat_pumps_rules_and_planners_follow_the_air(sunny_days):
    """The greedy rule and the comfort projection read the unit's limits at the observation's air temperature;
    MPC with a perfect forecast replays the optimum (it plans on the forecast's air part too)."""
    from hvacil.comfort import comfort_projection
    from hvacil.control.planning import MPCController, reference_controller
    from hvacil.forecasts import PerfectForecast

    day = sunny_days[0]
    k = int(np.argmax(day.outdoor_temp_c - day.air_temp_c))  # the sunniest hour
    out, air = float(day.outdoor_temp_c[k]), float(day.air_temp_c[k])
    state = PAPER.model.uniform_state(26.0)
    plant = Plant(SUNNY)
    plant.begin_day(day.air_temp_c)
    for rule in (lambda a: greedy_power(SUNNY, state, out, air_temp_c=a),
                 lambda a: comfort_projection(SUNNY, state, out, 0.0, air_temp_c=a)):
        power = rule(air)
        after, applied, _ = plant.step(state, k, out, power)
        assert PAPER.model.indoor_one(after) == pytest.approx(PAPER.comfort.upper_c, abs=1e-9)  # exactly to Tmax
        assert abs(rule(None) - power) > 1e-3  # at the sol-air temperature the EER is another
    days = sunny_days[:3]
    optimum = simulate_controller(reference_controller(SUNNY, days), days, SUNNY)
    mpc = simulate_controller(MPCController(SUNNY, PerfectForecast()), days, SUNNY)
    np.testing.assert_allclose(mpc.power_kw, optimum.power_kw, atol=1e-5)
    lp = DayOptimizer(SUNNY)  # and the optimum is each day's LP at its air temperatures (checked by the plant above)
    np.testing.assert_allclose(optimum.power_kw, [lp.solve_day(d).power_kw for d in days], atol=1e-6)
    assert (optimum.power_kw < -1e-3).any()
    from hvacil.learning.labelling import label_days

    labelled = label_days(days, SUNNY, feature_set="physics", progress=False)  # the labels are those optima too
    np.testing.assert_allclose(labelled.labels, optimum.power_kw.ravel(), atol=1e-6)
