"""Deep RL as users meet it: the documented recipe end to end, the sb3 plug-in with its options, the learning
curve through the CLI, and their refusals."""

import json
import re
import runpy
import sys
import tempfile
from pathlib import Path

import pytest

from hvacil.cli import main

pytest.importorskip("stable_baselines3")
pytestmark = pytest.mark.e2e
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_tutorials_agent_scores_in_evaluate_what_it_scored_in_its_env(tmp_path, monkeypatch, capsys):
    """examples/train_rl_agent.py (the tutorial) in a smoke-sized budget, then hvacil evaluate with the sb3 plug-in:
    the objective on the 90 test days is the env's to 0.01 %."""
    agent = tmp_path / "ppo.zip"
    monkeypatch.setattr(sys, "argv", ["train_rl_agent.py", "2048", str(agent)])
    runpy.run_path(str(EXAMPLES / "train_rl_agent.py"), run_name="__main__")
    printed = capsys.readouterr().out
    in_env = float(re.search(r"objective on the 90 test days in the env: ([\d.]+) cents", printed).group(1))
    out = tmp_path / "ev"
    assert main(["evaluate", "--scenario", "heavy-0.95 + time-of-use", "--controllers", "greedy,sb3",
                 "--controller-option", f"model={agent}", "--controller-option", "name=my agent", "--out", str(out),
                 "--quiet"]) == 0
    methods = json.loads((out / "results.json").read_text())["methods"]
    assert methods["my agent"]["objective_cents"] == pytest.approx(in_env, rel=1e-4)
    assert methods["my agent"]["n_days"] == 90


@pytest.mark.parametrize("argv, message", [
    (["--controllers", "greedy,sb3", "--controller-option", "model=nowhere.zip"],
     "model='nowhere.zip': no such file"),
    (["--controllers", "greedy,sb3", "--controller-option", "modle=a.zip"],
     "--controller-option modle: 'modle' not among its options; it takes: model, algorithm, features, "
     "name"),
    (["--controllers", "greedy", "--controller-option", "model=a.zip"],
     "--controllers names 0 controllers of your own (none); the options are for exactly one"),
    (["--controllers", "greedy,sb3", "--controller-option", "no value"],
     "--controller-option 'no value': allowed: KEY=VALUE"),
])
def test_controller_options_are_checked_before_any_work(tmp_path, capsys, argv, message):
    assert main(["evaluate", "--out", str(tmp_path / "x"), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_file_that_is_no_agent_is_refused_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.zip"
    bad.write_text("not an agent")
    assert main(["evaluate", "--controllers", "sb3", "--controller-option", f"model={bad}", "--out",
                 str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: not a stable-baselines3 agent of SAC, PPO" in err and len(err.strip().splitlines()) == 1


def test_the_learning_curve_through_the_cli(tmp_path, capsys, monkeypatch):
    out = tmp_path / "lc"
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # where SB3's default logger would make its folder
    assert main(["learning-curve", "--days", "7,14", "--drl", "ppo", "--drl-steps", "2048", "--drl-checkpoints", "1",
                 "--workers", "1", "--out", str(out), "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text())
    block = results["scenarios"]["paper"]
    assert [r["days"] for r in block["imitation"]] == [7, 14]
    assert all(r["test_regret_pct"] > 0 for r in block["imitation"])
    assert block["agents"][0]["algorithm"] == "ppo" and block["agents"][0]["curve"][0]["steps"] == 2048
    assert (out / "figures" / "learning_curve.png").stat().st_size > 0
    printed = capsys.readouterr().out
    assert "| 7 | 1 |" in printed and "| PPO | 0 | 2,048 |" in printed
    assert not [p.name for p in scratch.iterdir() if p.name.startswith("SB3-")]  # no log folder left behind


@pytest.mark.parametrize("argv, message", [
    (["--days", "28,14"], "argument --days: '28,14'; allowed: increasing positive day counts"),
    (["--days", "all,14"], "allowed: increasing positive day counts"),
    (["--scenario", "heat-pump"], "--scenario 'heat-pump': the learning curve runs on ideal-heater and on/off "
                                  "heat-pump scenarios"),
    (["--drl", "dqn"], "argument --drl: 'dqn': unknown algorithm 'dqn'; allowed: a comma-separated list of sac, ppo"),
    (["--drl-steps", "100"], "--drl-steps sets the budget of the --drl agents: give --drl sac,ppo too"),
    (["--seeds", "0,0"], "allowed: distinct seeds"),
    (["--days", "400"], "--days 400: the scenario 'paper' has 306 training days"),
])
def test_the_learning_curve_refuses_bad_options_in_one_line(tmp_path, capsys, argv, message):
    assert main(["learning-curve", "--out", str(tmp_path / "lc"), "--workers", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_the_learning_curve_of_a_summer_scenario_runs_on_its_summer_days(tmp_path, capsys):
    assert main(["learning-curve", "--scenario", "summer", "--days", "93", "--workers", "1", "--out",
                 str(tmp_path / "lc")]) == 2  # its 92 summer training days, not the 306 heating ones
    assert "--days 93: the scenario 'summer' has 92 training days" in capsys.readouterr().err
