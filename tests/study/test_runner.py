"""Runner orchestration with fake stages: determinism across workers/backends, caching,
resume after SIGKILL, failures, simulate-only-what-is-asked, common random numbers."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pfcmc.study import run
from pfcmc.study.runner import plan, status
from pfcmc.study.store import sample_polygons
from _study_fakes import fake_generate, fake_table, no_attrs, read_log, strip, study_dict

HERE = Path(__file__).parents[1]  # the helper modules (_study_fakes)


def _run(tmp, name, jobs=1, log=None, **kw):
    d = study_dict(**kw.pop("study", {}))
    return run(d, tmp / name, jobs=jobs, stages=fake_table(log=log, **kw))


def test_jobs1_jobs2_and_dask_give_identical_datasets(tmp_path):
    a = _run(tmp_path, "j1", jobs=1, fail_friction=0.7)
    b = _run(tmp_path, "j2", jobs=2, fail_friction=0.7)
    xr.testing.assert_identical(strip(a), strip(b))
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as cluster:
        d = run(study_dict(), tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address,
                stages=fake_table(fail_friction=0.7))
    xr.testing.assert_identical(strip(a), strip(d))
    # the comparison is not vacuous: a different study seed changes the data
    c = run(study_dict(seed=8), tmp_path / "seed8", jobs=1, stages=fake_table(fail_friction=0.7))
    assert not no_attrs(strip(a)).identical(no_attrs(strip(c)))


@pytest.mark.parametrize("address,says", [("foo://bar", "unknown address scheme"), ("tcp://127.0.0.1:9", "Timed out")])
def test_an_unreachable_scheduler_is_a_config_error_naming_it_and_nothing_is_written(tmp_path, address, says):
    import dask
    import distributed  # noqa: F401  (its defaults in dask's config before one of them is changed)

    from pfcmc.errors import ConfigError

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(ConfigError) as e:
            run(study_dict(), tmp_path / "d", backend="dask", scheduler=address, stages=fake_table())
    assert e.value.field == "scheduler" and e.value.value == address and says in str(e.value)
    assert not list((tmp_path / "d").glob("samples/*"))  # no sample was recorded as failed


def test_failed_sample_is_recorded_and_the_sweep_goes_on(tmp_path):
    ds = _run(tmp_path, "f", fail_friction=0.4)
    st = ds["status"].values
    fr = ds["friction"].values
    assert (st[fr == 0.4] == "failed").all() and (st[fr != 0.4] == "done").all()
    reasons = ds["reason"].values[fr == 0.4].ravel()
    assert all(r.startswith("deposit: DepositionError: fake pile too short") for r in reasons)
    assert np.isnan(ds["E_abs"].values[fr == 0.4]).all()
    assert np.isfinite(ds["E_abs"].values[fr != 0.4]).all()
    s = status(tmp_path / "f")
    assert (s["done"], s["failed"], s["pending"]) == (8, 4, 0)


def test_mesh_failure_keeps_metrics_and_names_the_stage(tmp_path):
    ds = _run(tmp_path, "mf", fail_mesh=True)
    assert (ds["status"].values == "failed").all()
    assert all(r == "mesh: MeshError: fake: nothing connects top to bottom" for r in ds["reason"].values.ravel())
    # the microstructure and its metrics are still stored (only the FEM part is missing)
    assert np.isfinite(ds["AV"].values).all() and np.isnan(ds["E_abs"].values).all()
    assert ds.sizes["particle"] > 0


def test_stage_times_are_accounted_to_their_own_stage(tmp_path):
    d = study_dict(replicates=1, parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]})
    ds = run(d, tmp_path / "t", jobs=1, stages=fake_table(gen_sleep=0.5))
    assert ds["time_generate"].values[0, 0] >= 0.5
    assert ds["time_deposit"].values[0, 0] < 0.5  # the generation it waited for is not its own time
    assert np.isfinite(ds["time_mesh"].values).all() and np.isfinite(ds["time_solve"].values).all()


def test_finished_study_run_again_computes_nothing(tmp_path):
    log = tmp_path / "calls.log"
    a = _run(tmp_path, "r", log=log)
    n = len(read_log(log))
    assert n > 0
    b = _run(tmp_path, "r", log=log)
    assert len(read_log(log)) == n  # no stage ran
    xr.testing.assert_identical(a, b)


def test_adding_a_frequency_reuses_deposits_and_meshes(tmp_path):
    log = tmp_path / "calls.log"
    _run(tmp_path, "fq", log=log, study={"fem": {"preset": "draft", "frequencies": [10.0]}})
    first = read_log(log)
    assert sum(x.startswith("mesh") for x in first) == 12
    open(log, "w").close()
    ds = _run(tmp_path, "fq", log=log, study={"fem": {"preset": "draft", "frequencies": [4.0, 10.0, 16.0]}})
    calls = read_log(log)
    assert not any(c.startswith(("generate", "deposit", "mesh")) for c in calls), calls
    # the piles and meshes are reused; the three frequencies are solved as one group (their cached values
    # are keyed by it: tests/test_store.py, fresh / resumed / repaired runs)
    assert [c for c in calls if c != "measure"] == ["solve 4 10 16"] * 12
    ref = _run(tmp_path, "fq_ref", study={"fem": {"preset": "draft", "frequencies": [4.0, 10.0, 16.0]}})
    xr.testing.assert_identical(no_attrs(strip(ds)), no_attrs(strip(ref)))


def test_metrics_only_study_never_meshes_or_solves(tmp_path):
    log = tmp_path / "calls.log"
    ds = _run(tmp_path, "m", log=log, study={"outputs": {"modulus": False}})
    calls = read_log(log)
    assert not any(c.startswith(("mesh", "solve")) for c in calls)
    assert sum(c == "measure" for c in calls) == 12
    assert np.isnan(ds["E_abs"].values).all() and np.isfinite(ds["AV"].values).all()


def test_modulus_only_study_never_measures(tmp_path):
    log = tmp_path / "calls.log"
    ds = _run(tmp_path, "e", log=log, study={"outputs": {"metrics": False}})
    assert not any(c == "measure" for c in read_log(log))
    assert np.isnan(ds["AV"].values).all() and np.isfinite(ds["E_abs"].values).all()


def test_common_random_numbers_same_aggregates_in_every_set(tmp_path):
    ds = _run(tmp_path, "crn")
    for r in range(2):
        sizes = [np.sort(ds["particle_size"].values[(ds["particle_set"].values == s)
                                                    & (ds["particle_replicate"].values == r)])
                 for s in range(6)]
        assert all(np.array_equal(sizes[0], x) for x in sizes[1:])
    s0 = ds["particle_size"].values[(ds["particle_set"].values == 0) & (ds["particle_replicate"].values == 0)]
    s1 = ds["particle_size"].values[(ds["particle_set"].values == 0) & (ds["particle_replicate"].values == 1)]
    assert len(s0) != len(s1) or not np.array_equal(s0, s1)


def test_results_do_not_depend_on_set_order(tmp_path):
    a = _run(tmp_path, "o1")
    rev = {"method": "grid", "values": {"deposition.drop_height": [10.0, 0.0], "deposition.friction": [0.7, 0.4, 0.0]}}
    b = _run(tmp_path, "o2", study={"parameters": rev})
    for i in range(6):
        j = int(np.flatnonzero((b["friction"].values == a["friction"].values[i])
                               & (b["drop_height"].values == a["drop_height"].values[i]))[0])
        assert a["sample_id"].values[i].tolist() == b["sample_id"].values[j].tolist()
        np.testing.assert_array_equal(a["E_abs"].values[i], b["E_abs"].values[j])
        np.testing.assert_array_equal(a["AV"].values[i], b["AV"].values[j])


def test_stored_geometry_redraws_the_packing(tmp_path):
    """Ragged vertex arrays give back exactly the deposited outlines (independent recomputation)."""
    ds = _run(tmp_path, "g")
    p = plan(study_dict())
    s = p.samples[3]  # set 1, replicate 1
    from pfcmc.study.identity import seed_sequence

    aggs = fake_generate(s.inputs["generate"], seed_sequence(s.seed, s.seed_keys["generate"]))
    from _study_fakes import fake_deposit

    pack = fake_deposit(aggs, s.inputs["deposit"], None)
    polys = sample_polygons(ds, s.set_index, s.replicate)
    assert len(polys) == pack.n
    for a, b in zip(polys, pack.polygons):
        np.testing.assert_array_equal(a, b)
    assert ds["window_xmax"].values[s.set_index, s.replicate] == pack.window[2]


def test_fields_give_particle_stress_and_mechanical_floating(tmp_path):
    ds = _run(tmp_path, "fld", study={"outputs": {"fields": True}})
    ps = ds["particle_stress"].values
    assert np.isfinite(ps).all()
    # independent check of FA_mech for one sample: share of particles below 0.05 MPa at the lowest frequency
    m = (ds["particle_set"].values == 0) & (ds["particle_replicate"].values == 0)
    n = int(m.sum())
    expect = 100.0 * np.mean(np.linspace(0, 1, n) * 4.0 < 0.05)
    assert ds["FA_mech"].values[0, 0] == pytest.approx(expect)


def test_pictures_only_when_asked(tmp_path):
    _run(tmp_path, "np", picture=True)
    assert not (tmp_path / "np" / "pictures").exists()
    d = study_dict(outputs={"pictures": True}, replicates=1,
                   parameters={"method": "list", "sets": [{"deposition.friction": 0.4}]})
    run(d, tmp_path / "pic", jobs=1, stages=fake_table(picture=True))
    assert [p.name for p in (tmp_path / "pic" / "pictures").iterdir()] == ["set000_r000.png"]


_KILL_SCRIPT = """
import sys
sys.path.insert(0, {here!r})
from _study_fakes import fake_table, study_dict
from pfcmc.study import run
run(study_dict(), {out!r}, jobs={jobs}, stages=fake_table(sleep=0.25))
"""


@pytest.mark.parametrize("jobs", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_sigkill_and_resume_gives_the_uninterrupted_dataset(tmp_path, jobs):
    out = tmp_path / "killed"
    script = _KILL_SCRIPT.format(here=str(HERE), out=str(out), jobs=jobs)
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    samples = out / "samples"
    t0 = time.time()
    while time.time() - t0 < 60:
        n = len(list(samples.glob("*.npz"))) if samples.exists() else 0
        if n >= 3:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(list(samples.glob("*.npz")))
    assert 3 <= done_before < 12, done_before
    assert not (out / "fake.nc").exists()
    assert status(out)["pending"] == 12 - done_before
    log = tmp_path / "resume.log"
    resumed = run(study_dict(), out, jobs=1, stages=fake_table(log=log))
    # only the unfinished samples were recomputed
    assert sum(c.startswith("deposit") for c in read_log(log)) <= 12 - done_before
    ref = run(study_dict(), tmp_path / "ref", jobs=1, stages=fake_table())
    xr.testing.assert_identical(strip(resumed), strip(ref))
    assert not list(out.rglob("*.tmp"))


def test_a_dataset_older_than_its_records_is_reassembled_and_the_report_says_so(tmp_path):
    # a run that stopped between writing its last records and the assembly: every sample is stored, the
    # dataset is the one before (here: a failed sample since retried); the next run must not return it
    from pfcmc.report import ReportParams, build_report
    from pfcmc.study.store import read_record, sample_path, write_record

    out = tmp_path / "s"
    first = run(study_dict(), out, jobs=1, stages=fake_table(fail_friction=0.4))
    ids, st = first["sample_id"].values.ravel(), first["status"].values.ravel()
    failed = [str(i) for i, s in zip(ids, st) if s == "failed"]
    assert failed
    done = run(study_dict(), tmp_path / "ok", jobs=1, stages=fake_table())
    for sid in failed:  # the retried records land, the run stops before the assembly
        write_record(out, read_record(sample_path(tmp_path / "ok", sid)))
    md = build_report(out, tmp_path / "rep", ReportParams(figures=False, delta=False, n_boot=0)).read_text()
    assert f"**Out of date:** {len(failed)} sample record(s)" in md and "pfcmc run" in md
    again = run(study_dict(), out, jobs=1, stages=fake_table())
    xr.testing.assert_identical(strip(again), strip(done))  # reassembled from the records, nothing recomputed
    md = build_report(out, tmp_path / "rep2", ReportParams(figures=False, delta=False, n_boot=0)).read_text()
    assert "Out of date" not in md


def test_a_big_study_shows_its_planning_progress_and_a_small_one_does_not(capsys):
    from pfcmc.study.runner import PLAN_PROGRESS_MIN

    big = plan({**study_dict(), "replicates": PLAN_PROGRESS_MIN}, progress=True)
    assert len(big.samples) == PLAN_PROGRESS_MIN * len(plan(study_dict()).sets)
    err = capsys.readouterr().err
    assert "planning" in err and f"{len(big.samples)}/{len(big.samples)}" in err
    plan({**study_dict(), "replicates": 2}, progress=True)
    assert "planning" not in capsys.readouterr().err
