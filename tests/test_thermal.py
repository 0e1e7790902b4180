import numpy as np
import pytest

from hvacil.params import PAPER, ComfortBand
from hvacil.thermal import (compute_discomfort_k, compute_free_floating_temp, simulate_indoor_temp,
                            step_indoor_temp)


def test_free_floating_zone_decays_geometrically():
    zone = PAPER.zone
    temps = simulate_indoor_temp(20.0, np.full(10, -5.0), np.zeros(10), zone)
    np.testing.assert_allclose(temps, compute_free_floating_temp(20.0, -5.0, 10, zone), rtol=1e-14)
    np.testing.assert_allclose(temps[3], -5.0 + 0.7 ** 3 * 25.0)


def test_constant_power_reaches_the_analytic_steady_state():
    zone = PAPER.zone
    temps = simulate_indoor_temp(0.0, np.full(200, 0.0), np.full(200, 2.0), zone)
    # Steady state of formula_input_temperature: T = Tout + eta*p/A.
    assert temps[-1] == pytest.approx(2.0 * 2.5 / 0.252, rel=1e-12)


def test_one_step_by_hand():
    assert step_indoor_temp(10.0, 0.0, 1.0, PAPER.zone) == pytest.approx(0.7 * 10 + 0.3 * (2.5 / 0.252))


def test_simulation_runs_many_days_at_once():
    rng = np.random.default_rng(0)
    outdoor = rng.normal(0, 5, (7, 24))
    power = rng.uniform(0, 15, (7, 24))
    batch = simulate_indoor_temp(outdoor[:, 0], outdoor, power, PAPER.zone)
    for d in range(7):
        np.testing.assert_allclose(batch[d], simulate_indoor_temp(outdoor[d, 0], outdoor[d], power[d], PAPER.zone))


def test_discomfort_is_distance_outside_the_band():
    band = ComfortBand(lower_c=19.0, upper_c=24.0)
    np.testing.assert_allclose(compute_discomfort_k([17.5, 19.0, 21.0, 24.0, 25.25], band), [1.5, 0, 0, 0, 1.25])


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match=r"outdoor_temp_c has shape \(24,\) but power_kw has shape \(23,\)"):
        simulate_indoor_temp(0.0, np.zeros(24), np.zeros(23), PAPER.zone)
