"""The package's layers, enforced: import-linter's contracts in pyproject.toml, and what they must catch."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _lint(config: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import lint_imports; "
                           f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True, no_logo=True))"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_the_layers_and_the_acyclic_contracts_hold():
    out = _lint(ROOT / "pyproject.toml")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "hvacil's layers KEPT" in out.stdout and "no import cycles inside a part KEPT" in out.stdout


def test_the_layers_contract_names_an_upward_import(tmp_path):
    """The same contracts with the layers of control and evaluation swapped: control's import of the runtime below
    it is fine, but evaluation now sits under control, which it imports (the simulator runs controllers)."""
    text = (ROOT / "pyproject.toml").read_text()
    swapped = text.replace('    "evaluation",\n    "control",\n', '    "control",\n    "evaluation",\n')
    assert swapped != text
    config = tmp_path / "pyproject.toml"
    config.write_text(swapped)
    out = _lint(config)
    assert out.returncode == 1
    assert "hvacil.evaluation is not allowed to import hvacil.control" in out.stdout
    assert re.search(r"- hvacil\.evaluation\.simulation -> hvacil\.control\.base", out.stdout), out.stdout
