"""The documentation builds with Sphinx, warnings as errors (API reference from the docstrings included)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("numpydoc")
    pytest.importorskip("pydata_sphinx_theme")
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(DOCS),
                          str(tmp_path / "html")], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-4000:]
    html = tmp_path / "html"
    page = (html / "api.html").read_text(encoding="utf-8")
    assert "Runtime" in page and "HvacilEnv" in page and "DayOptimizer" in page
    # The results pages are rendered from the results.json files: their figures are the files' own.
    reproduce = json.loads((DOCS / "results" / "reproduce.json").read_text())
    regret = reproduce["methods"]["imitation learning"]["objective_regret_pct"]
    assert f"{regret:.4g}" in (html / "results" / "reproduce.html").read_text(encoding="utf-8")
    compare = json.loads((DOCS / "results" / "compare.json").read_text())
    heavy = compare["scenarios"]["heavy-0.95 + time-of-use"]["methods"]["MPC (ar1-daily-high)"]
    assert f"{heavy['objective_regret_pct']:.4g}" in (html / "results" / "compare.html").read_text(encoding="utf-8")
    # Offline: math is typeset by the bundled MathJax, nothing is fetched from a CDN.
    model = (html / "model.html").read_text(encoding="utf-8")
    assert 'src="_static/mathjax/tex-chtml.js"' in model and "cdn." not in model
    assert (html / "_static" / "mathjax" / "tex-chtml.js").is_file()
