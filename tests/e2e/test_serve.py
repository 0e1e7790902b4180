"""`hvacil serve`: a real uvicorn server on 127.0.0.1, a real HTTP client, bad requests, a restart."""

import json
import os
import subprocess
import sys

import pytest

httpx = pytest.importorskip("httpx")
pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")

from hvacil.runtime import Runtime  # noqa: E402

from serving import DAY, TOKEN, Server, _free_port  # noqa: E402  (tests/e2e/serving.py: a real server)


def _prices(test_days):
    return [float(v) for v in list(test_days)[14].price_cents_per_kwh]


def test_decisions_over_http_are_the_runtimes(server, paper_policy_file, test_days):
    prices = _prices(test_days)
    with server.client() as client:
        assert client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": prices}).json()["stored"] is True
        answer = client.post("/decision", json={"time": "2017-01-15T12:00:00Z", "indoor_temp_c": 19.3,
                                                "outdoor_temp_c": -6.5})
        assert answer.status_code == 200, answer.text
        body = answer.json()
        expected = Runtime.load(paper_policy_file).decide(step=7, outdoor_temp_c=-6.5, indoor_temp_c=19.3,
                                                          prices_cents_per_kwh=prices)
        assert body["step"] == 7 and body["date"] == DAY  # 12:00 UTC is 07:00 EST
        assert body["power_kw"] == pytest.approx(expected.power_kw, abs=1e-12)
        assert body["setpoint_c"] == pytest.approx(expected.setpoint_c, abs=1e-12)
        assert body["model_version"] == Runtime.load(paper_policy_file).version
        assert {"safety_acted", "ood_fallback", "out_of_range", "network_power_kw"} <= set(body)
        assert client.get("/decision/last").json() == body
        assert client.get("/model").json()["feature_set"] == "paper"
        cold = client.post("/decision", json={"time": "2017-01-15T07:30:00-05:00", "indoor_temp_c": 19.3,
                                              "outdoor_temp_c": -50.0}).json()
        assert cold["ood_fallback"] is True and cold["out_of_range"][0].startswith("outdoor_temp_c=-50")
        # Sun and people folded into the sol-air temperature the policy takes (the paper's zone has no aperture).
        warm = client.post("/decision", json={"time": "2017-01-15T12:00:00Z", "indoor_temp_c": 19.3,
                                              "outdoor_temp_c": -6.5, "solar_w_m2": 500.0,
                                              "internal_gains_kw": 0.5}).json()
        runtime = Runtime.load(paper_policy_file)
        sol_air = float(runtime.params.model.sol_air_c(-6.5, 500.0, 0.5))
        assert sol_air == pytest.approx(-6.5 + 0.5 / runtime.params.zone.conductance_kw_per_k)
        assert warm["power_kw"] == pytest.approx(runtime.decide(step=7, outdoor_temp_c=sol_air, indoor_temp_c=19.3,
                                                                prices_cents_per_kwh=prices).power_kw, abs=1e-12)
        assert client.post("/decision", json={"time": "2017-01-15T12:00:00Z", "indoor_temp_c": 19.3,
                                              "outdoor_temp_c": -6.5, "solar_w_m2": 5000.0}).status_code == 422
    assert httpx.get(server.url + "/healthz").json()["status"] == "ok"


