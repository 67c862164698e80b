"""Store: netCDF round trip, atomic sample files, stage cache, identities and seeds."""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from pfcmc.study import identity as ident
from pfcmc.study.cache import StageCache, pack, unpack
from pfcmc.study.runner import plan, run, status
from pfcmc.study.store import assemble, open_dataset, read_records, sample_path, write_dataset
from _study_fakes import fake_table, read_log, strip, study_dict


def test_netcdf_round_trip_is_identical(tmp_path):
    run(study_dict(), tmp_path / "a", jobs=1, stages=fake_table(fail_friction=0.7))
    p = plan(study_dict())
    recs = read_records(tmp_path / "a", p.ids)
    ds = assemble(p.study, p.sets, recs, p.coord_names)
    write_dataset(ds, tmp_path / "x.nc")
    back = open_dataset(tmp_path / "x.nc")
    xr.testing.assert_identical(ds, back)
    # every variable and coordinate carries units and long_name
    for name, v in back.variables.items():
        assert "units" in v.attrs and "long_name" in v.attrs, name
    assert back.attrs["study"] == p.study.source and back.attrs["seed"] == 7
    assert "numpy" in back.attrs["versions"] and back.attrs["pfcmc_version"]
    assert back["friction"].attrs["units"] == "1" and back["drop_height"].attrs["units"] == "mm"
    assert back["E_abs"].dims == ("set", "replicate", "frequency")
    assert back["E_abs"].attrs["units"] == "MPa"


def test_partial_store_reports_pending_samples(tmp_path):
    p = plan(study_dict())
    ds = assemble(p.study, p.sets, {}, p.coord_names)
    assert (ds["status"].values == "pending").all() and ds.sizes["particle"] == 0
    write_dataset(ds, tmp_path / "e.nc")
    xr.testing.assert_identical(ds, open_dataset(tmp_path / "e.nc"))


def test_pack_round_trip_and_non_finite_meta(tmp_path):
    arrays = {"a": np.arange(5.0), "b": np.array([[1, 2], [3, 4]], np.int64)}
    meta = {"x": float("nan"), "y": [1.5, float("inf")], "s": "text", "n": np.int64(3)}
    (tmp_path / "f.npz").write_bytes(pack(arrays, meta))
    a, m = unpack(tmp_path / "f.npz")
    assert np.isnan(m["x"]) and m["y"][1] == float("inf") and m["s"] == "text" and m["n"] == 3
    assert all(np.array_equal(a[k], arrays[k]) and a[k].dtype == arrays[k].dtype for k in arrays)
    with pytest.raises(TypeError):
        pack({"o": np.array([object()])}, {})


def test_corrupt_sample_file_is_recomputed(tmp_path):
    out = tmp_path / "c"
    ref = run(study_dict(), out, jobs=1, stages=fake_table())
    p = plan(study_dict())
    victim = sample_path(out, p.ids[3])
    victim.write_bytes(b"garbage")
    (out / "fake.nc").unlink()
    log = tmp_path / "log"
    again = run(study_dict(), out, jobs=1, stages=fake_table(log=log))
    assert sum(c == "measure" for c in read_log(log)) == 1  # only the corrupt one
    xr.testing.assert_identical(strip(ref), strip(again))


def test_records_of_another_seed_are_not_reused(tmp_path):
    out = tmp_path / "s"
    run(study_dict(), out, jobs=1, stages=fake_table())
    p8 = plan(study_dict(seed=8))
    assert read_records(out, p8.ids, seed=8) == {}
    assert status(out)["done"] == 12


def test_retry_failed_recomputes_only_failed(tmp_path):
    out = tmp_path / "rf"
    ds = run(study_dict(), out, jobs=1, stages=fake_table(fail_friction=0.4))
    assert (ds["status"].values == "failed").sum() == 4
    log = tmp_path / "log"
    ds2 = run(study_dict(), out, jobs=1, stages=fake_table(log=log), retry_failed=True)
    assert sum(c.startswith("deposit") for c in read_log(log)) == 4
    assert (ds2["status"].values == "done").all()


