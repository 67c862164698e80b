"""End-to-end: tiny real studies through the real stages (generator, deposit, metrics, mesh, FEM)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pfcmc.study import run, sample_polygons
from _study_fakes import strip

ROOT = Path(__file__).resolve().parents[2]


def tiny(**over):
    d = {
        "name": "tiny",
        "seed": 5,
        "replicates": 1,
        "mixture": {"cutoff": 2.36},
        "deposition": {"box": [50.0, 150.0], "window": [50.0, 40.0]},
        "fem": {"preset": "draft", "frequencies": [10.0]},
        "outputs": {"metrics": True, "modulus": False},
        "parameters": {"method": "grid", "values": {"deposition.friction": [0.0, 0.4]}},
    }
    d.update(over)
    return d


@pytest.mark.slow
def test_real_metrics_study_stores_geometry_that_remeasures_to_the_same_metrics(tmp_path):
    from pfcmc.microstructure.metrics import MetricsParams, measure_polygons
    import shapely

    ds = run(tiny(), tmp_path / "t", jobs=1)
    st = ds["status"].values
    assert set(st.ravel()) <= {"done", "failed"}
    assert (st == "done").any(), ds["reason"].values
    for i in range(ds.sizes["set"]):
        if st[i, 0] != "done":
            assert ds["reason"].values[i, 0]  # a failure says why
            continue
        polys = [shapely.Polygon(p) for p in sample_polygons(ds, i, 0)]
        win = tuple(float(ds[f"window_{k}"].values[i, 0]) for k in ("xmin", "ymin", "xmax", "ymax"))
        m = measure_polygons(polys, win, MetricsParams(film=0.06))
        assert m.values["AV"] == pytest.approx(float(ds["AV"].values[i, 0]), rel=1e-9)
        assert m.values["CN"] == pytest.approx(float(ds["CN"].values[i, 0]), rel=1e-9)
        assert 0 <= ds["AV"].values[i, 0] <= 100
    # metrics-only: nothing meshed or solved
    assert np.isnan(ds["time_mesh"].values).all() and np.isnan(ds["E_abs"].values).all()
    # common random numbers: the same aggregate set dropped in both sets (sizes as a multiset)
    if (st == "done").all():
        s0 = np.sort(ds["particle_size"].values[ds["particle_set"].values == 0])
        s1 = np.sort(ds["particle_size"].values[ds["particle_set"].values == 1])
        if ds["particle_n_vertices"].size and len(s0) == len(s1):
            np.testing.assert_array_equal(s0, s1)
    # re-running does nothing and gives the same dataset
    again = run(tiny(), tmp_path / "t", jobs=1)
    xr.testing.assert_identical(ds, again)


@pytest.mark.slow
def test_real_modulus_study_jobs1_equals_jobs2(tmp_path):
    pytest.importorskip("pfcmc.fem.presets")
    d = tiny(outputs={"metrics": True, "modulus": True},
             parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]}, replicates=3)
    a = run(d, tmp_path / "a", jobs=1)
    b = run(d, tmp_path / "b", jobs=2)
    xr.testing.assert_identical(strip(a), strip(b))
    done = a["status"].values == "done"
    assert done.any(), a["reason"].values
    E = a["E_abs"].values[done]
    # bounds: the skeleton is softer than solid stone (10,000 MPa) and stiffer than zero
    assert np.all((E > 0) & (E < 10_000.0))
    # adding a frequency reuses deposits and meshes; the frequencies are solved again as one group, and the
    # 10 Hz values move within the sweep's certified tolerance only
    d2 = dict(d, fem={"preset": "draft", "frequencies": [4.0, 10.0]})
    c = run(d2, tmp_path / "a", jobs=1)
    np.testing.assert_allclose(c["E_abs"].sel(frequency=10.0).values, a["E_abs"].sel(frequency=10.0).values,
                               rtol=2e-6)
    assert np.all(c["time_deposit"].values[done] == a["time_deposit"].values[done])


def test_quick_study_cli_writes_dataset_and_figure(tmp_path):
    """The README's main job, as a user runs it: every sample done, every pile settled, and the windows
    behave like a porous mixture (AV of a PFC, |E*| between the all-mortar and all-stone moduli)."""
    from pfcmc.cli import main

    out = tmp_path / "quick"
    assert main(["run", str(ROOT / "studies" / "quick.yaml"), "--out", str(out), "--jobs", "2"]) == 0
    assert (out / "quick.nc").exists() and (out / "quick.png").stat().st_size > 1000
    ds = xr.load_dataset(out / "quick.nc")
    assert (ds["status"].values == "done").all()
    assert (ds["deposit_settled"].values == 1).all()
    assert np.all((ds["AV"].values > 8) & (ds["AV"].values < 30))
    E = ds["E_abs"].values
    # below the stones' 10 GPa (a porous two-phase window is softer than its stiffer phase), and of the
    # order of the laboratory PFC's 1,300-1,600 MPa at 10 Hz: above 500 MPa (the coated-contact default
    # with a traction load gave 50-120 MPa on these windows)
    assert np.all((E > 500.0) & (E < 10_000.0))
    assert main(["run", str(ROOT / "studies" / "quick.yaml"), "--out", str(out)]) == 0  # nothing to do


# ---------------------------------------------------------------- a cluster that is a cluster
def _processes_cluster(n=2):
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)


def test_a_multi_process_dask_cluster_gives_the_joblib_dataset_with_the_real_stages(tmp_path):
    """Two worker processes of a dask LocalCluster, the real pipeline (the quick study): the same dataset as
    joblib's, variable for variable."""
    from pfcmc.study.runner import run

    a = run(ROOT / "studies" / "quick.yaml", tmp_path / "joblib", jobs=2)
    with _processes_cluster() as cluster:
        b = run(ROOT / "studies" / "quick.yaml", tmp_path / "dask", backend="dask", scheduler=cluster)
    assert (a["status"].values == "done").all()
    xr.testing.assert_identical(strip(a), strip(b))


