"""One full-window FEM solve, printed on one line: for A/B timings of two checkouts on one machine.

The host's speed drifts by +-20 % over minutes, so two versions are compared
by alternating fresh processes in one time window, not by tables measured
hours apart. Run as a script so that ``PYTHONPATH`` picks the checkout::

    for i in 1 2 3; do for c in /path/to/old /path/to/new; do
      PYTHONPATH=$c .venv/bin/python pfcmc/bench/ab.py --preset standard [--fields]; done; done

The mesh is the full 100 x 150 mm window of deposit seed 0 (friction 0.4),
built by this checkout's pipeline and cached in ``results/bench_fem/cache``
(:func:`pfcmc.bench.fem.mesh_for`) by the checkout that runs first; one BLAS
thread; 4, 10 and 16 Hz. Printed: the checkout, preset, fields, wall s of
``fem.solve``, its assembly, the peak resident memory and |E*| at 10 Hz.
"""
from __future__ import annotations

import argparse
import pickle
import resource
import time
from pathlib import Path


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="standard")
    ap.add_argument("--fields", action="store_true")
    ap.add_argument("--cache", default="results/bench_fem/cache")
    a = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits

    import pfcmc
    from pfcmc import fem
    from pfcmc.presets import preset

    mp, fp = preset(a.preset)
    fn = Path(a.cache) / f"ab_mesh_{a.preset}.pkl"
    if fn.exists():
        m = pickle.loads(fn.read_bytes())
    else:
        from pfcmc.bench.fem import packing_for
        from pfcmc.mesh import mesh

        fn.parent.mkdir(parents=True, exist_ok=True)
        m = mesh(packing_for(0, {"cache": a.cache}), mp)
        fn.write_bytes(pickle.dumps(m))
    with threadpool_limits(1):
        t0 = time.perf_counter()
        r = fem.solve(m, [4.0, 10.0, 16.0], fp, fields=a.fields)
        t = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"{Path(pfcmc.__file__).parent.parent} {a.preset} fields={a.fields} {t:.2f} s "
          f"assemble {r.timings['assemble_s']:.2f} s peak {peak:.0f} MiB |E*|(10 Hz) {abs(r.E_star[1]):.6f} MPa")


if __name__ == "__main__":
    main()
