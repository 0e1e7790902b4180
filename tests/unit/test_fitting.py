import dataclasses

import numpy as np
import pandas as pd
import pytest

from hvacil.data import hold_hourly, read_zone_log
from hvacil.errors import DataError
from hvacil.fitting import fit_zone, simulate_zone_log
from hvacil.model import SingleZone, TwoNode

TRUE_TWO_NODE = TwoNode(air_capacity_kwh_per_k=0.6, mass_capacity_kwh_per_k=8.0, air_mass_resistance_k_per_kw=0.3,
                        air_outdoor_resistance_k_per_kw=4.0, efficiency=2.5, max_power_kw=15.0)
START = pd.Timestamp("2017-01-01", tz="EST")


def heating_blocks(steps: int, step_h: float, rng) -> np.ndarray:
    """Heat held in blocks of 1-6 hours, off or at a random level: a modulating heat pump's log."""
    heat = np.zeros(steps)
    k = 0
    per_hour = int(round(1 / step_h))
    while k < steps:
        length = int(rng.integers(per_hour, 6 * per_hour + 1))
        heat[k:k + length] = rng.choice([0.0, rng.uniform(2.0, 12.0)])
        k += length
    return heat


def make_log(tmp_path, zone, test_days, *, days=10, step_h=0.25, noise_k=0.05, seed=1, name="log.csv"):
    rng = np.random.default_rng(seed)
    outdoor = hold_hourly(np.concatenate([d.outdoor_temp_c for d in test_days[:days]]), step_h)
    heat = heating_blocks(outdoor.size, step_h, rng)
    frame = simulate_zone_log(zone, outdoor, heat, step_h=step_h, start=START, noise_k=noise_k, rng=rng)
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("step_h, loose", [(0.25, ()), (1.0, ("air_capacity_kwh_per_k",))])
def test_two_node_parameters_are_recovered_from_a_noisy_log(tmp_path, test_days, step_h, loose):
    path = make_log(tmp_path, TRUE_TWO_NODE, test_days, days=14, step_h=step_h)
    result = fit_zone(read_zone_log(path), "two-node", efficiency=2.5)
    truth = {"air_capacity_kwh_per_k": 0.6, "mass_capacity_kwh_per_k": 8.0, "air_mass_resistance_k_per_kw": 0.3,
             "air_outdoor_resistance_k_per_kw": 4.0}
    for name, value in truth.items():
        assert result.parameters[name] == pytest.approx(value, rel=0.05), name
        # The air node's time constant (about 10 min) is far below an hourly log's step: its capacity is
        # still found, but the uncertainty says how little an hourly log pins it down.
        if name in loose:
            assert result.std[name] > 0.1 * value, name
        else:
            assert result.std[name] < (0.05 if step_h < 1 else 0.1) * value, name
    # The held-out errors are those of the measurement noise (0.05 K), no more.
    assert result.rmse_1step_c < 0.07 and result.rmse_24h_c < 0.1
    assert result.zone.efficiency == 2.5


def test_single_zone_parameters_are_recovered(tmp_path, test_days):
    truth = SingleZone(inertia=0.85, efficiency=1.0, conductance_kw_per_k=0.3, max_power_kw=10.0)
    path = make_log(tmp_path, truth, test_days, days=8, step_h=0.5, noise_k=0.05)
    result = fit_zone(read_zone_log(path), "single")
    assert result.parameters["inertia"] == pytest.approx(0.85, rel=0.01)
    assert result.parameters["conductance_kw_per_k"] == pytest.approx(0.3, rel=0.05)
    assert result.rmse_1step_c < 0.1


def test_a_single_zone_cannot_explain_a_two_node_house(tmp_path, test_days):
    log = read_zone_log(make_log(tmp_path, TRUE_TWO_NODE, test_days, days=10))
    single, double = fit_zone(log, "single"), fit_zone(log, "two-node")
    assert single.rmse_24h_c > 5 * double.rmse_24h_c
    frame = double.to_pandas()
    assert list(frame["part"].unique()) == ["train", "held-out"]
    assert frame["simulated_indoor_temp_c"].notna().all()


def test_fit_refuses_what_cannot_be_fitted(tmp_path, test_days):
    path = make_log(tmp_path, TRUE_TWO_NODE, test_days, days=6)
    frame = pd.read_csv(path)
    constant = frame.assign(heat_kw=3.0)
    constant.to_csv(tmp_path / "constant.csv", index=False)
    with pytest.raises(DataError, match=r"heat_kw does not vary \(all 3 kW\); a log without heating variation"):
        fit_zone(read_zone_log(tmp_path / "constant.csv"))
    frame.iloc[:96 * 3].to_csv(tmp_path / "short.csv", index=False)
    with pytest.raises(DataError, match=r"the log covers 3.00 days; allowed: at least 4 days"):
        fit_zone(read_zone_log(tmp_path / "short.csv"))
    with pytest.raises(DataError, match=r"model 'three-node' cannot be fitted; allowed: single, two-node"):
        fit_zone(read_zone_log(path), "three-node")


