"""One full-window FEM solve, printed on one line: for A/B timings of two checkouts on one machine.

The host's speed drifts by +-20 % over minutes, so two versions are compared
by alternating fresh processes in one time window, not by tables measured
hours apart. Run as a script so that ``PYTHONPATH`` picks the checkout::

    for i in 1 2 3; do for c in /path/to/old /path/to/new; do
      PYTHONPATH=$c .venv/bin/python pfcmc/bench/ab.py --preset standard [--fields]; done; done

A checkout from ``git worktree add`` needs its compiled module built in place
first (``.venv/bin/python setup.py build_ext --inplace`` in it) where it has
``pfcmc/fem/linalg/_node_blocks.pyx``.

The mesh is the full 100 x 150 mm window of deposit seed 0 (friction 0.4),
built by this checkout's pipeline and cached in ``results/bench_fem/cache``
(:func:`pfcmc.bench.fem.mesh_for`) by the checkout that runs first; one BLAS
thread; 4, 10 and 16 Hz. Printed: the checkout, preset, fields, wall s of
``fem.solve``, its assembly, the peak resident memory and |E*| at 10 Hz.

``--repeat N`` solves the mesh N times in the one process (the later solves
are what a study worker pays per sample after its first); ``--ordering``
sets ``SolverParams.ordering``; ``--breakdown`` also prints each step's wall time
(assembly, node blocks, the mesh ordering, ``Ka + c Km``, PARDISO's analysis,
factorisation and triangular solves, the sweep's products, Gram-Schmidt and
true residuals).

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
    ap.add_argument("--repeat", type=int, default=1,
                    help="solve the mesh this many times in the process (the later ones: a study worker's cost)")
    ap.add_argument("--ordering", default=None, help="SolverParams.ordering (default: the preset's)")
    ap.add_argument("--breakdown", action="store_true",
                    help="also print the wall time of each step of every solve (assembly, PARDISO phases, sweep)")
    a = ap.parse_args(argv)
    from threadpoolctl import threadpool_limits

    import pfcmc
    from pfcmc.fem import modulus as fem
    from pfcmc.fem.presets import preset

    mp, fp = preset(a.preset)
    fn = Path(a.cache) / f"ab_mesh_{a.preset}.pkl"
    if fn.exists():
        m = pickle.loads(fn.read_bytes())
    else:
        from pfcmc.bench.fem import packing_for
        from pfcmc.meshing.mesher import mesh

        fn.parent.mkdir(parents=True, exist_ok=True)
        m = mesh(packing_for(0, {"cache": a.cache}), mp)
        fn.write_bytes(pickle.dumps(m))
    if a.tolerances:
        with threadpool_limits(1):
            _tolerances(m, fp)
        return
    if a.ordering is not None:

        fp = fp.replaced(solver={"ordering": a.ordering})
    steps = _instrument() if a.breakdown else None
    with threadpool_limits(1):
        for _ in range(max(1, a.repeat)):
            if steps is not None:
                steps.clear()
            t0 = time.perf_counter()
            r = fem.solve(m, [4.0, 10.0, 16.0], fp, fields=a.fields)
            t = time.perf_counter() - t0
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
            print(f"{Path(pfcmc.__file__).parent.parent} {a.preset} fields={a.fields} {t:.2f} s "
                  f"assemble {r.timings['assemble_s']:.2f} s peak {peak:.0f} MiB |E*|(10 Hz) {abs(r.E_star[1]):.6f} MPa")
            if steps is not None:
                print("  " + " ".join(f"{k} {v:.3f}" for k, v in steps.items()))


def _instrument() -> dict:
    """Wrap the steps of a solve so that each adds its wall time to the returned dict (``--breakdown``).

    Only names that exist in the checkout are wrapped (older checkouts lack some).
    """
    import functools

    from pfcmc.fem import modulus as fem
    from pfcmc.fem.linalg import solvers as linsolve, block_assembly as nodepairs, sweep

    steps: dict = {}
    targets = [(fem, "assemble", "assemble"), (linsolve, "block_upper_sum", "Ka+cKm"),
               (linsolve._Pardiso, "__init__", "pardiso_analysis"), (linsolve._Pardiso, "factor", "pardiso_factor"),
               (linsolve._Pardiso, "_solve", "pardiso_solves"), (sweep._Basis, "extend", "sweep_products"),
               (sweep._Basis, "residuals", "sweep_residuals"), (sweep._Basis, "orthonormalise", "sweep_gram_schmidt"),
               (nodepairs, "assemble_blocks", "node_blocks")]
    if hasattr(fem, "_ordering"):
        targets.append((fem, "_ordering", "ordering"))
    for owner, name, label in targets:
        if not hasattr(owner, name):
            continue
        f = getattr(owner, name)

        def timed(*args, _f=f, _label=label, **kw):
            t = time.perf_counter()
            try:
                return _f(*args, **kw)
            finally:
                steps[_label] = steps.get(_label, 0.0) + time.perf_counter() - t

        setattr(owner, name, functools.wraps(f)(timed))
    if hasattr(fem, "block_upper_sum"):
        fem.block_upper_sum = linsolve.block_upper_sum  # fem imported the name before it was wrapped
    return steps


def _tolerances(m, fp) -> None:

    import numpy as np

    from pfcmc.fem import modulus as fem

    freqs = [4.0, 10.0, 16.0]

    def run(fields, **kw):
        t0 = time.perf_counter()
        r = fem.solve(m, freqs, fp.replaced(solver=kw), fields=fields)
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
