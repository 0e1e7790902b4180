"""The household's tariff: its formula, day types, TOML round trip, errors, and the level check."""

import logging

import numpy as np
import pytest

from hvacil.data.tariffs import apply_tariff, check_price_level
from hvacil.errors import ConfigError, DataError
from hvacil.params import PAPER, parameters_from_dict, read_parameters, to_toml
from hvacil.tariff import Tariff, TariffPeriod, tariff_from_dict

TOU = Tariff(energy="time-of-use", periods=(
    TariffPeriod(start_hour=0, end_hour=7, cents_per_kwh=12.0),
    TariffPeriod(start_hour=7, end_hour=17, cents_per_kwh=20.0, days="weekdays"),
    TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=35.0, days="weekdays"),
    TariffPeriod(start_hour=7, end_hour=21, cents_per_kwh=18.0, days="weekends"),
    TariffPeriod(start_hour=21, end_hour=24, cents_per_kwh=12.0)), network_cents_per_kwh=5.0, tax_percent=10.0)


def test_the_price_is_energy_plus_adders_plus_network_times_tax():
    energy = np.linspace(1.0, 4.0, 24)
    tariff = Tariff(adders=(TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=10.0),),
                    network_cents_per_kwh=8.0, tax_percent=19.0)
    adder = np.where((np.arange(24) >= 17) & (np.arange(24) < 21), 10.0, 0.0)
    np.testing.assert_allclose(tariff.hourly(energy, weekend=False), (energy + adder + 8.0) * 1.19)
    flat = Tariff(energy="flat", flat_cents_per_kwh=18.0, network_cents_per_kwh=8.0, tax_percent=19.0)
    np.testing.assert_allclose(flat.hourly(energy, weekend=True), np.full(24, 26.0 * 1.19))
    assert Tariff().is_file_prices and Tariff().hourly(energy, False).tolist() == energy.tolist()


def test_time_of_use_follows_the_day_type(test_days):
    weekday = TOU.hourly(np.zeros(24), weekend=False)
    weekend = TOU.hourly(np.zeros(24), weekend=True)
    assert weekday[3] == pytest.approx(17.0 * 1.1) and weekday[18] == pytest.approx(40.0 * 1.1)
    assert weekend[18] == pytest.approx(23.0 * 1.1) and weekend[8] == pytest.approx(23.0 * 1.1)
    priced = apply_tariff(test_days[:7], TOU)
    for day, original in zip(priced, test_days[:7]):
        expected = weekend if day.date.weekday() >= 5 else weekday
        np.testing.assert_allclose(day.price_cents_per_kwh, expected)
        np.testing.assert_array_equal(day.outdoor_temp_c, original.outdoor_temp_c)
    assert {d.date.weekday() >= 5 for d in priced} == {False, True}
    assert apply_tariff(test_days, Tariff()) is test_days
    assert priced.report is test_days.report  # what building the days left out stays said


def test_a_tariff_round_trips_through_toml(tmp_path):
    path = tmp_path / "household.toml"
    for tariff in (TOU, Tariff(energy="flat", flat_cents_per_kwh=25.0),
                   Tariff(adders=(TariffPeriod(start_hour=6, end_hour=9, cents_per_kwh=-2.5),), tax_percent=7.0)):
        params = PAPER.replace(tariff=tariff)
        path.write_text(to_toml(params))
        assert read_parameters(path) == params
    assert "[tariff]" not in to_toml(PAPER)  # files and policies of earlier versions stay the same


def test_a_tariff_is_not_a_building_mismatch():
    household = PAPER.replace(tariff=Tariff(energy="flat", flat_cents_per_kwh=25.0))
    assert household.same_building(PAPER) and PAPER.same_building(household)
    assert not PAPER.replace(alpha_cents_per_kh=4.0).same_building(household)