def test_the_service_decides_as_the_simulator_on_real_days(server, paper_policy_file, test_days):
    """The one end-to-end equality test of the decision core: over HTTP, every step of two real test days decides
    what the closed loop's imitation+safety decided from the same measurements (power and setpoint)."""
    from hvacil.evaluation.simulation import simulate_controller
    from hvacil.experiments.controllers import build_controllers
    from hvacil.learning.network import load_policy
    from hvacil.params import PAPER

    days = [d for d in test_days if str(d.date) in (DAY, "2017-01-16")]
    (name, controller), = build_controllers(["imitation+safety"], PAPER, load_policy(paper_policy_file)).items()
    result = simulate_controller(controller, days, PAPER)
    with server.client() as client:
        for d, day in enumerate(days):
            prices = [float(v) for v in day.price_cents_per_kwh]
            assert client.put(f"/prices/{day.date}", json={"prices_cents_per_kwh": prices}).status_code == 200
            for k in range(24):
                body = client.post("/decision", json={"time": f"{day.date}T{k:02d}:00:00-05:00",
                                                      "indoor_temp_c": float(result.indoor_temp_c[d, k]),
                                                      "outdoor_temp_c": float(day.outdoor_temp_c[k])}).json()
                assert (body["date"], body["step"]) == (str(day.date), k)
                assert body["power_kw"] == pytest.approx(result.power_kw[d, k], abs=1e-9), (name, d, k)
                assert body["setpoint_c"] == pytest.approx(result.indoor_temp_c[d, k + 1], abs=1e-9)
    assert result.info["safety_acted"].any()  # the comfort rule had work to do on these days


