# The frequency sweep (pfcmc.fem.linalg.sweep, FemParams.solver.method "sweep", the default since
# this table) against one complex factorisation per frequency (analysis reused)
# and GMRES on a reused real factor: same meshes, MKL PARDISO, one thread,
# 4/10/16 Hz. Each row in a fresh process: peak_MiB includes the assembled system.
# Rebuild: .venv/bin/pfcmc bench studies/bench_sweep.yaml
kind: benchmark
benchmark: solver
seeds: [0]
friction: 0.4
drop_height: 0.0
frequencies: [4.0, 10.0, 16.0]
cache: results/bench_fem/cache
mesh: {min_angle: 0.0}
cases:
  - {window: [30.0, 45.0], presets: [draft, standard], backends: [pardiso], threads: [1],
     analysis: [reuse], strategies: [direct, reuse, sweep], ngsolve: false}
  - {window: null, presets: [draft, standard], backends: [pardiso], threads: [1],
     analysis: [reuse], strategies: [direct, sweep], ngsolve: false}
