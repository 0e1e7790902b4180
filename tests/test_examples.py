import runpy
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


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
