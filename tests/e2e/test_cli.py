import json
from pathlib import Path

import pandas as pd
import pytest

from hvacil.cli import main


def test_solve_prints_the_hourly_table(capsys):
    assert main(["solve", "--date", "2017-01-15"]) == 0
    out = capsys.readouterr().out
    assert "2017-01-15 (prices of 2020-01-15), single zone, 1 h steps, LP, status optimal" in out
    assert "power_kw" in out and out.count("\n") > 24


def test_solve_json_is_clean_and_both_formulations_agree(capsys):
    results = {}
    for formulation in ("lp", "milp"):
        assert main(["solve", "--date", "2017-01-15", "--format", "json", "--formulation", formulation]) == 0
        results[formulation] = json.loads(capsys.readouterr().out)
    assert len(results["lp"]["steps"]) == 24
    assert results["lp"]["objective_cents"] == pytest.approx(results["milp"]["objective_cents"], rel=1e-7)


def test_solve_on_user_files(tmp_path, capsys):
    temps = tmp_path / "t.csv"
    prices = tmp_path / "p.csv"
    temps.write_text("datetime,Springfield\n" + "".join(
        f"2018-02-0{1 + (h + 5) // 24} {(h + 5) % 24:02d}:00:00,{270 + h * 0.1:.2f}\n" for h in range(24)))
    prices.write_text("timestamp,price_usd_per_mwh\n" + "".join(
        f"2018-02-01T{h:02d}:00:00-05:00,{20 + h}\n" for h in range(24)))
    code = main(["solve", "--date", "2018-02-01", "--temperature", str(temps), "--city", "Springfield",
                 "--prices", str(prices), "--format", "json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["steps"][0]["outdoor_temp_c"] == pytest.approx(270 - 273.15)
    assert result["steps"][3]["price_cents_per_kwh"] == pytest.approx(2.3)


def test_a_household_tariff_sets_the_prices_every_command_sees(tmp_path, capsys):
    from hvacil.params import PAPER, to_toml
    from hvacil.tariff import Tariff, TariffPeriod

    tariff = Tariff(adders=(TariffPeriod(start_hour=17, end_hour=21, cents_per_kwh=10.0),),
                    network_cents_per_kwh=15.0, tax_percent=19.0)
    household = tmp_path / "household.toml"
    household.write_text(to_toml(PAPER.replace(tariff=tariff)))
    assert main(["solve", "--date", "2017-01-15", "--format", "json"]) == 0
    wholesale = [s["price_cents_per_kwh"] for s in json.loads(capsys.readouterr().out)["steps"]]
    assert main(["solve", "--date", "2017-01-15", "--format", "json", "--params", str(household)]) == 0
    paid = [s["price_cents_per_kwh"] for s in json.loads(capsys.readouterr().out)["steps"]]
    expected = [(w + (10.0 if 17 <= h < 21 else 0.0) + 15.0) * 1.19 for h, w in enumerate(wholesale)]
    assert paid == pytest.approx(expected)
    household.write_text(to_toml(PAPER.replace(tariff=Tariff(network_cents_per_kwh=190.0))))
    assert main(["solve", "--date", "2017-01-15", "--params", str(household)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hvacil: error: the packaged prices: on 2017-01-15 the household would pay") and \
        err.count("\n") == 1
    assert main(["solve", "--date", "2017-01-15", "--params", str(household), "--skip-plausibility-checks"]) == 0


def test_an_air_temperature_only_site_reports_the_estimate_beside_the_regret(tmp_path, capsys):
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.params import to_toml

    site = tmp_path / "site.toml"
    site.write_text(to_toml(packaged_scenarios()["two-node, air temperature only"].params))
    out = tmp_path / "eval"
    assert main(["evaluate", "--controllers", "greedy,mpc", "--params", str(site), "--start", "2017-01-02",
                 "--end", "2017-01-05", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "estimate RMSE indoor_temp_c [K] | estimate RMSE mass_temp_c [K] |" in printed
    methods = json.loads((out / "results.json").read_text())["methods"]
    assert methods["optimum"]["estimation_rmse_k"] is not None  # the replayed optimum saw it too, unused
    rmse = methods["greedy one-step"]["estimation_rmse_k"]
    assert set(rmse) == {"indoor_temp_c", "mass_temp_c"} and 0 < rmse["indoor_temp_c"] < 0.2
    frame = pd.read_parquet(out / "trajectories.parquet")
    assert {"measured_temp_c", "estimated_mass_temp_c"} <= set(frame.columns)


def test_alpha_sweep_writes_csv_and_json(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["alpha-sweep", "--alpha", "1", "4", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Effects of alpha over 396 days" in printed
    table = pd.read_csv(out / "alpha_sweep.csv")
    assert list(table.alpha_cents_per_f_h) == [1.0, 4.0]
    assert json.loads((out / "alpha_sweep.json").read_text())["n_days"] == 396
    assert table.indoor_temp_min_c.iloc[1] == pytest.approx(19.0, abs=1e-6)


def test_bad_input_exits_2_with_a_message(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[zone]\n")
    assert main(["solve", "--date", "2017-01-15", "--params", str(bad)]) == 2
    assert "hvacil: error: " in capsys.readouterr().err
    assert main(["solve", "--date", "2015-01-15"]) == 2
    assert "no packaged day 2015-01-15" in capsys.readouterr().err
    assert main(["solve", "--date", "2017-01-15", "--prices", str(bad)]) == 2
    assert "give both --temperature FILE and --prices FILE" in capsys.readouterr().err


def test_help_explains_each_command(capsys):
    commands = ("solve", "alpha-sweep", "reproduce", "label", "train", "evaluate", "compare", "fit-zone", "export",
                "serve")
    for argv in (["--help"], *([c, "--help"] for c in commands)):
        assert main(argv) == 0
        assert "usage: hvacil" in capsys.readouterr().out


def test_label_train_evaluate_through_the_cli(tmp_path, capsys):
    data, model, out = tmp_path / "data.parquet", tmp_path / "model.npz", tmp_path / "eval"
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-31", "--out", str(data), "--quiet"]) == 0
    assert "labelled 30 days (720 rows)" in capsys.readouterr().out
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "3", "--quiet"]) == 0
    assert "of 3," in capsys.readouterr().out
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01", "--end", "2017-01-07",
                 "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "| imitation learning | hvacil |" in printed and "| forecast-based MILP | paper |" in printed
    results = json.loads((out / "results.json").read_text())
    assert results["test_days"] == {"n": 7, "first": "2017-01-01", "last": "2017-01-07"}
    for method in ("imitation learning", "forecast-based MILP", "optimum"):
        assert results["methods"][method]["n_days"] == 7
    assert results["methods"]["optimum"]["objective_regret_pct"] == 0.0
    assert (out / "tables.md").exists() and (out / "figures" / "daily_power_mae.png").exists()


def test_evaluate_refuses_a_model_for_other_parameters(tmp_path, capsys):
    data, model = tmp_path / "data.parquet", tmp_path / "model.npz"
    main(["label", "--start", "2010-01-02", "--end", "2010-01-05", "--out", str(data), "--quiet"])
    main(["train", "--data", str(data), "--out", str(model), "--epochs", "1", "--quiet"])
    heavy = tmp_path / "heavy.toml"
    from hvacil.params import PAPER, to_toml

    heavy.write_text(to_toml(PAPER).replace("inertia = 0.7", "inertia = 0.9"))
    capsys.readouterr()
    assert main(["evaluate", "--model", str(model), "--params", str(heavy), "--start", "2017-01-01",
                 "--end", "2017-01-02", "--out", str(tmp_path / "e"), "--quiet"]) == 2
    assert "zone.inertia: model 0.7, given 0.9" in capsys.readouterr().err


def test_evaluate_runs_a_packaged_scenario_with_its_tariff(tmp_path, capsys):
    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.params import parameters_from_dict

    out = tmp_path / "tou"
    assert main(["evaluate", "--scenario", "time-of-use", "--controllers", "greedy", "--start", "2017-01-02",
                 "--end", "2017-01-03", "--out", str(out), "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text())
    scenario = packaged_scenarios()["time-of-use"]
    assert parameters_from_dict(results["params"]) == scenario.params
    plain = tmp_path / "plain"
    assert main(["evaluate", "--controllers", "greedy", "--start", "2017-01-02", "--end", "2017-01-03",
                 "--out", str(plain), "--quiet"]) == 0
    paid = json.loads((plain / "results.json").read_text())["methods"]["greedy one-step"]["cost_cents"]
    assert results["methods"]["greedy one-step"]["cost_cents"] > paid  # the peak surcharge is paid
    capsys.readouterr()
    assert main(["evaluate", "--scenario", "time-of-use", "--params", str(tmp_path / "x.toml"), "--controllers",
                 "greedy", "--out", str(tmp_path / "both"), "--quiet"]) == 2
    assert "--scenario 'time-of-use' brings its own parameters: give --scenario or --params, not both" in \
        capsys.readouterr().err
    assert main(["evaluate", "--scenario", "nowhere", "--out", str(tmp_path / "n"), "--quiet"]) == 2
    assert "argument --scenario: invalid choice: 'nowhere'" in capsys.readouterr().err


def test_reproduce_writes_every_output(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--epochs", "2", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "Effects of alpha over 396 days" in printed and "wall time: alpha sweep" in printed
    results = json.loads((out / "results.json").read_text())
    keys = {"hourly_power_mae_kw", "hourly_power_mape_pct", "daily_cost_mae_cents", "daily_cost_mape_pct",
            "indoor_temp_min_c", "indoor_temp_max_c", "indoor_temp_mean_c", "indoor_temp_std_c", "discomfort_kh",
            "energy_kwh", "cost_cents", "objective_regret_pct", "decision_time_us"}
    for method in ("imitation learning", "forecast-based MILP", "optimum"):
        assert keys <= set(results["methods"][method])
    assert set(results["phase_wall_time_s"]) == {"alpha sweep", "labelling", "training", "evaluation", "total"}
    names = {p.name for p in (out / "figures").iterdir()}
    assert {"outdoor_temperatures.png", "prices.png", "daily_power_mae.png", "daily_power_mape.png",
            "daily_cost_mae.png", "daily_cost_mape.png", "indoor_temperatures.png"} <= names
    assert (out / "policy.npz").exists() and (out / "dataset.parquet").exists()


def test_compare_runs_a_scenario_through_the_cli(tmp_path, capsys):
    out = tmp_path / "cmp"
    example = Path(__file__).resolve().parents[2] / "examples" / "custom_controller.py"
    pytest.importorskip("stable_baselines3")
    # the same plug-in twice, the second with an option; two deep-RL agents in a smoke-sized budget
    assert main(["compare", "--scenario", "paper", "--epochs", "2", "--dagger-iterations", "1", "--out", str(out),
                 "--controller", f"{example}:FixedSetpoint", "--controller", f"{example}:FixedSetpoint",
                 "--controller-option", "setpoint_c=20.5", "--drl", "sac,ppo", "--drl-steps", "200",
                 "--drl-checkpoints", "2", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "Objective regret [%] against the perfect-information optimum" in printed
    results = json.loads((out / "results.json").read_text())
    methods = results["scenarios"]["paper"]["methods"]
    assert {"imitation (paper inputs)", "imitation (+prices, DAgger)", "imitation (+prices, DAgger) + safety",
            "imitation (physics, augmented)", "imitation (physics+prices, augmented+noise)", "MPC (ar1-daily-high)",
            "MPC (boptest-high)", "thermostat (hysteresis)",
            "greedy one-step", "optimum",
            "setpoint 19.5 °C (example)", "setpoint 20.5 °C (example)", "SAC (200 steps)", "PPO (200 steps)"
            } <= set(methods)
    assert methods["setpoint 20.5 °C (example)"]["energy_kwh"] > methods["setpoint 19.5 °C (example)"]["energy_kwh"]
    assert all(m["objective_regret_pct"] >= -1e-9 for m in methods.values())
    agents = results["scenarios"]["paper"]["run"]["agents"]
    assert agents["SAC (200 steps)"]["environment_steps"] == 200
    assert agents["PPO (200 steps)"]["environment_steps"] == 2048  # PPO collects whole rollouts: counted as run
    assert [c["steps"] for c in agents["SAC (200 steps)"]["curve"]] == [100, 200]
    assert "SAC (200 steps): seed 0, 200 environment steps on the training days" in printed
    assert (out / "figures" / "regret.png").exists()
    assert main(["compare", "--scenario", "nowhere", "--out", str(out)]) == 2
    assert "unknown scenario 'nowhere'" in capsys.readouterr().err
    for spec, message in ((f"{example}:Nope", "has no attribute 'Nope'"),
                          ("no/such/file.py:X", "file no/such/file.py not found"),
                          ("no_such_module_xyz:X", "importing no_such_module_xyz failed: ModuleNotFoundError"),
                          ("not-an-entry-point", "no installed entry point of that name in group "
                                                 "'hvacil.controllers'")):
        assert main(["compare", "--scenario", "paper", "--controller", spec, "--out", str(out)]) == 2
        assert message in capsys.readouterr().err


def test_richer_inputs_through_the_cli(tmp_path, capsys):
    data, model = tmp_path / "data.parquet", tmp_path / "model.npz"
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-10", "--features", "prices+forecast",
                 "--forecast", "ar1-daily-high", "--out", str(data), "--quiet"]) == 0
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "2", "--quiet"]) == 0
    out = tmp_path / "eval"
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01",  # the recorded forecast
                 "--end", "2017-01-03", "--out", str(out), "--quiet", "--floor-area-m2", "120"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["methods"]["imitation learning"]["n_days"] == 3
    for name, kpis in results["kpis_boptest"].items():
        method = results["methods"][name]
        assert kpis["cost_tot"] == pytest.approx(method["cost_cents"] / 100 / 120)
        assert kpis["ener_tot"] == pytest.approx(method["energy_kwh"] / 120)
        assert kpis["tdis_tot"] == method["discomfort_kh"] and kpis["time_rat"] > 0
    assert set(results["kpi_definitions"]) == {"tdis_tot", "ener_tot", "cost_tot", "pele_tot", "time_rat"}
    capsys.readouterr()
    assert main(["evaluate", "--model", str(model), "--forecast", "boptest-high", "--start", "2017-01-01",
                 "--end", "2017-01-03", "--out", str(out), "--quiet"]) == 2
    assert ("--forecast boptest-high: the policy " in capsys.readouterr().err)
    assert main(["evaluate", "--model", str(model), "--forecast", "boptest-high", "--start", "2017-01-01",
                 "--end", "2017-01-03", "--out", str(out), "--quiet", "--allow-mismatch"]) == 0


def _fitted_two_node_toml(tmp_path, test_days, capsys):
    from test_fitting import TRUE_TWO_NODE, make_log

    log = make_log(tmp_path, TRUE_TWO_NODE, test_days, days=8, step_h=0.5)
    toml = tmp_path / "two_node.toml"
    assert main(["fit-zone", "--log", str(log), "--efficiency", "2.5", "--out", str(toml)]) == 0
    printed = capsys.readouterr().out
    assert "| air_outdoor_resistance_k_per_kw |" in printed and "held-out 24 h" in printed
    assert (tmp_path / "two_node_fit.png").exists()
    report = json.loads((tmp_path / "two_node_fit.json").read_text())
    assert report["parameters"]["air_outdoor_resistance_k_per_kw"] == pytest.approx(4.0, rel=0.05)
    return toml


def test_fit_zone_with_a_sensor_noise_writes_an_air_temperature_only_site(tmp_path, test_days, capsys):
    from test_fitting import TRUE_TWO_NODE, make_log

    from hvacil.params import read_parameters

    log = make_log(tmp_path, TRUE_TWO_NODE, test_days, days=8, step_h=0.5)
    toml = tmp_path / "site.toml"
    assert main(["fit-zone", "--log", str(log), "--efficiency", "2.5", "--sensor-noise-k", "0.05",
                 "--out", str(toml)]) == 0
    assert "[measurement]: the air temperature only, sensor noise 0.05 K, process noise" in capsys.readouterr().out
    measurement = read_parameters(toml).measurement
    assert measurement.estimated and measurement.sensor_noise_k == 0.05
    assert measurement.process_noise_k < 0.03  # the log's model is exact: little is left beside its 0.05 K noise
    assert main(["evaluate", "--controllers", "greedy", "--params", str(toml), "--start", "2017-01-02",
                 "--end", "2017-01-03", "--out", str(tmp_path / "eval"), "--quiet"]) == 0
    assert "estimate RMSE mass_temp_c [K]" in capsys.readouterr().out
    assert main(["fit-zone", "--log", str(log), "--sensor-noise-k", "0", "--out", str(toml)]) == 2
    assert "--sensor-noise-k: '0'" in capsys.readouterr().err


def test_fit_zone_on_a_log_with_sun_and_people_writes_the_aperture_and_the_gain_level(tmp_path, test_days, capsys):
    from test_fitting import _sunny_log

    from hvacil.params import read_parameters

    log = _sunny_log(tmp_path, test_days, days=10)
    toml = tmp_path / "sunny.toml"
    assert main(["fit-zone", "--log", str(log), "--efficiency", "2.5", "--out", str(toml)]) == 0
    printed = capsys.readouterr().out
    assert "| solar_aperture_m2 |" in printed and "| internal_gain_kw |" in printed
    assert "give [gains] occupancy" in printed and 'set [gains] solar = "clear-sky"' in printed
    params = read_parameters(toml)
    assert params.zone.solar_aperture_m2 == pytest.approx(4.0, rel=0.1)
    assert params.gains.internal_gain_kw == pytest.approx(0.5, rel=0.1)


def _rk4_step(zone, state, outdoor, power, substeps=2000):
    """The 2R2C equations integrated numerically: a reference independent of hvacil's exact discretisation."""
    ca, cm = zone["air_capacity_kwh_per_k"], zone["mass_capacity_kwh_per_k"]
    ram, rao = zone["air_mass_resistance_k_per_kw"], zone["air_outdoor_resistance_k_per_kw"]
    q = zone["efficiency"] * power

    def f(x):
        ta, tm = x
        return [((tm - ta) / ram + (outdoor - ta) / rao + q) / ca, (ta - tm) / (ram * cm)]

    h = 1.0 / substeps
    x = list(state)
    for _ in range(substeps):
        k1 = f(x)
        k2 = f([x[i] + h / 2 * k1[i] for i in range(2)])
        k3 = f([x[i] + h / 2 * k2[i] for i in range(2)])
        k4 = f([x[i] + h * k3[i] for i in range(2)])
        x = [x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(2)]
    return x


def test_fit_zone_toml_drives_solve_and_the_optimum_checks_out(tmp_path, test_days, capsys):
    import tomllib

    toml = _fitted_two_node_toml(tmp_path, test_days, capsys)
    assert main(["solve", "--params", str(toml), "--date", "2017-01-15", "--format", "json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["zone_model"] == "two-node" and result["state_names"] == ["indoor_temp_c", "mass_temp_c"]
    zone = tomllib.loads(toml.read_text())["zone"]
    steps = result["steps"]
    power = [s["power_kw"] for s in steps]
    assert all(-1e-9 <= p <= 15.0 + 1e-9 for p in power)
    # Independent check: integrate the ODE under the returned power and evaluate MOF_2 by hand.
    state = result["initial_state_c"]
    temps = [state[0]]
    for s in steps:
        state = _rk4_step(zone, state, s["outdoor_temp_c"], s["power_kw"])
        temps.append(state[0])
    cost = sum(s["power_kw"] * s["price_cents_per_kwh"] for s in steps)
    discomfort = sum(max(19.0 - t, 0.0, t - 24.0) for t in temps[1:-1])  # slots 2..24
    assert cost == pytest.approx(result["cost_cents"], rel=1e-9)
    assert discomfort == pytest.approx(result["discomfort_kh"], rel=1e-6, abs=1e-6)
    assert cost + 7.2 * discomfort == pytest.approx(result["objective_cents"], rel=1e-6)
    assert temps[-1] == pytest.approx(result["final_indoor_temp_c"], abs=1e-6)


def test_fitted_toml_runs_the_whole_pipeline(tmp_path, test_days, capsys):
    toml = _fitted_two_node_toml(tmp_path, test_days, capsys)
    out = tmp_path / "rep"
    assert main(["reproduce", "--params", str(toml), "--out", str(out), "--epochs", "1", "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["params"]["zone"]["model"] == "two-node"
    assert results["methods"]["optimum"]["objective_regret_pct"] == 0.0
    trajectories = pd.read_parquet(out / "trajectories.parquet")
    assert "mass_temp_c" in trajectories and set(trajectories["controller"]) == {
        "imitation learning", "forecast-based MILP", "optimum"}
    assert len(trajectories) == 3 * 90 * 24


def test_fit_zone_bad_input_is_one_line(tmp_path, capsys):
    log = tmp_path / "log.csv"
    log.write_text("timestamp,indoor_temp_c,outdoor_temp_c,heat_kw\n2017-01-01T00:00:00-05:00,20,0,1\n")
    assert main(["fit-zone", "--log", str(log), "--out", str(tmp_path / "z.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hvacil: error: ") and err.count("\n") == 1
    assert main(["fit-zone", "--log", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "z.toml")]) == 2
    assert "missing.csv: file not found" in capsys.readouterr().err
    from test_fitting import TRUE_TWO_NODE, make_log
    from hvacil.data import load_default_test_days

    good = make_log(tmp_path, TRUE_TWO_NODE, load_default_test_days(), days=5)
    assert main(["fit-zone", "--log", str(good), "--efficiency", "0", "--out", str(tmp_path / "z.toml")]) == 2
    assert "argument --efficiency: '0'; allowed: a number > 0" in capsys.readouterr().err
    assert not (tmp_path / "z.toml").exists()


@pytest.mark.parametrize("horizon, steps", [('hours = 12', 12), ('hours = 48', 48), ('hours = 24\nstep_h = 0.25', 96)])
def test_solve_any_horizon_and_step(tmp_path, capsys, horizon, steps):
    from hvacil.params import PAPER, to_toml

    path = tmp_path / "h.toml"
    path.write_text(to_toml(PAPER).replace("hours = 24\nstep_h = 1.0", horizon))
    assert main(["solve", "--params", str(path), "--date", "2017-01-15", "--format", "json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert len(result["steps"]) == steps and result["status"] == "optimal"
    assert main(["solve", "--params", str(path), "--date", "2017-01-15"]) == 0
    assert "status optimal" in capsys.readouterr().out


def test_a_horizon_past_the_data_is_a_clear_error(tmp_path, capsys):
    from hvacil.params import PAPER, to_toml

    path = tmp_path / "h.toml"
    path.write_text(to_toml(PAPER).replace("hours = 24", "hours = 48"))
    assert main(["solve", "--params", str(path), "--date", "2017-11-29"]) == 2
    assert "no 2 consecutive packaged days from 2017-11-29 (horizon.hours=48)" in capsys.readouterr().err


def test_faults_end_in_one_line_not_a_traceback(monkeypatch, capsys):
    import hvacil.cli as cli
    import hvacil.cli.commands as commands

    def boom(args):
        raise RuntimeError("something broke")

    def interrupted(args):
        raise KeyboardInterrupt

    def full_disk(args):
        raise OSError(28, "No space left on device", "out/results.json")

    for fault, code, text in ((boom, 3, "hvacil: internal error: RuntimeError: something broke"),
                              (interrupted, 130, "hvacil: interrupted"),
                              (full_disk, 1, "hvacil: error: No space left on device (out/results.json)")):
        monkeypatch.setattr(commands, "cmd_solve", fault)
        assert cli.main(["solve", "--date", "2017-01-15"]) == code
        err = capsys.readouterr().err
        assert err.startswith(text) and err.count("\n") == 1


def test_solve_an_on_off_heat_pump_day(tmp_path, capsys):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.params import PAPER, to_toml

    path = tmp_path / "hp.toml"
    path.write_text(to_toml(PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0))))
    assert main(["solve", "--date", "2017-01-05", "--params", str(path), "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["equipment"] == "on-off-heat-pump" and out["status"] == "optimal"
    on = [row["on"] for row in out["steps"]]
    assert set(on) <= {0.0, 1.0} and out["starts"] == sum(b > a for a, b in zip([0.0] + on, on))
    assert all(row["heat_kw"] == 0.0 for row in out["steps"] if row["on"] == 0.0)


def test_compare_runs_an_on_off_heat_pump_scenario_end_to_end(tmp_path, capsys):
    scenario = (Path(__file__).resolve().parents[2] / "src" / "hvacil" / "experiments" / "scenarios"
                / "10_heat_pump_on_off.toml").read_text()
    # The packaged scenario made small enough for CI: hourly, one week in thirty (training: one in twenty), a
    # short MPC time limit.
    small = (scenario.replace('name = "heat-pump-on-off"', 'name = "tiny on-off"')
             .replace("week_stride = 6", "week_stride = 30")
             .replace("train_week_stride = 1", "train_week_stride = 20")
             .replace("step_h = 0.25", "step_h = 1.0")
             .replace("min_on_h = 1.0", "min_on_h = 2.0").replace("mpc_time_limit_s = 0.5", "mpc_time_limit_s = 0.2"))
    path = tmp_path / "tiny.toml"
    path.write_text(small)
    out = tmp_path / "cmp"
    assert main(["compare", "--scenario-file", str(path), "--scenario", "heat-pump", "--epochs", "2",
                 "--dagger-iterations", "1", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "### tiny on-off" in printed and "decisions stopped at the time limit" in printed
    results = json.loads((out / "results.json").read_text())
    tiny = results["scenarios"]["tiny on-off"]
    assert tiny["run"]["test_days"] == 7 and tiny["run"]["train_days"] == 21
    assert tiny["params"]["equipment"]["kind"] == "on-off-heat-pump"
    methods = tiny["methods"]
    assert {"imitation (+prices, on/off state) + feasibility", "imitation (+prices, on/off state) + comfort guard",
            "imitation, 5 networks (+prices, on/off state) + comfort guard", "MILP-MPC (ar1-daily-medium)",
            "LP-relaxation MPC + repair (ar1-daily-medium)", "greedy one-step",
            "greedy one-step + comfort guard", "thermostat (hysteresis) + comfort guard", "optimum"} == set(methods) - {
        "thermostat (hysteresis)"}
    # The ensemble row is five networks, not the single one again.
    assert (methods["imitation, 5 networks (+prices, on/off state) + comfort guard"]["objective_cents"]
            != methods["imitation (+prices, on/off state) + comfort guard"]["objective_cents"])
    # The guard keeps the rules' zones warmer than the plant's rule alone does.
    for rule in ("greedy one-step", "thermostat (hysteresis)"):
        assert methods[f"{rule} + comfort guard"]["discomfort_kh"] < methods[rule]["discomfort_kh"]
    # Every controller acted through the feasibility layer: the plant never had to change a command.
    assert all(m["clipped_steps"] == 0 for m in methods.values())
    assert all(m["starts"] >= 1 for m in methods.values())
    assert "MPC (perfect forecast)" in results["scenarios"]["heat-pump"]["methods"]


def test_a_time_limited_solve_says_it_is_not_proven_optimal(tmp_path, capsys):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.params import PAPER, Horizon, to_toml

    path = tmp_path / "hp.toml"
    path.write_text(to_toml(PAPER.replace(horizon=Horizon(step_h=0.25),
                                          equipment=OnOffHeatPump(capacity_scale=2.0))))
    # Whether HiGHS has an incumbent after 1 ms depends on the machine and its load: either it is printed and
    # marked as not proven optimal, or the command refuses with the time limit named. Never "optimal".
    code = main(["solve", "--date", "2017-01-05", "--params", str(path), "--time-limit", "0.001"])
    captured = capsys.readouterr()
    if code == 0:
        first = captured.out.splitlines()[0]
        assert "status time_limit" in first and "not proven optimal" in first
    else:
        assert code == 2 and "status time_limit" in captured.err and "before any feasible schedule" in captured.err
    assert main(["solve", "--date", "2017-01-05", "--params", str(path), "--time-limit", "-1"]) == 2


def test_progress_messages_are_standard_logging(capsys):
    import logging

    from hvacil.cli import build_parser
    from hvacil.cli.main import _configure_logging
    from hvacil.experiments.reproduce import PhaseTimer

    records = []
    handler = logging.Handler()
    handler.emit = records.append
    logger = logging.getLogger("hvacil.experiments.reproduce")
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        PhaseTimer().run("labelling", lambda: None)
    finally:
        logger.removeHandler(handler)
        logger.setLevel(logging.NOTSET)
    assert [r.getMessage().split(" done")[0] for r in records] == ["[labelling] ...", "[labelling]"]
    capsys.readouterr()
    args = build_parser().parse_args(["label", "--out", "x.parquet", "--log-level", "warning"])
    _configure_logging(args)
    logging.getLogger("hvacil.experiments.reproduce").info("hidden")
    logging.getLogger("hvacil.experiments.reproduce").warning("shown")
    _configure_logging(build_parser().parse_args(["label", "--out", "x.parquet", "--quiet"]))
    logging.getLogger("hvacil.learning").info("hidden too")
    assert capsys.readouterr().err == "shown\n"
    _configure_logging(build_parser().parse_args(["label", "--out", "x.parquet"]))
    assert logging.getLogger("hvacil").level == logging.INFO
    from hvacil.cli.main import _StderrHandler

    assert sum(isinstance(h, _StderrHandler) for h in logging.getLogger("hvacil").handlers) == 1  # one, not three


def test_a_scenario_file_alone_runs_only_that_file(tmp_path):
    path = tmp_path / "mine.toml"
    from importlib import resources

    paper = resources.files("hvacil").joinpath("experiments/scenarios/1_paper.toml").read_text()
    path.write_text(paper.replace('name = "paper"', 'name = "mine"\nweek_stride = 13'))
    out = tmp_path / "cmp"
    assert main(["compare", "--scenario-file", str(path), "--epochs", "1", "--dagger-iterations", "0", "--quiet",
                 "--out", str(out)]) == 0
    assert list(json.loads((out / "results.json").read_text())["scenarios"]) == ["mine"]


def test_label_with_a_node_limit_says_so_and_records_it(tmp_path, capsys):
    from hvacil.equipment import OnOffHeatPump
    from hvacil.learning.labelling import read_labelled_dataset
    from hvacil.params import PAPER, Horizon, to_toml

    params = tmp_path / "on_off.toml"
    params.write_text(to_toml(PAPER.replace(equipment=OnOffHeatPump(capacity_scale=2.0, min_on_h=2.0, min_off_h=2.0),
                                            horizon=Horizon(mode="continuous", hours=24))))
    out = tmp_path / "labels.parquet"
    assert main(["label", "--params", str(params), "--start", "2017-01-01", "--end", "2017-01-04", "--features",
                 "on-off", "--node-limit", "1", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    data = read_labelled_dataset(out)
    assert data.node_limit == 1 and data.max_mip_gap > 0
    assert f"node limit 1, largest MIP gap {data.max_mip_gap:.2%}" in printed


def test_learning_curve_node_limit_reaches_the_scenarios_labelling(monkeypatch, capsys):
    import hvacil.rl
    from hvacil.errors import DataError

    seen = []

    def curves(scenarios, *args, **kwargs):
        seen.extend(s.labelling for s in scenarios)
        raise DataError("stopped by the test")

    monkeypatch.setattr(hvacil.rl, "run_learning_curves", curves)
    assert main(["learning-curve", "--scenario", "heat-pump-on-off", "--days", "all", "--node-limit", "700",
                 "--quiet"]) == 2
    assert seen == [{"chain": "whole", "node_limit": 700}]
    assert capsys.readouterr().err.strip() == "hvacil: error: stopped by the test"
