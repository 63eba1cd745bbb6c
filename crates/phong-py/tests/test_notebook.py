"""The tour notebook runs, and each cell tagged "image" shows an image."""

import pytest

from conftest import ROOT

NOTEBOOK = ROOT / "examples" / "python" / "tour.ipynb"


def test_the_tour_runs_and_shows_its_images():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3", cwd=str(NOTEBOOK.parent)).execute()
    tagged = [c for c in notebook.cells if "image" in c.metadata.get("tags", [])]
    assert len(tagged) >= 6
    for cell in tagged:
        kinds = [o.get("data", {}).keys() for o in cell.outputs if o.output_type in ("execute_result", "display_data")]
        assert any("image/png" in k for k in kinds), cell.source[:80]
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
