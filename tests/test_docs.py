"""The documentation (issue 14 item 6): the Sphinx site (API reference through autodoc and
numpydoc, the Markdown guides through myst-parser, the pydata theme) builds with warnings as
errors, and every name of ``workbench.__all__`` has an entry in the API reference; the tutorial
notebook (jupytext text form, ``docs/tutorial.py``) runs from top to bottom in a Jupyter kernel."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import workbench

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(ROOT / "docs"), str(out)],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-5000:]
    return out


def test_sphinx_builds_with_warnings_as_errors_and_every_public_name_is_in_the_reference(site):
    api = (site / "api.html").read_text(encoding="utf-8")
    missing = [name for name in workbench.__all__ if f'id="workbench.{name}"' not in api]
    assert not missing, f"in workbench.__all__ but not in docs/api.rst: {missing}"
    for guide in ("rulebases", "mpc", "reports", "teaching", "plugins"):
        assert (site / f"{guide}.html").is_file(), guide


def test_every_guide_is_in_the_toctree():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for md in (ROOT / "docs").glob("*.md"):
        if md.stem != "index":
            assert f"\n{md.stem}\n" in index, f"docs/{md.name} is not in docs/index.md's toctree"


def test_the_tutorial_notebook_runs(tmp_path):
    import jupytext
    from nbclient import NotebookClient

    nb = jupytext.read(ROOT / "docs" / "tutorial.py")
    kinds = [c.cell_type for c in nb.cells]
    assert kinds.count("code") >= 8 and kinds.count("markdown") >= 6
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    assert "dlqr closed-loop poles" in outputs and "total error: fuzzy" in outputs
    assert (tmp_path / "tutorial_fuzzy.png").stat().st_size > 10_000