def test_log_reader_refuses_gaps_and_bad_steps(tmp_path, test_days):
    path = make_log(tmp_path, TRUE_TWO_NODE, test_days, days=5)
    frame = pd.read_csv(path)
    frame.drop(index=[100]).to_csv(tmp_path / "gap.csv", index=False)
    with pytest.raises(DataError, match=r"gap.csv, line 102, field timestamp: step of 30 min after line 101, but the "
                                        r"log starts with 15 min steps"):
        read_zone_log(tmp_path / "gap.csv")
    seven = frame.assign(timestamp=pd.date_range(START, periods=len(frame), freq="7min").strftime(
        "%Y-%m-%dT%H:%M:%S-05:00"))
    seven.to_csv(tmp_path / "seven.csv", index=False)
    with pytest.raises(DataError, match=r"step of 7 min; allowed: a step that divides an hour"):
        read_zone_log(tmp_path / "seven.csv")
    frame.rename(columns={"heat_kw": "power_kw"}).to_csv(tmp_path / "power.csv", index=False)
    with pytest.raises(DataError, match=r"the log gives power_kw; give the heater's efficiency"):
        read_zone_log(tmp_path / "power.csv")
    np.testing.assert_allclose(read_zone_log(tmp_path / "power.csv", efficiency=2.0).heat_kw, 2.0 * frame.heat_kw)
    frame.assign(indoor_temp_c=frame.indoor_temp_c.astype(str).where(frame.index != 7, "")).to_csv(
        tmp_path / "hole.csv", index=False)
    with pytest.raises(DataError, match=r"hole.csv, line 9, field indoor_temp_c: missing value"):
        read_zone_log(tmp_path / "hole.csv")
    frame.drop(columns=["heat_kw"]).to_csv(tmp_path / "noheat.csv", index=False)
    with pytest.raises(DataError, match=r"need exactly one of the columns heat_kw or power_kw"):
        read_zone_log(tmp_path / "noheat.csv")


def _tiny_log(rows=6, step_min=60, **columns):
    stamps = pd.date_range("2017-01-01 00:00", periods=rows, freq=f"{step_min}min").strftime("%Y-%m-%dT%H:%M:%S-05:00")
    frame = {"timestamp": list(stamps), "indoor_temp_c": ["20.5"] * rows, "outdoor_temp_c": ["-3.0"] * rows,
             "heat_kw": ["4.0"] * rows}
    frame.update(columns)
    return pd.DataFrame({k: v for k, v in frame.items() if v is not None})


