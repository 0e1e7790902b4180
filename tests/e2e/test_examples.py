import runpy

import pytest
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_custom_controller_example_runs(capsys):
    runpy.run_path(str(EXAMPLES / "custom_controller.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "| mine |" in out and "| optimum |" in out


def test_numpy_deployment_example_runs(tmp_path, capsys, monkeypatch, train_days):
    import sys

    from hvacil.learning.labelling import label_days
    from hvacil.experiments.reproduce import train_policy
    from hvacil.params import PAPER
    from hvacil.learning.network import TrainingSettings

    policy = train_policy(label_days(train_days[:5], PAPER, progress=False), TrainingSettings(max_epochs=2))
    path = policy.save(tmp_path / "policy.npz")
    monkeypatch.setattr(sys, "argv", ["run_policy_without_torch.py", str(path)])
    runpy.run_path(str(EXAMPLES / "run_policy_without_torch.py"), run_name="__main__")
    assert "heat pump power for the coming hour:" in capsys.readouterr().out


def test_zone_log_example_is_fitted_as_the_readme_says(tmp_path, monkeypatch, capsys):
    import sys

    from hvacil.cli import main

    log = tmp_path / "zone_log.csv"
    monkeypatch.setattr(sys, "argv", ["make_zone_log.py", str(log)])
    runpy.run_path(str(EXAMPLES / "make_zone_log.py"), run_name="__main__")
    assert main(["fit-zone", "--log", str(log), "--efficiency", "2.5", "--out", str(tmp_path / "my_house.toml")]) == 0
    import json

    fitted = json.loads((tmp_path / "my_house_fit.json").read_text())["parameters"]
    truth = {"air_capacity_kwh_per_k": 0.6, "mass_capacity_kwh_per_k": 8.0, "air_mass_resistance_k_per_kw": 0.3,
             "air_outdoor_resistance_k_per_kw": 4.0}
    for name, value in truth.items():
        assert fitted[name] == pytest.approx(value, rel=0.05), name


def test_gym_example_runs(capsys):
    pytest.importorskip("gymnasium")
    runpy.run_path(str(EXAMPLES / "gym_agents.py"), run_name="__main__")
    lines = {line.split("|")[1].strip(): float(line.split("|")[2]) for line in capsys.readouterr().out.splitlines()
             if line.startswith("| random") or line.startswith("| greedy")}
    assert lines["greedy one-step (hvacil)"] > lines["random"]  # the rule beats random power on real days


def test_every_example_parameter_file_reads_as_its_scenario_says():
    """The example parameter files are the packaged scenarios' buildings (the commands in their first lines use
    them), and each unit is what its comment names."""
    from pathlib import Path

    from hvacil.experiments.scenario import packaged_scenarios
    from hvacil.params import read_parameters

    folder = Path(__file__).resolve().parents[2] / "examples"
    scenarios = packaged_scenarios()
    files = {p.name: read_parameters(p) for p in sorted(folder.glob("*.toml"))}
    assert set(files) == {"carrier_30aw015.toml", "daikin_edla14d3w1.toml", "paper_house_reversible.toml",
                          "heavy_house_reversible_tou.toml"}
    assert files["paper_house_reversible.toml"] == scenarios["whole year"].params
    assert files["heavy_house_reversible_tou.toml"] == scenarios["heavy-0.95 summer + time-of-use"].params
    assert files["daikin_edla14d3w1.toml"].equipment.cools and not files["carrier_30aw015.toml"].equipment.cools
