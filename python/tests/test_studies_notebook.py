"""`python/examples/paper.ipynb` runs from top to bottom (nbclient) and draws its figure."""

from __future__ import annotations

import nbformat
from nbclient import NotebookClient

from conftest import ROOT


def test_the_paper_notebook_runs_and_draws_its_figure():
    path = ROOT / "python" / "examples" / "paper.ipynb"
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    png = ROOT / "target" / "notebooks" / "paper" / "paper-notebook.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    figures = eval(nb.cells[-1].outputs[0]["data"]["text/plain"])
    assert {"paper.svg", "topview.svg", "paper.png", "topview.png"} <= set(figures)
