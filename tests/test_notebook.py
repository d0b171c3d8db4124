"""The tutorial notebook (examples/tutorial.ipynb) executes, and says what the code does.

It is run top to bottom in a fresh kernel with nbclient, as a reader would run it; the checks read
its outputs (printed text and the viewer's HTML), so a cell that fails or a claim that changes fails here."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "examples" / "tutorial.ipynb"


def _text(cell) -> str:
    out = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream":
            out.append(o["text"])
        elif "data" in o:
            out.append(o["data"].get("text/plain", ""))
    return "".join(out)


def test_the_tutorial_runs_and_its_outputs_say_what_the_code_does(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=None, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not any(o.get("output_type") == "error" for o in c.outputs) for c in code)
    paper, viewer, gust, mujoco, lin, folder = code
    assert "completed at t = 10 s" in _text(paper)
    error_cm = float(re.search(r"final error ([0-9.]+) cm", _text(paper)).group(1))
    assert error_cm < 2.0  # the paper's tracking claim
    html = viewer.outputs[0]["data"]["text/html"]
    assert html.startswith("<iframe srcdoc=") and "viewer_page.html" in html  # the page itself, inline
    text = _text(gust)
    assert "rods:   slack_cable at t = 4 s" in text and "hybrid: completed at t = 10 s" in text
    both = float(re.search(r"taut again at ([0-9.]+) s", text).group(1))
    assert 4.8 < both < 4.9
    errors = [float(v) for v in re.findall(r"final error ([0-9.]+) cm", _text(mujoco))]
    assert len(errors) == 2 and abs(errors[0] / errors[1] - 1) < 0.05  # hybrid model and MuJoCo agree
    assert "(14, 14)" in _text(lin)
    assert "'summary.json', 'trajectory.npz', 'viewer.html'" in _text(folder)
