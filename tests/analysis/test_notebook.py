"""The post-processing notebook runs on a small synthetic study result."""
from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "studies" / "notebooks" / "postprocess.ipynb"


def _run(tmp_path, monkeypatch, ds):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    kernelspec = pytest.importorskip("jupyter_client.kernelspec")
    if "python3" not in kernelspec.find_kernel_specs():
        pytest.skip("no python3 Jupyter kernel (install ipykernel)")
    res = tmp_path / "quick"
    res.mkdir()
    ds.to_netcdf(res / "quick.nc")
    monkeypatch.setenv("PFCMC_RESULT", str(res / "quick.nc"))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    return nb


def _images(nb) -> int:
    return sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
               if "image/png" in o.get("data", {}))


def test_notebook_rebuilds_main_figures(tmp_path, monkeypatch):
    from pfcmc.analysis.synthetic import synthetic_study

    nb = _run(tmp_path, monkeypatch, synthetic_study(seed=1, failed=[(3, 0)]))
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    # figures: metrics, CN-AV, |E*| pdf, |E*| per set, AI, FI, reliability, convergence, calibration, gallery
    # (no per-set pdfs: 3 replicates per set)
    assert _images(nb) == 10
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "done samples: 35 of 36" in text


def test_notebook_runs_on_its_default_input_from_a_fresh_clone(monkeypatch, tmp_path):
    """Without PFCMC_RESULT the notebook reads the calibration dataset the repository ships."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    kernelspec = pytest.importorskip("jupyter_client.kernelspec")
    if "python3" not in kernelspec.find_kernel_specs():
        pytest.skip("no python3 Jupyter kernel (install ipykernel)")
    default = NOTEBOOK.parents[2] / "results" / "paper_calibration" / "paper_calibration.nc"
    assert default.exists()  # tracked in git: a fresh clone has it
    monkeypatch.delenv("PFCMC_RESULT", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "paper_calibration.nc" in text and "done samples: 36 of 36" in text
