"""Sphinx configuration of hvacil's documentation (built in CI with warnings as errors)."""

import sys
from pathlib import Path

import hvacil

sys.path.insert(0, str(Path(__file__).resolve().parent / "_ext"))

project = "hvacil"
author = "the hvacil developers"
copyright = "2026, the hvacil developers"
release = hvacil.__version__
version = release

# Math is typeset by MathJax bundled with the docs (sphinx-mathjax-offline): they read the same offline.
extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "sphinx-mathjax-offline", "sphinx.ext.viewcode",
              "numpydoc", "myst_parser", "hvacil_results"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_heading_anchors = 3
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "none"  # the numpydoc sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
exclude_patterns = ["_build"]
html_theme = "pydata_sphinx_theme"
html_title = f"hvacil {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []
