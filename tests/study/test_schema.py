"""Study file validation: messages name the field; parameter-set designs."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from pfcmc.errors import ConfigError
from pfcmc.study.sampling import coord_names, parameter_sets
from pfcmc.study.schema import Study, json_schema, load_study, parse_study

ROOT = Path(__file__).resolve().parents[2]


def base(**over):
    d = {"name": "t", "seed": 1, "replicates": 2}
    d.update(over)
    return d


def err(d) -> ConfigError:
    with pytest.raises(ConfigError) as e:
        st = parse_study(d)
        parameter_sets(st)
    return e.value


def test_unknown_top_level_key_lists_valid_keys():
    e = err(base(replicats=3))
    assert e.field == "replicats"
    for k in ("replicates", "mixture", "deposition", "parameters", "outputs"):
        assert k in e.allowed


def test_unknown_nested_key_names_path_and_lists_section_keys():
    e = err(base(deposition={"fricton": 0.4}))
    assert e.field == "deposition.fricton"
    assert "friction" in e.allowed and "drop_height" in e.allowed and "window" in e.allowed
    e = err(base(mixture={"shape": {"vmin": 3}}))
    assert e.field == "mixture.shape.vmin" and "v_min" in e.allowed
    e = err(base(parameters={"method": "grid", "values": {"deposition.friction": [0.1]}, "extra": 1}))
    assert e.field == "parameters.extra" and "values" in e.allowed


def test_wrong_types_name_the_field():
    e = err(base(replicates="three"))
    assert e.field == "replicates" and e.value == "three"
    e = err(base(fem={"frequencies": "ten"}))
    assert e.field == "fem.frequencies"
    e = err(base(deposition={"window": [100]}))
    assert e.field.startswith("deposition.window")


def test_out_of_range_values_name_the_field():
    e = err(base(deposition={"restitution": 1.5}))
    assert e.field == "deposition.restitution" and e.value == 1.5 and "1" in e.allowed
    e = err(base(replicates=0))
    assert e.field == "replicates"
    e = err(base(fem={"frequencies": [10, -4]}))
    assert e.field == "fem.frequencies"
    e = err(base(mixture={"shape": {"v_min": 12, "v_max": 8}}))
    assert e.field == "mixture.shape" and "v_min" in e.allowed
    e = err(base(deposition={"box": [50, 300], "window": [100, 150]}))
    assert e.field == "deposition" and "window width" in e.allowed
    e = err(base(fem={"preset": "fast"}))
    assert e.field == "fem.preset" and "draft" in e.allowed


def test_missing_required_field():
    e = err({"name": "t", "seed": 1})
    assert e.field == "replicates" and "required" in e.allowed


def test_several_problems_are_all_reported():
    e = err(base(replicates=-1, deposition={"friction": -2}))
    assert "more problem" in str(e) and "deposition.friction" in str(e)


def test_empty_grid_names_the_parameter():
    e = err(base(parameters={"method": "grid", "values": {"deposition.friction": []}}))
    assert e.field == "parameters.values" and "deposition.friction" in e.allowed
    e = err(base(parameters={"method": "grid", "values": {}}))
    assert e.field == "parameters.values"
    e = err(base(parameters={"method": "list", "sets": []}))
    assert e.field == "parameters.sets"


def test_grid_value_out_of_range_names_path_and_index():
    e = err(base(parameters={"method": "grid", "values": {"deposition.friction": [0.0, -0.4]}}))
    assert e.field == "parameters.values.deposition.friction[1]" and e.value == -0.4
    e = err(base(parameters={"method": "list", "sets": [{"deposition.drop_height": 1}, {"deposition.drop_height": "x"}]}))
    assert e.field == "parameters.sets[1].deposition.drop_height"


def test_unknown_parameter_path_lists_valid_paths():
    e = err(base(parameters={"method": "grid", "values": {"deposition.phi": [0.1]}}))
    assert e.field == "parameters.values.deposition.phi"
    assert "deposition.friction" in e.allowed and "mixture.shape.elong" in e.allowed
    e = err(base(parameters={"method": "grid", "values": {"fem.frequencies": [[4]]}}))
    assert "fem.frequencies" not in e.allowed  # frequency is a dimension, not a set parameter
    e = err(base(parameters={"method": "sobol", "n": 4, "ranges": {"seed": [0, 1]}}))
    assert e.field == "parameters.ranges.seed"


def test_unknown_method():
    e = err(base(parameters={"method": "random", "n": 3}))
    assert e.field.startswith("parameters")


def test_grid_is_the_cartesian_product_first_key_slowest():
    st = parse_study(base(parameters={"method": "grid", "values": {
        "deposition.friction": [0, 0.35, 0.4, 0.7], "deposition.drop_height": [0, 10, 15]}}))
    sets = parameter_sets(st)
    assert len(sets) == 12
    pairs = [(s.overrides["deposition.friction"], s.overrides["deposition.drop_height"]) for s in sets]
    assert pairs == [(f, h) for f in (0.0, 0.35, 0.4, 0.7) for h in (0.0, 10.0, 15.0)]
    # ints are canonicalised to floats (identity must not depend on 0 vs 0.0)
    assert all(isinstance(v, float) for p in pairs for v in p)
    assert sets[5].resolved["deposition"]["friction"] == 0.35
    assert sets[5].resolved["deposition"]["restitution"] == 0.3  # base value kept
    assert [s.index for s in sets] == list(range(12))


def test_default_is_one_set_of_base_values():
    sets = parameter_sets(parse_study(base(deposition={"friction": 0.7})))
    assert len(sets) == 1 and sets[0].overrides == {} and sets[0].resolved["deposition"]["friction"] == 0.7


@pytest.mark.parametrize("method", ["lhs", "sobol"])
def test_qmc_designs_cover_ranges_and_are_seeded(method):
    d = base(parameters={"method": method, "n": 8, "seed": 3,
                         "ranges": {"deposition.friction": [0.0, 0.7], "deposition.drop_height": [0.0, 15.0]}})
    sets = parameter_sets(parse_study(d))
    x = np.array([[s.overrides["deposition.friction"], s.overrides["deposition.drop_height"]] for s in sets])
    assert x.shape == (8, 2)
    assert (x[:, 0] >= 0).all() and (x[:, 0] <= 0.7).all() and (x[:, 1] >= 0).all() and (x[:, 1] <= 15).all()
    # stratification: each of the 8 equal bins of each dimension holds exactly one point
    for c, hi in enumerate((0.7, 15.0)):
        bins = np.floor(x[:, c] / hi * 8).astype(int)
        assert sorted(bins) == list(range(8))
    again = parameter_sets(parse_study(d))
    assert [s.overrides for s in again] == [s.overrides for s in sets]
    d["parameters"]["seed"] = 4
    other = parameter_sets(parse_study(d))
    assert [s.overrides for s in other] != [s.overrides for s in sets]


def test_qmc_rounds_integer_fields():
    d = base(parameters={"method": "lhs", "n": 5, "seed": 0, "ranges": {"mixture.shape.v_max": [10, 20]}})
    vals = [s.overrides["mixture.shape.v_max"] for s in parameter_sets(parse_study(d))]
    assert all(isinstance(v, int) and 10 <= v <= 20 for v in vals)


def test_coordinate_names_use_last_component_unless_they_clash():
    assert coord_names(["deposition.friction", "deposition.drop_height"]) == {
        "deposition.friction": "friction", "deposition.drop_height": "drop_height"}
    assert coord_names(["coating.thickness", "fem.thickness"]) == {
        "coating.thickness": "coating_thickness", "fem.thickness": "fem_thickness"}


def test_every_schema_field_has_a_description():
    schema = json_schema()
    missing = []

    def walk(name, node):
        for k, v in node.get("properties", {}).items():
            if not v.get("description"):
                missing.append(f"{name}.{k}")
    walk("Study", schema)
    for name, node in schema.get("$defs", {}).items():
        walk(name, node)
    assert not missing, missing
    json.dumps(schema)


def test_schema_cli_prints_json(capsys):
    from pfcmc.cli import main

    assert main(["schema"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert "deposition" in s["properties"] and "replicates" in s["required"]


@pytest.mark.parametrize("name", ["quick", "paper_calibration", "paper_validation", "monte_carlo", "contact_gap", "master_curve",
                                  "window_size"])
def test_shipped_studies_are_valid(name):
    st = load_study(ROOT / "studies" / f"{name}.yaml")
    assert st.name == name
    assert st.source == (ROOT / "studies" / f"{name}.yaml").read_text()
    sets = parameter_sets(st)
    if name == "paper_calibration":
        assert len(sets) == 12 and st.replicates == 3 and st.fem.frequencies == [4.0, 10.0, 16.0]
        assert st.deposition.film == 0.0 and st.fem.preset == "fine"  # the paper's procedure, at the sizes of its tables
        assert sorted({s.overrides["deposition.friction"] for s in sets}) == [0.0, 0.35, 0.4, 0.7]
        assert sorted({s.overrides["deposition.drop_height"] for s in sets}) == [0.0, 10.0, 15.0]
    if name == "paper_validation":
        assert st.fem.frequencies == [4.0, 10.0, 16.0]
    if name == "monte_carlo":
        assert st.replicates >= 100


def test_load_study_errors():
    with pytest.raises(ConfigError, match="study file"):
        load_study("/nonexistent/study.yaml")
    with pytest.raises(ConfigError, match="<study>"):
        parse_study(["not", "a", "mapping"])


def test_source_of_a_study_built_in_code_round_trips():
    st = parse_study(base(deposition={"friction": 0.35}))
    again = parse_study(yaml.safe_load(st.source))
    assert again == st
    assert isinstance(st, Study)


# ---------------------------------------------------------------- bad input: one clear error at load time
@pytest.mark.parametrize("text,field,says", [
    ("name: a\nseed: 1\nreplicates: 1\nreplicates: 2\n", "replicates", "lines 3 and 4"),
    ("name: a\nseed: 1\nreplicates: 1\ndeposition: {drop_height: true}\n", "deposition.drop_height", "valid number"),
    ('name: a\nseed: 1\nreplicates: 1\ndeposition: {friction: "5"}\n', "deposition.friction", "valid number"),
    ("seed: 1\nreplicates: 1\n", "name", "required"),
    ("name: a\nseed: 1\nreplicates: 100000\nparameters: {method: grid, values: {deposition.friction: [0.1, 0.2]}}\n",
     "<study>", "max_samples = 100000 samples, not 200000"),
])
def test_bad_study_files_are_one_line_errors_naming_the_field(tmp_path, text, field, says):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_study(f)
    assert e.value.field == field and says in str(e.value)
    assert "\n" not in str(e.value) and "seed" not in str(e.value.value)  # the study is not echoed


@pytest.mark.parametrize("table,says", [
    ({"sieves": [12.5, 9.5, 4.75], "passing": [100, 80, 90]}, "80.0 % at 9.5 mm, then 90.0 % at 4.75 mm"),
    ({"sieves": [12.5, 9.5, 4.75], "passing": [100, 180, 20]}, "got 180.0 % at the 9.5 mm sieve"),
    ({"sieves": [4.75, 9.5, 12.5], "passing": [20, 80, 100]}, "largest opening down, strictly (got 4.75 then 9.5"),
    ({"sieves": [12.5, 9.5, 4.75], "passing": [100, 80]}, "3 sieves, 2 passing values"),
    ({"sieves": [12.5, 0.0], "passing": [100, 80]}, "> 0 mm (got 0.0)"),
    ({"sieves": [12.5], "passing": [100]}, "at least two sieves"),
    ("fdt", "a gradation pfcmc ships ('fdot'"),
    (3, "or a sieve table"),
])
def test_bad_gradation_tables_say_what_is_wrong_with_them(table, says):
    e = err(base(mixture={"gradation": table}))
    assert e.field == "mixture.gradation" and says in str(e)
    assert "literal" not in str(e) and "function-after" not in str(e)  # not the union's inner workings
    assert len(e.problems) == 1  # not one problem per form the gradation could take


def test_a_gradation_table_with_an_unknown_key_lists_the_table_keys():
    e = err(base(mixture={"gradation": {"sieves": [12.5, 9.5], "passing": [100, 80], "extra": 3}}))
    assert e.field == "mixture.gradation.extra" and "valid keys: name, passing, sieves" in str(e)


def test_binary_study_file_is_refused_by_name(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ConfigError, match="UTF-8 text"):
        load_study(f)


def test_raised_max_samples_admits_a_big_study():
    st = parse_study(base(replicates=150_000, max_samples=200_000))
    assert st.n_sets * st.replicates == 150_000


@pytest.mark.parametrize("section,values", [
    ("deposition", {"restitution": 1.0}), ("deposition", {"density": 1e9}), ("deposition", {"drop_height": 2e4}),
    ("deposition", {"friction": 11.0}), ("deposition", {"film": 5.0}), ("coating", {"contact_gap": 0.2}),
    ("coating", {"contact_gap": 0.01}),
])
def test_the_schema_refuses_what_the_stages_refuse(section, values):
    """The stages own the limits: a value the deposition or mesh stage would refuse in every worker is
    refused at load, naming the field."""
    with pytest.raises(ConfigError) as e:
        parse_study(base(**{section: values}))
    assert e.value.field == f"{section}.{next(iter(values))}"


@pytest.mark.parametrize("section,values", [
    ("deposition", {"restitution": 0.99, "friction": 5.0, "density": 9.9e4, "drop_height": 9.9e3, "film": 4.9}),
    ("coating", {"contact_gap": 0.0}), ("coating", {"contact_gap": 0.016}), ("coating", {"contact_gap": 0.119}),
])
def test_every_schema_valid_value_is_stage_valid(section, values):
    """At the edges of what the schema takes, the stages take it too (a study never fails in the workers on
    a value its file was allowed to hold)."""
    from pfcmc.deposition.engine import DepositParams
    from pfcmc.meshing.mesher import MeshParams

    st = parse_study(base(**{section: values}))
    d, c = st.deposition, st.coating
    DepositParams(friction=d.friction, restitution=d.restitution, density=d.density, drop_height=d.drop_height,
                  film=d.film, box={"width": d.box[0], "window": d.window})
    MeshParams(film=c.thickness, contact_gap=c.contact_gap)
