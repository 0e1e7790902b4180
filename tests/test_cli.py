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
    for argv in (["--help"], ["solve", "--help"], ["alpha-sweep", "--help"]):
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 0
        assert "usage: hvacil" in capsys.readouterr().out
