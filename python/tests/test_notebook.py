"""The example notebook executes headless and shows the summary, B(x) with the sets and the
trajectories (skipped when nbclient or ipykernel is not installed)."""

import pathlib

import pytest

NOTEBOOK = pathlib.Path(__file__).resolve().parents[1] / "examples" / "room.ipynb"


def test_room_notebook_executes():
    nbformat = pytest.importorskip("nbformat", reason="nbformat not installed")
    nbclient = pytest.importorskip("nbclient", reason="nbclient not installed")
    pytest.importorskip("ipykernel", reason="ipykernel not installed (no kernel to run on)")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    svg = [o["data"]["image/svg+xml"] for o in outputs if "image/svg+xml" in o.get("data", {})]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "form: tube" in text, "the certificate names its form"
    assert any("P(satisfy)" in h and "<svg" in h for h in html), "the summary with B"
    assert any("with the sets" in s for s in svg), "B(x) with the sets"
    assert any("step k" in s for s in svg), "the trajectories"
