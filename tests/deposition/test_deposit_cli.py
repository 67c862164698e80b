"""``pfcmc deposit`` CLI, Packing persistence and the pile picture."""
from __future__ import annotations

import numpy as np

from pfcmc.cli import main
from pfcmc.deposition.engine import DepositParams, deposit
from deposit_sets import random_set
from pfcmc.deposition.packing import Packing


def test_packing_round_trip(tmp_path):
    pk = deposit(random_set(20, 1, box_width=25.0),
                 DepositParams(box={"width": 25.0, "window": (25.0, 3.0), "floor_margin": 1.0}, settling={"max_time": 0.5}))
    q = Packing.load(pk.save(tmp_path / "p.npz"))
    assert q.n == pk.n and q.window == pk.window and q.film == pk.film
    assert all(np.array_equal(a, b) for a, b in zip(pk.polygons, q.polygons))
    assert q.diagnostics == pk.diagnostics


def test_cli_deposit_set_png_and_out(tmp_path, capsys):
    f = random_set(25, 3, box_width=25.0).save(tmp_path / "set.npz")
    png, out = tmp_path / "pile.png", tmp_path / "pk.npz"
    rc = main(["deposit", "--set", str(f), "--box-width", "25", "--window", "25", "3", "--floor-margin", "1",
               "--max-time", "0.6", "--png", str(png), "--out", str(out)])
    text = capsys.readouterr().out
    pk = Packing.load(out)
    assert rc == (0 if pk.diagnostics.settled else 1)
    assert png.stat().st_size > 1000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"{pk.n} stones" in text
    assert pk.window == (0.0, 1.0, 25.0, 4.0)


def test_cli_short_pile_is_an_error_exit(tmp_path, capsys):
    f = random_set(10, 3, box_width=25.0).save(tmp_path / "set.npz")
    rc = main(["deposit", "--set", str(f), "--box-width", "25", "--window", "25", "100", "--max-time", "0.5"])
    assert rc == 2
    assert "short by" in capsys.readouterr().err
