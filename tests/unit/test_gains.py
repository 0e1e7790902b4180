"""Sun and people: the E columns against the physics, the sol-air fold, the [gains] table, pvlib's irradiance."""

import datetime as dt

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hvacil.data import load_default_test_days
from hvacil.data.days import DaySet, join_days
from hvacil.data.gains import apply_gains, apply_site, clear_sky_irradiance_w_m2, plane_irradiance_w_m2
from hvacil.errors import ConfigError, DataError
from hvacil.forecasts import GaussianForecastError, PerfectForecast, make_forecast, solar_forecast_error_k
from hvacil.gains import Gains, gains_from_dict
from hvacil.model import LinearZone, SingleZone, TwoNode, ZoneModel
from hvacil.params import Parameters, parameters_from_dict, read_parameters, to_toml
from hvacil.tariff import Tariff

pvlib = pytest.importorskip("pvlib")

EVENINGS = ({"start_hour": 0, "end_hour": 7}, {"start_hour": 17, "end_hour": 24, "fraction": 0.8},
            {"start_hour": 7, "end_hour": 17, "fraction": 0.5, "days": "weekends"})


def test_two_node_sun_and_people_heat_the_air_node_as_the_ode_says():
    zone = TwoNode(air_capacity_kwh_per_k=0.8, mass_capacity_kwh_per_k=9.0, air_mass_resistance_k_per_kw=0.6,
                   air_outdoor_resistance_k_per_kw=5.0, solar_aperture_m2=4.0)
    model = zone.discretise(0.25)
    x0, t_out, power, sun, people = np.array([20.0, 18.0]), -5.0, 3.0, 600.0, 0.7
    heat = zone.efficiency * power + zone.solar_aperture_m2 * sun / 1000.0 + people

    def ode(_t, x):
        ta, tm = x
        return [((tm - ta) / zone.air_mass_resistance_k_per_kw + (t_out - ta) / zone.air_outdoor_resistance_k_per_kw
                 + heat) / zone.air_capacity_kwh_per_k,
                (ta - tm) / (zone.air_mass_resistance_k_per_kw * zone.mass_capacity_kwh_per_k)]

    exact = solve_ivp(ode, (0.0, 0.25), x0, rtol=1e-11, atol=1e-11).y[:, -1]
    folded = model.step(x0, model.sol_air_c(t_out, sun, people), power)
    full = model.a @ x0 + model.b_power * power + model.e @ np.array([t_out, sun, people])
    np.testing.assert_allclose(folded, exact, atol=1e-8)
    np.testing.assert_allclose(full, exact, atol=1e-8)


def test_single_zone_gains_are_heat_over_the_conductance():
    zone = SingleZone(solar_aperture_m2=2.0)
    model = zone.discretise(1.0)
    # T[t+1] = eps T + (1 - eps)(Tout + (eta p + aperture I / 1000 + Q) / A)
    eps, a = zone.inertia, zone.conductance_kw_per_k
    expected = eps * 18.0 + (1 - eps) * (-3.0 + (2.5 * 1.0 + 2.0 * 0.5 + 0.4) / a)
    assert model.step(np.array([18.0]), model.sol_air_c(-3.0, 500.0, 0.4), 1.0)[0] == pytest.approx(expected)
    assert model.gain_weights == pytest.approx((2.0 / 1000 / a, 1.0 / a))


def test_a_zone_without_gains_keeps_its_outdoor_temperature_and_its_file():
    model = SingleZone().discretise(1.0)
    assert model.e.shape == (1, 3) and model.gain_weights[0] == 0.0  # no aperture; people would still heat it
    np.testing.assert_array_equal(model.sol_air_c([1.0, 2.0]), [1.0, 2.0])
    assert "solar_aperture_m2" not in Parameters().to_dict()["zone"]
    assert Parameters(zone=TwoNode(solar_aperture_m2=3.5)).to_dict()["zone"]["solar_aperture_m2"] == 3.5


def test_a_linear_zone_takes_one_or_three_columns_and_refuses_gains_into_other_nodes():
    one = LinearZone(a=((0.9, 0.05), (0.02, 0.97)), b=(0.1, 0.0), e=((0.05,), (0.01,)), c=(1.0, 0.0))
    assert one.discretise().gain_weights == (0.0, 0.0)
    three = LinearZone(a=((0.9, 0.05), (0.02, 0.97)), b=(0.1, 0.0), e=((0.05, 0.001, 0.1), (0.01, 0.0002, 0.02)),
                       c=(1.0, 0.0))
    assert three.discretise().gain_weights == pytest.approx((0.02, 2.0))
    with pytest.raises(ConfigError, match=r"column 2 of E \(solar_w_m2\) is not a multiple of column 1"):
        ZoneModel(a=[[0.9, 0.05], [0.02, 0.97]], b=[0.1, 0.0], e=[[0.05, 0.001, 0.0], [0.01, 0.0, 0.0]],
                  c=[1.0, 0.0], step_h=1.0, efficiency=1.0, max_power_kw=5.0, state_names=("a", "b"))
    with pytest.raises(ConfigError, match=r"E shape \(2, 3\) or \(2, 1\)"):
        ZoneModel(a=[[0.9, 0.0], [0.0, 0.9]], b=[0.1, 0.0], e=[[0.05, 0.0], [0.01, 0.0]], c=[1.0, 0.0], step_h=1.0,
                  efficiency=1.0, max_power_kw=5.0, state_names=("a", "b"))


