"""Every design notebook executes from top to bottom (nbclient, fresh kernel)."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))

#: What each notebook must print (its own checks), and how many figures it must show at least.
EXPECT = {
    "01_attitude_control": (["largest increase of V", "widget update"], 6),
    "02_orbital_models": (["max |psi - e sin psi - M|"], 6),
    "04_gain_feasibility": (["tight feasible"], 1),
    "05_equilibrium_selection": (["hit rate"], 3),
    "08_collision_avoidance": (["escape bound", "head-on closing speeds braking cannot stop"], 4),
    "09_design_loop": (["design loop complete", "covers the scenario: True"], 3),
}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    images = sum(1 for o in outputs if "image/png" in o.get("data", {}))
    needles, min_images = EXPECT.get(path.stem, ([], 1))
    for needle in needles:
        assert needle in text, needle
    assert images >= min_images
