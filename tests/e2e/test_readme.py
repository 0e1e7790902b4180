"""The README is the front door: short, its quick start as CI reads it, and its one example runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_readme_is_an_entry_point():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    block = text.split("<!-- quickstart:begin -->")[1].split("<!-- quickstart:end -->")[0]
    commands = [line for line in block.splitlines() if line.strip() and not line.startswith("```")]
    assert len(commands) == 2 and "hvacil reproduce" in commands[0] and "pytest" in commands[1]
    for link in re.findall(r"\]\(((?:docs|CHANGELOG|CITATION)[^)#]*)\)", text):  # every link into the repository
        assert (README.parent / link).exists(), link


def test_the_readme_example_runs_as_written(tmp_path, monkeypatch, capsys):
    text = README.read_text(encoding="utf-8")
    example = text.split("## One example")[1].split("```python")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "README.md", "exec"), {})
    regret = float(capsys.readouterr().out.strip().splitlines()[-1])
    assert 0.0 < regret < 2.0  # the paper's network against the optimum on the 90 test days [%]
    from hvacil import Runtime

    runtime = Runtime.load(tmp_path / "policy.npz")
    assert runtime.decide(step=7, outdoor_temp_c=-4.0, indoor_temp_c=19.4, prices_cents_per_kwh=[2.5] * 24).power_kw > 0
