import dataclasses
import datetime as dt

import numpy as np
import pytest

from hvacil.errors import ConfigError
from hvacil.params import PAPER, to_toml
from hvacil.experiments.scenario import packaged_scenarios, read_scenario
from hvacil.gains import Gains
from hvacil.tariff import Tariff, TariffPeriod


def test_packaged_scenarios_load():
    scenarios = packaged_scenarios()
    assert list(scenarios) == ["paper", "continuous", "heavy-0.90", "heavy-0.95", "time-of-use",
                               "heavy-0.95 + time-of-use", "small heater", "two-node", "heat-pump",
                               "heat-pump-on-off", "heat-pump-on-off + time-of-use", "two-node, air temperature only",
                               "site", "two-node + comfort schedule", "summer", "heavy-0.95 summer + time-of-use",
                               "whole year", "heat-pump summer", "heavy-0.95 whole year + time-of-use",
                               "heat-pump summer, sun + schedule"]
    assert [s.in_default_set for s in scenarios.values()] == [True] * 9 + [False] * 11
    summer = scenarios["summer"]  # the paper's house, its heater mirrored as well, on the summer days
    assert summer.season == "summer" and not summer.equipment_study
    assert summer.params.replace(equipment=PAPER.equipment) == PAPER
    assert [s.season for s in scenarios.values()].count("summer") == 4
    reversible = scenarios["heat-pump summer"]  # the two-node house with hplib's reversible Daikin unit
    assert reversible.equipment_study and reversible.params.equipment.cools
    assert reversible.params.zone == scenarios["two-node"].params.zone
    sunny = scenarios["heat-pump summer, sun + schedule"].params  # the same unit with the site's sun, people, band
    assert sunny.replace(zone=reversible.params.zone, gains=Gains(), comfort=reversible.params.comfort) == \
        reversible.params
    site_gains = scenarios["site"].params.gains
    assert sunny.gains.has_solar and sunny.gains == dataclasses.replace(site_gains, solar_forecast_sd=0.0)
    assert sunny.comfort == scenarios["site"].params.comfort
    heavy_year = scenarios["heavy-0.95 whole year + time-of-use"]  # the whole year's unit in the heavy house
    assert heavy_year.season == "year" and heavy_year.params.zone == scenarios["heavy-0.95"].params.zone
    assert heavy_year.params.equipment == scenarios["whole year"].params.equipment
    site = scenarios["site"].params  # the air-only house with sun, people and a household tariff
    plain = scenarios["two-node"].params
    assert site.replace(zone=plain.zone, gains=Gains(), tariff=plain.tariff, horizon=plain.horizon,
                        comfort=plain.comfort) == scenarios["two-node, air temperature only"].params
    assert site.comfort.scheduled and site.comfort.hourly(dt.date(2017, 1, 7))[0][12] == 21.0  # a Saturday noon
    scheduled = scenarios["two-node + comfort schedule"].params
    assert scheduled.replace(comfort=plain.comfort, horizon=plain.horizon) == plain
    assert site.horizon.lookahead == "next-day"  # day-ahead prices are known from 14:00 the day before
    assert site.zone.solar_aperture_m2 == 3.0 and site.gains.internal_gain_kw == 0.4
    assert site.tariff.network_cents_per_kwh == 15.0 and site.tariff.tax_percent == 19.0
    air_only = scenarios["two-node, air temperature only"].params
    assert air_only.measurement.estimated and air_only.replace(measurement=two_node_measurement()) == \
        scenarios["two-node"].params
    assert scenarios["paper"].params == PAPER
    assert scenarios["heavy-0.95 + time-of-use"].params.zone.inertia == 0.95
    assert scenarios["small heater"].params.zone.max_power_kw == 3.5
    two = scenarios["two-node"].params
    assert two.model.n_states == 2 and two.horizon.mode == "continuous"
    # The same steady-state envelope conductance as the paper's house: 1/Rao = 0.25 kW/K.
    assert 1 / two.zone.air_outdoor_resistance_k_per_kw == pytest.approx(0.25)
    on_off = scenarios["heat-pump-on-off"]
    assert on_off.params.equipment.on_off and on_off.params.horizon.step_h == 0.25
    assert on_off.params.equipment.min_steps(0.25) == (4, 4)


def two_node_measurement():
    from hvacil.estimation import Measurement

    return Measurement()