def test_bad_requests_get_the_right_status_and_change_nothing(server, test_days, tmp_path):
    prices = _prices(test_days)
    good = {"time": "2017-01-15T07:00:00-05:00", "indoor_temp_c": 19.0, "outdoor_temp_c": -3.0}
    with server.client() as client:
        client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": prices})
        client.post("/decision", json=good)
        state = (tmp_path / "state" / "state.json").read_bytes()
        cases = [
            (client.post("/decision", json={"time": good["time"], "indoor_temp_c": 19.0}), 422,
             "outdoor_temp_c: Field required"),
            (client.post("/decision", content=b'{"time": "2017-01-15T07:00:00-05:00", "indoor_temp_c": NaN, '
                         b'"outdoor_temp_c": 1}', headers={"content-type": "application/json"}), 422,
             "indoor_temp_c: Input should be a finite number"),
            (client.post("/decision", json={**good, "indoor_temp_c": 1e300}), 422, "indoor_temp_c: Input should be "
             "less than or equal to 80"),
            (client.post("/decision", json={**good, "time": "2017-01-16T07:00:00-05:00"}), 409,
             "no prices pushed for 2017-01-16 (EST): PUT /prices/2017-01-16 first"),
            (client.post("/decision", json={**good, "time": "2017-01-15T07:00:00"}), 422, "has no UTC offset"),
            (client.post("/decision", json={**good, "time": "yesterday"}), 422, "time: Input should be a valid "
             "datetime"),
            (client.post("/decision", json={**good, "colour": "red"}), 422, "colour: Extra inputs are not permitted"),
            (client.post("/decision", content=b"{not json", headers={"content-type": "application/json"}), 422,
             "JSON decode error"),
            (client.put("/prices/2017-13-01", json={"prices_cents_per_kwh": prices}), 422,
             "date '2017-13-01' is not a date; allowed: YYYY-MM-DD"),
            (client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": prices[:23]}), 422,
             "prices_cents_per_kwh: 23 values; allowed: 24 (hourly) or 24 (one per step)"),
            (client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": ["cheap"] * 24}), 422,
             "prices_cents_per_kwh.0: Input should be a valid number"),
            (client.get("/prices/2017-02-01"), 404, "no prices pushed for 2017-02-01"),
        ]
        with server.client(token=None) as anonymous:
            cases.append((anonymous.post("/decision", json=good), 401, "missing bearer token"))
            cases.append((anonymous.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": [0] * 24}), 401,
                          "missing bearer token"))
        with server.client(token="not-the-token-at-all") as wrong:
            cases.append((wrong.get("/model"), 401, "wrong token"))
            cases.append((wrong.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": [0] * 24}), 401, "wrong token"))
        for response, status, message in cases:
            assert response.status_code == status, (response.request.url, response.text)
            assert message in response.json()["error"], response.text
        assert (tmp_path / "state" / "state.json").read_bytes() == state
        assert client.get(f"/prices/{DAY}").json()["prices_cents_per_kwh"] == prices
    assert TOKEN not in server.log_path.read_text()
    for line in server.log_path.read_text().splitlines():
        json.loads(line)  # structured: every log line is a JSON object


def test_a_restart_loses_nothing(paper_policy_file, test_days, tmp_path):
    prices = _prices(test_days)
    first = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    with first.client() as client:
        client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": prices, "outdoor_forecast_c": [0.0] * 24})
        last = client.post("/decision", json={"time": "2017-01-15T09:00:00-05:00", "indoor_temp_c": 20.0,
                                              "outdoor_temp_c": -1.0}).json()
    assert first.stop() == 0
    assert "Traceback" not in (tmp_path / "log.jsonl").read_text()
    second = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    try:
        with second.client() as client:
            assert client.get(f"/prices/{DAY}").json()["prices_cents_per_kwh"] == prices
            assert client.get("/decision/last").json() == last
    finally:
        second.stop()


def test_the_service_refuses_to_start_without_a_token_or_with_a_broken_state(paper_policy_file, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "HVACIL_TOKEN"}
    base = [sys.executable, "-m", "hvacil", "serve", "--model", str(paper_policy_file), "--state-dir",
            str(tmp_path / "state"), "--port", str(_free_port())]
    out = subprocess.run(base, env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr.strip().startswith("hvacil: error: no token: give --token-file")
    (tmp_path / "short").write_text("abc\n")
    out = subprocess.run(base + ["--token-file", str(tmp_path / "short")], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and "the token must be at least 16 characters" in out.stderr
    (tmp_path / "state").mkdir()
    (tmp_path / "state" / "state.json").write_text("{half")
    out = subprocess.run(base, env={**env, "HVACIL_TOKEN": TOKEN}, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "state.json: the service state cannot be read" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_an_air_temperature_only_service_keeps_its_estimate_across_a_restart(tmp_path, test_days, air_only_policy,
                                                                           air_only_policy_file):
    """A policy whose parameters estimate the state: each decision needs only the air temperature, the estimate
    moves from call to call, lives in the state file, and survives a restart."""
    params, model = air_only_policy.params, air_only_policy_file
    prices = _prices(test_days)
    state_dir, log = tmp_path / "state", tmp_path / "log.jsonl"
    server = Server(model, state_dir, log)
    try:
        with server.client() as client:
            assert client.put(f"/prices/{DAY}", json={"prices_cents_per_kwh": prices}).status_code == 200
            first = client.post("/decision", json={"time": f"{DAY}T07:00:00-05:00", "indoor_temp_c": 19.4,
                                                   "outdoor_temp_c": -6.0}).json()
            second = client.post("/decision", json={"time": f"{DAY}T08:00:00-05:00", "indoor_temp_c": 19.2,
                                                    "outdoor_temp_c": -6.5}).json()
    finally:
        server.stop()
    assert first["estimate_restarted"] is True and first["estimated_state"] == [19.4, 19.4]
    assert second["estimate_restarted"] is False and second["estimated_state"] != [19.2, 19.2]
    saved = json.loads((state_dir / "state.json").read_text())["estimator"]
    assert saved["estimate"] == second["estimated_state"] and saved["last"] == [DAY, 8]
    server = Server(model, state_dir, log)
    try:
        with server.client() as client:
            third = client.post("/decision", json={"time": f"{DAY}T09:00:00-05:00", "indoor_temp_c": 19.1,
                                                   "outdoor_temp_c": -7.0}).json()
    finally:
        server.stop()
    from hvacil.estimation import KalmanFilter

    kalman = KalmanFilter(params.model, params.measurement)  # what the three calls amount to, by hand
    kalman.start(19.4)
    for reading, outdoor, power in ((19.2, -6.0, first["power_kw"]), (19.1, -6.5, second["power_kw"])):
        kalman.predict(outdoor, power)
        kalman.correct(reading)
    assert third["estimate_restarted"] is False
    assert third["estimated_state"] == pytest.approx(kalman.estimate.tolist(), abs=1e-9)
