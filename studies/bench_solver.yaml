# The linear solve against the best sparse direct solvers from PyPI and an
# independent FE code: the same complex symmetric system
# K(w) = Ka + G*(w) Km of a deposited sample's mesh at 4, 10, 16 Hz, solved by
# SciPy SuperLU and MKL PARDISO (pfcmc.fem.linalg.solvers; 1 and 2 threads; ordering and
# symbolic analysis fresh at every frequency or reused from the first), by the
# "reuse" strategy (one real SPD factorisation as GMRES preconditioner), and by
# NGSolve (own P2 space, assembly and sparse Cholesky) on the same mesh.
# Each row in a fresh process: peak_MiB includes the assembled system.
# Rebuild: .venv/bin/pfcmc bench studies/bench_solver.yaml
# results/bench_solver.md was measured with PARDISO's METIS ordering; the default
# is minimum degree since (results/bench_solver_ordering.md: 5-20 % less CPU).
kind: benchmark
benchmark: solver
seeds: [0]
friction: 0.4
drop_height: 0.0
frequencies: [4.0, 10.0, 16.0]
# the deposited packings and meshes of bench_fem (same samples, same meshes)
cache: results/bench_fem/cache
mesh: {min_angle: 0.0}
cases:
  - {window: [30.0, 45.0], presets: [draft, standard], backends: [superlu, pardiso], threads: [1, 2],
     analysis: [fresh, reuse], strategies: [direct, reuse], ngsolve: true}
  - {window: null, presets: [draft], backends: [superlu, pardiso], threads: [1, 2],
     analysis: [fresh, reuse], strategies: [direct, reuse], ngsolve: true}
  # SuperLU needs 6.3 GB here (results/bench_fem.md), over the 6 GB per process
  # of this shared machine: PARDISO only
  - {window: null, presets: [standard], backends: [pardiso], threads: [1, 2],
     analysis: [reuse], strategies: [direct], ngsolve: false}
