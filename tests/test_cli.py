import json

import pandas as pd
import pytest

from hvacil.cli import main


def test_solve_prints_the_hourly_table(capsys):
    assert main(["solve", "--date", "2017-01-15"]) == 0
    out = capsys.readouterr().out
    assert "2017-01-15 (prices of 2020-01-15), LP, status optimal" in out
    assert "power_kw" in out and out.count("\n") > 24


def test_solve_json_is_clean_and_both_formulations_agree(capsys):
    results = {}
    for formulation in ("lp", "milp"):
        assert main(["solve", "--date", "2017-01-15", "--format", "json", "--formulation", formulation]) == 0
        results[formulation] = json.loads(capsys.readouterr().out)
    assert len(results["lp"]["hours"]) == 24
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
    assert result["hours"][0]["outdoor_temp_c"] == pytest.approx(270 - 273.15)
    assert result["hours"][3]["price_cents_per_kwh"] == pytest.approx(2.3)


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
    commands = ("solve", "alpha-sweep", "reproduce", "label", "train", "evaluate", "compare")
    for argv in (["--help"], *([c, "--help"] for c in commands)):
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 0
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
    assert main(["compare", "--scenario", "paper", "--epochs", "2", "--dagger-iterations", "1", "--out", str(out),
                 "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "Objective regret [%] against the perfect-information optimum" in printed
    results = json.loads((out / "results.json").read_text())
    methods = results["scenarios"]["paper"]["methods"]
    assert {"imitation (paper inputs)", "imitation (+prices, DAgger)", "imitation (+prices, DAgger) + safety",
            "MPC (ar1-high)", "thermostat (hysteresis)", "greedy one-step", "optimum"} <= set(methods)
    assert all(m["objective_regret_pct"] >= -1e-9 for m in methods.values())
    assert (out / "figures" / "regret.png").exists()
    assert main(["compare", "--scenario", "nowhere", "--out", str(out)]) == 2
    assert "unknown scenario 'nowhere'" in capsys.readouterr().err


def test_richer_inputs_through_the_cli(tmp_path, capsys):
    data, model = tmp_path / "data.parquet", tmp_path / "model.npz"
    assert main(["label", "--start", "2010-01-02", "--end", "2010-01-10", "--features", "prices+forecast",
                 "--forecast", "ar1-high", "--out", str(data), "--quiet"]) == 0
    assert main(["train", "--data", str(data), "--out", str(model), "--epochs", "2", "--quiet"]) == 0
    out = tmp_path / "eval"
    assert main(["evaluate", "--model", str(model), "--forecast", "ar1-high", "--start", "2017-01-01",
                 "--end", "2017-01-03", "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "results.json").read_text())["methods"]["imitation learning"]["n_days"] == 3
    capsys.readouterr()
    assert main(["evaluate", "--model", str(model), "--start", "2017-01-01", "--end", "2017-01-03",
                 "--out", str(out), "--quiet"]) == 2
    assert "the policy uses forecast temperatures; give a forecast model" in capsys.readouterr().err
