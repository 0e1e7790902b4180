"""State estimation: the sensor, the Kalman filter (against the scalar Riccati equation's closed form), and the
closed loop that shows controllers the estimate while the plant and the metrics keep the zone's own state."""

import math

import numpy as np
import pytest

from hvacil.errors import ConfigError
from hvacil.estimation import KalmanFilter, Measurement, Sensor, measurement_from_dict, steady_state_gain
from hvacil.experiments.scenario import packaged_scenarios
from hvacil.params import PAPER, parameters_from_dict, read_parameters, to_toml

NOISY = Measurement(state="estimated", sensor_noise_k=0.2)


def test_the_steady_gain_of_one_node_is_the_scalar_riccati_solution():
    model = PAPER.model  # x+ = 0.7 x + ...: A = 0.7, C = 1
    q, r = 0.05 ** 2, 0.2 ** 2
    gain, prior = steady_state_gain(model, np.array([[q]]), r)
    # P = a² P - a² P² / (P + R) + Q  <=>  P² + (R - a² R - Q) P - Q R = 0, the positive root
    a = 0.7
    b = r - a * a * r - q
    p = (-b + math.sqrt(b * b + 4 * q * r)) / 2
    assert prior[0, 0] == pytest.approx(p, rel=1e-10) and gain[0] == pytest.approx(p / (p + r), rel=1e-10)


def test_the_two_node_gain_solves_the_riccati_equation_and_the_time_varying_filter_reaches_it():
    model = packaged_scenarios()["two-node"].params.model
    kalman = KalmanFilter(model, Measurement(state="estimated", sensor_noise_k=0.2, filter="steady"))
    np.testing.assert_array_equal(kalman.q, np.eye(2) * 0.05 ** 2)  # Q = process_noise_k² I, R = the sensor's
    assert kalman.r == pytest.approx(0.04)
    np.testing.assert_array_equal(kalman.start(18.5), [18.5, 18.5])
    np.testing.assert_array_equal(kalman.covariance, np.eye(2) * 4.0)  # START_STD_K = 2 K per node
    a, c, q, r = model.a, model.c[None, :], kalman.q, kalman.r
    p = kalman.prior
    residual = a @ p @ a.T - a @ p @ c.T @ np.linalg.inv(c @ p @ c.T + r) @ c @ p @ a.T + q - p
    assert np.abs(residual).max() < 1e-12 and np.all(np.linalg.eigvalsh(p) > 0)
    varying = KalmanFilter(model, Measurement(state="estimated", sensor_noise_k=0.2, filter="time-varying"))
    varying.start(20.0)
    for _ in range(500):
        varying.predict(0.0, 1.0)
        before = varying.covariance.copy()
        varying.correct(20.0)
    gain = (before @ model.c) / float(model.c @ before @ model.c + varying.r)
    np.testing.assert_allclose(gain, kalman.gain, rtol=1e-6)


def _track(measurement, steps=72, seed=1):
    """Errors of the estimate (steps, 2) on a two-node house whose mass starts 3 K below its air."""
    model = packaged_scenarios()["two-node"].params.model
    truth = np.array([20.0, 17.0])
    kalman = KalmanFilter(model, measurement)
    sensor = Sensor(measurement, np.random.default_rng(seed))
    start = kalman.start(sensor.read(model.indoor_one(truth))) - truth
    errors = []
    for k in range(steps):
        outdoor, heat = -5.0 + 3 * math.sin(k / 4), 4.0 + 2 * math.cos(k / 3)
        truth = model.step_one(truth, outdoor, heat)
        kalman.predict(outdoor, heat)
        kalman.correct(sensor.read(model.indoor_one(truth)))
        errors.append(kalman.estimate - truth)
    return start, np.array(errors)


def test_the_filter_finds_the_mass_temperature_it_never_measures():
    start, errors = _track(NOISY)  # the default: time-varying
    assert start[1] == pytest.approx(3.0, abs=0.6)  # every node at the first reading: the mass 3 K off
    late = np.abs(errors[-24:])
    assert late[:, 1].max() < 0.3 and np.sqrt((late[:, 0] ** 2).mean()) < 0.2  # the air better than one reading
    _, steady = _track(Measurement(state="estimated", sensor_noise_k=0.2, filter="steady"))
    # from a start it knows to be uncertain, the time-varying gain finds the mass sooner than the steady one
    assert np.abs(errors[:6, 1]).mean() < 0.5 * np.abs(steady[:6, 1]).mean()


