"""One full-window FEM solve, printed on one line: for A/B timings of two checkouts on one machine.

The host's speed drifts by +-20 % over minutes, so two versions are compared
by alternating fresh processes in one time window, not by tables measured
hours apart. Run as a script so that ``PYTHONPATH`` picks the checkout::

    for i in 1 2 3; do for c in /path/to/old /path/to/new; do
      PYTHONPATH=$c .venv/bin/python pfcmc/bench/ab.py --preset standard [--fields]; done; done

A checkout from ``git worktree add`` needs its compiled module built in place
first (``.venv/bin/python setup.py build_ext --inplace`` in it) where it has
``pfcmc/_blocks.pyx``.

The mesh is the full 100 x 150 mm window of deposit seed 0 (friction 0.4),
built by this checkout's pipeline and cached in ``results/bench_fem/cache``
(:func:`pfcmc.bench.fem.mesh_for`) by the checkout that runs first; one BLAS
thread; 4, 10 and 16 Hz. Printed: the checkout, preset, fields, wall s of
``fem.solve``, its assembly, the peak resident memory and |E*| at 10 Hz.

``--tolerances`` instead prints, for the sweep's stopping tolerances, what
each costs and what it changes against a sweep to 1e-9: with fields, per
``sweep_energy_tol``, the basis, triangular solves, wall s, the |E*| error,
the largest element von Mises error (relative, elements above 1 % of the
peak) and stone mean stress error; without, per ``sweep_output_tol`` (energy
criterion off), the basis, solves, the certified compliance bound and the
true |E*| error (the numbers behind the ``FemParams`` defaults).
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
    ap.add_argument("--tolerances", action="store_true", help="the sweep tolerance table instead of one timing")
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
    if a.tolerances:
        with threadpool_limits(1):
            _tolerances(m, fp)
        return
    with threadpool_limits(1):
        t0 = time.perf_counter()
        r = fem.solve(m, [4.0, 10.0, 16.0], fp, fields=a.fields)
        t = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"{Path(pfcmc.__file__).parent.parent} {a.preset} fields={a.fields} {t:.2f} s "
          f"assemble {r.timings['assemble_s']:.2f} s peak {peak:.0f} MiB |E*|(10 Hz) {abs(r.E_star[1]):.6f} MPa")


def _tolerances(m, fp) -> None:
    import dataclasses

    import numpy as np

    from pfcmc import fem

    freqs = [4.0, 10.0, 16.0]

    def run(fields, **kw):
        t0 = time.perf_counter()
        r = fem.solve(m, freqs, dataclasses.replace(fp, **kw), fields=fields)
        return r, time.perf_counter() - t0

    ref, _ = run(True, sweep_energy_tol=1e-9)
    big = ref.von_mises > 0.01 * ref.von_mises.max(axis=1, keepdims=True)
    for tol in (1e-6, 1e-5, 1e-4, 1e-3):
        r, t = run(True, sweep_energy_tol=tol)
        g = r.info["sweep_groups"][0]
        e_vm = np.max(np.abs(r.von_mises - ref.von_mises)[big] / ref.von_mises[big])
        e_ps = np.max(np.abs(r.particle_stress - ref.particle_stress)) / np.abs(ref.particle_stress).max()
        print(f"fields energy_tol {tol:g}: basis {g['basis']} solves {g['triangular_solves']} {t:.2f} s "
              f"|E*| {np.max(np.abs(r.E_star / ref.E_star - 1)):.1e} von Mises {e_vm:.1e} stone means {e_ps:.1e}")
    for tol in (1e-9, 1e-8, 1e-7, 1e-6):
        r, t = run(False, sweep_output_tol=tol, sweep_energy_tol=None)
        g = r.info["sweep_groups"][0]
        print(f"|E*| only output_tol {tol:g}: basis {g['basis']} solves {g['triangular_solves']} {t:.2f} s "
              f"bound {max(g['compliance_bound']):.1e} |E*| {np.max(np.abs(r.E_star / ref.E_star - 1)):.1e}")


if __name__ == "__main__":
    main()
