"""Benchmark files: bad cases are refused by name before anything runs; the packing comparison's KS
summary compares each case with the first."""
import pytest

from pfcmc.errors import ConfigError


def test_a_bad_case_key_or_revision_is_refused_by_name():
    from pfcmc.bench import runner

    base = {"study": "studies/quick.yaml", "preset": "draft", "replicates": 1, "jobs": [1]}
    with pytest.raises(ConfigError, match="cases.revision"):
        runner.run({**base, "cases": [{"name": "x", "revision": "HEAD"}]})
    with pytest.raises(ConfigError, match="cases.code"):
        runner.run({**base, "cases": [{"name": "x", "code": "no-such-revision-0000"}]})
    with pytest.raises(ConfigError, match="study"):
        runner.run({**base, "study": "studies/no_such_study.yaml"})


def test_packing_ks_refuses_bad_cases_and_finds_no_difference_between_equal_settings():
    from pfcmc.bench import packing_ks

    small = {"friction": 0.35, "box": {"width": 30.0, "window": [30.0, 10.0]}}
    with pytest.raises(ConfigError, match="cases"):
        packing_ks.run({"seeds": 3, "deposit": small, "cases": [{"name": "only one"}]})
    with pytest.raises(ConfigError, match="cases.engines"):
        packing_ks.run({"seeds": 3, "deposit": small, "cases": [{"name": "a"}, {"name": "b", "engines": {}}]})
    with pytest.raises(ConfigError, match="cases.engine.*one of"):
        packing_ks.run({"seeds": 3, "deposit": small, "cases": [{"name": "a"}, {"name": "b", "engine": "box9"}]})
    with pytest.raises(ConfigError, match="engine_options.*iterations.*substeps"):
        packing_ks.run({"seeds": 3, "deposit": small,
                        "cases": [{"name": "a"}, {"name": "b", "engine": "box2d3", "engine_options": {"iterations": 4}}]})
    with pytest.raises(ConfigError, match="deposit.engine.shape_model"):
        packing_ks.run({"seeds": 3, "deposit": small,
                        "cases": [{"name": "a"}, {"name": "b", "deposit": {"engine": {"shape_model": "disk"}}}]})
    # the same setting twice: the same piles (deterministic), so KS finds nothing (statistic 0, p 1)
    df = packing_ks.run({"seeds": 3, "jobs": 1, "deposit": small, "cases": [{"name": "a"}, {"name": "a again"}]})
    s = df[df["seed"] == "3 piles"].set_index("case")
    assert s.loc["a again", "KS_AV"] == 0.0 and s.loc["a again", "p_CN"] == 1.0
    piles = df[df["seed"] != "3 piles"]
    a, b = piles[piles["case"] == "a"], piles[piles["case"] == "a again"]
    assert list(a["AV"]) == list(b["AV"]) and list(a["ACL"]) == list(b["ACL"])