@pytest.mark.parametrize("table, message", [
    ({"energy": "spot"}, r"tariff.energy='spot' is not allowed; allowed: file, flat, time-of-use"),
    ({"energy": "flat"}, r'energy = "flat" needs tariff.flat_cents_per_kwh'),
    ({"energy": "file", "flat_cents_per_kwh": 20.0}, r"flat_cents_per_kwh=20.0 is only for energy = \"flat\""),
    ({"energy": "flat", "flat_cents_per_kwh": 2500.0}, r"flat_cents_per_kwh=2500.0 is out of range; allowed: >= -100 "
                                                       r"and <= 200 \[cents/kWh\]"),
    ({"energy": "flat", "flat_cents_per_kwh": "25"}, r"flat_cents_per_kwh='25' must be a number"),
    ({"energy": "file", "tax_percent": 119.0},
     r"tariff.tax_percent=119.0 is out of range; allowed: >= 0 and <= 100 \[%"),
    ({"energy": "file", "network_cents_per_kwh": -1.0}, r"network_cents_per_kwh=-1.0 is out of range"),
    ({"energy": "file", "colour": 1}, r"unknown key tariff.colour; allowed: energy, flat_cents_per_kwh"),
    ({"flat_cents_per_kwh": 1.0}, r"missing value tariff.energy"),
    ({"energy": "time-of-use", "periods": [{"start_hour": 0, "end_hour": 20, "cents_per_kwh": 10.0}]},
     r"tariff.periods: hour 20 of a weekday is covered by 0 periods; allowed: every hour"),
    ({"energy": "time-of-use", "periods": [{"start_hour": 0, "end_hour": 24, "cents_per_kwh": 10.0},
                                           {"start_hour": 5, "end_hour": 6, "cents_per_kwh": 10.0,
                                            "days": "weekends"}]},
     r"hour 5 of a weekend is covered by 2 periods"),
    ({"energy": "file", "periods": [{"start_hour": 0, "end_hour": 24, "cents_per_kwh": 10.0}]},
     r"tariff.periods are the prices of energy = \"time-of-use\".*tariff.adders"),
    ({"energy": "file", "adders": [{"start_hour": 21, "end_hour": 17, "cents_per_kwh": 10.0}]},
     r"tariff.adders\[0\]: hours 21..17 are out of range; allowed: 0 <= start_hour < end_hour <= 24"),
    ({"energy": "file", "adders": [{"start_hour": 1.5, "end_hour": 3, "cents_per_kwh": 1.0}]},
     r"tariff.adders\[0\].start_hour=1.5; allowed: a whole hour"),
    ({"energy": "file", "adders": [{"start_hour": 1, "end_hour": 3, "cents_per_kwh": 1.0, "days": "sundays"}]},
     r"tariff.adders\[0\].days='sundays' is not allowed; allowed: all, weekdays, weekends"),
    ({"energy": "file", "adders": [{"start_hour": 1, "end_hour": 3}]}, r"tariff.adders\[0\]: missing value "
                                                                       r"cents_per_kwh"),
    ({"energy": "file", "adders": [{"start_hour": 1, "end_hour": 3, "cents_per_kwh": 1.0, "price": 2}]},
     r"tariff.adders\[0\]: unknown key price"),
    ({"energy": "file", "adders": {"start_hour": 1}}, r"tariff.adders=.* must be a list of tables"),
    ({"energy": "file", "adders": [3]}, r"tariff.adders\[0\]=3 must be a table"),
])
def test_bad_tariffs_are_refused_naming_the_key(table, message):
    with pytest.raises(ConfigError, match=message):
        tariff_from_dict(table)
    data = PAPER.to_dict()
    data["tariff"] = table
    with pytest.raises(ConfigError, match=r"^household.toml: "):
        parameters_from_dict(data, where="household.toml")


def test_the_level_check_knows_retail_from_wholesale(test_days, caplog):
    wholesale = Tariff(network_cents_per_kwh=15.0, tax_percent=19.0)
    with caplog.at_level(logging.WARNING, logger="hvacil.data"):
        check_price_level(test_days, wholesale, "prices.csv")
    assert not caplog.records
    retail_file = apply_tariff(test_days, wholesale)  # a retailer's dynamic prices, with the charges in them
    with caplog.at_level(logging.WARNING, logger="hvacil.data"):
        check_price_level(retail_file, wholesale, "retail.csv")
    assert "retail.csv: the prices have a median of" in caplog.text and "counted twice?" in caplog.text
    with pytest.raises(DataError, match=r"^retail.csv: on 2017-\d\d-\d\d the household would pay 1\d\d\.\d cents/kWh "
                                        r"on average .*at most 150 cents/kWh. Is a price or charge in \$/MWh"):
        check_price_level(retail_file, Tariff(network_cents_per_kwh=150.0), "retail.csv")


def test_the_messages_name_the_key_the_value_and_the_unit():
    with pytest.raises(ConfigError, match=r"^tariff\.adders\[0\]\.cents_per_kwh=500\.0 is out of range; allowed: "
                                          r">= -100 and <= 200 \[cents/kWh\]$"):
        tariff_from_dict({"energy": "file", "adders": [{"start_hour": 1, "end_hour": 2, "cents_per_kwh": 500.0}]})
    with pytest.raises(ConfigError, match=r"^tariff\.periods\[0\]: unknown key price; allowed: start_hour, end_hour, "
                                          r"cents_per_kwh, days$"):
        tariff_from_dict({"energy": "time-of-use", "periods": [{"start_hour": 0, "end_hour": 24, "price": 1.0}]})
    with pytest.raises(ConfigError, match=r'^tariff\.energy = "flat" needs tariff\.flat_cents_per_kwh \(the price of '
                                          r'every hour\)$'):
        tariff_from_dict({"energy": "flat"})
    with pytest.raises(ConfigError, match=r"^tariff\.network_cents_per_kwh=500\.0 is out of range; allowed: >= 0 and "
                                          r"<= 200 \[cents/kWh\]$"):
        tariff_from_dict({"energy": "file", "network_cents_per_kwh": 500.0})
    with pytest.raises(ConfigError, match=r"^tariff\.flat_cents_per_kwh=300\.0 is out of range; allowed: >= -100 and "
                                          r"<= 200 \[cents/kWh\]$"):
        tariff_from_dict({"energy": "flat", "flat_cents_per_kwh": 300.0})
    with pytest.raises(ConfigError, match=r"^tariff\.tax_percent=101\.0 is out of range; allowed: >= 0 and <= 100 "
                                          r"\[% of the price before tax\]$"):
        tariff_from_dict({"energy": "file", "tax_percent": 101.0})
    with pytest.raises(ConfigError, match=r"^tariff\.adders\[0\]: hours 5\.\.5 are out of range"):
        tariff_from_dict({"energy": "file", "adders": [{"start_hour": 5, "end_hour": 5, "cents_per_kwh": 1.0}]})
    with pytest.raises(ConfigError, match=r"^tariff\.periods\[0\]\.cents_per_kwh"):
        tariff_from_dict({"energy": "time-of-use", "periods": [{"start_hour": 0, "end_hour": 24,
                                                                 "cents_per_kwh": 900.0}]})


