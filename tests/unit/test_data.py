import datetime as dt

import numpy as np
import pandas as pd
import pytest

from hvacil.data import (build_days, load_default_days, packaged_path, read_kaggle_temperature, read_price_csv,
                             read_temperature_csv, read_temperature_file)
from hvacil.errors import DataError


def _hours(start_utc: str, n: int) -> pd.DatetimeIndex:
    return pd.date_range(start_utc, periods=n, freq="h", tz="UTC")


def write_long(path, index, values, column="outdoor_temp_c", offset="-05:00"):
    local = index.tz_convert(dt.timezone(dt.timedelta(hours=-5))) if offset == "-05:00" else index
    stamps = [t.isoformat() for t in local]
    lines = [f"timestamp,{column}"] + [f"{s},{v}" for s, v in zip(stamps, values)]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_kaggle(path, index, kelvin, city="Detroit"):
    lines = [f"datetime,{city},Elsewhere"] + [f"{t:%Y-%m-%d %H:%M:%S},{v},280.0" for t, v in zip(index, kelvin)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def two_days(tmp_path):
    """Two full EST days (2019-01-01 and -02) of temperatures and prices, exact values known."""
    index = _hours("2019-01-01 05:00", 48)
    temps = np.round(np.linspace(-5, 5, 48), 2)
    prices = np.round(np.linspace(20, 40, 48), 2)
    return (write_long(tmp_path / "t.csv", index, temps), write_long(tmp_path / "p.csv", index, prices,
                                                                    column="price_usd_per_mwh"), temps, prices)


def test_packaged_kaggle_file_reads_in_celsius():
    series = read_kaggle_temperature(packaged_path("kaggle"), "Detroit")
    assert len(series.values) == 8737
    assert series.values.min() == pytest.approx(-16.13, abs=0.01)
    assert series.values.max() == pytest.approx(33.20, abs=0.01)
    assert series.values.index[0] == pd.Timestamp("2016-12-01 00:00", tz="UTC")


def test_packaged_prices_convert_to_cents_per_kwh():
    series = read_price_csv(packaged_path("prices"))
    assert len(series.values) == 17544
    assert series.values.iloc[0] == pytest.approx(2.152)  # 21.52 $/MWh on 2019-01-01 00:00 EST


def test_default_days_match_the_design(train_days, test_days):
    assert len(train_days) == 306
    assert len(test_days) == 90
    assert test_days.dates[0] == dt.date(2017, 1, 1) and test_days.dates[-1] == dt.date(2017, 3, 31)
    assert all(d.price_date.year == 2020 for d in test_days)
    assert all(d.price_date.year == 2019 and d.date.month not in (6, 7, 8) for d in train_days)
    assert all(d.date < dt.date(2017, 1, 1) for d in train_days)


def test_days_are_est_and_paired_by_calendar_date(two_days):
    t, p, temps, prices = two_days
    days = build_days(read_temperature_csv(t), read_price_csv(p))
    assert [d.date for d in days] == [dt.date(2019, 1, 1), dt.date(2019, 1, 2)]
    np.testing.assert_allclose(days[0].outdoor_temp_c, temps[:24])
    np.testing.assert_allclose(days[1].price_cents_per_kwh, prices[24:] / 10)


def test_utc_shift_to_est_trims_partial_days_and_reports_them(tmp_path):
    index = _hours("2019-01-01 00:00", 72)  # 00:00 UTC is 19:00 EST of the day before
    t = write_long(tmp_path / "t.csv", index, np.zeros(72), offset="+00:00")
    p = write_long(tmp_path / "p.csv", index, np.full(72, 30.0), column="price_usd_per_mwh")
    days = build_days(read_temperature_csv(t), read_price_csv(p))
    assert [d.date for d in days] == [dt.date(2019, 1, 1), dt.date(2019, 1, 2)]
    assert days.report.boundary_hours_trimmed == 24


def test_kaggle_layout_with_another_city(tmp_path):
    index = _hours("2019-01-01 05:00", 24)
    path = write_kaggle(tmp_path / "k.csv", index, np.full(24, 273.15), city="Chicago")
    series = read_kaggle_temperature(path, "Chicago")
    np.testing.assert_allclose(series.values.to_numpy(), 0.0, atol=1e-12)
    assert read_temperature_file(path, "Chicago").source.endswith("[Chicago]")
    with pytest.raises(DataError, match=r"k.csv, line 1: no column for city 'Paris'; allowed: Chicago, Elsewhere"):
        read_kaggle_temperature(path, "Paris")


def test_unparsable_timestamp_names_file_line_and_value(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T00:00:00-05:00,1.0\nyesterday,2.0\n")
    with pytest.raises(DataError, match=r"t.csv, line 3, field timestamp: unparsable timestamp 'yesterday'"):
        read_temperature_csv(path)


def test_timestamp_without_offset_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T00:00:00,1.0\n")
    with pytest.raises(DataError, match=r"line 2, field timestamp: .*explicit UTC offset"):
        read_temperature_csv(path)


def test_unparsable_number(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("timestamp,price_usd_per_mwh\n2019-01-01T00:00:00-05:00,21.5\n2019-01-01T01:00:00-05:00,2l.5\n")
    with pytest.raises(DataError, match=r"p.csv, line 3, field price_usd_per_mwh: unparsable number '2l.5'"):
        read_price_csv(path)


def test_duplicate_timestamp(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T00:00:00-05:00,1\n2019-01-01T01:00:00-05:00,1\n"
                    "2019-01-01T01:00:00-05:00,2\n")
    with pytest.raises(DataError, match=r"line 4, field timestamp: duplicate timestamp .*first at line 3"):
        read_temperature_csv(path)


def test_out_of_order_and_non_hourly_timestamps(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T02:00:00-05:00,1\n2019-01-01T01:00:00-05:00,1\n")
    with pytest.raises(DataError, match=r"line 3, field timestamp: .* is earlier than the line before"):
        read_temperature_csv(path)
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T00:00:00-05:00,1\n2019-01-01T00:30:00-05:00,1\n")
    with pytest.raises(DataError, match=r"line 3, field timestamp: .* is not on the hour"):
        read_temperature_csv(path)


def test_missing_value_is_refused_by_default(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("timestamp,outdoor_temp_c\n2019-01-01T00:00:00-05:00,1\n2019-01-01T01:00:00-05:00,\n")
    with pytest.raises(DataError, match=r"t.csv, line 3, field outdoor_temp_c: missing value \(1 missing in all\)"):
        read_temperature_csv(path)


def test_missing_column(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("time,temp\n2019-01-01T00:00:00-05:00,1\n")
    with pytest.raises(DataError, match=r"t.csv, line 1: missing column\(s\) timestamp, outdoor_temp_c"):
        read_temperature_csv(path)


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(DataError, match=r"nothing.csv: file not found"):
        read_price_csv(tmp_path / "nothing.csv")
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(DataError, match=r"empty.csv: file is empty"):
        read_price_csv(tmp_path / "empty.csv")


def test_kelvin_given_as_celsius_is_caught(tmp_path):
    index = _hours("2019-01-01 05:00", 3)
    path = write_long(tmp_path / "t.csv", index, [272.1, 273.0, 274.2])
    with pytest.raises(DataError, match=r"line 2, field outdoor_temp_c: implausible value '272.1'.*Kelvin"):
        read_temperature_csv(path)


def test_celsius_in_a_kaggle_file_is_caught(tmp_path):
    path = write_kaggle(tmp_path / "k.csv", _hours("2019-01-01 05:00", 3), [-1.5, 0.2, 3.0])
    with pytest.raises(DataError, match=r"line 2, field Detroit: implausible value '-1.5'.*Kelvin"):
        read_kaggle_temperature(path)


def test_dollars_per_kwh_given_as_dollars_per_mwh_is_caught(tmp_path):
    index = _hours("2019-01-01 05:00", 24)
    path = write_long(tmp_path / "p.csv", index, np.full(24, 0.027), column="price_usd_per_mwh")
    with pytest.raises(DataError, match=r"p.csv, field price_usd_per_mwh: the whole file has a median price of "
                                        r"0.027 \$/MWh.*looks like \$/kWh: multiply by 1000"):
        read_price_csv(path)


def test_day_with_a_gap_is_refused_and_listed_then_dropped_on_request(tmp_path, two_days):
    _, p, _, _ = two_days
    index = _hours("2019-01-01 05:00", 48).delete(30)  # one hour missing on 2019-01-02
    t = write_long(tmp_path / "gap.csv", index, np.zeros(47))
    with pytest.raises(DataError, match=r"gap.csv: 1 selected day\(s\) with missing hours: 2019-01-02; .*drop"):
        build_days(read_temperature_csv(t), read_price_csv(p))
    days = build_days(read_temperature_csv(t), read_price_csv(p), on_incomplete="drop")
    assert [d.date for d in days] == [dt.date(2019, 1, 1)]
    assert days.report.incomplete_days_dropped == (dt.date(2019, 1, 2),)
    assert "1 days with missing hours dropped" in days.report.describe()


def test_missing_value_dropped_on_request_drops_its_day(tmp_path, two_days):
    _, p, temps, _ = two_days
    index = _hours("2019-01-01 05:00", 48)
    values = [str(v) for v in temps]
    values[3] = ""
    t = write_long(tmp_path / "t.csv", index, values)
    series = read_temperature_csv(t, on_incomplete="drop")
    assert series.n_missing == 1
    days = build_days(series, read_price_csv(p), on_incomplete="drop")
    assert [d.date for d in days] == [dt.date(2019, 1, 2)]


def test_day_without_price_day(two_days):
    t, p, _, _ = two_days
    with pytest.raises(DataError, match=r"no complete price day for 2 selected day\(s\): 2019-01-01, 2019-01-02"):
        build_days(read_temperature_csv(t), read_price_csv(p), price_year=2030)
    days = build_days(read_temperature_csv(t), read_price_csv(p), price_year=2030, on_incomplete="drop")
    assert len(days) == 0 and len(days.report.unpaired_days_dropped) == 2


def test_months_are_excluded_and_ranges_selected(two_days):
    t, p, _, _ = two_days
    assert len(build_days(read_temperature_csv(t), read_price_csv(p), exclude_months=[1])) == 0
    days = build_days(read_temperature_csv(t), read_price_csv(p), start="2019-01-02")
    assert [d.date for d in days] == [dt.date(2019, 1, 2)]
    with pytest.raises(DataError, match=r"exclude_months contains 13; allowed: integers 1-12"):
        build_days(read_temperature_csv(t), read_price_csv(p), exclude_months=[13])
    with pytest.raises(DataError, match=r"start='Jan 2' is not a date"):
        build_days(read_temperature_csv(t), read_price_csv(p), start="Jan 2")


def test_price_year_offset_pairs_year_by_year(tmp_path):
    temps_index = _hours("2013-01-01 05:00", 24)
    t = write_long(tmp_path / "t.csv", temps_index, np.zeros(24))
    p = write_long(tmp_path / "p.csv", _hours("2017-01-01 05:00", 24), np.full(24, 25.0), column="price_usd_per_mwh")
    days = build_days(read_temperature_csv(t), read_price_csv(p), price_year_offset=4)
    assert days[0].price_date == dt.date(2017, 1, 1)


def test_load_default_days_finds_a_packaged_date():
    day = load_default_days("2017-01-15")[0]
    assert day.price_date == dt.date(2020, 1, 15)
    assert day.hours == 24


def test_packaged_period_spans_both_files_and_pairings():
    from hvacil.data import load_packaged_days

    days = load_packaged_days("2016-12-30", "2017-01-02")
    assert [d.date.isoformat() for d in days] == ["2016-12-30", "2016-12-31", "2017-01-01", "2017-01-02"]
    assert [d.price_date.year for d in days] == [2019, 2019, 2020, 2020]
    assert len(load_packaged_days("2010-06-01", "2010-08-31")) == 0  # summer left out by default
    assert len(load_packaged_days("2010-06-01", "2010-06-30", exclude_months=())) == 30


def test_remaining_build_and_reader_errors(tmp_path, two_days):
    t, p, _, _ = two_days
    temps, prices = read_temperature_csv(t), read_price_csv(p)
    with pytest.raises(DataError, match=r"give price_year or price_year_offset, not both"):
        build_days(temps, prices, price_year=2019, price_year_offset=1)
    with pytest.raises(DataError, match=r"on_incomplete='fill' is not allowed; allowed: raise, drop"):
        build_days(temps, prices, on_incomplete="fill")
    with pytest.raises(DataError, match=r"t.csv, line 1: a city was given but the header is 'timestamp,outdoor"):
        read_temperature_file(t, "Detroit")
    assert read_temperature_file(t).quantity == "outdoor_temp_c"
    with pytest.raises(DataError, match=r"missing.csv: file not found"):
        read_temperature_file(tmp_path / "missing.csv")
    with pytest.raises(DataError, match=r"no packaged data file 'weather'; allowed: kaggle, detroit_2010, prices"):
        packaged_path("weather")


def test_a_byte_order_mark_is_read_like_plain_utf8(tmp_path):
    """Excel's "CSV UTF-8" starts the file with a byte-order mark; it must not become part of a column name."""
    from hvacil.data.readers import read_price_csv, read_temperature_file
    from hvacil.params import PAPER, read_parameters, to_toml

    temps = "timestamp,outdoor_temp_c\n" + "".join(f"2017-01-01T{h:02d}:00:00+00:00,{-3 + 0.1 * h:.2f}\n"
                                                   for h in range(24))
    prices = "timestamp,price_usd_per_mwh\n" + "".join(f"2017-01-01T{h:02d}:00:00-05:00,{25 + h}\n"
                                                       for h in range(24))
    for name, text in (("t.csv", temps), ("p.csv", prices)):
        (tmp_path / name).write_bytes(b"\xef\xbb\xbf" + text.encode())
        (tmp_path / ("plain_" + name)).write_text(text)
    bom, plain = read_temperature_file(tmp_path / "t.csv"), read_temperature_file(tmp_path / "plain_t.csv")
    assert bom.values.equals(plain.values)
    assert read_price_csv(tmp_path / "p.csv").values.equals(read_price_csv(tmp_path / "plain_p.csv").values)
    kaggle = "datetime,Detroit\n" + "".join(f"2017-01-01 {h:02d}:00:00,{270 + 0.1 * h:.2f}\n" for h in range(24))
    (tmp_path / "k.csv").write_bytes(b"\xef\xbb\xbf" + kaggle.encode())
    (tmp_path / "plain_k.csv").write_text(kaggle)
    kaggle_bom = read_temperature_file(tmp_path / "k.csv")
    assert kaggle_bom.values.equals(read_temperature_file(tmp_path / "plain_k.csv").values)
    (tmp_path / "p.toml").write_bytes(b"\xef\xbb\xbf" + to_toml(PAPER).encode())
    assert read_parameters(tmp_path / "p.toml") == PAPER


def _price_file(tmp_path, stamps, values, name="p.csv"):
    path = tmp_path / name
    path.write_text("timestamp,price_usd_per_mwh\n" + "".join(f"{t},{v}\n" for t, v in zip(stamps, values)))
    return path


HOURS_Z = [f"2019-01-01T{h:02d}:00:00Z" for h in range(24)]


@pytest.mark.parametrize("stamps, values, options, message", [
    (HOURS_Z, ["30"] * 23 + [""], {}, r"p.csv, line 25, field price_usd_per_mwh: missing value \(1 missing in all\); "
                                      r"allowed: a number in every hour, or on_incomplete='drop' \(--drop-incomplete\) "
                                      r"to drop the days that contain missing values$"),
    (HOURS_Z, ["30"] * 23 + ["20000"], {}, r"p.csv, line 25, field price_usd_per_mwh: implausible value '20000'; "
                                           r"allowed: -1000 to 10000 \$/MWh$"),
    (HOURS_Z, ["30"] * 23 + ["abc"], {}, r"p.csv, line 25, field price_usd_per_mwh: unparsable number 'abc'; "
                                         r"allowed: a decimal number in \$/MWh$"),
    ([t[:-1] for t in HOURS_Z], ["30"] * 24, {}, r"p.csv, line 2, field timestamp: unparsable timestamp "
                                                 r"'2019-01-01T00:00:00'; allowed: ISO 8601 with an explicit UTC "
                                                 r"offset, e.g. 2019-01-01T00:00:00-05:00$"),
    (HOURS_Z[:23] + ["2019-01-01T23:00:30Z"], ["30"] * 24, {}, r"p.csv, line 25, field timestamp: timestamp "
                                                               r"'2019-01-01T23:00:30Z' is not on the hour; allowed: "
                                                               r"hourly timestamps \(minutes and seconds 0\)$"),
    (HOURS_Z[:23] + [HOURS_Z[3]], ["30"] * 24, {}, r"p.csv, line 25, field timestamp: duplicate timestamp "
                                                   r"'2019-01-01T03:00:00Z' \(first at line 5\); allowed: each hour "
                                                   r"once$"),
    (HOURS_Z[:22] + [HOURS_Z[23], HOURS_Z[22]], ["30"] * 24, {}, r"p.csv, line 25, field timestamp: timestamp "
                                                                 r"'2019-01-01T22:00:00Z' is earlier than the line "
                                                                 r"before \('2019-01-01T23:00:00Z'\); allowed: "
                                                                 r"increasing timestamps$"),
    (HOURS_Z, ["30"] * 23 + [""], {"on_incomplete": "drop"}, None),
])
def test_every_price_file_message_to_its_end(tmp_path, stamps, values, options, message):
    from hvacil.data import read_price_csv

    path = _price_file(tmp_path, stamps, values)
    if message is None:  # missing hours are kept as NaN when asked to, for the day builder to drop and report
        series = read_price_csv(path, **options)
        assert np.isnan(series.values.iloc[-1]) and series.values.iloc[0] == pytest.approx(3.0)
        assert series.quantity == "price_cents_per_kwh" and series.values.name == "price_cents_per_kwh"
        assert series.source == str(path) and str(series.values.index.tz) == "UTC"
        return
    with pytest.raises(DataError, match=message):
        read_price_csv(path, **options)


def test_a_kaggle_file_with_a_bad_timestamp_names_its_format(tmp_path):
    from hvacil.data import read_kaggle_temperature

    path = tmp_path / "k.csv"
    path.write_text("datetime,Detroit\n" + "".join(f"2017-01-01 {h:02d}:00:00,270.0\n" for h in range(23))
                    + "2017-01-01T23:00:00Z,270.0\n")
    with pytest.raises(DataError, match=r"k.csv, line 25, field datetime: unparsable timestamp "
                                        r"'2017-01-01T23:00:00Z'; allowed: YYYY-MM-DD HH:MM:SS \(UTC, no offset\)$"):
        read_kaggle_temperature(path, "Detroit")
    path.write_text("datetime,Detroit\n" + "".join(f"2017-01-01 {h:02d}:00:00,270.0\n" for h in range(24)))
    series = read_kaggle_temperature(path, "Detroit")
    assert str(series.values.index.tz) == "UTC" and series.values.index[5].hour == 5
    assert series.values.iloc[0] == pytest.approx(270.0 - 273.15) and series.quantity == "outdoor_temp_c"


def test_the_table_reader_takes_a_bom_and_spaces_and_refuses_folders_non_utf8_and_twin_columns(tmp_path):
    from hvacil.data import read_price_csv, read_temperature_file

    bom = _price_file(tmp_path, HOURS_Z, ["30"] * 24, name="bom.csv")
    bom.write_bytes("\ufeff".encode() + bom.read_bytes().replace(b",", b", "))  # Excel's BOM, spaces after commas
    assert read_price_csv(bom).values.iloc[0] == pytest.approx(3.0)
    (tmp_path / "data").mkdir()
    with pytest.raises(DataError, match=r"data: is a folder; expected a CSV file$"):
        read_price_csv(tmp_path / "data")
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"timestamp,price_usd_per_mwh\n2019-01-01T00:00:00Z,30\xe9\n")
    with pytest.raises(DataError, match=r"latin.csv: not UTF-8 text \(byte \d+: [^)]+\); save the file as UTF-8 "
                                        r"\(Excel: 'CSV UTF-8'\)$"):
        read_price_csv(latin)
    with pytest.raises(DataError, match=r"latin.csv: not UTF-8 text \(byte \d+: [^)]+\); save the file as UTF-8$"):
        read_temperature_file(latin)
    twins = tmp_path / "twins.csv"
    twins.write_text("timestamp,price_usd_per_mwh,price_usd_per_mwh\n2019-01-01T00:00:00Z,30,31\n")
    with pytest.raises(DataError, match=r"twins.csv, line 1: column\(s\) price_usd_per_mwh appear more than once; "
                                        r"allowed: each column once \(hvacil does not choose between two columns of "
                                        r"the same name\)$"):
        read_price_csv(twins)
    with pytest.raises(DataError, match=r"nowhere.csv: file not found$"):
        read_temperature_file(tmp_path / "nowhere.csv")
    with pytest.raises(DataError, match=r"data: is a folder; expected a CSV file$"):
        read_temperature_file(tmp_path / "data")


def test_the_temperature_file_reader_passes_its_options_on(tmp_path):
    from hvacil.data import read_temperature_file

    kaggle = tmp_path / "k.csv"
    kaggle.write_text("datetime,Detroit,Chicago\n" + "".join(f"2017-01-01 {h:02d}:00:00,270.0,{'' if h == 3 else 260}\n"
                                                             for h in range(24)))
    chicago = read_temperature_file(kaggle, "Chicago", on_incomplete="drop")
    assert np.isnan(chicago.values.iloc[3]) and chicago.values.iloc[0] == pytest.approx(260 - 273.15)
    with pytest.raises(DataError, match=r"field Chicago: missing value"):
        read_temperature_file(kaggle, "Chicago")
    assert read_temperature_file(kaggle).values.iloc[3] == pytest.approx(270 - 273.15)  # Detroit by default
    long = tmp_path / "long.csv"
    stamps = pd.date_range("2019-01-01", periods=24 * 20, freq="h", tz="UTC").strftime("%Y-%m-%dT%H:%M:%SZ")
    long.write_text("timestamp,outdoor_temp_c\n" + "".join(f"{t},{55 if i else ''}\n" for i, t in enumerate(stamps)))
    hot = read_temperature_file(long, on_incomplete="drop", check_units=False)  # a hot month, taken as asked
    assert np.isnan(hot.values.iloc[0]) and hot.values.iloc[1] == 55.0
    with pytest.raises(DataError, match=r"long.csv, field outdoor_temp_c: month 2019-01 averages 55.0 °C"):
        read_temperature_file(long, on_incomplete="drop")  # the unit check: a month averaging above 40 °C
    with pytest.raises(DataError, match=r"long.csv, line 1: a city was given but the header is "
                                        r"'timestamp,outdoor_temp_c'; allowed with a city: Kaggle's layout "
                                        r"'datetime,<city>,...'$"):
        read_temperature_file(long, "Detroit")


def test_a_zone_log_as_a_table(tmp_path):
    from hvacil.data import read_zone_log

    path = tmp_path / "log.csv"
    path.write_text("timestamp,indoor_temp_c,outdoor_temp_c,heat_kw\n" + "".join(
        f"2017-01-01T{h:02d}:00:00-05:00,{20 + h / 10},{-h},{h}\n" for h in range(4)))
    frame = read_zone_log(path).to_pandas()
    assert list(frame.columns) == ["indoor_temp_c", "outdoor_temp_c", "heat_kw"]
    np.testing.assert_allclose(frame["heat_kw"], [0, 1, 2, 3])
    np.testing.assert_allclose(frame["outdoor_temp_c"], [0, -1, -2, -3])
    assert frame.index[0] == pd.Timestamp("2017-01-01 05:00", tz="UTC")


def test_kaggle_messages_word_for_word_and_missing_hours_refused_by_default(tmp_path):
    path = tmp_path / "k.csv"
    rows = "".join(f"2017-01-01 {h:02d}:00:00,{270 + h / 10:.1f}\n" for h in range(24))
    path.write_text("datetime,Detroit\n" + rows.replace(",270.3", ",-1.5"))
    with pytest.raises(DataError, match=r"k.csv, line 5, field Detroit: implausible value '-1.5'; allowed: 180 to 335 "
                                        r"K \(Kaggle temperatures are in Kelvin; is this column in °C\?\)$"):
        read_kaggle_temperature(path)
    path.write_text("when,Detroit\n" + rows)
    with pytest.raises(DataError, match=r"k.csv, line 1: missing column\(s\) datetime; found: when, Detroit$"):
        read_kaggle_temperature(path)
    path.write_text("datetime,Detroit\n" + rows.replace(",270.3", ","))
    with pytest.raises(DataError, match=r"k.csv, line 5, field Detroit: missing value \(1 missing in all\); allowed: "
                                        r"a number in every hour, or on_incomplete='drop' \(--drop-incomplete\) to "
                                        r"drop the days that contain missing values$"):
        read_kaggle_temperature(path)
    dropped = read_kaggle_temperature(path, on_incomplete="drop")
    assert dropped.values.name == "outdoor_temp_c" and np.isnan(dropped.values.iloc[3])


def test_temperature_file_defaults_and_messages_word_for_word(tmp_path):
    """Missing hours and hot months are refused unless asked; the plausibility check's ends; every message whole."""
    from hvacil.data import read_temperature_file

    index = _hours("2019-07-01 05:00", 72)  # exactly the fewest hours a month needs to be checked
    hot = write_long(tmp_path / "hot.csv", index, np.full(72, 45.0))
    message = (r"hot.csv, field outdoor_temp_c: month 2019-07 averages 45.0 °C; allowed: monthly means up to 40 °C "
               r"\(is the file in °F\? convert it to °C; or skip this check with --skip-plausibility-checks\)$")
    for reader in (read_temperature_csv, read_temperature_file):
        with pytest.raises(DataError, match=message):
            reader(hot)
    assert read_temperature_csv(hot, check_units=False).values.mean() == 45.0
    assert read_temperature_csv(write_long(tmp_path / "warm.csv", index, np.full(72, 40.0))).values.mean() == 40.0
    short = write_long(tmp_path / "short.csv", index[:71], np.full(71, 45.0))  # too few hours to judge a month
    assert read_temperature_csv(short).values.name == "outdoor_temp_c"
    values = np.full(72, 1.5).astype(object)
    values[4] = ""
    hole = write_long(tmp_path / "hole.csv", index, values)
    for reader in (read_temperature_csv, read_temperature_file):
        with pytest.raises(DataError, match=r"hole.csv, line 6, field outdoor_temp_c: missing value \(1 missing in "
                                            r"all\); allowed: a number in every hour, or on_incomplete='drop' "
                                            r"\(--drop-incomplete\) to drop the days that contain missing values$"):
            reader(hole)
    values[4] = "272.5"
    kelvin = write_long(tmp_path / "kelvin.csv", index, values)
    with pytest.raises(DataError, match=r"kelvin.csv, line 6, field outdoor_temp_c: implausible value '272.5'; "
                                        r"allowed: -90 to 60 °C \(a value near 273 is Kelvin, not °C\)$"):
        read_temperature_file(kelvin)
    with pytest.raises(DataError, match=r"x\.csv: cannot read: File name too long$"):
        read_temperature_file(tmp_path / ("x" * 300 + ".csv"))


def test_timestamps_across_a_clock_change_mixed_iso_forms_and_missing_markers(tmp_path):
    """Offsets that change with daylight saving time, 'T' or ' ' between date and time, NaN/NA/null as missing."""
    lines = ["timestamp,outdoor_temp_c", "2019-03-10T00:00:00-05:00,1.0", "2019-03-10 01:00:00-05:00,2.0",
             "2019-03-10T03:00:00-04:00,3.0", "2019-03-10T08:00:00Z,60", "2019-03-10T09:00:00+00:00,-90"]
    path = tmp_path / "dst.csv"
    path.write_text("\n".join(lines) + "\n")
    series = read_temperature_csv(path, check_units=False).values
    assert str(series.index.tz) == "UTC" and list(series.index.hour) == [5, 6, 7, 8, 9]
    assert list(series) == [1.0, 2.0, 3.0, 60.0, -90.0]  # the range's ends are allowed
    for marker in ("NaN", "NA", "null", "nan", "NULL"):
        path.write_text("\n".join(lines[:3] + [f"2019-03-10T03:00:00-04:00,{marker}"]) + "\n")
        with pytest.raises(DataError, match=r"dst.csv, line 4, field outdoor_temp_c: missing value \(1 missing"):
            read_temperature_csv(path)
    kaggle = tmp_path / "k.csv"
    kaggle.write_text("datetime,Detroit\n2017-01-01 00:00:00,270\n2017-01-01 01:00,270\n")
    with pytest.raises(DataError, match=r"k.csv, line 3, field datetime: unparsable timestamp '2017-01-01 01:00'; "
                                        r"allowed: YYYY-MM-DD HH:MM:SS \(UTC, no offset\)$"):
        read_kaggle_temperature(kaggle)


def test_column_messages_and_price_checks_word_for_word(tmp_path, monkeypatch):
    one = tmp_path / "one.csv"
    one.write_text("timestamp\n2019-01-01T00:00:00-05:00\n")
    with pytest.raises(DataError, match=r"one.csv, line 1: missing column\(s\) price_usd_per_mwh; found: timestamp$"):
        read_price_csv(one)
    semicolons = tmp_path / "semi.csv"
    semicolons.write_text("timestamp;price_usd_per_mwh\n2019-01-01T00:00:00-05:00;21,5\n")
    with pytest.raises(DataError, match=r"semi.csv, line 1: missing column\(s\) timestamp, price_usd_per_mwh; found: "
                                        r"timestamp;price_usd_per_mwh; the header is separated by ';' \(a spreadsheet "
                                        r"export with decimal commas\?\): hvacil reads comma-separated files with '\.' "
                                        r"as the decimal point$"):
        read_price_csv(semicolons)
    twins = tmp_path / "twins.csv"
    twins.write_text("timestamp,a,b,a,b\n2019-01-01T00:00:00-05:00,1,2,3,4\n")
    with pytest.raises(DataError, match=r"twins.csv, line 1: column\(s\) a, b appear more than once"):
        read_price_csv(twins)
    index = _hours("2019-01-01 05:00", 72)  # exactly the fewest hours a month needs to be checked on its own
    for value, looks in ((1.0, r"cents/kWh: multiply by 10"), (0.5, r"cents/kWh: multiply by 10"),
                         (0.4, r"\$/kWh: multiply by 1000")):
        path = write_long(tmp_path / "p.csv", index, np.full(72, value), column="price_usd_per_mwh")
        with pytest.raises(DataError, match=rf"p.csv, field price_usd_per_mwh: month 2019-01 has a median price of "
                                            rf"{value:g} \$/MWh; allowed: a monthly median of at least 5 \$/MWh \(it "
                                            rf"looks like {looks}; 1 month checked; skip this check with "
                                            r"--skip-plausibility-checks\)$"):
            read_price_csv(path)
    assert read_price_csv(write_long(tmp_path / "floor.csv", index, np.full(72, 5.0),
                                     column="price_usd_per_mwh")).values.iloc[0] == pytest.approx(0.5)
    holes = np.full(72, 30.0).astype(object)
    holes[3] = ""
    with pytest.raises(DataError, match=r"p.csv, line 5, field price_usd_per_mwh: missing value \(1 missing in all\)"):
        read_price_csv(write_long(tmp_path / "p.csv", index, holes, column="price_usd_per_mwh"))

    def refused(*args, **kwargs):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(pd, "read_csv", refused)
    with pytest.raises(DataError, match=r"floor.csv: cannot read: permission denied$"):
        read_price_csv(tmp_path / "floor.csv")


def test_a_bad_on_incomplete_is_refused_by_every_reader(tmp_path):
    from hvacil.data import read_temperature_file
    from hvacil.errors import ConfigError

    for reader in (read_temperature_csv, read_price_csv, read_kaggle_temperature, read_temperature_file):
        with pytest.raises(ConfigError, match=r"^on_incomplete='skip'; allowed: raise, drop$"):
            reader(tmp_path / "any.csv", on_incomplete="skip")


def test_unreadable_links_foreign_dates_and_impossible_timestamps_by_message(tmp_path):
    from hvacil.data import read_temperature_file

    (tmp_path / "a.csv").symlink_to(tmp_path / "b.csv")
    (tmp_path / "b.csv").symlink_to(tmp_path / "a.csv")
    with pytest.raises(DataError, match=r"a.csv: cannot read: Too many levels of symbolic links$"):
        read_temperature_file(tmp_path / "a.csv")
    kaggle = tmp_path / "k.csv"
    kaggle.write_text("datetime,Detroit\n" + "".join(f"01/{d:02d}/2017 00:00:00,270\n" for d in range(1, 4)))
    with pytest.raises(DataError, match=r"k.csv, line 2, field datetime: unparsable timestamp '01/01/2017 00:00:00'; "
                                        r"allowed: YYYY-MM-DD HH:MM:SS \(UTC, no offset\)$"):
        read_kaggle_temperature(kaggle)
    month13 = write_long(tmp_path / "t.csv", _hours("2019-01-01 05:00", 3), [1.0, 2.0, 3.0])
    month13.write_text(month13.read_text().replace("2019-01-01T02:00:00-05:00", "2019-13-01T02:00:00-05:00"))
    with pytest.raises(DataError, match=r"t.csv, line 4, field timestamp: unparsable timestamp "
                                        r"'2019-13-01T02:00:00-05:00'; allowed: ISO 8601 with an explicit UTC offset"):
        read_temperature_csv(month13)


def test_a_twin_first_column_behind_a_byte_order_mark_is_found(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + b"timestamp,outdoor_temp_c,timestamp\n2019-01-01T00:00:00-05:00,1.0,x\n")
    with pytest.raises(DataError, match=r"bom.csv, line 1: column\(s\) timestamp appear more than once"):
        read_temperature_csv(path)


def test_an_unclosed_quote_names_its_line(tmp_path):
    from hvacil.data import read_price_csv
    from hvacil.errors import DataError

    path = tmp_path / "p.csv"
    path.write_text('timestamp,price_usd_per_mwh\n2017-01-01T00:00-05:00,20\n"2017-01-01T01:00-05:00,21\n')
    with pytest.raises(DataError, match=r'^.*p\.csv line 3: not a readable CSV file: a quote \(\"\) opened there is '
                                        r'never closed$'):
        read_price_csv(path)


def test_a_decimal_comma_and_a_capitalised_kaggle_header_are_named_to_the_end_of_the_message(tmp_path):
    from hvacil.data import read_temperature_file

    decimal = tmp_path / "decimal.csv"
    decimal.write_text("timestamp,outdoor_temp_c\n2017-01-01T00:00:00-05:00,-3,5\n")
    with pytest.raises(DataError, match=r"decimal.csv, line 2: 3 fields, the header has 2 "
                                        r"\('2017-01-01T00:00:00-05:00,-3,5'\): a decimal comma\? hvacil reads "
                                        r"comma-separated files with '\.' as the decimal point$"):
        read_temperature_file(decimal)
    upper = tmp_path / "upper.csv"
    upper.write_text("Datetime,Detroit\n2017-01-01 00:00:00,270.1\n")
    with pytest.raises(DataError, match=r"upper.csv, line 1: the first column is 'Datetime'; Kaggle's layout starts "
                                        r"'datetime,<city>,\.\.\.' in lower case \(Kelvin, UTC\), the long layout is "
                                        r"'timestamp,outdoor_temp_c' \(°C, UTC offsets\)$"):
        read_temperature_file(upper)
