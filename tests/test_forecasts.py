import numpy as np
import pytest

from hvacil.errors import ConfigError
from hvacil.forecasts import AR1_LEVELS, AR1ForecastError, PerfectForecast, forecast_model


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
    assert forecast_model("ar1-high") is AR1_LEVELS["high"]
    np.testing.assert_array_equal(PerfectForecast().make(np.arange(3.0), None), np.arange(3.0))
    with pytest.raises(ConfigError, match=r"unknown forecast model 'psychic'; allowed: perfect, gaussian"):
        forecast_model("psychic")
    with pytest.raises(ConfigError, match=r"AR\(1\) forecast error f=1.0 is out of range"):
        AR1ForecastError(f0=0, k0=1, f=1.0, k=1)