def test_a_tariff_table_is_a_table_with_an_energy():
    with pytest.raises(ConfigError, match=r"^\[tariff\] must be a table, got 'flat'$"):
        tariff_from_dict("flat")
    with pytest.raises(ConfigError, match=r"^missing value tariff.energy; allowed: file, flat, time-of-use$"):
        tariff_from_dict({"tax_percent": 5.0})


def test_a_tariff_describes_itself_in_one_line():
    assert Tariff().describe() == "the price file's hourly prices"
    assert Tariff(energy="flat", flat_cents_per_kwh=25.0).describe() == "flat 25 cents/kWh"
    assert TOU.describe() == ("time-of-use 00-07 h 12, 07-17 h 20 (weekdays), 17-21 h 35 (weekdays), 07-21 h 18 "
                              "(weekends), 21-24 h 12 cents/kWh + network 5 cents/kWh + 10 % tax")
    peak = Tariff(adders=(TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=10.0),
                          TariffPeriod(start_hour=6, end_hour=9, cents_per_kwh=2.5, days="weekdays")))
    assert peak.describe() == ("the price file's hourly prices + 10 cents/kWh 17-21 h + 2.5 cents/kWh 06-09 h "
                               "(weekdays)")


def test_adders_add_up_where_they_overlap_and_keep_to_their_day_types():
    tariff = Tariff(adders=(TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=10.0),
                            TariffPeriod(start_hour=18, end_hour=19, cents_per_kwh=5.0),
                            TariffPeriod(start_hour=6, end_hour=9, cents_per_kwh=3.0, days="weekdays"),
                            TariffPeriod(start_hour=10, end_hour=12, cents_per_kwh=4.0, days="weekends")))
    weekday, weekend = tariff.hourly(np.zeros(24), weekend=False), tariff.hourly(np.zeros(24), weekend=True)
    assert weekday[18] == 15.0 and weekday[17] == 10.0 and weekday[7] == 3.0 and weekday[11] == 0.0
    assert weekend[18] == 15.0 and weekend[7] == 0.0 and weekend[11] == 4.0
    part = TOU.hourly(np.zeros(12), weekend=False)  # a day's first 12 hours: as many prices as hours
    assert part.shape == (12,) and part[8] == pytest.approx(25.0 * 1.1)
    assert TariffPeriod(start_hour=1, end_hour=2, cents_per_kwh=1.0).to_dict() == {
        "start_hour": 1, "end_hour": 2, "cents_per_kwh": 1.0}  # the default day type is not written
    assert 'days = "all"' not in to_toml(PAPER.replace(tariff=Tariff(adders=(
        TariffPeriod(start_hour=1, end_hour=2, cents_per_kwh=1.0),))))


def test_the_level_check_names_the_worst_day_and_only_warns_where_the_file_sets_the_energy(test_days, caplog):
    retail = apply_tariff(test_days[:5], Tariff(network_cents_per_kwh=15.0))  # a retailer's dynamic prices
    with caplog.at_level(logging.WARNING, logger="hvacil.data"):
        check_price_level(retail, Tariff(energy="flat", flat_cents_per_kwh=20.0, network_cents_per_kwh=8.0), "r.csv")
    assert not caplog.records  # the file's prices are not used: nothing is counted twice
    with caplog.at_level(logging.WARNING, logger="hvacil.data"):
        check_price_level(retail, Tariff(network_cents_per_kwh=8.0), "r.csv")  # a network charge alone
    assert [r.name for r in caplog.records] == ["hvacil.data"] and caplog.records[0].getMessage().endswith(
        "the tariff adds a network charge of 8 cents/kWh and 0 % tax on top: are they counted twice?")
    means = retail.price_cents_per_kwh.mean(axis=1)
    worst = int(np.argmax(means))
    ceiling = Tariff(network_cents_per_kwh=150.0 - float(means.max()) + 0.5 * float(np.ptp(means)))
    with pytest.raises(DataError) as caught:
        check_price_level(retail, ceiling, "r.csv")
    message = str(caught.value)
    assert message.startswith(f"r.csv: on {retail.dates[worst]} the household would pay ")
    assert message.endswith("Is a price or charge in $/MWh? (divide by 10 for cents/kWh); or skip this check with "
                            "--skip-plausibility-checks")
