"""The documentation site builds without a warning, with the API reference and the notebooks.

The build runs ``sphinx -b html -W --keep-going`` (as ``make docs`` does, warnings as errors) on
a copy of ``docs/`` and of what its pages read from outside it (``README.md``, ``examples/``,
``notebooks/``), so that the pages ``docs/conf.py`` generates go to the temporary directory:
nothing under the repository's ``docs/`` changes.  The toolbox itself is imported from the
repository.  The notebooks are not executed (``TOOLBOX_DOCS_EXECUTE`` is unset);
``tests/test_notebooks.py`` executes them.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

import toolbox.conditions

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: what the pages of docs/ read from the rest of the repository
OUTSIDE = ("README.md", "examples", "notebooks")


def _snapshot(path: Path) -> dict[str, int]:
    return {str(p.relative_to(path)): p.stat().st_mtime_ns for p in path.rglob("*")}


def _text(page: Path) -> str:
    """The page's text, without its tags."""
    return html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))


def _title(nb) -> str:
    first = next(c for c in nb.cells if c.cell_type == "markdown")
    return first.source.splitlines()[0].lstrip("#").strip()


@pytest.mark.slow  # 19-30 s (5 runs, 2 cores shared with other work), about 19 s of CPU: ~550 autodoc entries
def test_sphinx_build(tmp_path):
    src = tmp_path / "repo"
    shutil.copytree(ROOT / "docs", src / "docs", ignore=shutil.ignore_patterns("_build", "_generated"))
    for name in OUTSIDE:
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy)(ROOT / name, src / name)
    env = {k: v for k, v in os.environ.items() if k != "TOOLBOX_DOCS_EXECUTE"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    out = tmp_path / "html"
    before = _snapshot(ROOT / "docs")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q",
                           str(src / "docs"), str(out)], env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    assert _snapshot(ROOT / "docs") == before  # nothing written into the repository's docs/

    api = (out / "_generated" / "api.html").read_text()
    packages = ["toolbox"] + [f"toolbox.{p.parent.name}" for p in (ROOT / "toolbox").glob("*/__init__.py")]
    for pkg in packages:
        assert f'href="api_{pkg}.html"' in api, pkg
    conditions = out / "_generated" / "api_toolbox.conditions.html"
    assert 'id="toolbox.conditions.check"' in conditions.read_text()
    summary = toolbox.conditions.check.__doc__.splitlines()[0].replace("``", "")
    assert summary in _text(conditions)

    index = (out / "notebooks.html").read_text()
    downloads = {p.name for p in (out / "_downloads").glob("*/*.ipynb")}
    assert NOTEBOOKS
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        page = out / "_generated" / "notebooks" / f"{path.stem}.html"
        assert f'href="_generated/notebooks/{path.stem}.html"' in index, path.stem
        assert _title(nb) in _text(page), path.stem
        code = sum(1 for c in nb.cells if c.cell_type == "code")
        assert page.read_text().count('class="cell docutils container"') == code, path.stem
        assert path.name in downloads, path.stem