def test_stage_cache_atomic_and_ignores_corrupt_entries(tmp_path):
    c = StageCache(tmp_path)
    c.save("deposit", "k1", {"x": np.ones(3)}, {"t": 1.0})
    arr, meta = c.load("deposit", "k1")
    assert meta["t"] == 1.0 and np.array_equal(arr["x"], np.ones(3))
    assert not list(tmp_path.rglob("*.tmp"))
    c.path("deposit", "k2").write_bytes(b"\x00" * 10)
    assert c.load("deposit", "k2") is None
    assert StageCache(None).load("deposit", "k1") is None


def test_sample_identity_and_stage_keys():
    st = plan(study_dict())
    s = st.samples
    # 6 sets x 2 replicates, all distinct
    assert len(set(st.ids)) == 12
    # common random numbers: generate key depends on replicate only (same mixture/box/window)
    gen = {(x.set_index, x.replicate): x.keys["generate"] for x in s}
    assert all(gen[(i, r)] == gen[(0, r)] for i in range(6) for r in range(2))
    assert gen[(0, 0)] != gen[(0, 1)]
    # deposit keys differ across sets, meshes and solves chain on them
    assert len({x.keys["deposit"] for x in s}) == 12
    # the identity is the hash of the canonical parameters + replicate: recomputable independently
    import hashlib
    import json

    x = s[5]
    canon = json.dumps({"outputs": x.outputs, "params": st.sets[x.set_index].resolved, "replicate": x.replicate},
                       sort_keys=True, separators=(",", ":"))
    assert x.sample_id == hashlib.sha256(canon.encode()).hexdigest()
    # a frequency added changes the sample id, but not the deposit or mesh keys
    st2 = plan(study_dict(fem={"preset": "draft", "frequencies": [4.0, 10.0, 16.0]}))
    y = st2.samples[5]
    assert y.sample_id != x.sample_id
    assert y.keys["deposit"] == x.keys["deposit"] and y.keys["mesh"] == x.keys["mesh"]
    # ... and the 10 Hz solve of the group (4, 10, 16) is another one than that of (4, 10): keyed by its group
    assert y.keys["solve"][10.0] != x.keys["solve"][10.0]
    # another preset changes the mesh key but not the deposit key
    st3 = plan(study_dict(fem={"preset": "standard", "frequencies": [4.0, 10.0]}))
    assert st3.samples[5].keys["mesh"] != x.keys["mesh"] and st3.samples[5].keys["deposit"] == x.keys["deposit"]


def test_seed_sequences_depend_on_study_seed_and_key():
    k = ident.digest({"a": 1})
    a = np.random.default_rng(ident.seed_sequence(1, k)).random(4)
    b = np.random.default_rng(ident.seed_sequence(1, k)).random(4)
    c = np.random.default_rng(ident.seed_sequence(2, k)).random(4)
    d = np.random.default_rng(ident.seed_sequence(1, ident.digest({"a": 2}))).random(4)
    assert np.array_equal(a, b) and not np.array_equal(a, c) and not np.array_equal(a, d)


def test_canonical_json_is_order_and_type_stable():
    assert ident.canonical_json({"b": 1, "a": [np.float64(0.1), np.int64(2)]}) == '{"a":[0.1,2],"b":1}'
    assert ident.digest({"x": 1, "y": 2}) == ident.digest({"y": 2, "x": 1})
    with pytest.raises(ValueError):
        ident.canonical_json({"x": float("nan")})


def test_status_cli_and_run_cli(tmp_path, capsys, monkeypatch):
    from pfcmc.cli import main

    out = tmp_path / "cli"
    run(study_dict(), out, jobs=1, stages=fake_table(fail_friction=0.0))
    assert main(["status", str(out)]) == 0
    text = capsys.readouterr().out
    assert "8 done, 4 failed, 0 pending of 12" in text and "DepositionError" in text
    assert main(["status", str(tmp_path / "nothing")]) == 2


def test_run_cli_writes_dataset_and_figure_then_does_nothing(tmp_path, capsys):
    import yaml

    from pfcmc.cli import main

    f = tmp_path / "fake.yaml"
    f.write_text(yaml.safe_dump(study_dict()))
    out = tmp_path / "out"
    args = ["run", str(f), "--out", str(out), "--jobs", "1", "--stages", "_study_fakes:fake_table"]
    assert main(args) == 0
    assert (out / "fake.nc").exists() and (out / "fake.png").stat().st_size > 1000
    assert "12 done, 0 failed of 12" in capsys.readouterr().out
    mtime = (out / "fake.nc").stat().st_mtime_ns
    assert main(args) == 0
    assert "nothing to do" in capsys.readouterr().out
    assert (out / "fake.nc").stat().st_mtime_ns == mtime
    assert main(["run", str(f), "--stages", "nope:nothing"]) == 2  # a usage error
    assert main(["run", str(f), "--out", str(out), "--scheduler", "tcp://x:1"]) == 2


