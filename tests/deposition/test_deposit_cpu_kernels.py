"""The same seed deposits the same pile whatever BLAS kernel the CPU selects.

OpenBLAS picks its kernels by CPU (Haswell on an AVX2 machine, SkylakeX on
an AVX-512 one, ...) and each rounds a dot or matrix product differently in
the last bit. Deposition is chaotic: a stone mass one ulp off (its area by
``np.dot``) ends in another pile. The generator and the deposition therefore
use no BLAS call; this test runs the same small deposition in two
subprocesses, one forced to OpenBLAS's oldest x86-64 kernels
(``OPENBLAS_CORETYPE=Prescott``, SSE3), and compares the piles bit for bit.
(It failed before, when the area was ``np.dot``'s.)
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

_SCRIPT = r"""
from pfcmc.deposition.engine import DepositParams, make_packing
from pfcmc.aggregates.generator import GeneratorParams
dep = DepositParams(box={"width": 30.0, "window": (30.0, 12.0), "floor_margin": 3.0}, sizing={"height_allowance": 6.0},
                    settling={"max_time": 1.0})
p = make_packing(GeneratorParams(box=(30.0, 80.0)), dep, 3)
print(len(p.polygons), p.stones_digest())
"""


def _pile(coretype: str | None) -> str:
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-2000:])
    return out.stdout.strip().splitlines()[-1]


def _openblas() -> bool:
    from threadpoolctl import threadpool_info

    import numpy  # noqa: F401  (loads its BLAS)

    return any(i.get("internal_api") == "openblas" for i in threadpool_info())


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64") or not _openblas(),
                    reason="OPENBLAS_CORETYPE=Prescott selects x86-64 OpenBLAS kernels")
def test_pile_independent_of_blas_kernel():
    a = _pile(None)
    b = _pile("Prescott")
    assert int(a.split()[0]) > 10  # a pile, not an empty window
    assert a == b, f"default kernels: {a}; Prescott kernels: {b}"