@pytest.mark.parametrize("frame, options, message", [
    (_tiny_log(rows=2), {}, r"log.csv: 2 data rows; a log needs many days of rows$"),
    (_tiny_log(rows=3), {}, None),
    (_tiny_log(heat_kw=None), {}, r"log.csv, line 1: need exactly one of the columns heat_kw or power_kw; found: "
                                  r"timestamp, indoor_temp_c, outdoor_temp_c$"),
    (_tiny_log(indoor_temp_c=None), {}, r"log.csv.*indoor_temp_c"),
    (_tiny_log(step_min=120), {}, r"log.csv: step of 120 min; allowed: a step that divides an hour \(60, 30, 20, "
                                  r"15, 10, \.\.\. min\)$"),
    (_tiny_log(step_min=45), {}, r"log.csv: step of 45 min; allowed: a step that divides an hour"),
    (_tiny_log(indoor_temp_c=["20"] * 5 + [""]), {}, r"log.csv, line 7, field indoor_temp_c: missing value \(1 "
                                                     r"missing in all\); allowed: a number in every row of a log "
                                                     r"\(fill or cut the log\)$"),
    (_tiny_log(indoor_temp_c=["20"] * 5 + ["99"]), {}, r"log.csv, line 7, field indoor_temp_c: implausible value "
                                                       r"'99'; allowed: -40 to 60 °C$"),
    (_tiny_log(outdoor_temp_c=["270.1"] * 6), {}, r"log.csv, line 2, field outdoor_temp_c: implausible value "
                                                  r"'270.1'; allowed: -90 to 60 °C \(a value near 273 is Kelvin, "
                                                  r"not °C\)$"),
    (_tiny_log(outdoor_temp_c=["1"] * 5 + [""]), {}, r"field outdoor_temp_c: missing value \(1 missing in all\); "
                                                     r"allowed: a number in every row of a log"),
    (_tiny_log(heat_kw=["-1"] + ["4"] * 5), {}, r"log.csv, line 2, field heat_kw: implausible value '-1'; allowed: "
                                                r"0 to 1000 kW$"),
    (_tiny_log(heat_kw=["4"] * 5 + [""]), {}, r"field heat_kw: missing value .*every row of a log"),
    (_tiny_log(heat_kw=None, power_kw=["2"] * 6), {"efficiency": 0.0}, r"log.csv: the log gives power_kw; give the "
                                                                        r"heater's efficiency \(> 0, heat per unit of "
                                                                        r"electric power\), got 0\.0$"),
    (_tiny_log(heat_kw=None, power_kw=["2"] * 5 + ["x"]), {"efficiency": 0.5}, r"log.csv, line 7, field power_kw: "
                                                                               r"unparsable number 'x'; allowed: a "
                                                                               r"decimal number in kW$"),
    (_tiny_log(heat_kw=None, power_kw=["2"] * 5 + [""]), {"efficiency": 0.5}, r"log.csv, line 7, field power_kw: "
                                                                              r"missing value \(1 missing in all\); "
                                                                              r"allowed: a number in every row of a "
                                                                              r"log \(fill or cut the log\)$"),
    (_tiny_log(heat_kw=None, power_kw=["-1"] + ["2"] * 5), {"efficiency": 0.5}, r"log.csv, line 2, field power_kw: "
                                                                                r"implausible value '-1'; allowed: 0 "
                                                                                r"to 1000 kW$"),
    (_tiny_log(heat_kw=["4"] * 5 + [""]), {}, r"log.csv, line 7, field heat_kw: missing value \(1 missing in all\); "
                                              r"allowed: a number in every row of a log \(fill or cut the log\)$"),
    (_tiny_log(timestamp=["2017-01-01T00:00:00-05:00"] * 5 + ["2017-01-01 05:00"]), {},
     r"log.csv, line 7, field timestamp: unparsable timestamp '2017-01-01 05:00'; allowed: ISO 8601 with an explicit "
     r"UTC offset, e.g. 2019-01-01T00:00:00-05:00$"),
    (_tiny_log(timestamp=[f"2017-01-01T00:{m:02d}:00-05:00" for m in (0, 15, 45, 50, 55, 59)]), {},
     r"log.csv, line 4, field timestamp: step of 30 min after line 3, but the log starts with 15 min steps; "
     r"allowed: one regular step, no gaps \(fill or cut the log\)$"),
    (_tiny_log(timestamp=["2017-01-01T00:00:00-05:00", "2017-01-01T00:10:00-05:00", "2017-01-01T00:10:00-05:00",
                          "2017-01-01T00:20:00-05:00", "2017-01-01T00:30:00-05:00", "2017-01-01T00:40:00-05:00"]), {},
     r"log.csv, line 4, field timestamp: duplicate timestamp '2017-01-01T00:10:00-05:00' \(first at line 3\); "
     r"allowed: each time once$"),
    (_tiny_log(step_min=40), {}, r"log.csv: step of 40 min; allowed: a step that divides an hour \(60, 30, 20, 15, "
                                 r"10, \.\.\. min\)$"),
    (_tiny_log(step_min=90), {}, r"log.csv: step of 90 min; allowed: a step that divides an hour"),
])
def test_every_log_message_names_the_file_line_field_and_what_is_allowed(tmp_path, frame, options, message):
    path = tmp_path / "log.csv"
    frame.to_csv(path, index=False)
    if message is None:
        log = read_zone_log(path, **options)
        assert log.step_h == 1.0 and log.source == str(path) and len(log.timestamps) == 3
        np.testing.assert_array_equal(log.indoor_temp_c, [20.5] * 3)
        return
    with pytest.raises(DataError, match=message):
        read_zone_log(path, **options)


def test_a_log_in_electric_power_at_half_hour_steps_is_read_exactly(tmp_path):
    path = tmp_path / "log.csv"
    _tiny_log(step_min=30, heat_kw=None, power_kw=["2", "0", "1.5", "3", "0.25", "1"]).to_csv(path, index=False)
    log = read_zone_log(path, efficiency=0.5)  # an efficiency below 1 is allowed (a resistive heater's losses)
    assert log.step_h == 0.5
    np.testing.assert_allclose(log.heat_kw, [1.0, 0.0, 0.75, 1.5, 0.125, 0.5])
    np.testing.assert_array_equal(log.outdoor_temp_c, [-3.0] * 6)
    assert log.timestamps[1] - log.timestamps[0] == pd.Timedelta(minutes=30) and str(log.timestamps.tz) == "UTC"