def test_undecodable_cache_entry_is_recomputed(tmp_path):
    """A cache entry written by an older format (decode fails) is a miss, not a failure."""
    from pfcmc.study.cache import StageCache

    out = tmp_path / "u"
    ref = run(study_dict(), out, jobs=1, stages=fake_table())
    p = plan(study_dict())
    cache = StageCache(out / "cache")
    for s in p.samples:
        cache.save("deposit", s.keys["deposit"], {"junk": np.zeros(1)}, {"format": "old"})
    for f in (out / "samples").iterdir():
        f.unlink()
    log = tmp_path / "log"
    again = run(study_dict(), out, jobs=1, stages=fake_table(log=log))
    assert sum(c.startswith("deposit") for c in read_log(log)) == 12
    assert (again["status"].values == "done").all()
    xr.testing.assert_identical(strip(ref), strip(again))


def test_varied_parameter_named_like_a_variable_gets_its_full_path(tmp_path):
    """Varying deposition.film must not clash with the per-sample 'film' variable."""
    st = study_dict(parameters={"method": "grid", "values": {"deposition.film": [0.0, 0.03]}})
    ds = run(st, tmp_path / "f", jobs=1, stages=fake_table())
    assert "deposition_film" in ds.coords and ds["deposition_film"].dims == ("set",)
    assert list(ds["deposition_film"].values) == [0.0, 0.03]
    assert ds["deposition_film"].attrs["units"] == "mm"
    assert "film" in ds.data_vars and ds["film"].dims == ("set", "replicate")


def test_run_cli_exits_3_naming_failures_and_counts_unsettled_piles(tmp_path, capsys):
    """A nightly script must notice: failed samples give exit code 3 (not 2, a usage error), the summary
    names the failing stage and error, and piles kept unsettled are counted by run and named by status."""
    import yaml

    from pfcmc.cli import main

    f = tmp_path / "fake.yaml"
    f.write_text(yaml.safe_dump(study_dict()))
    out = tmp_path / "out"
    rc = main(["run", str(f), "--out", str(out), "--jobs", "1", "--stages", "_study_fakes:fake_table_troubled"])
    text = capsys.readouterr().out
    assert rc == 3
    assert "8 done, 4 failed (4 x deposit: DepositionError) of 12" in text
    assert "4 done with a pile that hit the time cap unsettled" in text
    assert main(["status", str(out)]) == 0
    text = capsys.readouterr().out
    assert "4 done samples with a pile that hit the time cap unsettled: " in text
    ds = xr.load_dataset(out / "fake.nc")
    settled = ds["deposit_settled"].values
    fr = ds["friction"].values
    assert np.all(settled[fr == 0.7] == 0) and np.all(settled[fr == 0.4] == 1)
    assert ds["deposit_settled"].attrs["units"] == "1"


def test_on_unsettled_fail_records_the_reason_and_keep_is_the_default(tmp_path):
    """deposition.on_unsettled decides what an unsettled pile is: kept and flagged (default), or a failed
    sample with the reason; the policy is not in the pile's identity (the same cached pile either way)."""
    keep = run(study_dict(), tmp_path / "k", jobs=1, stages=fake_table(unsettled_friction=0.7))
    assert (keep["status"].values == "done").all()
    d = study_dict(deposition={"on_unsettled": "fail"})
    fail = run(d, tmp_path / "k", jobs=1, stages=fake_table(unsettled_friction=0.7))
    fr = fail["friction"].values
    assert (fail["status"].values[fr == 0.7] == "failed").all() and (fail["status"].values[fr != 0.7] == "done").all()
    assert all("time cap unsettled" in r for r in fail["reason"].values[fr == 0.7].ravel())
    # the keep study's identity is the one it had before the field existed
    assert "on_unsettled" not in plan(study_dict()).sets[0].resolved["deposition"]
    assert plan(study_dict()).samples[0].keys["deposit"] == plan(d).samples[0].keys["deposit"]


