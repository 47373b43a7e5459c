"""The example notebook runs top to bottom in a Jupyter kernel and shows what it says.

It is executed with nbclient (test extras) in a temporary directory; the
kernel inherits PYTHONPATH, so it imports this checkout.
"""
import os
import shutil

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _outputs(cell, mime):
    return [o.get("data", {}).get(mime, "") for o in cell.get("outputs", []) if "data" in o]


def test_example_notebook_runs_and_shows_table_scene_and_picture(tmp_path):
    src = os.path.join(ROOT, "examples", "notebook.ipynb")
    nb = nbformat.read(src, as_version=4)
    shutil.copy(src, tmp_path / "notebook.ipynb")
    env_path = os.environ.get("PYTHONPATH", "")
    os.environ["PYTHONPATH"] = ROOT + (os.pathsep + env_path if env_path else "")
    try:
        nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                resources={"metadata": {"path": str(tmp_path)}}).execute()
    finally:
        os.environ["PYTHONPATH"] = env_path
        if not env_path:
            del os.environ["PYTHONPATH"]
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert not [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    table = "".join(_outputs(code[0], "text/html"))
    assert "pinlocal-analysis" in table and "bifurcation" in table and "rank J(q0) / d_max" in table
    scene = "".join(_outputs(code[1], "text/html"))
    assert scene.startswith('<div class="pinlocal-scene"><iframe srcdoc=') and "pinlocal-legend" in scene
    # no warning in the notebook (IPython warns about HTML that starts with <iframe)
    assert not [o for o in code[1].get("outputs", []) if o.get("name") == "stderr"]
    own = "".join(o.get("text", "") for o in code[2].get("outputs", []))
    assert "smooth branch through q0" in own
    assert "srcdoc" in "".join(_outputs(code[2], "text/html"))
    assert _outputs(code[3], "image/png") and (tmp_path / "four_bar_motions.png").stat().st_size > 1000