def test_week_stride_keeps_runs_of_seven_consecutive_days(test_days):
    scenario = packaged_scenarios()["heat-pump-on-off"]
    chosen = scenario.select(test_days)
    index = [list(test_days).index(d) for d in chosen]
    assert index == [i for i in range(len(test_days)) if (i // 7) % 6 == 0]
    assert all((b.date - a.date).days == 1 for a, b in zip(list(chosen)[:7], list(chosen)[1:7]))


def test_training_days_take_their_own_stride(tmp_path, test_days):
    head = '[scenario]\nname = "x"\ndescription = "y"\nprice = "real"\nweek_stride = 4\n'
    path = tmp_path / "s.toml"
    path.write_text(head + to_toml(PAPER))
    same = read_scenario(path)
    assert list(same.select_training(test_days)) == list(same.select(test_days))
    path.write_text(head + "train_week_stride = 2\n" + to_toml(PAPER))
    scenario = read_scenario(path)
    index = [list(test_days).index(d) for d in scenario.select_training(test_days)]
    assert index == [i for i in range(len(test_days)) if (i // 7) % 2 == 0]
    assert [list(test_days).index(d) for d in scenario.select(test_days)] == [
        i for i in range(len(test_days)) if (i // 7) % 4 == 0]
    path.write_text(head + "train_week_stride = 0\n" + to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"s.toml: scenario.train_week_stride=0 is out of range; allowed: an integer"):
        read_scenario(path)


def test_time_of_use_adds_the_peak_to_the_real_price(test_days):
    scenario = packaged_scenarios()["time-of-use"]
    assert scenario.params.tariff == Tariff(adders=(TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=10.0),))
    assert scenario.params.replace(tariff=Tariff()) == PAPER
    changed = scenario.apply(test_days[:2])
    difference = changed.price_cents_per_kwh - test_days[:2].price_cents_per_kwh
    expected = np.zeros(24)
    expected[17:21] = 10.0
    np.testing.assert_allclose(difference, np.tile(expected, (2, 1)))
    np.testing.assert_array_equal(changed.outdoor_temp_c, test_days[:2].outdoor_temp_c)


def test_a_scenario_file_before_tariffs_reads_as_its_tariff(tmp_path, test_days):
    path = tmp_path / "s.toml"
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "time-of-use"\npeak_start_hour = 18\n'
                    'peak_end_hour = 20\npeak_adder_cents_per_kwh = 4.0\n' + to_toml(PAPER))
    old = read_scenario(path)
    assert old.params.tariff == Tariff(adders=(TariffPeriod(start_hour=18, end_hour=20, cents_per_kwh=4.0),))
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "real"\n' + to_toml(PAPER))
    assert read_scenario(path).params == PAPER
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "real"\n' + to_toml(PAPER)
                    + '[tariff]\nenergy = "flat"\nflat_cents_per_kwh = 20.0\n')
    with pytest.raises(ConfigError, match=r"scenario.price and \[tariff\] both set the prices"):
        read_scenario(path)
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\npeak_end_hour = 20\n' + to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"scenario.peak_end_hour belongs to price = \"time-of-use\""):
        read_scenario(path)


def test_scenario_file_errors(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"s.toml: missing section \[scenario\]"):
        read_scenario(path)
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "spot"\n' + to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"scenario.price='spot' is not allowed; allowed: real, time-of-use \(or"):
        read_scenario(path)
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "real"\ncolour = 1\n' + to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"unknown key scenario.colour"):
        read_scenario(path)
    path.write_text('[scenario]\nname = "x"\ndescription = "y"\nprice = "time-of-use"\npeak_start_hour = 20\n'
                    'peak_end_hour = 18\npeak_adder_cents_per_kwh = 4.0\n' + to_toml(PAPER))
    with pytest.raises(ConfigError, match=r"s.toml: scenario peak settings: tariff.adders\[0\]: hours 20..18 are out "):
        read_scenario(path)



def test_a_scenario_labels_with_its_node_limit(tmp_path):
    head = '[scenario]\nname = "x"\ndescription = "y"\nprice = "real"\n'
    path = tmp_path / "s.toml"
    path.write_text(head + "label_node_limit = 2000\n" + to_toml(PAPER))
    assert read_scenario(path).labelling == {"chain": "whole", "node_limit": 2000}
    path.write_text(head + 'chain = "weekly"\n' + to_toml(PAPER))
    assert read_scenario(path).labelling == {"chain": "weekly", "node_limit": None}
    for bad in ("0", "2.5", "true"):
        path.write_text(head + f"label_node_limit = {bad}\n" + to_toml(PAPER))
        with pytest.raises(ConfigError, match=r"s.toml: scenario.label_node_limit=.* is out of range; allowed: an "):
            read_scenario(path)