def test_an_implausibly_slow_building_is_refused_with_its_likely_cause(tmp_path, test_days, monkeypatch):
    """A fit whose time constant is beyond any house's (a temperature in °F, heat in W, a log too short) is not
    written as a building: the bound is lowered here below the true 6.7 h so that the true house trips it."""
    import hvacil.fitting as fitting

    truth = SingleZone(inertia=0.86, efficiency=1.0, conductance_kw_per_k=0.3, max_power_kw=10.0)
    path = make_log(tmp_path, truth, test_days, days=8, step_h=0.5, noise_k=0.05)
    monkeypatch.setattr(fitting, "MAX_TIME_CONSTANT_H", 5.0)
    with pytest.raises(DataError, match=r"log\.csv: the single fit gives the building a time constant of 7 h; "
                                        r"allowed: at most 5 h \(a heavy house is 100-300 h\)\. The likely cause is a "
                                        r"column in the wrong unit"):
        fit_zone(read_zone_log(path), "single")


def _sunny_log(tmp_path, test_days, *, occupancy=True, sun=True, days=14, name="sunny.csv", seed=3):
    """A log of a two-node house with sun through 4 m² of aperture and 0.5 kW of people, on cloudy and clear days
    (the fold into the sol-air temperature is checked against the ODEs in test_gains)."""
    from hvacil.data.gains import clear_sky_irradiance_w_m2
    from hvacil.gains import Gains

    rng = np.random.default_rng(seed)
    chosen = test_days[:days]
    step_h, per_hour = 0.25, 4
    outdoor = hold_hourly(np.concatenate([d.outdoor_temp_c for d in chosen]), step_h)
    clear = clear_sky_irradiance_w_m2(Gains(solar="clear-sky", surface_tilt_deg=90.0), [d.date for d in chosen])
    irradiance = hold_hourly((clear * rng.uniform(0.1, 1.0, (days, 1))).ravel(), step_h)
    home = np.r_[np.ones(7 * per_hour), np.zeros(10 * per_hour), np.ones(7 * per_hour)]
    occupied = np.tile(home, days) * np.repeat(rng.uniform(0.5, 1.0, days), 24 * per_hour)
    zone = dataclasses.replace(TRUE_TWO_NODE, solar_aperture_m2=4.0)
    frame = simulate_zone_log(zone, outdoor, heating_blocks(outdoor.size, step_h, rng), step_h=step_h, start=START,
                              noise_k=0.05, rng=rng, solar_w_m2=irradiance if sun else None,
                              occupancy=occupied if occupancy else None, internal_gain_kw=0.5)
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


def test_the_aperture_and_the_internal_gain_level_are_recovered_from_a_log_with_sun_and_people(tmp_path, test_days):
    result = fit_zone(read_zone_log(_sunny_log(tmp_path, test_days)), "two-node", efficiency=2.5)
    assert result.parameters["solar_aperture_m2"] == pytest.approx(4.0, rel=0.1)
    assert result.parameters["internal_gain_kw"] == pytest.approx(0.5, rel=0.1)
    assert result.zone.solar_aperture_m2 == result.parameters["solar_aperture_m2"]
    assert result.parameters["air_outdoor_resistance_k_per_kw"] == pytest.approx(4.0, rel=0.05)
    assert result.rmse_24h_c < 0.1
    # Without the columns the same log is fitted worse: the sun's heat is an error the envelope cannot explain.
    blind = read_zone_log(_sunny_log(tmp_path, test_days, name="blind.csv"))
    blind = dataclasses.replace(blind, solar_w_m2=None, occupancy=None)
    assert fit_zone(blind, "two-node").rmse_24h_c > 3 * result.rmse_24h_c


def test_gain_columns_that_cannot_be_identified_are_refused(tmp_path, test_days):
    log = read_zone_log(_sunny_log(tmp_path, test_days, occupancy=False))
    constant = dataclasses.replace(log, occupancy=np.full(log.heat_kw.size, 0.7))
    with pytest.raises(DataError, match=r"occupancy does not vary \(all 0.7\).*internal_gain_kw cannot be identified"):
        fit_zone(constant, "two-node")
    follows_heat = dataclasses.replace(log, occupancy=log.heat_kw / log.heat_kw.max())
    with pytest.raises(DataError, match=r"occupancy moves with heat_kw"):
        fit_zone(follows_heat, "two-node")
    night = np.zeros(log.heat_kw.size)
    night[5] = 1e-3  # one sunbeam of a thousandth of a W/m² in two weeks
    with pytest.raises(DataError, match=r"the log does not identify solar_aperture_m2"):
        fit_zone(dataclasses.replace(log, solar_w_m2=night), "two-node")


def test_a_bad_gain_column_names_its_line(tmp_path, test_days):
    path = _sunny_log(tmp_path, test_days, days=5)
    frame = pd.read_csv(path)
    frame.loc[3, "occupancy"] = 3.0
    frame.to_csv(path, index=False)
    with pytest.raises(DataError, match=r"line 5, field occupancy: implausible value '3.0'; allowed: 0 to 1"):
        read_zone_log(path)
