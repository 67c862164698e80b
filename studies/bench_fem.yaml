# Cost of the FEM solve per sample, three frequencies, one BLAS thread, each
# solve in a fresh process (peak resident memory). Target for the
# standard preset: <= 5 s per sample and <= 1.5 GB.
# Solvers: "sweep" (the default: one real SPD factorisation + reduced-basis
# projection, pfcmc.fem.linalg.sweep), "reuse" (one real SPD factorisation + GMRES per
# frequency) and "direct" (one complex factorisation per frequency), all with
# the default backend (MKL PARDISO where installed). Time-domain Prony
# reference at 10 Hz: its error against the frequency domain and cost ratio.
kind: benchmark
benchmark: fem
seeds: [0]
friction: 0.4
drop_height: 0.0
frequencies: [4.0, 10.0, 16.0]
cases:
  - {window: [30.0, 45.0], presets: [draft, standard], solvers: [sweep, reuse, direct]}
  # the paper's whole 100 x 150 mm window
  - {window: null, presets: [draft, standard], solvers: [sweep, direct]}
timedomain: {preset: draft, steps_per_cycle: 100, cycles: 4, fit_cycles: 1}
cache: results/bench_fem/cache
# each frequency-domain solve twice in its process: warm_3f_s is the second (a study worker after its
# first sample), solve_3f_s the first
repeat: 2
# the mesher's sliver gate is off here: slivers are measured, not refused
mesh: {min_angle: 0.0}
