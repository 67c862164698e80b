# Cost of the FEM solve per sample, three frequencies, one BLAS thread, each
# solve in a fresh process (peak resident memory). Issue 5 goal for the
# standard preset: <= 5 s per sample and <= 1.5 GB.
# Solvers: "reuse" (one real SPD factorisation + GMRES per frequency) vs
# "direct" (one complex factorisation per frequency). Time-domain Prony
# reference at 10 Hz: its error against the frequency domain and cost ratio.
kind: benchmark
benchmark: fem
seeds: [0]
friction: 0.4
drop_height: 0.0
frequencies: [4.0, 10.0, 16.0]
cases:
  - {window: [30.0, 45.0], presets: [draft, standard], solvers: [reuse, direct]}
  # the paper's whole 100 x 150 mm window, default solver
  - {window: null, presets: [draft, standard], solvers: [direct]}
timedomain: {preset: draft, steps_per_cycle: 100, cycles: 4, fit_cycles: 1}
cache: results/bench_fem/cache
# the mesher's sliver gate is off here: slivers are measured, not refused
mesh: {min_angle: 0.0}
