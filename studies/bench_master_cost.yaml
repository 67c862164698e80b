# What a master curve costs against the three frequencies at 25 C: the master-curve study's three full
# windows (Phi 0.35, DH 0, fine preset, the master-curve study's own) solved once at 4/10/16 Hz and once over the AASHTO grid
# (5 temperatures x 6 frequencies, each at its reduced frequency), two workers on two cores, each case in
# a fresh folder (no stage cache: generation, deposition and meshing are paid in both), side by side in
# one run.
# Rebuild: pfcmc bench studies/bench_master_cost.yaml (on a machine doing nothing else)
kind: benchmark
benchmark: runner
study: studies/master_curve.yaml
preset: fine
replicates: 3
jobs: [2]
rounds: 1
cases:
  - {name: 3 frequencies at 25 C, set: {fem.temperatures: null, fem.shift: null, fem.frequencies: [4.0, 10.0, 16.0]}}
  - {name: master curve (AASHTO 5 x 6), set: {}}