def test_the_sensor_adds_noise_bias_and_rounding():
    rng = np.random.default_rng(0)
    assert Sensor(Measurement(bias_k=0.5), rng).read(20.0) == 20.5  # no noise: the biased truth exactly
    assert Sensor(Measurement(quantum_k=0.1), rng).read(20.04) == pytest.approx(20.0, abs=1e-12)
    assert Sensor(Measurement(quantum_k=0.5), rng).read(20.3) == pytest.approx(20.5, abs=1e-12)
    readings = np.array([Sensor(Measurement(sensor_noise_k=0.3, bias_k=0.5), rng).read(20.0) for _ in range(4000)])
    assert readings.mean() == pytest.approx(20.5, abs=0.02) and readings.std() == pytest.approx(0.3, rel=0.05)
    rounded = [Sensor(Measurement(quantum_k=0.1), rng).read(20.0 + u) for u in rng.uniform(0, 1, 50)]
    assert all(abs(v * 10 - round(v * 10)) < 1e-9 for v in rounded)
    assert Measurement(sensor_noise_k=0.2, quantum_k=0.1).sensor_variance == pytest.approx(0.04 + 0.01 / 12)


def test_measurement_round_trips_through_toml_and_refuses_what_cannot_work(tmp_path):
    path = tmp_path / "site.toml"
    params = packaged_scenarios()["two-node"].params.replace(measurement=NOISY)
    path.write_text(to_toml(params))
    assert read_parameters(path) == params and "[measurement]" in path.read_text()
    assert "[measurement]" not in to_toml(PAPER)
    assert params.same_building(PAPER.replace(zone=params.zone, horizon=params.horizon))
    for table, message in (({"state": "guessed"}, r"measurement.state='guessed' is not allowed; allowed: true, "
                                                  r"estimated"),
                           ({"state": "estimated"}, r"needs a sensor_noise_k or quantum_k > 0"),
                           ({"state": "estimated", "sensor_noise_k": 0.2, "process_noise_k": 0.0},
                            r"needs process_noise_k > 0"),
                           ({"sensor_noise_k": -0.1}, r"measurement.sensor_noise_k=-0.1 is out of range"),
                           ({"filter": "particle"}, r"measurement.filter='particle' is not allowed"),
                           ({"noise": 0.1}, r"unknown key measurement.noise")):
        with pytest.raises(ConfigError, match=message):
            measurement_from_dict(table)
        with pytest.raises(ConfigError, match=r"^site.toml: "):
            parameters_from_dict({**PAPER.to_dict(), "measurement": table}, where="site.toml")
    with pytest.raises(ConfigError, match=r"^unknown key measurement.noise; allowed: state, sensor_noise_k, quantum_k, "
                                          r"bias_k, process_noise_k, filter$"):
        measurement_from_dict({"noise": 0.1})
    with pytest.raises(ConfigError, match=r"^\[measurement\] must be a table, got 3$"):
        measurement_from_dict(3)
    for key, bad, high in (("sensor_noise_k", 10.5, 10), ("quantum_k", 5.5, 5), ("bias_k", 10.5, 10),
                           ("process_noise_k", 10.5, 10)):
        with pytest.raises(ConfigError, match=rf"^measurement\.{key}={bad} is out of range; allowed: >= -?\d+ and "
                                              rf"<= {high} \[K\]$"):
            Measurement(**{key: bad})
    with pytest.raises(ConfigError, match=r"^measurement\.bias_k=-10\.5 is out of range; allowed: >= -10 and <= 10"):
        Measurement(bias_k=-10.5)
    assert Measurement(sensor_noise_k=10.0, quantum_k=5.0, bias_k=-10.0, process_noise_k=10.0).bias_k == -10.0
    with pytest.raises(ConfigError, match=r"^measurement\.filter='particle' is not allowed; allowed: steady, "
                                          r"time-varying$"):
        Measurement(filter="particle")
    with pytest.raises(ConfigError, match=r'^measurement\.state = "estimated" needs a sensor_noise_k or quantum_k > 0 '
                                          r'\(a filter weighs the measurement by its noise\)$'):
        Measurement(state="estimated")
    with pytest.raises(ConfigError, match=r'^measurement\.state = "estimated" needs process_noise_k > 0 \(a model '
                                          r'without error would never let the measurement correct it\)$'):
        Measurement(state="estimated", sensor_noise_k=0.1, process_noise_k=0.0)


