import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hvacil.errors import ConfigError
from hvacil.model import LinearZone, SingleZone, TwoNode, ZoneModel
from hvacil.params import PAPER

MODEL = PAPER.model


def test_free_floating_zone_decays_geometrically():
    temps = MODEL.indoor_temp_c(MODEL.simulate([20.0], np.full(10, -5.0), np.zeros(10)))
    # T[k] = Tout + eps**k (T[0] - Tout)
    np.testing.assert_allclose(temps, -5.0 + 0.7 ** np.arange(11) * 25.0, rtol=1e-14)


def test_constant_power_reaches_the_analytic_steady_state():
    temps = MODEL.indoor_temp_c(MODEL.simulate([0.0], np.zeros(200), np.full(200, 2.0)))
    # Steady state of formula_input_temperature: T = Tout + eta*p/A.
    assert temps[-1] == pytest.approx(2.0 * 2.5 / 0.252, rel=1e-12)


def test_one_step_by_hand():
    after = MODEL.step(np.array([10.0]), 0.0, 1.0)
    assert after[0] == pytest.approx(0.7 * 10 + 0.3 * (2.5 / 0.252), rel=1e-14)


def test_simulation_runs_many_days_at_once():
    rng = np.random.default_rng(0)
    outdoor = rng.normal(0, 5, (7, 24))
    power = rng.uniform(0, 15, (7, 24))
    model = TwoNode().discretise(1.0)
    batch = model.simulate(model.uniform_state(outdoor[:, 0]), outdoor, power)
    for d in range(7):
        np.testing.assert_allclose(batch[d], model.simulate(model.uniform_state(outdoor[d, 0]), outdoor[d], power[d]))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match=r"outdoor_temp_c has shape \(24,\) but power_kw has shape \(23,\)"):
        MODEL.simulate([0.0], np.zeros(24), np.zeros(23))


def test_single_zone_on_finer_steps_is_the_same_physics():
    # Four quarter-hour steps under constant inputs equal one hourly step, exactly as the continuous model says.
    quarter = PAPER.zone.discretise(0.25)
    assert quarter.a[0, 0] == pytest.approx(0.7 ** 0.25)
    state = np.array([12.0])
    for _ in range(4):
        state = quarter.step(state, -3.0, 6.0)
    np.testing.assert_allclose(state, MODEL.step(np.array([12.0]), -3.0, 6.0), rtol=1e-12)


def test_two_node_matches_a_fine_numerical_integration():
    zone = TwoNode(air_capacity_kwh_per_k=0.8, mass_capacity_kwh_per_k=12.0, air_mass_resistance_k_per_kw=0.4,
                   air_outdoor_resistance_k_per_kw=5.0, efficiency=2.0, max_power_kw=10.0)
    model = zone.discretise(1.0)
    x = np.array([15.0, 10.0])
    outdoor, power = -4.0, 3.0

    def f(s):  # the 2R2C equations written out here, not taken from hvacil
        ta, tm = s
        return np.array([((tm - ta) / 0.4 + (outdoor - ta) / 5.0 + 2.0 * power) / 0.8, (ta - tm) / (0.4 * 12.0)])

    # Classic RK4 on 20000 sub-steps of the ODE.
    h = 1.0 / 20000
    y = x.copy()
    for _ in range(20000):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(model.step(x, outdoor, power), y, rtol=1e-10)


@pytest.mark.parametrize("mass_kwh_per_k, air_mass_k_per_kw, atol", [
    (1e-6, 1e-2, 1e-3),   # a mass node that stores almost nothing and follows the air at once
    (10.0, 1e12, 1e-8),   # a mass node that is practically cut off from the air
])
def test_two_node_with_a_negligible_mass_node_reduces_to_the_single_zone(mass_kwh_per_k, air_mass_k_per_kw, atol):
    # Then Ca dTa/dt = (Tout - Ta)/Rao + q: the paper's zone with A = 1/Rao and time constant
    # Ca*Rao = -1/ln(eps) hours.
    conductance = PAPER.zone.conductance_kw_per_k
    tau = PAPER.zone.time_constant_h
    zone = TwoNode(air_capacity_kwh_per_k=tau * conductance, mass_capacity_kwh_per_k=mass_kwh_per_k,
                   air_mass_resistance_k_per_kw=air_mass_k_per_kw, air_outdoor_resistance_k_per_kw=1.0 / conductance,
                   efficiency=PAPER.zone.efficiency, max_power_kw=PAPER.zone.max_power_kw)
    two = zone.discretise(1.0)
    rng = np.random.default_rng(3)
    outdoor, power = rng.normal(-3, 6, (5, 24)), rng.uniform(0, 15, (5, 24))
    start = outdoor[:, 0]
    single = MODEL.indoor_temp_c(MODEL.simulate(MODEL.uniform_state(start), outdoor, power))
    double = two.indoor_temp_c(two.simulate(two.uniform_state(start), outdoor, power))
    np.testing.assert_allclose(double, single, atol=atol)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([0.5, 0.25, 1 / 6]), st.floats(0.5, 3.0), st.floats(2.0, 40.0), st.floats(0.3, 2.0),
       st.floats(1.0, 10.0))