def test_resampling_keeps_the_gain_weights_physical():
    zone = TwoNode(solar_aperture_m2=5.0)
    direct, resampled = zone.discretise(0.25), zone.discretise(1.0).resample(0.25)
    np.testing.assert_allclose(resampled.gain_weights, direct.gain_weights, rtol=1e-7)
    # A step's steady state: sol-air weights are the heat's steady-state gain, R_ao per kW.
    assert direct.gain_weights[1] == pytest.approx(zone.air_outdoor_resistance_k_per_kw)


@pytest.mark.parametrize("table, message", [
    ({"solar": "cloudy"}, r"gains.solar='cloudy' is not allowed; allowed: none, clear-sky"),
    ({"latitude_deg": 95}, r"gains.latitude_deg=95 is out of range; allowed: >= -90 and <= 90 \[degrees north\]"),
    ({"surface_tilt_deg": 120}, r"gains.surface_tilt_deg=120 is out of range"),
    ({"internal_gain_kw": 500}, r"gains.internal_gain_kw=500 is out of range; allowed: >= 0 and <= 100 \[kW\]"),
    ({"internal_gain_kw": 0.5, "occupancy": [{"start_hour": 0, "end_hour": 8}, {"start_hour": 7, "end_hour": 9}]},
     r"gains.occupancy: hour 7 of a weekday is in 2 windows; allowed: at most one"),
    ({"internal_gain_kw": 0.5, "occupancy": [{"start_hour": 0, "end_hour": 8, "fraction": 1.5}]},
     r"gains.occupancy\[0\].fraction=1.5 is out of range; allowed: >= 0 and <= 1"),
    ({"internal_gain_kw": 0.5, "occupancy": [{"start_hour": 0}]}, r"gains.occupancy\[0\]: missing value end_hour"),
    ({"occupancy": [{"start_hour": 0, "end_hour": 8}]}, r"gains.internal_gain_kw is 0"),
    ({"sun": "yes"}, r"unknown key gains.sun; allowed: solar, latitude_deg"),
    ({"solar_forecast_sd": -0.1}, r"gains.solar_forecast_sd=-0.1 is out of range"),
])
def test_bad_gains_tables_name_the_key_and_what_is_allowed(table, message):
    with pytest.raises(ConfigError, match=message):
        gains_from_dict(table)


def test_sun_or_people_need_a_zone_that_lets_them_in():
    with pytest.raises(ConfigError, match=r"zone.solar_aperture_m2 is 0"):
        Parameters(gains=Gains(solar="clear-sky"))
    linear = LinearZone(a=((0.9,),), b=(0.1,), e=((0.1,),), c=(1.0,))
    with pytest.raises(ConfigError, match=r"a linear zone's E needs three columns"):
        Parameters(zone=linear, gains=Gains(internal_gain_kw=0.5, occupancy=EVENINGS))
    with pytest.raises(ConfigError, match=r"zone.solar_aperture_m2=-1 is out of range; allowed: >= 0 and <= 1000"):
        TwoNode(solar_aperture_m2=-1)


def test_gains_round_trip_through_toml(tmp_path):
    params = Parameters(zone=TwoNode(solar_aperture_m2=3.0),
                        gains=Gains(solar="clear-sky", surface_tilt_deg=90.0, internal_gain_kw=0.6,
                                    occupancy=EVENINGS, solar_forecast_sd=0.3))
    path = tmp_path / "site.toml"
    path.write_text(to_toml(params))
    assert read_parameters(path) == params
    old_file = Parameters().to_dict()
    assert "gains" not in old_file and parameters_from_dict(old_file) == Parameters()


def test_the_occupancy_follows_the_day_type():
    gains = Gains(internal_gain_kw=0.5, occupancy=EVENINGS)
    weekday, saturday = dt.date(2017, 1, 2), dt.date(2017, 1, 7)
    np.testing.assert_allclose(gains.internal_gains_kw(weekday), [0.5] * 7 + [0.0] * 10 + [0.4] * 7)
    np.testing.assert_allclose(gains.internal_gains_kw(saturday), [0.5] * 7 + [0.25] * 10 + [0.4] * 7)


