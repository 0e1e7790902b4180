import numpy as np
import pytest

from hvacil.errors import ConfigError
from hvacil.forecasts import (AR1_LEVELS, BOPTEST_LEVELS, AR1ForecastError, BoptestForecastError, PerfectForecast,
                              forecast_model)


@pytest.mark.parametrize("level", ["low", "medium", "high"])
def test_ar1_errors_match_their_lead_time_moments(level):
    model = AR1_LEVELS[level]
    rng = np.random.default_rng(11)
    errors = np.stack([model.make(np.zeros(24), rng) for _ in range(4000)])
    mean, sd = model.lead_time_moments(24)
    np.testing.assert_allclose(errors.mean(axis=0), mean, atol=4 * sd.max() / np.sqrt(4000))
    np.testing.assert_allclose(errors.std(axis=0), sd, rtol=0.06)


@pytest.mark.parametrize("level", ["low", "medium", "high"])
def test_ar1_long_run_mean_and_spread(level):
    model = AR1_LEVELS[level]
    errors = model.make(np.zeros(400_000), np.random.default_rng(3))[1000:]
    assert errors.mean() == pytest.approx(model.mu / (1 - model.f), abs=0.05)
    assert errors.std() == pytest.approx(model.k / np.sqrt(1 - model.f ** 2), rel=0.03)


def test_ar1_lead_time_moments_by_hand():
    model = AR1ForecastError(f0=1.0, k0=2.0, f=0.5, k=1.0, mu=0.1)
    mean, sd = model.lead_time_moments(3)
    np.testing.assert_allclose(mean, [1.0, 0.6, 0.4])
    np.testing.assert_allclose(sd ** 2, [4.0, 2.0, 1.5])


def test_forecast_models_by_name_and_errors():
    assert isinstance(forecast_model("perfect"), PerfectForecast)
    assert forecast_model("ar1-daily-high") is AR1_LEVELS["high"]
    assert forecast_model("boptest-high") is BOPTEST_LEVELS["high"]
    with pytest.raises(ConfigError, match=r"'ar1-high' was renamed in hvacil 0.3: 'ar1-daily-high' is the same"):
        forecast_model("ar1-high")
    np.testing.assert_array_equal(PerfectForecast().make(np.arange(3.0), None), np.arange(3.0))
    with pytest.raises(ConfigError, match=r"unknown forecast model 'psychic'; allowed: perfect, gaussian"):
        forecast_model("psychic")
    with pytest.raises(ConfigError, match=r"AR\(1\) forecast error f=1.0 is out of range"):
        AR1ForecastError(f0=0, k0=1, f=1.0, k=1)
    with pytest.raises(ConfigError, match=r"BOPTEST forecast error spreads k0=-1"):
        BoptestForecastError(f0=0, k0=-1, f=0.5, k=1)


@pytest.mark.parametrize("level", ["low", "medium", "high"])
def test_boptest_convention_sign_and_moments(level):
    """BOPTEST's forecast is real - e: at lead 0 its mean error is -F0 (+0.58 K at 'high'), not +F0."""
    model = BOPTEST_LEVELS[level]
    rng = np.random.default_rng(12)
    errors = np.stack([model.make(np.zeros(24), rng) for _ in range(4000)])
    mean, sd = model.lead_time_moments(24)
    assert mean[0] == pytest.approx(-model.f0)
    np.testing.assert_allclose(errors.mean(axis=0), mean, atol=4 * sd.max() / np.sqrt(4000))
    np.testing.assert_allclose(errors.std(axis=0), sd, rtol=0.06)
    daily = AR1_LEVELS[level].lead_time_moments(24)[0]
    np.testing.assert_allclose(mean, -daily)


def test_boptest_forecasts_are_issued_anew_every_hour():
    model = BOPTEST_LEVELS["high"]
    real = np.linspace(-5.0, 5.0, 48)
    issued = model.issue(real, 24, np.random.default_rng(0))
    assert issued.shape == (24, 48)
    for h in range(24):
        assert np.isnan(issued[h, :h]).all() and np.isfinite(issued[h, h:]).all()
    # Each hour's forecast of the same later hour is a fresh draw: they differ.
    assert len({round(issued[h, 30], 9) for h in range(24)}) == 24
    # Lead-0 errors of the 24 issues: their mean is about +0.58 K (real - e with e[0] ~ N(-0.58, 1.5)).
    many = np.stack([model.issue(np.zeros(24), 24, np.random.default_rng(s)) for s in range(300)])
    lead0 = np.stack([many[:, h, h] for h in range(24)])
    assert lead0.mean() == pytest.approx(0.58, abs=4 * 1.5 / np.sqrt(lead0.size))


def test_mpc_sees_the_forecast_issued_at_the_current_hour():
    from hvacil.control.base import DayContext
    from hvacil.control.planning import forecast_at_step

    issued = np.full((24, 48), np.nan)
    for h in range(24):
        issued[h, h:] = 100.0 * h + np.arange(h, 48)
    context = DayContext(date=None, price_cents_per_kwh=np.zeros(96), initial_indoor_temp_c=20.0,
                         outdoor_forecast_c=np.repeat(issued[0, :24], 4), step_h=0.25, outdoor_forecast_issued_c=issued,
                         next_outdoor_forecast_c=np.repeat(issued[0, 24:], 4))
    today, tomorrow = forecast_at_step(context, 30)  # 07:30: the forecast issued at 07:00
    assert today.size == 96 - 30
    np.testing.assert_array_equal(today[:2], [707.0, 707.0])  # the rest of hour 7
    np.testing.assert_array_equal(today[2:6], [708.0] * 4)
    np.testing.assert_array_equal(tomorrow[:4], [724.0] * 4)
    daily = DayContext(date=None, price_cents_per_kwh=np.zeros(24), initial_indoor_temp_c=20.0,
                       outdoor_forecast_c=np.arange(24.0))
    np.testing.assert_array_equal(forecast_at_step(daily, 5)[0], np.arange(5.0, 24.0))
