import subprocess
import sys

import numpy as np
import pytest

from pfcmc import ConfigError, PfcmcError, geometry as geo
from pfcmc.aggregates.aggregate_set import AggregateSet
from pfcmc.cli import main


def test_config_error_names_field_value_and_allowed():
    e = ConfigError("shape.v_min", 20, "an integer <= shape.v_max = 15")
    assert isinstance(e, PfcmcError)
    s = str(e)
    assert "shape.v_min" in s and "20" in s and "<= shape.v_max = 15" in s


def test_version_command(capsys):
    with pytest.raises(SystemExit) as ex:
        main(["--version"])
    assert ex.value.code == 0
    from pfcmc import __version__

    assert __version__ in capsys.readouterr().out


def test_module_entry_point_runs():
    r = subprocess.run([sys.executable, "-m", "pfcmc", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and "pfcmc" in r.stdout


def test_polygon_measures_of_unit_square_and_triangle():
    sq = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    assert geo.area(sq) == pytest.approx(2.0)
    assert np.allclose(geo.centroid(sq), [1.0, 0.5])
    # polar moment of a b x h rectangle: b h (b^2 + h^2) / 12
    assert geo.second_moment_about_centroid(sq) == pytest.approx(2 * 1 * (4 + 1) / 12)
    tri = np.array([[0, 0], [3, 0], [0, 3]], float)
    assert np.allclose(geo.centroid(tri), [1, 1])
    assert geo.signed_area(tri[::-1]) == pytest.approx(-4.5)


def test_ragged_round_trip_and_aggregate_set_save_load(tmp_path):
    rng = np.random.default_rng(0)
    polys = [rng.random((k, 2)) + [0, 0] for k in (3, 5, 7)]
    polys = [geo.ccw(p) for p in polys]
    c, o = geo.to_ragged(polys)
    back = geo.from_ragged(c, o)
    assert all(np.array_equal(a, b) for a, b in zip(polys, back))
    s = AggregateSet(polys, size=np.ones(3), size_class=np.zeros(3, int), box=(100, 300), AI=np.zeros(3), FI=np.zeros(3))
    s2 = AggregateSet.load(s.save(tmp_path / "a.npz"))
    assert s.equals(s2)
    t = s.translated(1.5, -2.0)
    assert np.allclose(t.centroids() - s.centroids(), [1.5, -2.0])
    assert np.allclose(t.areas(), s.areas())
