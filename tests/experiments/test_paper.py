"""The paper's calibration/validation tables (pfcmc.experiments.paper) on synthetic studies with known answers.

The synthetic model (pfcmc.analysis.synthetic) is E_f(Phi, DH) = lab_f (1 + g)
with g = c ((Phi - Phi*) / s_Phi)^2 + c ((DH - DH*) / s_DH)^2, plus metric
slopes and noise. Without noise and slopes, a set's mean lies in the band
lab_f +- std_f exactly when g <= std_f / lab_f: the expected matching sets
follow from the model, not from the code under test.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from pfcmc.experiments import paper
from pfcmc.analysis.lab import LabTable, paper_lab
from pfcmc.analysis.synthetic import synthetic_study
from pfcmc.cli import main
from pfcmc.errors import ConfigError

PHI = (0.0, 0.35, 0.40, 0.70)
DH = (0.0, 10.0, 15.0)
BEST, CURV, SCALES = (0.45, 8.0), 0.15, (0.35, 7.5)
ZERO = {"AV": 0.0, "ACL": 0.0, "theta_N": 0.0}


def _g():
    phi, dh = np.meshgrid(PHI, DH, indexing="ij")
    return (CURV * (((phi - BEST[0]) / SCALES[0]) ** 2 + ((dh - BEST[1]) / SCALES[1]) ** 2)).ravel()


def _noise_free(**kw):
    return synthetic_study(PHI, DH, noise=0.0, slopes=ZERO, best=BEST, curvature=CURV, scales=SCALES, **kw)


def test_sets_inside_the_band_are_those_the_model_puts_there():
    ds = _noise_free()
    pairs = paper.pair_table(ds)
    m = paper.matches(pairs)
    g = _g()
    lab = paper_lab()
    for f, mean, std in zip(lab.frequency, lab.mean, lab.std):
        expected = set(np.flatnonzero(g <= std / mean - 1e-12).tolist())
        assert expected, "the synthetic design must put some set in the band"
        got = m[m["frequency"] == f]
        assert set(got["set"]) == expected
        assert (got["kind"] == "inside").all()
        # ordered by distance to the lab mean
        assert list(got["z"].abs()) == sorted(got["z"].abs())
        # the set means are the model values, the spread is zero
        np.testing.assert_allclose(got["E_mean"], mean * (1 + g[got["set"]]), rtol=1e-12)
        np.testing.assert_allclose(got["E_std"], 0.0, atol=1e-9)
        assert pairs[f"inside_{f:g}Hz"].sum() == len(expected)


def test_closest_set_when_none_is_inside():
    ds = _noise_free()
    lab = LabTable((4.0, 10.0, 16.0), (5000.0, 6000.0, 7000.0), (100.0, 100.0, 100.0))
    m = paper.matches(paper.pair_table(ds, lab))
    assert len(m) == 3 and (m["kind"] == "closest").all()
    # every set lies below the shifted lab means: the closest is the stiffest, largest g
    assert set(m["set"]) == {int(np.argmax(_g()))}


def test_means_stds_and_counts_skip_failed_samples():
    ds = synthetic_study(PHI, DH, noise=60.0, seed=3, failed=[(2, 1), (5, 0), (5, 2)])
    tab = paper.set_summary(ds)
    E = ds["E_abs"].values
    st = ds["status"].values
    for s in range(len(tab)):
        vals = [E[s, r, 1] for r in range(E.shape[1]) if st[s, r] == "done"]
        assert tab.loc[s, "E_n_10Hz"] == len(vals) == tab.loc[s, "n_done"]
        assert tab.loc[s, "E_mean_10Hz"] == pytest.approx(sum(vals) / len(vals), rel=1e-12)
        if len(vals) >= 2:
            mu = sum(vals) / len(vals)
            sd = (sum((v - mu) ** 2 for v in vals) / (len(vals) - 1)) ** 0.5
            assert tab.loc[s, "E_std_10Hz"] == pytest.approx(sd, rel=1e-9)
        else:
            assert np.isnan(tab.loc[s, "E_std_10Hz"])
        av = [ds["AV"].values[s, r] for r in range(E.shape[1]) if st[s, r] == "done"]
        assert tab.loc[s, "AV_mean"] == pytest.approx(np.mean(av), rel=1e-12)


def test_matching_metrics_pool_the_matched_sets():
    ds = _noise_free(n_replicates=4, seed=1)
    m = paper.matches(paper.pair_table(ds))
    mm = paper.matching_metrics(ds, m)
    for _, row in mm.iterrows():
        sets = [int(s) for s in row["sets"].split()]
        assert sets == sorted(m[m["frequency"] == row["frequency"]]["set"])
        for name in ("AV", "CN", "ACL"):
            v = ds[name].values[sets].ravel()
            assert row[f"{name}_mean"] == pytest.approx(v.mean(), rel=1e-12)
            assert row[f"{name}_std"] == pytest.approx(v.std(ddof=1), rel=1e-9)
        assert row["n"] == 4 * len(sets)


def test_regression_recovers_the_known_slope():
    # flat surface (curvature 0): |E*| = lab - 30 (AV - 20) + noise, nothing else depends on AV
    ds = synthetic_study(PHI, DH, n_replicates=10, noise=10.0, curvature=0.0,
                         slopes={"AV": -30.0, "ACL": 0.0, "theta_N": 0.0}, seed=4)
    reg = paper.regressions(ds)
    for f in (4.0, 10.0, 16.0):
        r = reg[(reg["frequency"] == f) & (reg["predictor"] == "AV")].iloc[0]
        assert r["slope_lo"] < -30.0 < r["slope_hi"]
        assert r["r2"] > 0.8 and r["n"] == 120
        a = reg[(reg["frequency"] == f) & (reg["predictor"] == "ACL")].iloc[0]
        assert abs(a["slope"]) < 3 * (a["slope_hi"] - a["slope_lo"])  # no real ACL effect


def test_cli_writes_markdown_and_csv(tmp_path):
    ds = _noise_free()
    nc = tmp_path / "syn.nc"
    ds.to_netcdf(nc)
    assert main(["paper", "band", str(nc), "--out", str(tmp_path / "band"), "--title", "T"]) == 0
    md = (tmp_path / "band.md").read_text()
    csv = pd.read_csv(tmp_path / "band.csv")
    assert len(csv) == ds.sizes["set"]
    assert md.startswith("# T") and "inside" in md and "MPa/%" in md
    assert main(["paper", "sets", str(nc), "--out", str(tmp_path / "sets")]) == 0
    s = pd.read_csv(tmp_path / "sets.csv")
    np.testing.assert_allclose(s["E_mean_10Hz"], csv["E_mean_10Hz"], rtol=1e-6)


def test_partial_dataset_of_a_stopped_study(tmp_path):
    from pfcmc.study import run
    from pfcmc.study.runner import plan
    from pfcmc.study.store import sample_path
    from _study_fakes import fake_table, study_dict

    out = tmp_path / "fake"
    full = run(study_dict(), out, jobs=1, stages=fake_table())
    p = plan(study_dict())
    gone = p.samples[1]
    sample_path(out, gone.sample_id).unlink()
    part = paper.partial_dataset(out)
    st = part["status"].values
    assert st[gone.set_index, gone.replicate] == "pending"
    assert (st == "done").sum() == st.size - 1
    ok = st == "done"
    np.testing.assert_array_equal(part["E_abs"].values[ok], full["E_abs"].values[ok])
    tab = paper.set_summary(part)
    assert tab.loc[gone.set_index, "n_done"] == part.sizes["replicate"] - 1


def test_mesh_areas_from_the_stage_cache(tmp_path):
    from pfcmc.meshing.mesher import PHASE_MORTAR
    from pfcmc.study import run
    from pfcmc.study.cache import StageCache
    from pfcmc.study.runner import plan
    from pfcmc.study.stages import decode_mesh
    from _study_fakes import fake_table, study_dict

    out = tmp_path / "fake"
    run(study_dict(), out, jobs=1, stages=fake_table())
    tab = paper.mesh_areas(out)
    p = plan(study_dict())
    cache = StageCache(out / "cache")
    for i in range(len(p.sets)):
        vals = []
        for s in p.samples:
            if s.set_index == i:
                m = decode_mesh(*cache.load("mesh", s.keys["mesh"]))
                x0, y0, x1, y1 = m.window
                vals.append(100 * m.element_areas()[m.phase == PHASE_MORTAR].sum() / ((x1 - x0) * (y1 - y0)))
        assert all(v > 0 for v in vals)
        assert tab.loc[i, "mesh_n"] == len(vals) == p.study.replicates
        assert tab.loc[i, "mesh_mortar_mean"] == pytest.approx(np.mean(vals), rel=1e-12)
        assert tab.loc[i, "mesh_mortar_std"] == pytest.approx(np.std(vals, ddof=1), rel=1e-9, abs=1e-12)


def test_paired_ratios_cancel_the_replicate_effect():
    # noise-free surface times a factor per replicate (its stones), the same in every set:
    # the set means mix both, the paired ratios recover the surface alone
    ds = _noise_free(seed=5, failed=[(3, 0)])
    c = np.array([0.5, 1.0, 3.0])
    ds["E_abs"] = ds["E_abs"] * xr.DataArray(c, dims="replicate")
    r = paper.paired_ratios(ds, {"friction": 0.40, "drop_height": 10.0})
    g = _g()
    ref = int(np.flatnonzero(np.isclose(ds["friction"].values, 0.4) & np.isclose(ds["drop_height"].values, 10.0))[0])
    np.testing.assert_allclose(r["ratio_gmean"], (1 + g) / (1 + g[ref]), rtol=1e-12)
    np.testing.assert_allclose(r["ratio_min"], r["ratio_max"], rtol=1e-12)
    assert r.loc[ref, "ratio_gmean"] == pytest.approx(1.0)
    assert r.loc[3, "ratio_n"] == ds.sizes["replicate"] - 1
    assert paper.set_summary(ds).loc[0, "E_std_10Hz"] > 100  # the replicate factor shows in the plain std
    with pytest.raises(ConfigError):
        paper.paired_ratios(ds, {"friction": 0.40})  # names three sets


def test_partial_dataset_planned_with_another_replicate_count(tmp_path):
    import yaml

    from pfcmc.study import run
    from _study_fakes import fake_table, study_dict

    out = tmp_path / "fake"
    full = run(study_dict(), out, jobs=1, stages=fake_table())  # 2 replicates
    (out / "study.yaml").write_text(yaml.safe_dump(study_dict(replicates=1)))  # a later run asked for 1
    y = tmp_path / "full.yaml"
    y.write_text(yaml.safe_dump(study_dict()))
    one = paper.partial_dataset(out)
    both = paper.partial_dataset(out, y)
    assert one.sizes["replicate"] == 1 and both.sizes["replicate"] == 2
    assert (both["status"].values == "done").all()
    np.testing.assert_array_equal(both["E_abs"].values, full["E_abs"].values)