def test_a_killed_worker_is_that_samples_failure_and_the_study_goes_on(tmp_path):
    import dask

    from pfcmc.study.runner import run
    from _study_fakes import fake_table_killer, study_dict

    # no retry of a task whose worker died, and one task at a time per worker (dask's default saturation
    # hands a one-thread worker a second, queued task, which its death would fail with the poisoned one)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}), _processes_cluster() as cluster:
        ds = run(study_dict(), tmp_path / "o", backend="dask", scheduler=cluster, stages=fake_table_killer())
    fr = ds["friction"].values
    st = ds["status"].values
    assert (st[fr == 0.7] == "failed").all() and (st[fr != 0.7] == "done").all()
    assert all(r.startswith("worker: KilledWorker") for r in ds["reason"].values[fr == 0.7].ravel())


def test_relative_out_dir_lands_where_the_parent_runs_and_workers_must_see_it(tmp_path, monkeypatch):
    """A relative --out is made absolute before the workers get it: the cache and pictures written by the
    workers are under the parent's folder; a folder the workers cannot see is refused by name."""
    from pfcmc.errors import StudyError
    from pfcmc.study import runner
    from _study_fakes import fake_table, study_dict

    monkeypatch.chdir(tmp_path)
    d = study_dict(outputs={"metrics": True, "modulus": True, "fields": False, "pictures": True})
    with _processes_cluster() as cluster:
        ds = runner.run(d, "rel/out", backend="dask", scheduler=cluster, stages=fake_table(picture=True))
        assert (ds["status"].values == "done").all()
        assert len(list((tmp_path / "rel" / "out" / "pictures").glob("*.png"))) == ds["status"].size
        assert any((tmp_path / "rel" / "out" / "cache").rglob("*.npz"))
        from dask.distributed import Client

        with Client(cluster, set_as_default=False) as client:
            with pytest.raises(StudyError, match="cannot write the study folder"):
                runner._check_workers_see(client, tmp_path / "nowhere")