def test_resampling_equals_discretising_the_physical_model(step_h, ca, cm, ram, rao):
    zone = TwoNode(air_capacity_kwh_per_k=ca, mass_capacity_kwh_per_k=cm, air_mass_resistance_k_per_kw=ram,
                   air_outdoor_resistance_k_per_kw=rao)
    direct, resampled = zone.discretise(step_h), zone.discretise(1.0).resample(step_h)
    for name in ("a", "b", "e"):
        np.testing.assert_allclose(getattr(resampled, name), getattr(direct, name), rtol=1e-7, atol=1e-10)


@settings(max_examples=60, deadline=None)
@given(st.floats(-30, 30), st.floats(5, 30), st.floats(-10, 40), st.floats(-30, 25))
def test_power_to_reach_hits_its_target(outdoor, air, mass, target):
    model = TwoNode().discretise(0.5)
    state = np.array([air, mass])
    power = model.power_to_reach(target, state, outdoor)
    assert model.indoor_temp_c(model.step(state, outdoor, power)) == pytest.approx(target, abs=1e-9)


def test_a_users_linear_model_is_checked():
    ok = LinearZone(a=[[0.8, 0.1], [0.05, 0.9]], b=[0.3, 0.0], e=[[0.1], [0.05]], c=[1.0, 0.0])
    assert ok.discretise().n_states == 2
    with pytest.raises(ConfigError, match=r"spectral radius 1.05"):
        LinearZone(a=[[1.05]], b=[0.3], e=[[0.1]], c=[1.0])
    with pytest.raises(ConfigError, match=r"B and C need 2 entries"):
        LinearZone(a=[[0.8, 0.1], [0.05, 0.9]], b=[0.3], e=[[0.1], [0.05]], c=[1.0, 0.0])
    with pytest.raises(ConfigError, match=r"C·B = 0; allowed: > 0"):
        LinearZone(a=[[0.8, 0.1], [0.05, 0.9]], b=[0.0, 0.3], e=[[0.1], [0.05]], c=[1.0, 0.0])
    with pytest.raises(ConfigError, match=r"zone.a=.* must be a matrix"):
        LinearZone(a=[0.8], b=[0.3], e=[[0.1]], c=[1.0])
    with pytest.raises(ConfigError, match=r"zone.b='x' must be a number"):
        LinearZone(a=[[0.8]], b=["x"], e=[[0.1]], c=[1.0])


def test_steps_that_do_not_divide_an_hour_are_refused():
    for bad in (0.0, 0.3, 2.0, -1.0, math.nan):
        with pytest.raises(ConfigError, match=r"step_h=.* (is out of range; allowed: a step that divides an hour"
                                              r"|must be a finite number)"):
            SingleZone().discretise(bad)


def test_model_matrices_are_read_only():
    with pytest.raises(ValueError):
        MODEL.a[0, 0] = 0.5
    assert isinstance(MODEL, ZoneModel)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-30, 40), min_size=3, max_size=3), st.floats(-30, 30), st.floats(0, 15))
def test_one_state_fast_paths_equal_the_vectorised_model(state, outdoor, power):
    zone = LinearZone(a=[[0.6, 0.25, 0.05], [0.1, 0.85, 0.02], [0.02, 0.03, 0.9]], b=[0.45, 0.05, 0.0],
                      e=[[0.1], [0.03], [0.05]], c=[0.8, 0.2, 0.0])
    for model in (zone.discretise(), MODEL, TwoNode().discretise(0.25)):
        x = np.array(state[:model.n_states])
        np.testing.assert_allclose(model.step_one(x, outdoor, power), model.step(x, outdoor, power), rtol=1e-12,
                                   atol=1e-12)
        assert model.indoor_one(x) == pytest.approx(float(model.indoor_temp_c(x)), rel=1e-12, abs=1e-12)
        assert model.power_to_reach_one(20.0, x, outdoor) == pytest.approx(
            float(model.power_to_reach(20.0, x, outdoor)), rel=1e-10, abs=1e-10)