def test_controllers_see_the_estimate_and_the_metrics_the_zone(test_days):
    from hvacil.evaluation.simulation import simulate_controller

    params = packaged_scenarios()["two-node"].params
    seen = []

    class Recorder:
        name, forecast = "recorder", None

        def reset(self, context):
            pass

        def decide(self, observation):
            assert not observation.state.flags.writeable  # what a controller sees is not its to change
            seen.append((observation.indoor_temp_c, observation.state.copy()))
            return 3.0

    days = test_days[:3]
    truth = simulate_controller(Recorder(), days, params)
    assert truth.estimated_state is None and truth.estimation_rmse_k() is None
    seen.clear()
    noisy = simulate_controller(Recorder(), days, params.replace(measurement=NOISY), seed=4)
    # the same plant under the same commands; the controller saw the estimate, step by step
    np.testing.assert_allclose(noisy.state, truth.state)
    shown = np.array([s for _, s in seen]).reshape(3, 24, 2)
    np.testing.assert_allclose(shown, noisy.estimated_state[:, :-1])
    np.testing.assert_allclose([t for t, _ in seen], shown.reshape(-1, 2) @ params.model.c)
    assert not np.allclose(noisy.estimated_state, noisy.state)
    rmse = noisy.estimation_rmse_k()
    assert set(rmse) == {"indoor_temp_c", "mass_temp_c"} and 0.0 < rmse["indoor_temp_c"] < 0.2
    from hvacil.evaluation.metrics import compute_metrics

    assert compute_metrics(noisy, truth, params).estimation_rmse_k == rmse  # the metrics carry it
    assert compute_metrics(truth, truth, params).estimation_rmse_k is None
    assert np.std(noisy.measured_temp_c - noisy.indoor_temp_c) == pytest.approx(0.2, rel=0.2)
    again = simulate_controller(Recorder(), days, params.replace(measurement=NOISY), seed=4)
    np.testing.assert_array_equal(again.estimated_state, noisy.estimated_state)  # seeded per day
    frame = noisy.to_pandas()
    assert {"measured_temp_c", "estimated_indoor_temp_c", "estimated_mass_temp_c"} <= set(frame.columns)


def _air_only():
    return packaged_scenarios()["two-node, air temperature only"].params


def test_the_deployed_tracker_follows_consecutive_calls_and_restarts_after_a_gap():
    from hvacil.estimation import StateTracker

    params = _air_only()
    model, measurement = params.model, params.measurement
    tracker = StateTracker(model, measurement, steps_per_day=24)
    manual = KalmanFilter(model, measurement)
    estimate, restarted = tracker.observe("2017-01-15", 22, 19.4)
    np.testing.assert_allclose(estimate, manual.start(19.4)) and restarted
    assert restarted
    tracker.decided(-3.0, 2.5)
    again, restarted = tracker.observe("2017-01-15", 22, 19.6)  # a retry of the same step: no new information
    assert not restarted and np.array_equal(again, estimate)
    tracker.decided(-3.0, 2.0)
    following, restarted = tracker.observe("2017-01-15", 23, 19.2)
    manual.predict(-3.0, 2.0)
    np.testing.assert_allclose(following, manual.correct(19.2))
    assert not restarted
    tracker.decided(-4.0, 3.0)
    next_day, restarted = tracker.observe("2017-01-16", 0, 19.1)  # midnight: the next day's first step follows
    manual.predict(-4.0, 3.0)
    np.testing.assert_allclose(next_day, manual.correct(19.1))
    assert not restarted
    tracker.decided(-4.0, 2.5)
    saved = tracker.to_dict()
    assert saved["last"] == ["2017-01-16", 0] and saved["pending"] == [-4.0, 2.5]
    assert saved["estimate"] == tracker.kalman.estimate.tolist()
    resumed = StateTracker(model, measurement, steps_per_day=24)
    resumed.load(saved, "state.json")
    assert resumed.to_dict() == saved
    a, _ = tracker.observe("2017-01-16", 1, 19.3)  # the resumed one continues exactly as the original
    b, restarted = resumed.observe("2017-01-16", 1, 19.3)
    assert not restarted and np.array_equal(a, b)
    tracker.decided(-4.0, 3.0)
    _, restarted = tracker.observe("2017-01-16", 5, 19.0)  # a gap: start again from the reading
    assert restarted and np.allclose(tracker.kalman.estimate, 19.0)
    _, restarted = tracker.observe("2017-01-16", 6, 19.0)  # the next step, but nothing decided for the last one
    assert restarted
    tracker.decided(-4.0, 3.0)
    _, restarted = tracker.observe("2017-01-18", 0, 19.0)  # step 0 two days later
    assert restarted
    tracker.decided(-4.0, 3.0)
    _, restarted = tracker.observe("2017-01-18", 0, 19.1)  # the same step again
    assert not restarted
    tracker.decided(-4.0, 3.0)
    tracker.observe("2017-01-18", 5, 19.0)
    tracker.decided(-4.0, 3.0)
    assert tracker.observe("2017-01-19", 0, 19.0)[1]  # the next day's first step, but not after the last step
    undated = StateTracker(model, measurement, steps_per_day=24)
    undated.observe(None, 23, 19.0)
    undated.decided(-4.0, 3.0)
    assert not undated.observe(None, 0, 19.0)[1]  # without dates, step 0 after the last step follows
    undated.decided(-4.0, 3.0)
    assert undated.observe("2017-01-19", 1, 19.0)[1]  # a dated call after an undated one does not
    undated.observe(None, 23, 19.0)
    undated.decided(-4.0, 3.0)
    assert undated.observe("2017-01-20", 0, 19.0)[1]  # nor at midnight
    for bad in ({**saved, "estimate": [1.0]}, {**saved, "covariance": [[1.0, np.nan], [0.0, 1.0]]},
                {**saved, "last": ["2017-01-16", 24]}, {**saved, "last": [3, 4]}, {**saved, "last": ["d", True]},
                {**saved, "pending": ["x", 1.0]}, {**saved, "pending": [1.0, 2.0, 3.0]}):
        with pytest.raises(ConfigError, match=r"^state.json: the estimator's state must hold estimate \(2 numbers\), "
                                              r"covariance \(2x2\), last \(\[day, step\] or null\) and pending "
                                              r"\(\[outdoor, input\] or null\)$"):
            resumed.load(bad, "state.json")
    with pytest.raises(ConfigError, match=r"^state.json: the estimator's state is int; allowed: an object$"):
        resumed.load(3, "state.json")
    resumed.load({**saved, "last": [None, 3], "pending": None}, "state.json")
    assert resumed.last == (None, 3) and resumed.pending is None and resumed.to_dict()["pending"] is None
    resumed.load({**saved, "last": None}, "state.json")
    assert resumed.to_dict()["last"] is None


