"""Sphinx configuration: the API reference (autodoc + numpydoc) and the Markdown guides
(myst-parser), pydata theme. Built with warnings as errors by tests/test_docs.py:

    python -m sphinx -W -b html docs docs/_build/html
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from workbench._version import __version__  # noqa: E402

project = "WMR control workbench"
author = "The WMR control workbench developers"
copyright = "2026, " + author
release = version = __version__

extensions = ["sphinx.ext.autodoc", "numpydoc", "myst_parser", "sphinx.ext.intersphinx"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "sweeps", "tuning", "**/.ipynb_checkpoints"]   # sweeps/, tuning/: generated study reports
html_theme = "pydata_sphinx_theme"
html_title = "WMR control workbench"

autodoc_typehints = "none"            # numpydoc's Parameters sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False   # classes list their documented methods themselves
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
myst_heading_anchors = 3
# Links from the guides to files of the repository outside docs/ (scenarios/, README.md …) are
# meant for readers of the repository on GitHub; in the built site they are not pages.
suppress_warnings = ["myst.xref_missing", "myst.header"]
intersphinx_mapping: dict[str, tuple[str, None]] = {}