def test_clear_sky_irradiance_follows_the_sun_in_detroit_in_january():
    flat = Gains(solar="clear-sky")
    facade = Gains(solar="clear-sky", surface_tilt_deg=90.0)
    days = [dt.date(2017, 1, 15), dt.date(2017, 6, 21)]
    horizontal, south = clear_sky_irradiance_w_m2(flat, days), clear_sky_irradiance_w_m2(facade, days)
    assert (horizontal[:, :5] == 0).all() and (horizontal[:, 22:] == 0).all()  # night
    assert int(np.argmax(horizontal[0])) == 12  # solar noon at 83 W is about 12:35 EST
    assert 350 < horizontal[0].max() < 600  # the sun 25° high at noon
    assert south[0].max() > 1.4 * horizontal[0].max()  # the winter sun is low: a south facade catches more
    assert horizontal[1].max() > 850 and south[1].max() < horizontal[1].max()  # and in June the reverse
    assert (horizontal[1] > 0).sum() > (horizontal[0] > 0).sum() + 4  # longer days


def test_measured_horizontal_irradiance_is_checked_and_transposed():
    dates = [dt.date(2017, 1, 15)]
    ghi = clear_sky_irradiance_w_m2(Gains(solar="clear-sky"), dates)
    np.testing.assert_array_equal(plane_irradiance_w_m2(Gains(), dates, ghi), ghi)
    south = plane_irradiance_w_m2(Gains(surface_tilt_deg=90.0), dates, ghi)
    clear_south = clear_sky_irradiance_w_m2(Gains(solar="clear-sky", surface_tilt_deg=90.0), dates)
    assert abs(south.sum() - clear_south.sum()) < 0.25 * clear_south.sum()  # Erbs' split is close to clear sky's
    bad = ghi.copy()
    bad[0, 12] = 2000.0
    with pytest.raises(DataError, match=r"sensor.csv: day 2017-01-15 hour 12: global horizontal irradiance 2000 W/m² "
                                        r"is out of range; allowed: 0 to 1400 W/m²"):
        plane_irradiance_w_m2(Gains(), dates, bad, source="sensor.csv")


def _site(aperture=4.0, **gains):
    return Parameters(zone=TwoNode(solar_aperture_m2=aperture),
                      gains=Gains(solar="clear-sky", surface_tilt_deg=90.0, internal_gain_kw=0.5, occupancy=EVENINGS,
                                  **gains))


def test_apply_gains_folds_sun_and_people_into_the_outdoor_temperature():
    days = load_default_test_days()[:9]
    params = _site()
    site = apply_gains(days, params)
    sun = clear_sky_irradiance_w_m2(params.gains, days.dates)
    for measured, seen, irradiance in zip(days, site, sun):
        people = params.gains.internal_gains_kw(measured.date)
        np.testing.assert_allclose(seen.outdoor_temp_c, params.model.sol_air_c(measured.outdoor_temp_c, irradiance,
                                                                               people))
        np.testing.assert_allclose(seen.outdoor_temp_c - measured.outdoor_temp_c,
                                   seen.solar_gain_k + seen.internal_gain_k)
        np.testing.assert_array_equal(seen.price_cents_per_kwh, measured.price_cents_per_kwh)
    assert apply_gains(days, Parameters()) is days
    with pytest.raises(DataError, match="already have sun and internal gains applied"):
        apply_gains(site, params)
    joined = join_days(list(site)[:2])
    np.testing.assert_array_equal(joined.solar_gain_k, np.concatenate([site[0].solar_gain_k, site[1].solar_gain_k]))


def test_apply_site_prices_then_folds():
    days = load_default_test_days()[:3]
    params = _site().replace(tariff=Tariff(energy="flat", flat_cents_per_kwh=25.0))
    site = apply_site(days, params)
    assert (site.price_cents_per_kwh == 25.0).all() and site[0].solar_gain_k is not None
    assert isinstance(site, DaySet) and site.dates == days.dates


def test_the_solar_forecast_error_scales_the_sun_only_and_leaves_the_temperature_draw_alone():
    sun = np.array([0.0] * 8 + [4.0] * 8 + [0.0] * 8)
    outdoor = np.linspace(-5, 5, 24)
    forecast = GaussianForecastError()
    plain = forecast.make(outdoor, np.random.default_rng(3))
    with_sun = make_forecast(forecast, outdoor, np.random.default_rng(3), sun, 0.3)
    error = with_sun - plain
    assert (error[sun == 0] == 0).all() and error[8] != 0
    np.testing.assert_allclose(error[8:16] / sun[8:16], error[8] / sun[8])  # one factor per day
    assert (make_forecast(PerfectForecast(), outdoor, np.random.default_rng(3), sun, 0.3) == outdoor).all()
    draws = np.array([solar_forecast_error_k(forecast, sun, 0.3, np.random.default_rng(i))[8] for i in range(4000)])
    assert abs(draws.mean()) < 0.05 and 0.9 < draws.std() / (4.0 * 0.3) < 1.1  # mean 0, relative spread ~ sd
    assert not solar_forecast_error_k(forecast, sun, 0.0, np.random.default_rng(0)).any()
