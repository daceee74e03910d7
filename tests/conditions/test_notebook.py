"""notebooks/04_gain_feasibility.ipynb executes (and asserts tight admits a superset)."""

from pathlib import Path

import pytest


@pytest.mark.slow
def test_notebook_04_executes():
    nbformat = pytest.importorskip("nbformat")
    from nbclient import NotebookClient

    path = Path(__file__).resolve().parents[2] / "notebooks" / "04_gain_feasibility.ipynb"
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=90, kernel_name="python3").execute()
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "tight feasible" in text