def test_a_second_run_on_the_same_folder_is_refused_and_a_stale_lock_taken_over(tmp_path):
    import json
    import socket
    import subprocess
    import sys

    from pfcmc.errors import StudyError

    out = tmp_path / "o"
    out.mkdir()
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (out / "run.lock").write_text(json.dumps({"pid": alive.pid, "host": socket.gethostname()}))
        with pytest.raises(StudyError, match="is being run by process"):
            run(study_dict(), out, jobs=1, stages=fake_table())
        assert not list(out.glob("samples/*"))  # nothing computed twice
    finally:
        alive.kill()
        alive.wait()
    # the holder is gone: its lock is taken over, the run completes and releases it
    ds = run(study_dict(), out, jobs=1, stages=fake_table())
    assert (ds["status"].values == "done").all() and not (out / "run.lock").exists()


def test_cli_takes_verbosity_after_the_subcommand_and_runs_without_a_bar(tmp_path, capsys):
    import yaml

    from pfcmc.cli import build_parser, main

    a = build_parser().parse_args(["status", "-vv", "x"])
    b = build_parser().parse_args(["-v", "status", "x"])
    c = build_parser().parse_args(["-q", "status", "x"])
    assert (a.verbose, b.verbose, c.quiet) == (2, 1, 1)
    f = tmp_path / "fake.yaml"
    f.write_text(yaml.safe_dump(study_dict()))
    rc = main(["run", str(f), "--out", str(tmp_path / "o"), "--jobs", "1", "--no-progress", "-q",
               "--stages", "_study_fakes:fake_table"])
    assert rc == 0 and "sample/s" not in capsys.readouterr().err


def test_stage_keys_hold_every_resolved_default_and_the_preset_contents():
    """A changed default or preset can never reuse an old pile or mesh: the keys digest the parameter
    objects the stages run with, not only what the study file wrote."""
    from dataclasses import fields

    from pfcmc.deposition.engine import DepositParams
    from pfcmc.fem.presets import PRESETS
    from pfcmc.meshing.mesher import MeshParams
    from pfcmc.study.stages import resolve_real

    s = plan(study_dict()).samples[0]
    dep = resolve_real("deposit", s.inputs)["deposition"]
    assert set(dep) == {f.name for f in fields(DepositParams)}
    mesh = resolve_real("mesh", s.inputs)
    assert set(mesh) == {f.name for f in fields(MeshParams)}
    draft = PRESETS["draft"][0].sizes
    assert mesh["sizes"]["h_bridge"] == draft.h_bridge and mesh["sizes"]["h_min"] == draft.h_min
    for group in ("box", "engine", "settling", "sizing"):
        assert set(dep[group]) == {f.name for f in fields(type(getattr(DepositParams(), group)))}
    assert "max_time" in dep["settling"] and "iterations" in dep["engine"]


def test_an_upgraded_library_changes_the_fingerprint_and_stored_samples_are_recomputed(tmp_path, monkeypatch):
    import importlib.metadata

    from pfcmc.study import identity

    before = identity.stage_fingerprint.__wrapped__("deposit")
    real_version = importlib.metadata.version
    monkeypatch.setattr(importlib.metadata, "version",
                        lambda name: "999.0" if name == "pymunk" else real_version(name))
    assert identity.stage_fingerprint.__wrapped__("deposit") != before
    assert identity.stage_fingerprint.__wrapped__("mesh") == identity.stage_fingerprint("mesh")  # no pymunk there
    monkeypatch.undo()
    # a study run, then run again by "other code": every sample is recomputed, none reused
    log = tmp_path / "log.txt"
    run(study_dict(), tmp_path / "o", jobs=1, stages=fake_table(log=log))
    n0 = read_log(log).count("solve 4 10")
    monkeypatch.setattr(identity, "stage_fingerprint", lambda stage: "other code")
    run(study_dict(), tmp_path / "o", jobs=1, stages=fake_table(log=log))
    assert read_log(log).count("solve 4 10") == 2 * n0


def test_report_names_unsettled_piles_and_degraded_metrics(tmp_path):
    from pfcmc.report import ReportParams, write_report

    ds = run(study_dict(), tmp_path / "o", jobs=1, stages=fake_table(unsettled_friction=0.7))
    md = write_report(ds, tmp_path / "rep", ReportParams(figures=False, delta=False, n_boot=10))
    text = md.read_text()
    assert "## Done samples with a flag" in text
    assert text.count("pile hit the time cap unsettled") == int((ds["friction"].values == 0.7).sum()) * 2