def test_the_runtime_decides_from_its_estimate_of_the_air_temperature_only(test_days, air_only_policy):
    from hvacil.runtime import Runtime

    params = _air_only()
    runtime = Runtime(air_only_policy.to_network(), params)
    manual = KalmanFilter(params.model, params.measurement)
    prices = test_days[0].price_cents_per_kwh
    readings = [19.5, 19.3, 19.1, 19.2]
    for k, reading in enumerate(readings):
        decision = runtime.decide(step=k, outdoor_temp_c=-5.0, indoor_temp_c=reading, prices_cents_per_kwh=prices,
                                  day="2017-01-15")
        expected = manual.start(reading) if k == 0 else manual.correct(reading)
        np.testing.assert_allclose(decision.estimated_state, expected)
        assert decision.estimate_restarted == (k == 0)
        assert decision.to_dict()["estimated_state"] == list(decision.estimated_state)
        assert decision.to_dict()["estimate_restarted"] == (k == 0)
        manual.predict(-5.0, decision.power_kw)  # the ideal heater: the zone model's input is the power
    given = runtime.decide(step=4, outdoor_temp_c=-5.0, indoor_temp_c=19.2, prices_cents_per_kwh=prices,
                           state=[19.2, 18.0], day="2017-01-15")
    assert given.estimated_state is None and given.estimate_restarted is False
    assert "estimated_state" not in given.to_dict() and "estimate_restarted" not in given.to_dict()
    runtime.decide(step=23, outdoor_temp_c=-5.0, indoor_temp_c=19.0, prices_cents_per_kwh=prices, day="2017-01-15")
    later = runtime.decide(step=0, outdoor_temp_c=-5.0, indoor_temp_c=19.0, prices_cents_per_kwh=prices,
                           day="2017-01-17")
    assert later.estimate_restarted  # the day it is told: two days on, the estimate starts again


def test_a_fit_gives_the_filter_what_its_one_step_error_leaves_beside_the_sensor():
    from hvacil.estimation import MIN_FITTED_PROCESS_NOISE_K, measurement_from_fit

    zone = packaged_scenarios()["two-node"].params.zone
    log_model = zone.discretise(0.25)  # a 15-minute log
    a = float(log_model.c @ log_model.a @ log_model.c)
    rmse = math.sqrt(0.1 ** 2 * (1 + a * a) + 0.02 ** 2)  # a sensor of 0.1 K, a model error of 0.02 K per log step
    fitted = measurement_from_fit(log_model, rmse, 0.1, step_h=1.0)
    assert fitted.estimated and fitted.sensor_noise_k == 0.1
    assert fitted.process_noise_k == pytest.approx(0.02 * 2.0, abs=1e-6)  # four log steps per hour: sqrt(4)
    assert measurement_from_fit(log_model, rmse, 0.1, step_h=0.25).process_noise_k == pytest.approx(0.02, abs=1e-6)
    exact = measurement_from_fit(log_model, 0.1 * math.sqrt(1 + a * a), 0.1, step_h=1.0)  # all the sensor's
    assert exact.process_noise_k == MIN_FITTED_PROCESS_NOISE_K
    assert measurement_from_fit(log_model, 0.01, 0.2, step_h=1.0).process_noise_k == MIN_FITTED_PROCESS_NOISE_K
