# PARDISO's fill-reducing ordering on the deposited samples' P2 meshes:
# minimum degree (iparm[1] = 0) against METIS nested dissection (2), analysis
# reused across the 3 frequencies, one thread. dE_rel is against the first row.
# Rebuild: .venv/bin/pfcmc bench studies/bench_solver_ordering.yaml
kind: benchmark
benchmark: solver
seeds: [0]
friction: 0.4
drop_height: 0.0
frequencies: [4.0, 10.0, 16.0]
cache: results/bench_fem/cache
mesh: {min_angle: 0.0}
cases:
  - {window: [30.0, 45.0], presets: [draft, standard], backends: [pardiso], threads: [1], analysis: [reuse],
     strategies: [direct], orderings: [metis, md]}
  - {window: null, presets: [draft, standard], backends: [pardiso], threads: [1], analysis: [reuse],
     strategies: [direct], orderings: [metis, md]}