def test_a_window_of_floating_stones_says_why_its_network_metrics_are_nan():
    from pfcmc.study.runner import _degraded_metrics

    nan = float("nan")
    assert "every stone is floating" in _degraded_metrics({"CN": [nan, "1", ""], "FA": [100.0, "%", ""]})
    assert _degraded_metrics({"CN": [3.2, "1", ""], "FA": [5.0, "%", ""]}) == ""


@pytest.mark.parametrize("argv,says", [
    (["generate", "--seed", "-1"], None),  # argparse: exit 2 through SystemExit
    (["deposit", "--set", "{missing}"], "expected an existing file"),
    (["deposit", "--set", "{junk}"], "an AggregateSet saved by"),
    (["solve", "--mesh", "{junk}"], "a mesh .npz"),
    (["report", "{trunc}"], "study netCDF file written by"),
])
def test_cli_bad_inputs_are_one_line_errors(tmp_path, capsys, argv, says):
    from pfcmc.cli import main

    (tmp_path / "junk.npz").write_text("junk")
    d = tmp_path / "trunc"
    d.mkdir()
    (d / "trunc.nc").write_bytes(b"CDF\x01" + b"\x00" * 100)
    paths = {"missing": str(tmp_path / "missing.npz"), "junk": str(tmp_path / "junk.npz"), "trunc": str(d)}
    argv = [a.format(**paths) for a in argv]
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse refuses the value before any work
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1
    if says:
        assert says in err


def test_fresh_resumed_repaired_and_shared_cache_runs_store_the_same_values(tmp_path):
    """A sample's frequencies are solved as one group, keyed by the group: a resumed run, a repaired cache
    entry and a folder holding another study's cache give a dataset identical to a fresh run."""
    import shutil

    d = study_dict()
    fresh = run(d, tmp_path / "fresh", jobs=1, stages=fake_table(group_sensitive=True))
    # resumed: half of the records gone
    shutil.copytree(tmp_path / "fresh", tmp_path / "resumed")
    for f in sorted((tmp_path / "resumed" / "samples").glob("*.npz"))[::2]:
        f.unlink()
    resumed = run(d, tmp_path / "resumed", jobs=1, stages=fake_table(group_sensitive=True))
    # repaired: a solve entry gone from the cache and its sample's record too
    shutil.copytree(tmp_path / "fresh", tmp_path / "repaired")
    next((tmp_path / "repaired" / "cache" / "solve").rglob("*.npz")).unlink()
    for f in (tmp_path / "repaired" / "samples").glob("*.npz"):
        f.unlink()
    repaired = run(d, tmp_path / "repaired", jobs=1, stages=fake_table(group_sensitive=True))
    # shared: a folder holding the cache of a study with other frequencies
    other = study_dict(name="other", fem={"preset": "draft", "frequencies": [4.0, 10.0, 16.0]})
    run(other, tmp_path / "shared", jobs=1, stages=fake_table(group_sensitive=True))
    shutil.rmtree(tmp_path / "shared" / "samples")
    shared = run(d, tmp_path / "shared", jobs=1, stages=fake_table(group_sensitive=True))
    for ds in (resumed, repaired, shared):
        xr.testing.assert_identical(strip(fresh), strip(ds))


def test_the_generator_resolved_once_per_set_is_what_each_replicate_resolves_to_alone():
    """Planning resolves a set's generator once for all its replicates: the memo must give, replicate by
    replicate, the sizing the generator's own rule gives (only the replicate differs)."""
    from dataclasses import asdict

    from pfcmc.aggregates.generator import GeneratorParams
    from pfcmc.deposition.engine import first_set_area, sized_set
    from pfcmc.study.stages import _deposit_params_of, _generator_params, resolve_real

    samples = plan({**study_dict(), "replicates": 3}).samples
    for s in samples:
        g = s.inputs["generate"]
        direct = asdict(sized_set(GeneratorParams(**_generator_params(g)), first_set_area(_deposit_params_of(g))))
        got = resolve_real("generate", s.inputs)
        assert got == {**direct, "replicate": s.replicate}
        got["cutoff"] = -1.0  # the caller's copy: the memo is not changed through it
        assert resolve_real("generate", s.inputs)["cutoff"] == direct["cutoff"]
    assert len({str(s.keys["generate"]) for s in samples}) == 3
