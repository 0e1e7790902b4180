import numpy as np
import pytest

from hvacil.errors import ConfigError
from hvacil.policy.features import build_features, feature_names, feature_set_of


def test_paper_features_are_the_four_inputs():
    prices = np.arange(24.0)[None, :]
    x = build_features("paper", [5], [1.5], [19.0], prices)
    np.testing.assert_array_equal(x, [[1.5, 19.0, 5.0, 5.0]])


def test_later_prices_repeat_the_last_price_past_midnight():
    prices = np.arange(24.0)[None, :]
    x = build_features("prices", [20], [0.0], [19.0], prices)
    assert x.shape == (1, 4 + 23)
    np.testing.assert_array_equal(x[0, 4:7], [21.0, 22.0, 23.0])
    np.testing.assert_array_equal(x[0, 7:], 23.0)


def test_forecast_features_need_a_forecast():
    prices = np.ones((1, 24))
    forecast = np.linspace(-5, 5, 24)[None, :]
    x = build_features("prices+forecast", [0], [0.0], [19.0], prices, forecast)
    np.testing.assert_allclose(x[0, -23:], forecast[0, 1:])
    with pytest.raises(ConfigError, match=r"feature set 'prices\+forecast' needs a forecast"):
        build_features("prices+forecast", [0], [0.0], [19.0], prices)


def test_feature_set_names_round_trip():
    for name in ("paper", "prices", "prices+forecast"):
        assert feature_set_of(feature_names(name)) == name
    with pytest.raises(ConfigError, match=r"unknown feature set 'weather'"):
        feature_names("weather")


def test_later_prices_are_hours_ahead_on_sub_hourly_steps():
    hourly = np.arange(24, dtype=float)
    per_step = np.repeat(hourly, 2)[None, :]  # half-hour steps
    x = build_features("prices", [5], [0.0], [20.0], per_step, step_h=0.5)  # 02:30
    names = feature_names("prices")
    assert x[0, names.index("hour")] == 2.5
    assert x[0, names.index("price_cents_per_kwh")] == 2.0
    assert x[0, names.index("price_ahead_1h_cents_per_kwh")] == 3.0
    assert x[0, names.index("price_ahead_21h_cents_per_kwh")] == 23.0
    assert x[0, names.index("price_ahead_22h_cents_per_kwh")] == 23.0  # past the day: the last price repeated


def test_hours_in_state_counts_steps_as_hours_up_to_the_cap():
    from hvacil.policy.features import HOURS_IN_STATE_CAP, hours_in_state

    np.testing.assert_allclose(hours_in_state([0, 2, 6, 10_000], 0.25), [0.0, 0.5, 1.5, HOURS_IN_STATE_CAP])
    np.testing.assert_allclose(hours_in_state([3], 1.0), [3.0])


def test_an_unknown_list_of_inputs_names_them_and_the_feature_sets():
    with pytest.raises(ConfigError, match=r"^features \('hour', 'mystery'\) are not one of the feature sets paper, "):
        feature_set_of(["hour", "mystery"])


def test_every_missing_input_of_the_builders_is_named_to_the_end_of_its_message():
    from hvacil.equipment import OnOffHeatPump
    from hvacil.params import PAPER, Horizon
    from hvacil.policy.features import FEATURE_SETS, InputRows, day_rows

    one = dict(step=[0], outdoor_temp_c=[0.0], indoor_temp_c=[19.0], day_price_cents_per_kwh=np.ones((1, 24)))
    cases = [("physics", {}, r"^feature set 'physics' needs the power that reaches Tmin next step \(need_power_kw\)$"),
             ("physics+schedule", {"need_power_kw": [0.0]},
              r"^feature set 'physics\+schedule' needs the comfort schedule's inputs \(schedule\)$"),
             ("on-off", {}, r"^feature set 'on-off' needs the mass temperature, the unit's on/off state, the greedy "
                            r"power and Pmax$")]
    for feature_set, extra, message in cases:
        with pytest.raises(ConfigError, match=message):
            build_features(feature_set, **one, **extra)
    with pytest.raises(ConfigError, match=r"^unknown feature set 'mystery'; allowed: paper, prices, prices\+forecast, "
                                          r"on-off, physics, physics\+prices, physics\+schedule$"):
        feature_names("mystery")
    with pytest.raises(ConfigError, match=r"^feature set 'prices\+forecast' needs a forecast$"):
        day_rows("prices+forecast", np.ones((1, 24)))
    for feature_set in ("physics", "on-off"):
        with pytest.raises(ConfigError, match=rf"^feature set '{feature_set}' needs the parameters of its zone model$"):
            InputRows(feature_set)
    params = PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=1.0, min_off_h=1.0),
                           horizon=Horizon(step_h=0.25))
    rows = InputRows("on-off", params)
    rows.begin_day(np.ones(96), 0.25)
    with pytest.raises(ConfigError, match=r"^feature set 'on-off' needs an on/off unit's state; the observation has "
                                          r"none$"):
        rows.fill(0, 0.0, 19.0, np.array([19.0]))
    x = rows.fill(5, 0.0, 19.0, np.array([19.0]), on=True, steps_in_state=6)  # six quarter hours on: 1.5 h
    assert x[FEATURE_SETS["on-off"].index("hours_in_state")] == 1.5
